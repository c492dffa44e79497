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
  // distances (distance2's operations) in a loop of their own over coordinate arrays, which
  // vectorises.
  alignas(16) std::array<double, kBlockPoints> x{}, y{}, z{}, d2;
  for (std::size_t b = 0, lo = 0; lo < ps.size(); ++b, lo += kBlockPoints) {
    const std::size_t count = ps.blockPositions(b, x.data(), y.data(), z.data());
    // All kBlockPoints entries (a constant trip count vectorises at -O2); the last block's extra
    // entries are not tested.
    for (std::size_t j = 0; j < kBlockPoints; ++j) {
      const double dx = q.x - x[j], dy = q.y - y[j], dz = q.z - z[j];
      d2[j] = dx * dx + dy * dy + dz * dz;
    }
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
