#include "index/ray_grid.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>

#include "index/build_timer.hpp"
#include "pbvo/error.hpp"

namespace pbvo::detail {

namespace {

/// Chords are computed for balls this much larger (see the file comment of ray_grid.hpp).
constexpr double kChordInflation = 1 + 0x1p-20;
/// Sweeps decline rays whose coordinates exceed this many minimum radii.
constexpr double kMaxMagnitudeInRadii = 0x1p26;
/// Cells are about this many mean radii wide: a ball overlaps about 8 cells, and a ray tests
/// about (1 + 1/kCellRadii)² times the balls it meets per cell crossed.
constexpr double kCellRadii = 2;
/// At most 2^33 cells (2^24 bricks, a 64 MB brick table).
constexpr double kMaxCells = 0x1p33;

/// The chord [te, tx] of the ray o + t d (|d|² = dd) through the ball (p, r), if it meets it.
bool chord(const Vec3d& o, const Vec3d& d, double dd, const Vec3d& p, double r, double& te,
           double& tx) {
  const Vec3d oc = o - p;
  const double tc = -dot(oc, d) / dd;  // closest approach
  const Vec3d f = oc + d * tc;
  const double rr = r * kChordInflation, h2 = dot(f, f);
  if (!(h2 < rr * rr)) return false;
  const double half = std::sqrt((rr * rr - h2) / dd);
  te = tc - half;
  tx = tc + half;
  return true;
}

}  // namespace

RayGrid::RayGrid(const PointSet& ps) {
  const BuildTimer timer;
  const std::size_t n = ps.size();
  if (n == 0) return;
  if (n > std::numeric_limits<std::uint32_t>::max())
    throw Error("ray grid: more than 2^32 points");
  minRadius_ = ps.minRadius();
  const double rSum = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n, 1 << 16), 0.0,
      [&](const tbb::blocked_range<std::size_t>& r, double s) {
        for (std::size_t i = r.begin(); i != r.end(); ++i)
          s += ps.radius(i);
        return s;
      },
      std::plus<>());
  const Box3d& dom = ps.domain();
  const Vec3d e = dom.extent();
  const double maxExtent = std::max({e.x, e.y, e.z});
  // The box is padded so that rounding never puts a ball's box outside it.
  const double pad = maxExtent * 0x1p-20 + ps.maxRadius() * 0x1p-20;
  box_ = Box3d{dom.lo - Vec3d{pad, pad, pad}, dom.hi + Vec3d{pad, pad, pad}};
  const Vec3d be = box_.extent();
  cell_ = std::max({kCellRadii * rSum / static_cast<double>(n), maxExtent * 0x1p-20,
                    std::cbrt(be.x * be.y * be.z / kMaxCells)});
  invCell_ = 1.0 / cell_;
  std::size_t totalBricks = 1;
  for (int a = 0; a < 3; ++a) {
    cells_[a] = std::max(1, static_cast<int>(std::ceil(be[a] * invCell_)));
    bricks_[a] = (cells_[a] + kBrick - 1) / kBrick;
    totalBricks *= static_cast<std::size_t>(bricks_[a]);
  }
  // A ball is listed in every cell its box, grown by a margin far above the rounding of the
  // sweep's cell boundaries (2^-24 cell under the magnitude bound), overlaps.
  const double margin = cell_ * 0x1p-16;
  const auto cellRange = [&](std::size_t i, int lo[3], int hi[3]) {
    const Vec3d p = ps.position(i);
    const double r = ps.radius(i) * kChordInflation + margin;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::clamp(static_cast<int>(std::floor((p[a] - r - box_.lo[a]) * invCell_)), 0,
                         cells_[a] - 1);
      hi[a] = std::clamp(static_cast<int>(std::floor((p[a] + r - box_.lo[a]) * invCell_)), 0,
                         cells_[a] - 1);
    }
  };
  const auto brickOf = [&](int i, int j, int k) {
    return (static_cast<std::size_t>(k >> kBrickLog2) * bricks_[1] + (j >> kBrickLog2)) *
               bricks_[0] +
           (i >> kBrickLog2);
  };
  const auto localCell = [](int i, int j, int k) {
    return (((k & (kBrick - 1)) << kBrickLog2) + (j & (kBrick - 1))) * kBrick + (i & (kBrick - 1));
  };
  const auto forEachCell = [&](auto&& f) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 12),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        int lo[3], hi[3];
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          cellRange(i, lo, hi);
                          for (int k = lo[2]; k <= hi[2]; ++k)
                            for (int j = lo[1]; j <= hi[1]; ++j)
                              for (int c = lo[0]; c <= hi[0]; ++c)
                                f(i, c, j, k);
                        }
                      });
  };

  brickSlot_.assign(totalBricks, 0);
  forEachCell([&](std::size_t, int i, int j, int k) {
    std::atomic_ref<std::uint32_t>(brickSlot_[brickOf(i, j, k)]).store(1, std::memory_order_relaxed);
  });
  std::uint32_t slots = 0;
  for (std::uint32_t& s : brickSlot_)
    if (s != 0) s = ++slots;
  cellStart_.assign(static_cast<std::size_t>(slots) * (kBrickCells + 1), 0);
  forEachCell([&](std::size_t, int i, int j, int k) {
    const std::size_t slot = brickSlot_[brickOf(i, j, k)] - 1;
    std::atomic_ref<std::uint32_t>(cellStart_[slot * (kBrickCells + 1) + localCell(i, j, k) + 1])
        .fetch_add(1, std::memory_order_relaxed);
  });
  brickStart_.resize(slots);
  std::uint64_t total = 0;
  for (std::size_t s = 0; s < slots; ++s) {
    brickStart_[s] = total;
    std::uint32_t* c = cellStart_.data() + s * (kBrickCells + 1);
    for (int k = 0; k < kBrickCells; ++k)
      c[k + 1] += c[k];
    total += c[kBrickCells];
  }
  if (total > std::numeric_limits<std::uint32_t>::max())
    throw Error("ray grid: more than 2^32 cell entries (" + std::to_string(total) + ")");
  ids_.resize(total);
  std::vector<std::uint32_t> cursor(cellStart_);
  forEachCell([&](std::size_t id, int i, int j, int k) {
    const std::size_t slot = brickSlot_[brickOf(i, j, k)] - 1;
    const std::uint32_t at = std::atomic_ref<std::uint32_t>(
                                 cursor[slot * (kBrickCells + 1) + localCell(i, j, k)])
                                 .fetch_add(1, std::memory_order_relaxed);
    ids_[brickStart_[slot] + at] = static_cast<std::uint32_t>(id);
  });
  // Sorted cells make the layout independent of the threads' interleaving.
  tbb::parallel_for(std::size_t{0}, static_cast<std::size_t>(slots), [&](std::size_t s) {
    const std::uint32_t* c = cellStart_.data() + s * (kBrickCells + 1);
    std::uint32_t* base = ids_.data() + brickStart_[s];
    for (int k = 0; k < kBrickCells; ++k)
      std::sort(base + c[k], base + c[k + 1]);
  });
  buildSeconds_ = timer.seconds();
}

