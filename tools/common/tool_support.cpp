#include "tool_support.hpp"

#include <sys/resource.h>

#include <iostream>
#include <new>
#include <sstream>

#include "pbvo/error.hpp"

namespace pbvo::tools {

int guardedMain(const char* tool, const std::function<int()>& body) {
  auto report = [&](const std::string& what) {
    std::istringstream lines(what);
    std::string line;
    while (std::getline(lines, line))
      std::cerr << tool << ": error: " << line << "\n";
  };
  try {
    return body();
  } catch (const Error& e) {
    report(e.what());
  } catch (const std::bad_alloc&) {
    report("out of memory");
  } catch (const std::exception& e) {
    report(e.what());
  }
  return 2;
}

void printWarnings(const char* tool, const std::vector<std::string>& warnings, bool quiet) {
  if (quiet) return;
  for (const std::string& w : warnings)
    std::cerr << tool << ": warning: " << w << "\n";
}

std::size_t peakMemoryBytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<std::size_t>(u.ru_maxrss) * 1024;  // ru_maxrss is in KiB on Linux
}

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

nlohmann::json toJson(const SceneStats& s) {
  nlohmann::json files = nlohmann::json::array(), indexes = nlohmann::json::array();
  for (const auto& f : s.files)
    files.push_back({{"path", f.path},
                     {"kind", f.kind},
                     {"objects", f.objects},
                     {"seconds", f.seconds},
                     {"bytes", f.bytes},
                     {"elements", f.elements}});
  for (const auto& i : s.indexes) {
    nlohmann::json j = toJson(i.stats);
    j["file"] = i.file;
    j["objects"] = i.objects;
    indexes.push_back(j);
  }
  return {{"files_loaded", files},
          {"indexes_built", indexes},
          {"reachable_objects", s.reachable},
          {"unreachable_objects_not_loaded", s.unreachable},
          {"terminal_instances", s.terminalInstances},
          {"warnings", s.warnings},
          {"parse_seconds", s.parseSeconds},
          {"load_seconds", s.loadSeconds},
          {"index_build_seconds", s.indexSeconds}};
}

nlohmann::json toJson(const SceneCounters& c) {
  return {{"samples", c.samples},
          {"node_visits", c.nodeVisits},
          {"box_skips", c.boxSkips},
          {"terminal_evaluations", c.terminalEvaluations},
          {"color_evaluations", c.colorEvaluations},
          {"point_queries", c.pointQueries},
          {"candidates_tested", c.candidates},
          {"kernel_evaluations", c.influences}};
}

}  // namespace pbvo::tools
