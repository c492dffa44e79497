// File resolution: where each reachable object's data file is, before anything is read.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <optional>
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

// `file` with its frame number, "{frame}" or "{frame:0Nd}" (N from 1 to 9), replaced by `frame`;
// nullopt when it has none, and `error` set when a "{frame" is malformed.
std::optional<std::string> expandFrame(const std::string& file, int frame, std::string& error) {
  const std::size_t at = file.find("{frame");
  if (at == std::string::npos) return std::nullopt;
  const std::size_t end = file.find('}', at);
  const std::string spec = end == std::string::npos ? "" : file.substr(at, end + 1 - at);
  int width = 0;
  if (spec.size() == 11 && spec.compare(0, 8, "{frame:0") == 0 && spec[8] >= '1' &&
      spec[8] <= '9' && spec[9] == 'd')
    width = spec[8] - '0';
  else if (spec != "{frame}") {
    error = "a series' file names its frame as {frame} or {frame:0Nd} (N from 1 to 9)";
    return std::nullopt;
  }
  std::string digits = std::to_string(frame);
  if (static_cast<int>(digits.size()) < width) digits.insert(0, width - digits.size(), '0');
  const std::string rest = file.substr(end + 1);
  if (rest.find("{frame") != std::string::npos) {
    error = "a series' file names its frame once";
    return std::nullopt;
  }
  return file.substr(0, at) + digits + rest;
}

// A series object's file for `frame` written into its `file` (the pattern's or the list's);
// true when it is a series.
bool pickFrameFile(ObjectSpec& o, const SceneSpec& spec, int frame, Diagnostics& d) {
  const auto [file, files] = o.fileKeys();
  if (file == nullptr) return false;
  const std::string what = "object '" + o.id + "': file: ";
  if (!files->empty()) {
    const int n = static_cast<int>(files->size());
    if (spec.animation.frames > n)
      d.error(*o.dataFileLoc(), what + "the series lists " + std::to_string(n) +
                                    " files, the animation has " +
                                    std::to_string(spec.animation.frames) + " frames");
    else if (frame >= n)
      d.error(*o.dataFileLoc(), what + "the series lists " + std::to_string(n) +
                                    " files, none for frame " + std::to_string(frame));
    else
      *file = (*files)[static_cast<std::size_t>(frame)];
    return true;
  }
  std::string error;
  const std::optional<std::string> expanded = expandFrame(*file, frame, error);
  if (!error.empty()) d.error(*o.dataFileLoc(), what + error);
  if (!expanded) return false;
  *file = *expanded;
  return true;
}

}  // namespace

std::vector<std::string> resolveFiles(SceneSpec& spec, const std::vector<std::string>& reachable,
                                      const std::string& scenePath, const SceneOptions& options,
                                      Diagnostics& d) {
  const std::vector<std::string> dirs = searchFolders(spec, scenePath, options);
  for (const std::string& id : reachable) {
    ObjectSpec& o = spec.objects.at(id);
    const std::size_t errors = d.errorCount();
    if (pickFrameFile(o, spec, options.frame, d)) spec.timeSeries = true;
    if (d.errorCount() != errors) continue;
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
