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

/// A fresh empty folder under the build tree for files a test writes. It lies under the running
/// test's own folder: ctest runs tests in parallel, and a helper shared by two tests (one scene
/// written for both) would otherwise have one remove the other's files mid-run.
inline std::filesystem::path scratchDir(const std::string& name) {
  std::string test = "no-test";
  if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info()) {
    test = std::string(info->test_suite_name()) + "." + info->name();
    for (char& c : test)
      if (c == '/') c = '_';  // parameterised tests are named Prefix/Suite.Name/Index
  }
  const auto dir = std::filesystem::path(PBVO_BINARY_DIR) / "test-scratch" / test / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace pbvo::test
