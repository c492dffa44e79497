// Shared by the libFuzzer harnesses: the loaders take paths, so each input is written to a file
// in a per-process folder on a RAM disk when there is one.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace pbvo::fuzz {

/// The folder <tmp>/pbvo-fuzz-<pid> (created on the first call) for this process's inputs.
inline const std::filesystem::path& inputDir() {
  static const std::filesystem::path dir = [] {
    std::error_code ec;
    const std::filesystem::path shm = "/dev/shm";
    const auto base =
        std::filesystem::is_directory(shm, ec) ? shm : std::filesystem::temp_directory_path();
    auto d = base / ("pbvo-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

/// Writes `data` to inputDir()/input<extension> and returns the path.
inline std::string writeInput(const std::uint8_t* data, std::size_t size,
                              const std::string& extension) {
  const std::string path = (inputDir() / ("input" + extension)).string();
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

}  // namespace pbvo::fuzz
