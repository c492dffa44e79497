// `auto`: the one rule choosing a structure for a point set, and its registry entry.
#include "index/index_spec.hpp"
#include "index/index_types.hpp"
#include "pbvo/format.hpp"

namespace pbvo {

std::string_view autoIndexName(const PointSet& points) {
  // The rule the benchmark suite measured (benchmarks/run, report "Acceleration structures",
  // cheapest build + 10^6 queries): the VDB influence grid for 4096 to 500000 points of
  // similar radii; else the octree (cheapest for small sets; with radii spread over more than a
  // factor 16 the grid's mean-radius voxels make large balls fill (2 r_max / r_mean)^3 voxels;
  // above 500000 points the grid's build outgrows its faster queries).
  // Above 500000 points the cell grid: it builds in O(n) (61 ns per point on a 10^7-point mesh
  // sample, against 7.6 s for the octree, whose fixed h_max left 309 candidates per query) and
  // rendered that cloud's 256^2 DVR in 1.08 s against 3.14 s for point-index-grid (one run,
  // 2 cores; docs/numerics.md, "Scale").
  const std::size_t n = points.size();
  if (n > kAutoGridMaxPoints) return "cell-grid";
  if (n >= kAutoGridMinPoints && points.maxRadius() <= kAutoGridMaxRadiusRatio * points.minRadius())
    return "vdb-grid";
  return "octree";
}

IndexType detail::autoIndexType() {
  return {"auto",
          "vdb-grid for " + std::to_string(kAutoGridMinPoints) + " to " +
              std::to_string(kAutoGridMaxPoints) + " points whose radii span at most a factor " +
              formatDouble(kAutoGridMaxRadiusRatio) + ", cell-grid above " +
              std::to_string(kAutoGridMaxPoints) + " points, else octree",
          {},
          [](std::shared_ptr<const PointSet> points, IndexSpec& spec) {
            spec.finish();
            const std::string_view name = autoIndexName(*points);
            return makeIndex(std::move(points), name);
          }};
}

}  // namespace pbvo
