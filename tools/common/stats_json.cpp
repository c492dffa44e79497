#include "stats_json.hpp"

#include <sys/resource.h>

#include <ostream>

#include "pbvo/core/atomic_file.hpp"
#include "pbvo/version.hpp"
#include "tool_main.hpp"

namespace pbvo::tools {

std::size_t peakMemoryBytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<std::size_t>(u.ru_maxrss) * 1024;  // ru_maxrss is in KiB on Linux
}

namespace {

nlohmann::json toJson(const IndexStats& s) {
  return {{"name", s.name},
          {"parameters", s.parameters},
          {"build_seconds", s.buildSeconds},
          {"bytes", s.bytes},
          {"megabytes", static_cast<double>(s.bytes) / 1e6},
          {"height", s.height},
          {"nodes", s.nodes},
          {"terminal_nodes", s.terminalNodes},
          {"nonempty_terminal_nodes", s.nonEmptyTerminalNodes},
          {"min_points_per_leaf", s.minPointsPerLeaf},
          {"max_points_per_leaf", s.maxPointsPerLeaf},
          {"stored_indices", s.storedIndices}};
}

}  // namespace

nlohmann::json indexSection(const std::vector<SceneStats::Index>& built) {
  nlohmann::json list = nlohmann::json::array();
  for (const SceneStats::Index& i : built) {
    nlohmann::json j = toJson(i.stats);
    j["file"] = i.file;
    j["objects"] = i.objects;
    if (i.autoExpectedQueries > 0) j["auto_expected_queries"] = i.autoExpectedQueries;
    list.push_back(j);
  }
  return {{"built", list}};
}

nlohmann::json metadataJson(const PointMetadata& metadata) {
  nlohmann::json m = nlohmann::json::object();
  for (const auto& [key, value] : metadata)
    m[key] = value;
  return m;
}

nlohmann::json sceneSection(const Scene& scene) {
  const SceneStats& s = scene.stats();
  nlohmann::json files = nlohmann::json::array();
  for (const auto& f : s.files) {
    files.push_back({{"path", f.path},
                     {"kind", f.kind},
                     {"objects", f.objects},
                     {"seconds", f.seconds},
                     {"bytes", f.bytes},
                     {"elements", f.elements}});
    if (f.kind == "volume") files.back()["non_finite_voxels"] = f.nonFiniteVoxels;
    if (!f.metadata.empty()) files.back()["metadata"] = metadataJson(f.metadata);
  }
  const Box3d b = scene.bounds();
  return {{"files_loaded", files},
          {"reachable_objects", s.reachable},
          {"unreachable_objects_not_loaded", s.unreachable},
          {"terminal_instances", s.terminalInstances},
          {"warnings", s.warnings},
          {"bounds", {{b.lo.x, b.lo.y, b.lo.z}, {b.hi.x, b.hi.y, b.hi.z}}}};
}

nlohmann::json sceneTimings(const SceneStats& s) {
  return {{"parse_seconds", s.parseSeconds},
          {"load_seconds", s.loadSeconds},
          {"index_build_seconds", s.indexSeconds}};
}

nlohmann::json sceneWork(const SceneCounters& c) {
  return {{"scene_evaluations", c.samples},
          {"node_visits", c.nodeVisits},
          {"box_skips", c.boxSkips},
          {"field_evaluations", c.terminalEvaluations},
          {"color_evaluations", c.colorEvaluations},
          {"point_queries", c.pointQueries},
          {"candidates_tested", c.candidates},
          {"kernel_evaluations", c.influences},
          {"swept_point_queries", c.sweptQueries},
          {"ray_chords", c.chords},
          {"run_kernel_evaluations", c.runInfluences},
          {"point_runs", c.runs},
          {"point_run_balls", c.runBalls},
          {"delaunay_samples", c.delaunaySamples},
          {"delaunay_cells_visited", c.delaunayCells}};
}

nlohmann::json withToolStats(const char* tool, nlohmann::json sections) {
  sections["tool"] = tool;
  sections["version"] = PBVO_VERSION_STRING;
  sections["threads"] = activeThreads();
  sections["timings"]["total_seconds"] = secondsSinceStart();
  sections["peak_memory_bytes"] = peakMemoryBytes();
  return sections;
}

void writeStats(const std::string& path, const char* tool, nlohmann::json sections) {
  sections = withToolStats(tool, std::move(sections));
  writeFileAtomically(path, [&](std::ostream& os) { os << sections.dump(2) << "\n"; });
}

}  // namespace pbvo::tools
