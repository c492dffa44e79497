// `auto`: the one rule choosing a structure for a point set and a job, and its registry entry.
#include <algorithm>
#include <cmath>
#include <limits>

#include "index/index_spec.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo {

namespace {

// benchmarks/run --full, section "Scaling" (benchmarks/scaling.py): mesh-sampled dragon clouds,
// 512² DVR with shading, one cvg-render process per row; grouped by structure, ascending in n.
constexpr AutoCost kCosts[] = {
    {"brute", 1e4, 0, 1.91e4},
    {"cell-grid", 1e4, 205, 283},
    {"cell-grid", 1e5, 114, 226},
    {"cell-grid", 1e6, 50.8, 193},
    {"cell-grid", 1e7, 54.3, 114},
    {"cell-grid", 1e8, 53.6, 120},
    {"octree", 1e4, 1.41e4, 199},
    {"octree", 1e5, 1.15e3, 147},
    {"octree", 1e6, 635, 98.1},
    {"octree", 1e7, 378, 80.3},
    {"vdb-grid", 1e4, 1.65e3, 218},
    {"vdb-grid", 1e5, 695, 155},
    {"vdb-grid", 1e6, 567, 104},
    {"vdb-grid", 1e7, 608, 79.4},
    {"particle-atlas", 1e4, 477, 565},
    {"particle-atlas", 1e5, 106, 505},
    {"particle-atlas", 1e6, 48.1, 362},
    {"particle-atlas", 1e7, 57.4, 216},
    {"particle-atlas", 1e8, 70.5, 180},
    {"point-index-grid", 1e4, 492, 547},
    {"point-index-grid", 1e5, 87.8, 495},
    {"point-index-grid", 1e6, 52.2, 356},
    {"point-index-grid", 1e7, 57.9, 220},
    {"point-index-grid", 1e8, 69.8, 199},
    {"embree-bvh", 1e4, 821, 365},
    {"embree-bvh", 1e5, 446, 265},
    {"embree-bvh", 1e6, 382, 164},
    {"embree-bvh", 1e7, 310, 115},
    {"embree-bvh", 1e8, 437, 167},
    {"kdtree", 1e4, 247, 514},
    {"kdtree", 1e5, 304, 399},
    {"kdtree", 1e6, 372, 261},
    {"kdtree", 1e7, 459, 182},
    {"kdtree", 1e8, 585, 187},
};

std::vector<AutoCost> rowsOf(std::string_view structure) {
  std::vector<AutoCost> rows;
  for (const AutoCost& c : kCosts)
    if (c.structure == structure) rows.push_back(c);
  return rows;
}

double largestMeasured() {
  double n = 0;
  for (const AutoCost& c : kCosts)
    n = std::max(n, c.points);
  return n;
}

double logInterpolate(double x0, double y0, double x1, double y1, double x) {
  const double t = std::log(x / x0) / std::log(x1 / x0);
  return std::exp(std::log(y0) + t * (std::log(y1) - std::log(y0)));
}

}  // namespace

std::span<const AutoCost> autoCosts() {
  return kCosts;
}

std::optional<double> autoCostSeconds(std::string_view structure, double n, double queries) {
  const std::vector<AutoCost> rows = rowsOf(structure);
  if (rows.empty() || n <= 0) return std::nullopt;
  double build = 0, sample = 0;  // ns per point (wall), ns per sample (core)
  if (structure == "brute") {
    // Its cost is exact: no build, every point tested at every sample.
    sample = rows.front().sampleNs * n / rows.front().points;
  } else if (n <= rows.front().points) {
    build = rows.front().buildNsPerPoint, sample = rows.front().sampleNs;
  } else if (n >= rows.back().points) {
    // Beyond the table's largest size only the structures measured there, per point constant.
    if (n > rows.back().points && rows.back().points < largestMeasured()) return std::nullopt;
    build = rows.back().buildNsPerPoint, sample = rows.back().sampleNs;
  } else {
    const auto hi =
        std::find_if(rows.begin(), rows.end(), [&](const AutoCost& c) { return c.points >= n; });
    const auto lo = hi - 1;
    build = logInterpolate(lo->points, lo->buildNsPerPoint, hi->points, hi->buildNsPerPoint, n);
    sample = logInterpolate(lo->points, lo->sampleNs, hi->points, hi->sampleNs, n);
  }
  return 1e-9 * (build * n + sample * queries / kAutoCostThreads);
}

std::string_view autoIndexName(const PointSet& points, double expectedQueries) {
  const double n = static_cast<double>(points.size());
  const bool spread = points.maxRadius() > kAutoGridMaxRadiusRatio * points.minRadius();
  std::string_view best = "octree";
  double bestCost = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < std::size(kCosts); ++k) {
    const AutoCost& c = kCosts[k];
    if (k > 0 && kCosts[k - 1].structure == c.structure) continue;  // one cost per structure
    // The VDB grid's voxels follow the mean radius: with radii spread wider than the factor, the
    // large balls fill (2 r_max / r_mean)^3 voxels each and its memory, not its speed, decides.
    if (spread && c.structure == "vdb-grid") continue;
    const std::optional<double> cost = autoCostSeconds(c.structure, n, expectedQueries);
    if (cost && *cost < bestCost) best = c.structure, bestCost = *cost;
  }
  return best;
}

namespace detail {

IndexType autoIndexType() {
  return {"auto",
          "the structure with the least build time plus queries x time per sample, both measured "
          "per structure and size on this project's reference machine (autoCosts(), "
          "docs/scene-format.md), vdb-grid only for radii within a factor " +
              formatDouble(kAutoGridMaxRadiusRatio),
          {{"queries", formatDouble(kAutoDefaultQueries),
            "the expected number of queries (scenes estimate it from the camera and the step)",
            ">= 0"}},
          [](std::shared_ptr<const PointSet> points, RowSpec& spec) {
            const double queries = spec.number("queries", kAutoDefaultQueries);
            if (!(queries >= 0))
              throw Error("index '" + spec.text() + "': queries must be a number >= 0");
            spec.finish();
            const std::string_view name = autoIndexName(*points, queries);
            return pbvo::makeIndex(std::move(points), name);
          }};
}

}  // namespace detail

}  // namespace pbvo
