#include <array>

#include "index/index_spec.hpp"
#include "index/index_types.hpp"

namespace pbvo {

BruteForceIndex::BruteForceIndex(std::shared_ptr<const PointSet> points)
    : InfluenceIndex(std::move(points), Gathered::inIndexOrder) {}

void BruteForceIndex::gather(const Vec3d& q, QueryContext& ctx) const {
  const PointSet& ps = *points_;
  ctx.candidates += ps.size();
  // Block by block: one block frame per 64 points instead of one lookup per point, and the
  // distances in a loop of their own (distance2's operations, vectorised).
  std::array<Vec3d, kBlockPoints> p;
  std::array<double, kBlockPoints> d2;
  for (std::size_t b = 0, lo = 0; lo < ps.size(); ++b, lo += kBlockPoints) {
    const std::size_t count = ps.blockPositions(b, p.data());
    for (std::size_t j = 0; j < count; ++j)
      d2[j] = distance2(q, p[j]);
    for (std::size_t j = 0; j < count; ++j)
      testDistance2(static_cast<std::uint32_t>(lo + j), d2[j], ctx);
  }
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
