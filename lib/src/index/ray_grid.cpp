#include "index/ray_grid.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>

#include "core/build_timer.hpp"
#include "pbvo/core/error.hpp"

namespace pbvo::detail {

namespace {

/// Chords are computed for balls this much larger (see the file comment of ray_grid.hpp).
constexpr double kChordInflation = 1 + 0x1p-20;
/// Sweeps decline rays whose coordinates exceed this many minimum radii.
constexpr double kMaxMagnitudeInRadii = 0x1p26;
/// Cells are 1/kReach of the largest ball wide, so a ball reaches kReach cells from its centre's:
/// a ray meets the balls centred within (2 kReach + 1) cells of it, a tube about 2.5 r_max wide.
constexpr int kReach = 1;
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
  if (n > std::numeric_limits<std::uint32_t>::max()) throw Error("ray grid: more than 2^32 points");
  minRadius_ = ps.minRadius();
  const Box3d& dom = ps.domain();
  const Vec3d e = dom.extent();
  const double maxExtent = std::max({e.x, e.y, e.z});
  // The box is padded so that rounding never puts a centre outside it.
  const double pad = maxExtent * 0x1p-20 + ps.maxRadius() * 0x1p-20;
  box_ = Box3d{dom.lo - Vec3d{pad, pad, pad}, dom.hi + Vec3d{pad, pad, pad}};
  const Vec3d be = box_.extent();
  // Cells at least as wide as the largest inflated ball, with a margin far above the rounding
  // of cell coordinates (2^-24 cell under the sweeps' magnitude bound): every point of a ball
  // lies in its centre's cell or a neighbour.
  cell_ = std::max({ps.maxRadius() * kChordInflation * (1 + 0x1p-16) / kReach, maxExtent * 0x1p-20,
                    std::cbrt(be.x * be.y * be.z / kMaxCells)});
  invCell_ = 1.0 / cell_;
  std::size_t totalBricks = 1;
  for (int a = 0; a < 3; ++a) {
    cells_[a] = std::max(1, static_cast<int>(std::ceil(be[a] * invCell_)));
    bricks_[a] = (cells_[a] + kBrick - 1) / kBrick;
    totalBricks *= static_cast<std::size_t>(bricks_[a]);
  }
  // Each ball once, in its centre's cell: (brick, cell within the brick).
  const auto cellOf = [&](std::size_t i) {
    const Vec3d p = ps.position(i);
    int c[3];
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp(static_cast<int>(std::floor((p[a] - box_.lo[a]) * invCell_)), 0,
                        cells_[a] - 1);
    const std::size_t brick =
        (static_cast<std::size_t>(c[2] >> kBrickLog2) * bricks_[1] + (c[1] >> kBrickLog2)) *
            bricks_[0] +
        (c[0] >> kBrickLog2);
    const int local = (((c[2] & (kBrick - 1)) << kBrickLog2) + (c[1] & (kBrick - 1))) * kBrick +
                      (c[0] & (kBrick - 1));
    return std::pair{brick, local};
  };
  const auto forEachBall = [&](auto&& f) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 14),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          const auto [brick, local] = cellOf(i);
                          f(i, brick, local);
                        }
                      });
  };

  brickSlot_.assign(totalBricks, 0);
  forEachBall([&](std::size_t, std::size_t brick, int) {
    std::atomic_ref<std::uint32_t>(brickSlot_[brick]).store(1, std::memory_order_relaxed);
  });
  std::uint32_t slots = 0;
  for (std::uint32_t& s : brickSlot_)
    if (s != 0) s = ++slots;
  cellStart_.assign(static_cast<std::size_t>(slots) * (kBrickCells + 1), 0);
  forEachBall([&](std::size_t, std::size_t brick, int local) {
    const std::size_t slot = brickSlot_[brick] - 1;
    std::atomic_ref<std::uint32_t>(cellStart_[slot * (kBrickCells + 1) + local + 1])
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
  ids_.resize(total);
  // The starts serve as cursors; afterwards entry c holds the start of cell c + 1, so shifting
  // each slot's offsets by one restores them (no copy of the offsets).
  forEachBall([&](std::size_t id, std::size_t brick, int local) {
    const std::size_t slot = brickSlot_[brick] - 1;
    const std::uint32_t at =
        std::atomic_ref<std::uint32_t>(cellStart_[slot * (kBrickCells + 1) + local])
            .fetch_add(1, std::memory_order_relaxed);
    ids_[brickStart_[slot] + at] = static_cast<std::uint32_t>(id);
  });
  tbb::parallel_for(std::size_t{0}, static_cast<std::size_t>(slots), [&](std::size_t s) {
    std::uint32_t* c = cellStart_.data() + s * (kBrickCells + 1);
    std::copy_backward(c, c + kBrickCells - 1, c + kBrickCells);
    c[0] = 0;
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
  met_.clear();
  live_.clear();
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
  for (int a = 0; a < 3; ++a) {
    step_[a] = d[a] > 0 ? 1 : d[a] < 0 ? -1 : 0;
    invD_[a] = step_[a] != 0 ? 1.0 / d[a] : 0.0;
  }
  seeded_ = false;
  lastTa_ = lastTb_ = -INFINITY;
  active_ = true;
}

void RaySweep::cellAt(double t, int ijk[3]) const {
  const RayGrid& g = *grid_;
  const Vec3d p = o_ + d_ * t;
  for (int a = 0; a < 3; ++a)
    ijk[a] = std::clamp(static_cast<int>(std::floor((p[a] - g.box_.lo[a]) * g.invCell_)), 0,
                        g.cells_[a] - 1);
}

// Starts the walk at t afresh: its first cell visits all 3x3x3 cells around it, so every ball
// holding a point at or after t is met again from there (the balls met before are dropped).
void RaySweep::seed(double t) {
  cellAt(t, ijk_);
  frontier_ = t;
  enteredAlong_ = -1;
  cellsLeft_ = true;
  met_.clear();
  seeded_ = true;
}

// Visits the current cell c, whose range of t runs from the frontier to the nearest cell boundary
// (the ray's end for the last cell): the balls centred in the cells next to c (3x3x3) that no
// earlier cell of the ray had next to it, which are all of them for the first cell and, since
// the walk moves monotonically along each axis, the 3x3 face ahead for every later one. So each
// ball near the ray is met once, and every ball holding a point of c is met by the time the
// sweep reaches c. Chords ending before `needed` are never asked for again.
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
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max(ijk_[a] - kReach, 0);
    hi[a] = std::min(ijk_[a] + kReach, g.cells_[a] - 1);
  }
  if (enteredAlong_ >= 0) {  // only the face ahead is new
    const int a = enteredAlong_, face = ijk_[a] + kReach * step_[a];
    if (face < 0 || face >= g.cells_[a])
      lo[a] = 1, hi[a] = 0;  // none
    else
      lo[a] = hi[a] = face;
  }
  for (int k = lo[2]; k <= hi[2]; ++k)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int i = lo[0]; i <= hi[0]; ++i) {
        const auto [begin, end] = g.cell(i, j, k);
        for (const std::uint32_t* it = begin; it != end; ++it) {
          const Vec3d p = points_->position(*it);
          const double r = points_->radius(*it);
          double te, tx;
          if (!chord(o_, d_, dd_, p, r, te, tx) || tx < needed || tx < t0_ || te > t1_) continue;
          ++chords_;
          met_.push_back({te, tx, p, r, points_->value(*it), *it});
        }
      }
  frontier_ = last ? t1_ : std::max(tb, frontier_);
  if (last) {
    cellsLeft_ = false;
  } else {
    ijk_[axis] += step_[axis];
    enteredAlong_ = axis;
  }
}

