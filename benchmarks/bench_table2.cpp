// Section "table2": the rows of Chen 2005 Table 2, the octree (h_max = 7, the paper's rule) for
// each p_max against brute force.
#include <iostream>

#include "bench.hpp"

namespace pbvo::bench {

namespace {

json pmaxRow(const Mode& m, const fs::path& dir, const Workload& w, const std::string& mode, int p,
             const Timed& brute) {
  const std::string spec = "octree:hmax=7,pmax=" + std::to_string(p) + ",prune=off";
  const auto scene = sceneFor(dir, w, spec, mode, m.bruteSize);
  const Timed t = renderScene(*scene);
  const pbvo::IndexStats st = scene->stats().indexes.at(0).stats;
  return {{"workload", w.name},
          {"mode", mode},
          {"pmax", p},
          {"size", m.bruteSize},
          {"preprocessing_seconds", st.buildSeconds},
          {"render_seconds", t.stats.seconds},
          {"brute_render_seconds", brute.stats.seconds},
          {"speedup", brute.stats.seconds / (st.buildSeconds + t.stats.seconds)},
          {"height", st.height},
          {"megabytes", static_cast<double>(st.bytes) / 1e6},
          {"min_points_per_leaf", st.minPointsPerLeaf},
          {"max_points_per_leaf", st.maxPointsPerLeaf}};
}

}  // namespace

json table2Section(const Run& r) {
  const std::vector<Workload> workloads =
      r.mode.name == "quick" ? std::vector<Workload>{r.w.bunny}
                             : std::vector<Workload>{r.w.sphere(), r.w.ball(), r.w.bunny};
  json rows = json::array();
  for (const Workload& w : workloads) {
    // The paper: DVR for the random clouds, direct surface rendering for the bunny.
    const std::string mode = w.name == "bunny" ? "iso" : "dvr";
    std::cerr << "  table2: " << w.name << " (" << mode << ")\n";
    const Timed& brute = bruteRender(r.dir, w, mode, r.mode.bruteSize);
    for (const int p : r.mode.pmax)
      rows.push_back(pmaxRow(r.mode, r.dir, w, mode, p, brute));
  }
  return rows;
}

}  // namespace pbvo::bench
