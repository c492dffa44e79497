#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>

#include "index/index_spec.hpp"

namespace pbvo {

BruteForceIndex::BruteForceIndex(std::shared_ptr<const PointSet> points)
    : InfluenceIndex(std::move(points), Gathered::inIndexOrder) {
  const PointSet& ps = *points_;
  const std::size_t n = ps.size();
  x_.resize(n);
  y_.resize(n);
  z_.resize(n);
  tbb::parallel_for(std::size_t{0}, (n + kBlockPoints - 1) / kBlockPoints, [&](std::size_t b) {
    const std::size_t lo = b * kBlockPoints;
    ps.blockPositions(b, x_.data() + lo, y_.data() + lo, z_.data() + lo);
  });
}

void BruteForceIndex::gather(const Vec3d& q, QueryContext& ctx) const {
  const std::size_t n = x_.size();
  ctx.candidates += n;
  // The distances (distance2's operations) in a loop of their own, with a constant trip count
  // for whole blocks of points so that GCC's -O2 vectorises it.
  alignas(16) std::array<double, kBlockPoints> d2;
  const auto distances = [&](std::size_t lo, std::size_t count) {
    for (std::size_t j = 0; j < count; ++j) {
      const double dx = q.x - x_[lo + j], dy = q.y - y_[lo + j], dz = q.z - z_[lo + j];
      d2[j] = dx * dx + dy * dy + dz * dz;
    }
  };
  for (std::size_t lo = 0; lo < n; lo += kBlockPoints) {
    const std::size_t count = std::min(kBlockPoints, n - lo);
    if (count == kBlockPoints)
      distances(lo, kBlockPoints);
    else
      distances(lo, count);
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
  s.bytes = 3 * x_.capacity() * sizeof(double);
  return s;
}

namespace detail {

IndexType bruteForceIndexType() {
  return {
      "brute",
      "tests every point: O(n) per query; the reference for every other structure (24 bytes "
      "per point: the positions in double, by coordinate, so that the tests vectorise)",
      {},
      [](std::shared_ptr<const PointSet> points, RowSpec& spec) -> std::unique_ptr<InfluenceIndex> {
        spec.finish();
        return std::make_unique<BruteForceIndex>(std::move(points));
      }};
}

}  // namespace detail

}  // namespace pbvo
