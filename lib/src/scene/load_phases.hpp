// The phases of Scene::load after parsing (scene_builder.cpp runs them in order); they work on the
// parsed SceneSpec, not on YAML, and record their errors in Diagnostics. Private.
#pragma once

#include <chrono>
#include <map>
#include <string>
#include <vector>

#include "pbvo/scene/scene.hpp"
#include "scene/diagnostics.hpp"
#include "scene/scene_impl.hpp"
#include "scene/scene_spec.hpp"

namespace pbvo::detail {

using Clock = std::chrono::steady_clock;

inline double secondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

/// References, cycles and nesting (validate.cpp): every referenced id is defined ("did you mean"
/// otherwise), no cvg object refers to itself through any chain, and no chain of cvg objects and
/// operators is deeper than `maxNesting`. Returns the ids reachable from the root term in
/// first-reference order (empty when it recorded errors).
std::vector<std::string> validateScene(const SceneSpec& spec, std::size_t maxNesting,
                                       Diagnostics& d);

/// Sets resolvedFile of every reachable points and volume object (resolve_files.cpp): an absolute
/// file as it is; a relative one in the first of the scene file's folder, its data_path folders
/// (relative to it), options.dataPaths and PBVO_DATA_PATH (colon-separated) that has it.
/// @returns the folders searched, in order.
std::vector<std::string> resolveFiles(SceneSpec& spec, const std::vector<std::string>& reachable,
                                      const std::string& scenePath, const SceneOptions& options,
                                      Diagnostics& d);

/// The sources of the reachable terminal objects, by id (load_sources.cpp): each distinct file is
/// read once and each distinct (point set, index) built once; the sources go to impl.sources, the
/// files, indexes and times to impl.stats. Data-file errors are recorded at the object's `file:`.
std::map<std::string, const Source*> loadSources(const SceneSpec& spec,
                                                 const std::vector<std::string>& reachable,
                                                 const std::string& scenePath,
                                                 const SceneOptions& options, Scene::Impl& impl,
                                                 Diagnostics& d);

/// The node DAG of the root term (build_graph.cpp): one node per object however often it is used,
/// one per operator, with their boxes; sets impl.root, impl.smallestFeature and
/// impl.stats.terminalInstances.
void buildGraph(const SceneSpec& spec, const std::map<std::string, const Source*>& sources,
                Scene::Impl& impl);

}  // namespace pbvo::detail
