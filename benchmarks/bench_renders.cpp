// Section "renders": DVR and iso render times of every structure, and the speedup over brute
// force at equal work (the images must be identical to brute force's).
#include <iostream>

#include "bench.hpp"

namespace pbvo::bench {

namespace {

// Structure `spec` rendering `w` in `mode`: against brute force at the small size, and its
// sample and kernel counts at the full size.
json structureRow(const Mode& m, const fs::path& dir, const Workload& w, const std::string& mode,
                  const std::string& spec, const Timed& brute) {
  const Timed small =
      spec == "brute" ? brute : renderScene(*sceneFor(dir, w, spec, mode, m.bruteSize));
  json row = {{"workload", w.name},
              {"mode", mode},
              {"structure", spec},
              {"index_build_seconds", small.indexSeconds},
              {"size_small", m.bruteSize},
              {"render_seconds_small", small.stats.seconds},
              {"speedup_render", brute.stats.seconds / small.stats.seconds},
              {"speedup_total", brute.stats.seconds / (small.stats.seconds + small.indexSeconds)},
              {"identical_to_brute", small.image.rgba == brute.image.rgba}};
  const Timed big = m.renderSize == m.bruteSize || spec == "brute"
                        ? small
                        : renderScene(*sceneFor(dir, w, spec, mode, m.renderSize));
  row["size"] = m.renderSize;
  row["render_seconds"] = big.stats.seconds;
  row["samples"] = big.stats.samples;
  row["samples_skipped"] = big.stats.samplesSkipped;
  row["kernel_evaluations"] = big.stats.counters.influences;
  row["candidates_tested"] = big.stats.counters.candidates;
  return row;
}

}  // namespace

json rendersSection(const Run& r) {
  const std::vector<Workload> workloads =
      r.mode.name == "quick"
          ? std::vector<Workload>{r.w.bunny}
          : std::vector<Workload>{r.w.bunny, r.w.sphere(), r.w.ball(), r.w.skull};
  json rows = json::array();
  for (const Workload& w : workloads) {
    for (const std::string mode : {"dvr", "iso"}) {
      std::cerr << "  renders: " << w.name << " " << mode << "\n";
      const Timed& brute = bruteRender(r.dir, w, mode, r.mode.bruteSize);
      for (const std::string& spec : structures())
        rows.push_back(structureRow(r.mode, r.dir, w, mode, spec, brute));
    }
  }
  return rows;
}

}  // namespace pbvo::bench
