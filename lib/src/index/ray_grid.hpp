// "Which balls does this ray pass": the renderer's ray-coherent path to a point field (the design
// of Knoll et al. 2014 and Open VKL's particle volume: gather the particles along a ray once,
// then integrate a segment of samples at a time). A RayGrid buckets each ball by its centre into
// a uniform grid of cells as wide as the largest ball; a RaySweep walks one ray's cells with a 3D
// DDA as the ray's runs of samples advance, meets the balls centred next to each cell once,
// computes each one's chord [t_e, t_x], and hands each run the balls whose chords overlap it, in
// index order (a run's balls are a few dozen: sorting them per run is cheaper than keeping the
// met chords ordered). The caller (scatterBalls, field/point_sums.hpp) decides each sample's influences
// by the shared predicate distance2(q, p_i) < r_i² (math.hpp) in that order, so the field value
// is bit for bit the one an index query gives. Private.
//
// The bound this rests on: a chord is computed for the radius r (1 + 2^-20), so it contains every
// ray parameter t whose point o + t d lies within r (1 + 2^-21) of the centre, as long as the
// chord's rounding, a few units of 2^-52 times the coordinates' magnitude |o| + |t d|, stays
// below r 2^-22. RaySweep::begin checks that magnitude against 2^26 r_min (leaving a factor 16
// for the constant) and otherwise declines the ray. A sample q is answered from a run only when
// it lies within 2^-24 r_min of o + t d on every axis (RaySweep::passes; sqrt(3) 2^-24 < 2^-22),
// so a ball holding q holds o + t d in its inflated radius. Declined rays and samples are
// answered by index queries.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

#include "pbvo/index/influence.hpp"
#include "pbvo/points/point_set.hpp"

namespace pbvo::detail {

/// @brief Balls bucketed by the grid cell of their centre (4 bytes per ball). Cells are as wide
/// as the largest ball (so radii spread widely make many balls near each ray) and stored in
/// bricks of 8³ cells, allocated only where balls are.
class RayGrid {
 public:
  /// Builds in parallel (TBB). @throws Error for more than 2^32 points.
  explicit RayGrid(const PointSet& points);

  std::size_t bytes() const;
  double buildSeconds() const { return buildSeconds_; }

 private:
  friend class RaySweep;
  static constexpr int kBrickLog2 = 3, kBrick = 1 << kBrickLog2,
                       kBrickCells = kBrick * kBrick * kBrick;

  /// The balls listed in cell (i, j, k), as [begin, end) of ids_.
  std::pair<const std::uint32_t*, const std::uint32_t*> cell(int i, int j, int k) const {
    const std::size_t b =
        (static_cast<std::size_t>(k >> kBrickLog2) * bricks_[1] + (j >> kBrickLog2)) * bricks_[0] +
        (i >> kBrickLog2);
    const std::uint32_t slot = brickSlot_[b];
    if (slot == 0) return {nullptr, nullptr};
    const std::uint32_t* starts = cellStart_.data() + (slot - 1) * (kBrickCells + 1);
    const int c =
        (((k & (kBrick - 1)) << kBrickLog2) + (j & (kBrick - 1))) * kBrick + (i & (kBrick - 1));
    const std::uint32_t* base = ids_.data() + brickStart_[slot - 1];
    return {base + starts[c], base + starts[c + 1]};
  }

  Box3d box_;
  double cell_ = 0, invCell_ = 0;
  int cells_[3] = {1, 1, 1}, bricks_[3] = {1, 1, 1};
  std::vector<std::uint32_t> brickSlot_;   ///< per brick: its slot + 1, 0 when empty
  std::vector<std::uint64_t> brickStart_;  ///< per slot: its first entry in ids_
  std::vector<std::uint32_t> cellStart_;   ///< per slot: kBrickCells + 1 offsets from brickStart_
  std::vector<std::uint32_t> ids_;
  double minRadius_ = 0;
  double buildSeconds_ = 0;
};

/// @brief A RayGrid built on first use, shared by the objects of one point set.
class LazyRayGrid {
 public:
  explicit LazyRayGrid(std::shared_ptr<const PointSet> points) : points_(std::move(points)) {}
  /// Builds the grid the first time (thread-safe).
  const RayGrid& get() const;

 private:
  std::shared_ptr<const PointSet> points_;
  mutable std::once_flag once_;
  mutable std::unique_ptr<RayGrid> grid_;
};

/// @brief One ray's sweep through a RayGrid (per thread, per point terminal; reused from ray to
/// ray). See the file comment.
class RaySweep {
 public:
  /// Starts the ray o + t d (data coordinates) over [tmin, tmax]; it stays inactive (collect
  /// returns false) when the ray misses the grid or the coordinates are too large for the bound.
  void begin(const RayGrid& grid, const PointSet& points, const Vec3d& o, const Vec3d& d,
             double tmin, double tmax);
  /// Whether q lies on the ray at t within the ray's range inside the grid: within 2^-24 r_min
  /// of o + t d on every axis (that keeps it inside the margin of the chords, see the file
  /// comment). false when inactive.
  bool passes(double t, const Vec3d& q) const {
    if (!active_ || !(t >= t0_ && t <= t1_)) return false;
    const Vec3d p = o_ + d_ * t;
    return std::fabs(p.x - q.x) <= tolerance_ && std::fabs(p.y - q.y) <= tolerance_ &&
           std::fabs(p.z - q.z) <= tolerance_;
  }

  /// A ball met along the current ray.
  struct Ball {
    double te, tx;  ///< chord of the inflated ball
    Vec3d p;        ///< stored position (PointSet::position)
    double r, v;    ///< radius and value (PointSet::radius, PointSet::value)
    std::uint32_t id;
  };

  /// Makes balls() the balls whose chords overlap [ta, tb], in ascending index order. The runs
  /// advance: ta at least the ta of the call before. false (balls() untouched) when the sweep
  /// cannot answer: inactive, or ta further back.
  bool collect(double ta, double tb);
  /// Whether [ta, tb] lies within the range of the last collect(), whose balls() then hold every
  /// ball whose chord overlaps it (a point back within the last run, as a bisection takes).
  bool covers(double ta, double tb) const { return active_ && ta >= lastTa_ && tb <= lastTb_; }
  /// The balls of the last collect().
  std::span<const Ball> balls() const { return live_; }

  /// Balls whose chords this sweep computed, over all rays.
  std::uint64_t chords() const { return chords_; }

 private:
  void visitCell(double needed);
  void seed(double t);
  void cellAt(double t, int ijk[3]) const;

  const RayGrid* grid_ = nullptr;
  const PointSet* points_ = nullptr;
  bool active_ = false, cellsLeft_ = false, seeded_ = false;
  Vec3d o_, d_, invD_;
  double dd_ = 0;           ///< |d|²
  double tolerance_ = 0;    ///< of passes()
  double t0_ = 0, t1_ = 0;  ///< the ray's range inside the grid
  double frontier_ = 0;     ///< where the next cell's range starts
  double lastTa_ = 0, lastTb_ = 0;  ///< the range of the last collect
  int ijk_[3] = {0, 0, 0}, step_[3] = {0, 0, 0};
  int enteredAlong_ = -1;      ///< the axis the walk entered the current cell along; -1: first cell
  std::vector<Ball> met_;   ///< chords met by the cells visited and not yet left behind
  std::vector<Ball> live_;  ///< the last collect's balls, in index order
  std::uint64_t chords_ = 0;
};

}  // namespace pbvo::detail
