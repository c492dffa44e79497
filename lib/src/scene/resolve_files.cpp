// File resolution: where each reachable object's data file is, before anything is read.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "scene/load_phases.hpp"

namespace pbvo::detail {

namespace {

namespace fs = std::filesystem;

// The folders searched for a relative data file, in order.
std::vector<std::string> searchFolders(const SceneSpec& spec, const std::string& scenePath,
                                       const SceneOptions& options) {
  std::vector<std::string> dirs{fs::path(scenePath).parent_path().string()};
  if (dirs[0].empty()) dirs[0] = ".";
  for (const std::string& d : spec.dataPath)
    dirs.push_back((fs::path(dirs[0]) / d).lexically_normal().string());
  for (const std::string& d : options.dataPaths)
    dirs.push_back(d);
  if (const char* env = std::getenv("PBVO_DATA_PATH")) {
    std::stringstream ss(env);
    std::string d;
    while (std::getline(ss, d, ':'))
      if (!d.empty()) dirs.push_back(d);
  }
  return dirs;
}

// Whether `file` lies under one of `folders` once symbolic links and ".." are resolved.
bool insideFolders(const std::string& file, const std::vector<std::string>& folders) {
  std::error_code ec;
  const fs::path f = fs::weakly_canonical(file, ec);
  if (ec) return false;
  for (const std::string& folder : folders) {
    const fs::path root = fs::weakly_canonical(folder, ec);
    if (ec) continue;
    const auto [end, at] = std::mismatch(root.begin(), root.end(), f.begin(), f.end());
    if (end == root.end()) return true;
  }
  return false;
}

}  // namespace

std::vector<std::string> resolveFiles(SceneSpec& spec, const std::vector<std::string>& reachable,
                                      const std::string& scenePath, const SceneOptions& options,
                                      Diagnostics& d) {
  const std::vector<std::string> dirs = searchFolders(spec, scenePath, options);
  for (const std::string& id : reachable) {
    ObjectSpec& o = spec.objects.at(id);
    const std::string* file = o.dataFile();
    if (!file) continue;
    if (fs::path(*file).is_absolute()) {
      if (fs::exists(*file)) o.resolvedFile = *file;
    } else {
      for (const std::string& dir : dirs) {
        const fs::path candidate = fs::path(dir) / *file;
        std::error_code ec;
        if (fs::is_regular_file(candidate, ec)) {
          o.resolvedFile = candidate.lexically_normal().string();
          break;
        }
      }
    }
    if (!o.resolvedFile.empty() && !options.allowedFolders.empty() &&
        !insideFolders(o.resolvedFile, options.allowedFolders)) {
      d.error(*o.dataFileLoc(), "object '" + id + "': data file '" + *file +
                                    "' lies outside the folders this scene may read");
      o.resolvedFile.clear();
      continue;
    }
    if (o.resolvedFile.empty()) {
      std::string searched;
      for (const std::string& dir :
           fs::path(*file).is_absolute() ? std::vector<std::string>{} : dirs)
        // Absolute, so that "." names the folder it was.
        searched += (searched.empty() ? "" : ", ") + fs::absolute(dir).lexically_normal().string();
      d.error(*o.dataFileLoc(),
              "object '" + id + "': data file '" + *file + "' not found" +
                  (searched.empty() ? std::string() : " (searched: " + searched + ")"));
    }
  }
  return dirs;
}

}  // namespace pbvo::detail