bool RaySweep::collect(double ta, double tb) {
  if (!active_ || !(ta >= lastTa_)) return false;
  lastTa_ = ta;
  lastTb_ = tb;
  // The walk starts at the first run, not where the ray enters the grid, and jumps a gap of more
  // than a few cells between runs (skipped samples) instead of walking it: a fresh start costs
  // 27 cells, walking costs 9 per cell.
  if (!seeded_) {
    seed(std::max(ta, t0_));
  } else if (cellsLeft_ && frontier_ < ta && ta <= t1_) {
    int at[3];
    cellAt(ta, at);
    if (std::max({std::abs(at[0] - ijk_[0]), std::abs(at[1] - ijk_[1]), std::abs(at[2] - ijk_[2])}) >
        3)
      seed(ta);
  }
  while (cellsLeft_ && frontier_ <= tb)
    visitCell(ta);
  live_.clear();
  std::size_t kept = 0;
  for (const Ball& b : met_) {
    if (b.tx < ta) continue;  // behind every later run too
    met_[kept++] = b;
    if (b.te <= tb) live_.push_back(b);
  }
  met_.resize(kept);
  // Each sample's influences come in index order.
  std::sort(live_.begin(), live_.end(), [](const Ball& a, const Ball& b) { return a.id < b.id; });
  return true;
}

}  // namespace pbvo::detail
