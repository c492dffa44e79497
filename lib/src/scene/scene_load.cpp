// Scene::load, phase by phase: YAML -> parsed specs (parse_*.cpp) -> validated (validate.cpp) ->
// data files found (resolve_files.cpp) -> reachable data loaded once (load_sources.cpp) -> the
// node DAG (build_graph.cpp). Every phase collects all its errors, with file:line:col, before
// the load stops.
#include <cmath>
#include <filesystem>
#include <set>

#include "scene/load_phases.hpp"
#include "pbvo/format.hpp"
#include "scene/scene_parse.hpp"

namespace pbvo {

std::unique_ptr<Scene> Scene::load(const std::string& path, const SceneOptions& options) {
  namespace fs = std::filesystem;
  using namespace detail;
  const auto start = Clock::now();
  if (options.maxNesting < 1 || options.maxNesting > kMaxNestingLimit)
    throw Error("SceneOptions::maxNesting must be in [1, " + std::to_string(kMaxNestingLimit) +
                "], got " + std::to_string(options.maxNesting));
  const RenderJob& job = options.job;
  for (const auto& [name, v] : {std::pair{"width", job.width}, std::pair{"height", job.height},
                                std::pair{"spp", job.spp}})
    if (v && *v < 1)
      throw Error("SceneOptions::job." + std::string(name) + " must be >= 1, got " +
                  std::to_string(*v));
  if (job.step && !(std::isfinite(*job.step) && *job.step > 0))
    throw Error("SceneOptions::job.step must be finite and > 0, got " + formatDouble(*job.step));
  if (job.queries && !(std::isfinite(*job.queries) && *job.queries >= 0))
    throw Error("SceneOptions::job.queries must be finite and >= 0, got " +
                formatDouble(*job.queries));
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw Error(FileLoc{path}, fs::exists(path, ec) ? "not a regular file" : "no such file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::ParserException& e) {
    throw Error(FileLoc{path, e.mark.line + 1, e.mark.column + 1}, e.msg);
  } catch (const YAML::Exception& e) {
    throw Error(FileLoc{path}, e.what());
  }
  YamlReader r(path);
  SceneSpec spec = parseSceneFile(r, root, options);
  std::vector<std::string> reachable;
  if (!r.failed()) reachable = validateScene(spec, options.maxNesting, r);
  r.throwIfFailed();
  resolveFiles(spec, reachable, path, options, r);
  r.throwIfFailed();
  const double parseSeconds = secondsSince(start);

  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->camera = spec.camera;
  impl->render = spec.render;
  SceneStats& st = impl->stats;
  st.parseSeconds = parseSeconds;
  st.reachable = reachable;
  const std::set<std::string> loaded(reachable.begin(), reachable.end());
  for (const auto& [id, o] : spec.objects)
    if (!loaded.count(id)) {
      st.unreachable.push_back(id);
      st.warnings.push_back(path + ": object '" + id +
                            "' is not reachable from 'scene' and was not loaded");
    }
  const std::map<std::string, const Source*> sources =
      loadSources(spec, reachable, path, options, *impl, r);
  r.throwIfFailed();
  buildGraph(spec, sources, *impl);
  return std::unique_ptr<Scene>(new Scene(std::move(impl)));
}

}  // namespace pbvo
