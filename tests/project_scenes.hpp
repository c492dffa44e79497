// Loading the committed scenes/*.yaml from a test on a clean checkout: the point set that
// scripts/render-figures extracts from the CT skull (data/extracted/skull.vdb) is not committed,
// so it is extracted here with the same options into a scratch folder searched before data/.
#pragma once

#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>

#include "pbvo/pbvo.hpp"
#include "test_data.hpp"

namespace pbvo::test {

/// The options of scripts/render-figures: iso 40%, epsilon 20%, radius 2 voxels.
inline ExtractOptions skullExtractOptions() {
  ExtractOptions o;
  o.iso = 40;
  o.isoPercent = true;
  o.epsilonPercent = 20;
  o.radius = 2;
  return o;
}

/// Writes <scratch>/extracted/skull.vdb and returns <scratch>, a folder of the running test's
/// own (ctest runs tests in parallel).
inline std::filesystem::path extractedSkullDir() {
  const auto dir = scratchDir(std::string("skull-") +
                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  const auto skull = VolumeData::load(dataFile("cgal/images/skull_2.9.inr"));
  std::filesystem::create_directories(dir / "extracted");
  writePointSetVdb((dir / "extracted" / "skull.vdb").string(),
                   extractPoints(*skull, skullExtractOptions()).points);
  return dir;
}

/// scenes/<name> with `data_path: [../data]` widened to the extracted skull's folder first.
inline std::unique_ptr<Scene> loadProjectScene(const std::filesystem::path& scene) {
  std::ifstream is(scene);
  std::string text((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
  const std::string key = "data_path: [../data]";
  const auto at =
      text.find("extracted/skull.vdb") == std::string::npos ? std::string::npos : text.find(key);
  if (at == std::string::npos) return Scene::load(scene.string());
  static const std::filesystem::path extracted = extractedSkullDir();
  text.replace(at, key.size(),
               "data_path: [" + extracted.string() + ", " +
                   (scene.parent_path() / "../data").lexically_normal().string() + "]");
  const auto copy = extracted / scene.filename();
  std::ofstream(copy) << text;
  return Scene::load(copy.string());
}

}  // namespace pbvo::test
