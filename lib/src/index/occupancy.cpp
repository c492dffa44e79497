#include "index/occupancy.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>

namespace pbvo {

int OccupancyGrid::resolutionFor(const PointSet& points) {
  const Box3d& d = points.domain();
  const double extent = std::max({d.hi.x - d.lo.x, d.hi.y - d.lo.y, d.hi.z - d.lo.z});
  const double cells = extent / (2 * points.maxRadius());
  if (!(cells > kResolution)) return kResolution;  // also an empty set or a NaN
  return cells < kMaxResolution ? static_cast<int>(std::ceil(cells)) : kMaxResolution;
}

OccupancyGrid::OccupancyGrid(const PointSet& points, int resolution)
    : n_(resolution), cells_(static_cast<std::size_t>(resolution) * resolution * resolution, 0) {
  // The domain rounded outwards, so that every ball lies strictly inside.
  const Box3d& d = points.domain();
  for (int a = 0; a < 3; ++a) {
    box_.lo[a] = std::nextafter(d.lo[a], -INFINITY);
    box_.hi[a] = std::nextafter(d.hi[a], INFINITY);
    cell_[a] = (box_.hi[a] - box_.lo[a]) / n_;
  }
  // A product, not a quotient (a tenth of a 10^7-point scene's load): the cell of margin below
  // absorbs its rounding.
  const Vec3d perCell{1 / cell_[0], 1 / cell_[1], 1 / cell_[2]};
  auto cellOf = [&](double x, int a) {
    return std::clamp(static_cast<int>(std::floor((x - box_.lo[a]) * perCell[a])), 0, n_ - 1);
  };
  // A ball's box of more than kDirectCells cells (large radii on a coarse grid) is added to a 3D
  // difference array instead, +-1 at its 8 corners, so that marking costs O(points + cells), not
  // the cells of every ball (the bunny at radius 0.05, 40³ of 64³ cells per ball, took 0.27 s in
  // Release and 122 s in the fuzz build: a CI timeout). The array is only made when some ball can
  // be that large.
  constexpr std::size_t kDirectCells = 512;
  double widest = 1;  // cells of the largest ball's box, bounded by the grid (also on NaN)
  for (int a = 0; a < 3; ++a) {
    const double span = std::floor(2 * points.maxRadius() / cell_[a]) + 5;
    widest *= span < n_ ? span : n_;
  }
  const std::size_t m = static_cast<std::size_t>(n_) + 1;
  // int64: a corner's count is bounded by the number of points, up to 2^32 - 2.
  std::vector<std::int64_t> diff(widest > kDirectCells ? m * m * m : 0);
  auto at = [&](int x, int y, int z) -> std::int64_t& {
    return diff[(static_cast<std::size_t>(z) * m + y) * m + x];
  };
  // In parallel (10^8 points took 7 s alone); threads only ever store 1 to a cell, or add to the
  // difference array, through atomic_ref so that concurrent access is defined. Consecutive points
  // (Morton order) usually cover the same cells: a range equal to the previous one is skipped.
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, points.size(), 1 << 14),
      [&](const tbb::blocked_range<std::size_t>& range) {
        int last[6] = {-1, -1, -1, -1, -1, -1};
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
          const Vec3d p = points.position(i);
          const double r = points.radius(i);
          int c[6];
          for (int a = 0; a < 3; ++a) {
            c[a] = std::max(cellOf(p[a] - r, a) - 1, 0);  // one cell of margin against rounding
            c[a + 3] = std::min(cellOf(p[a] + r, a) + 1, n_ - 1);
          }
          if (std::equal(c, c + 6, last)) continue;
          std::copy(c, c + 6, last);
          const std::size_t cells =
              static_cast<std::size_t>(c[3] - c[0] + 1) * (c[4] - c[1] + 1) * (c[5] - c[2] + 1);
          if (cells > kDirectCells && !diff.empty()) {
            for (int corner = 0; corner < 8; ++corner) {
              const int x = corner & 1 ? c[3] + 1 : c[0];
              const int y = corner & 2 ? c[4] + 1 : c[1];
              const int z = corner & 4 ? c[5] + 1 : c[2];
              const int sign = std::popcount(static_cast<unsigned>(corner)) % 2 ? -1 : 1;
              std::atomic_ref<std::int64_t>(at(x, y, z)).fetch_add(sign, std::memory_order_relaxed);
            }
            continue;
          }
          for (int k = c[2]; k <= c[5]; ++k)
            for (int j = c[1]; j <= c[4]; ++j)
              for (int x = c[0]; x <= c[3]; ++x)
                std::atomic_ref<std::uint8_t>(cells_[cellIndex(x, j, k)])
                    .store(1, std::memory_order_relaxed);
        }
      });
  if (diff.empty()) return;
  // Prefix sums along x, then y, then z turn the corners into each cell's count of covering boxes.
  const std::size_t stride[3] = {1, m, m * m};
  for (int a = 0; a < 3; ++a)
    for (int z = a == 2; z < n_; ++z)
      for (int y = a == 1; y < n_; ++y)
        for (int x = a == 0; x < n_; ++x) {
          const std::size_t i = (static_cast<std::size_t>(z) * m + y) * m + x;
          diff[i] += diff[i - stride[a]];
        }
  for (int z = 0; z < n_; ++z)
    for (int y = 0; y < n_; ++y)
      for (int x = 0; x < n_; ++x)
        if (at(x, y, z) > 0) cells_[cellIndex(x, y, z)] = 1;
}