std::size_t RayGrid::bytes() const {
  return brickSlot_.capacity() * sizeof(std::uint32_t) +
         brickStart_.capacity() * sizeof(std::uint64_t) +
         cellStart_.capacity() * sizeof(std::uint32_t) + ids_.capacity() * sizeof(std::uint32_t);
}

const RayGrid& LazyRayGrid::get() const {
  std::call_once(once_, [&] { grid_ = std::make_unique<RayGrid>(*points_); });
  return *grid_;
}

void RaySweep::begin(const RayGrid& grid, const PointSet& points, const Vec3d& o, const Vec3d& d,
                     double tmin, double tmax) {
  active_ = false;
  pending_.clear();
  live_.clear();
  retired_.clear();
  if (grid.ids_.empty()) return;
  double t0 = tmin, t1 = tmax;
  if (!clipRayToBox(grid.box_, o, d, t0, t1)) return;
  const auto maxAbs = [](const Vec3d& v) {
    return std::max({std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)});
  };
  const double magnitude = maxAbs(o) + std::max(std::fabs(t0), std::fabs(t1)) * maxAbs(d) +
                           std::max(maxAbs(grid.box_.lo), maxAbs(grid.box_.hi));
  if (!(magnitude < kMaxMagnitudeInRadii * grid.minRadius_)) return;
  dd_ = dot(d, d);
  if (!(dd_ > 0)) return;
  grid_ = &grid;
  points_ = &points;
  o_ = o;
  d_ = d;
  t0_ = t0;
  t1_ = t1;
  tolerance_ = grid.minRadius_ * 0x1p-24;
  const Vec3d p = o + d * t0;
  for (int a = 0; a < 3; ++a) {
    ijk_[a] = std::clamp(static_cast<int>(std::floor((p[a] - grid.box_.lo[a]) * grid.invCell_)),
                         0, grid.cells_[a] - 1);
    step_[a] = d[a] > 0 ? 1 : d[a] < 0 ? -1 : 0;
    invD_[a] = step_[a] != 0 ? 1.0 / d[a] : 0.0;
  }
  frontier_ = t0;
  lastT_ = windowLo_ = -INFINITY;
  cellsLeft_ = true;
  active_ = true;
}

