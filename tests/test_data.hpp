// Locating test data in the project's data/ folder: the committed Stanford bunny and the files
// scripts/test copies there from Debian packages (mricron-data, libcgal-demo).
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace pbvo::test {

/// Path of a data file such as "stanford-bunny/bun_zipper.ply"; fails the test with a message
/// saying where to get it when it is missing.
inline std::string dataFile(const std::string& relative) {
  const auto p = std::filesystem::path(PBVO_SOURCE_DIR) / "data" / relative;
  if (std::filesystem::exists(p)) return p.string();
  ADD_FAILURE() << "test data '" << relative << "' not found in " << PBVO_SOURCE_DIR
                << "/data: run scripts/test (it copies the files of Debian packages there)";
  return {};
}

inline std::string bunnyPath() {
  return dataFile("stanford-bunny/bun_zipper.ply");
}

/// A fresh empty folder under the build tree for files a test writes.
inline std::filesystem::path scratchDir(const std::string& name) {
  const auto dir = std::filesystem::path(PBVO_BINARY_DIR) / "test-scratch" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace pbvo::test
