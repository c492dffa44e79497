#include "index/index_spec.hpp"
#include "index/index_types.hpp"

namespace pbvo {

BruteForceIndex::BruteForceIndex(std::shared_ptr<const PointSet> points)
    : InfluenceIndex(std::move(points), Gathered::inIndexOrder) {}

void BruteForceIndex::gather(const Vec3d& q, QueryContext& ctx) const {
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

IndexType detail::bruteForceIndexType() {
  return {"brute",
          "tests every point: O(n) per query, no memory; the reference for every other structure",
          {},
          [](std::shared_ptr<const PointSet> points,
             IndexSpec& spec) -> std::unique_ptr<InfluenceIndex> {
            spec.finish();
            return std::make_unique<BruteForceIndex>(std::move(points));
          }};
}

}  // namespace pbvo