// Visits the current cell: its range of t runs from the frontier to the nearest cell boundary
// (the ray's end for the last cell), and it emits each listed ball whose chord starts there, or
// at the ray's start for the first cell: max(te, t0) in the range, so that each ball is emitted
// by exactly one cell. Chords ending before `needed` are never asked for again.
void RaySweep::visitCell(double needed) {
  const RayGrid& g = *grid_;
  double tb = INFINITY;
  int axis = -1;
  for (int a = 0; a < 3; ++a) {
    if (step_[a] == 0) continue;
    const double boundary = g.box_.lo[a] + (ijk_[a] + (step_[a] > 0 ? 1 : 0)) * g.cell_;
    const double ta = (boundary - o_[a]) * invD_[a];
    if (ta < tb) {
      tb = ta;
      axis = a;
    }
  }
  const bool last = axis < 0 || !(tb < t1_) || ijk_[axis] + step_[axis] < 0 ||
                    ijk_[axis] + step_[axis] >= g.cells_[axis];
  const double tc0 = frontier_, tc1 = last ? t1_ : std::max(tb, tc0);
  const auto [begin, end] = g.cell(ijk_[0], ijk_[1], ijk_[2]);
  for (const std::uint32_t* it = begin; it != end; ++it) {
    const Vec3d p = points_->position(*it);
    const double r = points_->radius(*it);
    double te, tx;
    if (!chord(o_, d_, dd_, p, r, te, tx) || tx < needed || te > t1_) continue;
    const double s = std::max(te, t0_);
    if (s < tc0 || (s >= tc1 && !last)) continue;
    ++chords_;
    pending_.push_back({te, tx, p, r, *it});
    std::push_heap(pending_.begin(), pending_.end(),
                   [](const Ball& a, const Ball& b) { return a.te > b.te; });
  }
  frontier_ = tc1;
  if (last)
    cellsLeft_ = false;
  else
    ijk_[axis] += step_[axis];
}

bool RaySweep::gather(double t, const Vec3d& q, std::vector<Influence>& out,
                      std::uint64_t& candidates) {
  // Outside [t0_, t1_] (the ray's range within the grid) the sweep has not gathered.
  if (!active_ || !(t >= windowLo_ && t >= t0_ && t <= t1_)) return false;
  out.clear();
  const auto test = [&](const Ball& b) {
    // The shared predicate (InfluenceIndex::testDistance2), bit for bit.
    const double d2 = distance2(q, b.p);
    if (d2 < b.r * b.r) out.push_back(Influence{b.id, std::sqrt(d2) / b.r});
  };
  if (t < lastT_) {
    // Back inside the last step: a ball holding ray(t) has te <= t < lastT_, so it is live or
    // was retired by the last forward gather.
    for (const Ball& b : live_)
      test(b);
    for (const Ball& b : retired_)
      test(b);
    candidates += live_.size() + retired_.size();
    std::sort(out.begin(), out.end(),
              [](const Influence& a, const Influence& b) { return a.index < b.index; });
    return true;
  }
  windowLo_ = lastT_;
  lastT_ = t;
  while (cellsLeft_ && frontier_ <= t)
    visitCell(windowLo_);
  const auto later = [](const Ball& a, const Ball& b) { return a.te > b.te; };
  while (!pending_.empty() && pending_.front().te <= t) {
    std::pop_heap(pending_.begin(), pending_.end(), later);
    // live_ stays in index order, so that the influences come out in it.
    const Ball b = pending_.back();
    pending_.pop_back();
    live_.push_back(b);
    std::size_t j = live_.size() - 1;
    for (; j > 0 && live_[j - 1].id > b.id; --j)
      live_[j] = live_[j - 1];
    live_[j] = b;
  }
  retired_.clear();
  std::size_t kept = 0;
  for (std::size_t k = 0; k < live_.size(); ++k) {
    const Ball& b = live_[k];
    if (b.tx < t) {  // left behind: only samples back to windowLo_ may still need it
      if (b.tx >= windowLo_) retired_.push_back(b);
      continue;
    }
    test(b);
    live_[kept++] = b;
  }
  candidates += kept;
  live_.resize(kept);
  return true;
}

}  // namespace pbvo::detail
