// Section "error": error against run time of the approximate options on the bunny (the step, the
// raster, kernel tables, early termination).
#include <iostream>
#include <type_traits>
#include <utility>

#include "bench.hpp"
#include "pbvo/core/format.hpp"
#include "pbvo/field/kernel.hpp"

namespace pbvo::bench {

namespace {

// The bunny's DVR renders of the sweep, at the mode's error size with the octree.
struct Sweep {
  const Mode& m;
  const fs::path& dir;
  const Workload& bunny;
  double step0;  // the default step, r/2

  // The row of one render (its error against `ref` unless null) and its image.
  std::pair<json, pbvo::Image> render(const std::string& option, const std::string& value,
                                      const std::string& extraObject, double step, double early,
                                      const pbvo::Image* ref) const {
    const auto scene =
        sceneFor(dir, bunny, "octree", "dvr", m.errorSize, extraObject,
                 ", step: " + std::to_string(step) + ", reference_step: " + std::to_string(step0) +
                     ", early_termination: " + std::to_string(early));
    const Timed t = renderScene(*scene);
    json row = {{"option", option},
                {"value", value},
                {"build_seconds", t.indexSeconds},
                {"render_seconds", t.stats.seconds},
                {"seconds", t.indexSeconds + t.stats.seconds},
                {"samples", t.stats.samples}};
    if (ref) row.update(imageError(*ref, t.image));
    return std::make_pair(row, t.image);
  }
};

// The largest error of a tabulated kernel against its formula; 0 for an exact one.
double tableMaxError(const pbvo::Kernel& k) {
  return k.visit([](const auto& x) {
    if constexpr (std::is_same_v<std::decay_t<decltype(x)>, pbvo::TabulatedKernel>)
      return x.maxError();
    else
      return 0.0;
  });
}

// Chen's kernel tabulated with more and more entries, against the exact render `ref`.
void kernelTableRows(const Sweep& sweep, const pbvo::Image& ref, json& rows) {
  const std::vector<int> lut = sweep.m.name == "quick"
                                   ? std::vector<int>{256, 4096, 65536}
                                   : std::vector<int>{256, 1024, 4096, 16384, 65536};
  for (const int n : lut) {
    const pbvo::Kernel k =
        pbvo::Kernel::parse("chen:alpha1=1.2,alpha2=3,table=" + std::to_string(n));
    json row = sweep
                   .render("kernel table", std::to_string(n) + " entries",
                           ", kernel: \"chen:alpha1=1.2,alpha2=3,table=" + std::to_string(n) + "\"",
                           sweep.step0, 1.0, &ref)
                   .first;
    row["kernel_max_error"] = tableMaxError(k);
    rows.push_back(row);
  }
}

}  // namespace

json errorSection(const Run& run) {
  json rows = json::array();
  const double r = run.w.bunny.points->minRadius();
  const double step0 = 0.5 * r;
  const Sweep sweep{run.mode, run.dir, run.w.bunny, step0};
  // The step sweep is measured against a render at 1/8 of the step; every other option against
  // the exact render at the default step r/2, so that each row shows that option's own error.
  std::cerr << "  error: references\n";
  const auto [fineRow, fine] =
      sweep.render("reference", "step r/16, exact", "", step0 / 8, 1.0, nullptr);
  rows.push_back(fineRow);
  const auto [exactRow, ref] = sweep.render("reference", "step r/2, exact", "", step0, 1.0, &fine);
  rows.push_back(exactRow);
  for (const double f : {4.0, 2.0, 0.5, 0.25})
    rows.push_back(
        sweep.render("step", pbvo::formatDouble(f) + " x r/2", "", step0 * f, 1.0, &fine).first);
  for (const double f : {1.0, 0.5, 0.25})
    rows.push_back(sweep
                       .render("raster", "voxel " + pbvo::formatDouble(f) + " r",
                               ", raster: " + pbvo::formatDouble(f * r), step0, 1.0, &ref)
                       .first);
  kernelTableRows(sweep, ref, rows);
  for (const double e : {0.9, 0.95, 0.99, 0.999})
    rows.push_back(
        sweep.render("early termination", pbvo::formatDouble(e), "", step0, e, &ref).first);
  return rows;
}

}  // namespace pbvo::bench
