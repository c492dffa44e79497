// A coarse grid over a point set's data domain marking every cell that a ball of influence
// overlaps; rays walk it with a 3D DDA (Amanatides & Woo) to find the stretches worth sampling
// (outside them no point influences, whatever index the object uses). Private.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "pbvo/points/point_set.hpp"

namespace pbvo {

class OccupancyGrid {
 public:
  /// 64³ cells: a ray crosses at most ~200 of them, cheap to walk, fine enough to skip most of the
  /// empty space around a surface-like point cloud (and the grid of a volume's value ranges).
  static constexpr int kResolution = 64;
  /// The finest grid for point sets: 256³ bytes (16 MiB), at most ~770 cells per ray.
  static constexpr int kMaxResolution = 256;

  /// Cells about two of the largest radii wide, between kResolution and kMaxResolution per axis:
  /// a ball then marks a few cells per axis, and a sample in a marked cell is rarely far from a
  /// ball. Coarser cells evaluate samples no ball reaches (at 10⁷ points of the dragon, 64³ cells
  /// let through 3.3× the samples of 256³); finer ones cost the ray walk more than they save.
  static int resolutionFor(const PointSet& points);

  /// Marks every cell overlapped by some ball's bounding box (conservative: a position in an
  /// unmarked cell has no influencing point).
  OccupancyGrid(const PointSet& points, int resolution);
  /// A grid of resolution³ cells over `box` with the given marks (x fastest).
  OccupancyGrid(const Box3d& box, int resolution, std::vector<std::uint8_t> marks);

  /// Calls f(t0, t1) for each run of marked cells the ray o + t d crosses within [tmin, tmax].
  void forEachOccupiedSegment(const Vec3d& o, const Vec3d& d, double tmin, double tmax,
                              const std::function<void(double, double)>& f) const;
  /// The volume of the marked cells.
  double occupiedVolume() const;
  const Box3d& box() const { return box_; }

 private:
  std::size_t cellIndex(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * n_ + j) * n_ + i;
  }
  bool marked(int i, int j, int k) const { return cells_[cellIndex(i, j, k)] != 0; }
  Box3d box_;
  int n_;
  Vec3d cell_;
  std::vector<std::uint8_t> cells_;
};

}  // namespace pbvo