OccupancyGrid::OccupancyGrid(const Box3d& box, int resolution, std::vector<std::uint8_t> marks)
    : box_(box), n_(resolution), cells_(std::move(marks)) {
  for (int a = 0; a < 3; ++a)
    cell_[a] = (box_.hi[a] - box_.lo[a]) / n_;
}

void OccupancyGrid::forEachOccupiedSegment(const Vec3d& o, const Vec3d& d, double tmin, double tmax,
                                           const std::function<void(double, double)>& f) const {
  double t0 = tmin, t1 = tmax;
  if (!clipRayToBox(box_, o, d, t0, t1)) return;
  int idx[3], step[3];
  double tNext[3], tDelta[3];
  const Vec3d p = o + d * t0;
  for (int a = 0; a < 3; ++a) {
    idx[a] = std::clamp(static_cast<int>(std::floor((p[a] - box_.lo[a]) / cell_[a])), 0, n_ - 1);
    if (d[a] > 0) {
      step[a] = 1;
      tNext[a] = (box_.lo[a] + (idx[a] + 1) * cell_[a] - o[a]) / d[a];
      tDelta[a] = cell_[a] / d[a];
    } else if (d[a] < 0) {
      step[a] = -1;
      tNext[a] = (box_.lo[a] + idx[a] * cell_[a] - o[a]) / d[a];
      tDelta[a] = -cell_[a] / d[a];
    } else {
      step[a] = 0;
      tNext[a] = INFINITY;
      tDelta[a] = INFINITY;
    }
  }
  bool open = false;
  double r0 = 0, t = t0;
  for (;;) {
    const int a =
        tNext[0] < tNext[1] ? (tNext[0] < tNext[2] ? 0 : 2) : (tNext[1] < tNext[2] ? 1 : 2);
    const double exit = std::min(tNext[a], t1);
    if (marked(idx[0], idx[1], idx[2])) {
      if (!open) open = true, r0 = t;
    } else if (open) {
      f(r0, t);
      open = false;
    }
    if (tNext[a] >= t1) break;
    t = exit;
    idx[a] += step[a];
    if (idx[a] < 0 || idx[a] >= n_) break;
    tNext[a] += tDelta[a];
  }
  if (open) f(r0, t1);
}

double OccupancyGrid::occupiedVolume() const {
  const auto marked = std::count_if(cells_.begin(), cells_.end(), [](std::uint8_t c) { return c; });
  return static_cast<double>(marked) * cell_.x * cell_.y * cell_.z;
}

}  // namespace pbvo
