// Loading the committed scenes/*.yaml from a test on a clean checkout: the files that
// scripts/render-figures makes in data/extracted/ (the skull's and the MRI head's point sets, the
// masked MRI volume) are not committed, so they are made here with the same options into a
// scratch folder searched before data/.
#pragma once

#include "pbvo/scene/render_spec.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "pbvo/pbvo.hpp"
#include "test_data.hpp"

namespace pbvo::test {

/// The options of scripts/render-figures for data/extracted/skull.vdb: iso 40%, epsilon 20%,
/// radius 2 voxels.
inline ExtractOptions skullExtractOptions() {
  ExtractOptions o;
  o.iso = 40;
  o.isoPercent = true;
  o.epsilonPercent = 20;
  o.radius = 2;
  return o;
}

/// The files scripts/render-figures writes into data/extracted/ for scenes/*.yaml, each made here
/// the same way (the same options) into `dir`/extracted.
inline void writeExtracted(const std::string& name, const std::filesystem::path& dir) {
  const std::filesystem::path out = dir / "extracted" / name;
  if (name == "skull.vdb") {
    const auto skull = VolumeData::load(dataFile("cgal/images/skull_2.9.inr"));
    writePointSetVdb(out.string(), extractPoints(*skull, skullExtractOptions()).points);
  } else if (name == "ch2-skin.vdb") {  // --file-frame --iso 15% --epsilon 4% --radius 3
    ExtractOptions o;
    o.iso = 15;
    o.isoPercent = true;
    o.epsilonPercent = 4;
    o.radius = 3;
    o.fileFrame = true;
    writePointSetVdb(out.string(),
                     extractPoints(*VolumeData::load(dataFile("mri/ch2.nii.gz")), o).points);
  } else if (name == "ch2-masked.nii.gz") {
    const std::string cmd = "/usr/bin/python3 '" PBVO_SOURCE_DIR
                            "/scripts/make_masked_nifti.py' '" +
                            dataFile("mri/ch2.nii.gz") + "' '" + out.string() + "' > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  } else {
    FAIL() << "a scene names data/extracted/" << name << ", which the tests cannot make";
  }
}

/// The names of the render modes that march each ray's sample lattice (every mode but the
/// object-order ones, RenderModeRow::objectOrder): the modes the lattice tests compare.
inline std::vector<std::string> rayMarchedModeNames() {
  std::vector<std::string> names;
  for (const RenderModeRow& row : renderModes())
    if (!row.objectOrder) names.push_back(row.name);
  return names;
}

/// scenes/<name>, with `data_path: [../data]` widened to a folder of the running test's own (ctest
/// runs tests in parallel) holding the extracted/ files the scene names, made first.
inline std::unique_ptr<Scene> loadProjectScene(const std::filesystem::path& scene) {
  std::ifstream is(scene);
  std::string text((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
  const std::string key = "data_path: [../data]";
  std::vector<std::string> names;
  for (auto at = text.find("file: extracted/"); at != std::string::npos;
       at = text.find("file: extracted/", at + 1)) {
    const auto begin = at + std::string("file: extracted/").size();
    names.push_back(text.substr(begin, text.find_first_of(" \n", begin) - begin));
  }
  const auto at = names.empty() ? std::string::npos : text.find(key);
  if (at == std::string::npos) return Scene::load(scene.string());
  const auto dir = scratchDir(scene.stem().string());
  std::filesystem::create_directories(dir / "extracted");
  for (const std::string& name : names)
    writeExtracted(name, dir);
  text.replace(at, key.size(),
               "data_path: [" + dir.string() + ", " +
                   (scene.parent_path() / "../data").lexically_normal().string() + "]");
  const auto copy = dir / scene.filename();
  std::ofstream(copy) << text;
  return Scene::load(copy.string());
}

}  // namespace pbvo::test
