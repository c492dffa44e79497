#include "pbvo/influence.hpp"

#include <algorithm>
#include <cmath>

#include "index/index_factories.hpp"
#include "pbvo/error.hpp"
#include "pbvo/octree.hpp"
#include "core/spec.hpp"

namespace pbvo {

InfluenceIndex::InfluenceIndex(std::shared_ptr<const PointSet> points)
    : points_(std::move(points)) {
  if (!points_) throw Error("influence index: no point set given");
  positions_ = points_->positions().data();
  radii_ = points_->radii().data();
}

void InfluenceIndex::sortResult(QueryContext& ctx) {
  std::sort(ctx.result.begin(), ctx.result.end(),
            [](const Influence& a, const Influence& b) { return a.index < b.index; });
}

BruteForceIndex::BruteForceIndex(std::shared_ptr<const PointSet> points)
    : InfluenceIndex(std::move(points)) {}

void BruteForceIndex::query(const Vec3d& q, QueryContext& ctx) const {
  ctx.result.clear();
  ++ctx.queries;
  const auto n = static_cast<std::uint32_t>(points_->size());
  ctx.candidates += n;
  for (std::uint32_t i = 0; i < n; ++i)
    test(q, i, ctx);
}

IndexStats BruteForceIndex::stats() const {
  IndexStats s;
  s.name = "brute";
  s.parameters = "brute";
  s.terminalNodes = 1;
  s.nonEmptyTerminalNodes = 1;
  s.minPointsPerLeaf = s.maxPointsPerLeaf = points_->size();
  return s;
}

std::string_view autoIndexName(const PointSet& points) {
  // The rule the benchmark suite measured (benchmarks/run, report "Acceleration structures",
  // cheapest build + 10^6 queries): the VDB influence grid for 4096 to 500000 points of
  // similar radii; else the octree (cheapest for small sets; with radii spread over more than a
  // factor 16 the grid's mean-radius voxels make large balls fill (2 r_max / r_mean)^3 voxels;
  // above 500000 points the grid's build outgrows its faster queries).
  const std::size_t n = points.size();
  if (n >= kAutoGridMinPoints && n <= kAutoGridMaxPoints &&
      points.maxRadius() <= kAutoGridMaxRadiusRatio * points.minRadius())
    return "vdb-grid";
  return "octree";
}

std::unique_ptr<InfluenceIndex> makeIndex(std::shared_ptr<const PointSet> points,
                                          std::string_view text) {
  detail::Spec spec(text, "index");
  if (spec.name() == "auto") {
    spec.finish("");
    return makeIndex(points, autoIndexName(*points));
  }
  if (spec.name() == "brute") {
    spec.finish("");
    return std::make_unique<BruteForceIndex>(std::move(points));
  }
  if (spec.name() == "octree") {
    OctreeParams p;
    const double hmax = spec.number("hmax", p.maxDepth);
    const double pmax = spec.number("pmax", static_cast<double>(p.maxPoints));
    if (hmax != std::floor(hmax) || hmax < 0 || hmax > 20)
      throw Error("index '" + std::string(text) + "': hmax must be an integer in [0, 20]");
    if (pmax != std::floor(pmax) || pmax < 1 || pmax > 4e9)
      throw Error("index '" + std::string(text) + "': pmax must be an integer >= 1");
    p.maxDepth = static_cast<int>(hmax);
    p.maxPoints = static_cast<std::size_t>(pmax);
    p.lastLeafCache = spec.flag("cache", p.lastLeafCache);
    p.prune = spec.flag("prune", p.prune);
    p.memoryLimit =
        static_cast<std::size_t>(spec.bytes("memory", static_cast<double>(p.memoryLimit)));
    spec.finish("hmax, pmax, cache, prune, memory");
    return std::make_unique<Octree>(std::move(points), p);
  }
  if (spec.name() == "vdb-grid") return detail::makeVdbGridIndex(std::move(points), spec);
  if (spec.name() == "particle-atlas")
    return detail::makeParticleAtlasIndex(std::move(points), spec);
  if (spec.name() == "point-index-grid")
    return detail::makePointIndexGridIndex(std::move(points), spec);
  if (spec.name() == "embree-bvh") return detail::makeEmbreeIndex(std::move(points), spec);
  if (spec.name() == "kdtree") return detail::makeKdTreeIndex(std::move(points), spec);
  throw Error(
      "index '" + std::string(text) +
      "': unknown structure (expected brute, octree, vdb-grid, particle-atlas, point-index-grid, "
      "embree-bvh or kdtree)");
}

}  // namespace pbvo
