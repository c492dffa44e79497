// Section "table1": the rows of Chen 2005 Table 1, brute force against the octree (h_max = 7,
// p_max = 10) on the random clouds.
#include <iostream>

#include "bench.hpp"

namespace pbvo::bench {

json table1Section(const Run& r) {
  json rows = json::array();
  for (const Workload& w : r.w.table1) {
    std::cerr << "  table1: " << w.name << "\n";
    const Timed& brute = bruteRender(r.dir, w, "dvr", r.mode.bruteSize);
    const auto scene =
        sceneFor(r.dir, w, "octree:hmax=7,pmax=10,prune=off", "dvr", r.mode.bruteSize);
    const Timed tree = renderScene(*scene);
    const double build = scene->stats().indexes.at(0).stats.buildSeconds;
    rows.push_back({{"workload", w.name},
                    {"points", w.points->size()},
                    {"size", r.mode.bruteSize},
                    {"brute_render_seconds", brute.stats.seconds},
                    {"octree_build_seconds", build},
                    {"octree_render_seconds", tree.stats.seconds},
                    {"speedup", brute.stats.seconds / (build + tree.stats.seconds)},
                    {"identical", brute.image.rgba == tree.image.rgba}});
  }
  return rows;
}

}  // namespace pbvo::bench
