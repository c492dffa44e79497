#include "pbvo/core/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "pbvo/core/error.hpp"

namespace pbvo {

namespace {

// ".NAME.tmp-PID-N.EXT" beside `path`: hidden, unique, and with the same extension so that
// writers choosing the format by extension still see it.
std::string temporaryPathFor(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path p(path);
  const std::string name = "." + p.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                           std::to_string(counter++) + p.extension().string();
  return (p.parent_path() / name).string();
}

void discardTemporary(const std::string& temporary) noexcept {
  std::remove(temporary.c_str());
}

void commitTemporary(const std::string& temporary, const std::string& path) {
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    const int err = errno;
    discardTemporary(temporary);
    throw Error(FileLoc{path}, std::string("cannot write the file: ") + std::strerror(err));
  }
}

}  // namespace

void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write,
                         bool binary) {
  const auto mode = binary ? std::ios::out | std::ios::binary : std::ios::out;
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    // A device or pipe such as /dev/stdout or /dev/null: nothing to replace, write straight to it
    // (renaming a temporary onto it would replace the device node itself).
    std::ofstream os(path, mode);
    if (!os) throw Error(FileLoc{path}, "cannot open for writing");
    write(os);
    os.flush();
    if (!os) throw Error(FileLoc{path}, "write failed");
    return;
  }
  const std::string tmp = temporaryPathFor(path);
  {
    std::ofstream os(tmp, mode);
    if (!os) {
      const int err = errno;
      throw Error(FileLoc{path}, std::string("cannot create the file: ") + std::strerror(err));
    }
    try {
      write(os);
      os.flush();
    } catch (...) {
      os.close();
      discardTemporary(tmp);
      throw;
    }
    if (!os) {
      os.close();
      discardTemporary(tmp);
      throw Error(FileLoc{path}, "write failed (disk full?)");
    }
  }
  commitTemporary(tmp, path);
}

void writeFileViaTemporary(const std::string& path,
                           const std::function<void(const std::string&)>& write) {
  const std::string tmp = temporaryPathFor(path);
  try {
    write(tmp);
  } catch (...) {
    discardTemporary(tmp);
    throw;
  }
  commitTemporary(tmp, path);
}

}  // namespace pbvo
