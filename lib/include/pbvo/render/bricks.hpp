/// @file bricks.hpp
/// @brief A k-d partition of a scene's world bounds into N convex bricks balanced by a work
/// estimate: the data decomposition of distributed rendering (cvg-render over MPI).
///
/// Every point of space belongs to exactly one brick (brickOf descends the tree, p[axis] <
/// split going left), so the lattice samples of a ray are shared out without overlap or gap, and
/// a ray meets each brick in one stretch (bricks are convex), so one rank's samples of a ray are
/// consecutive. A k-d tree orders its bricks front to back for any eye position (and any view
/// direction of a parallel projection): at each node the child on the eye's side comes first.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "pbvo/core/math.hpp"

namespace pbvo {

/// @brief Work per cell of a res³ grid over a box (points, voxels, samples: any non-negative
/// weight), from which KdBricks balances its bricks.
class WorkGrid {
 public:
  /// @throws Error for an empty or non-finite box or a resolution outside [1, 1024].
  WorkGrid(const Box3d& box, int resolution);
  const Box3d& box() const { return box_; }
  int resolution() const { return res_; }
  /// Adds `w` to the cell holding p (points outside the box go to the nearest cell).
  void add(const Vec3d& p, double w = 1);
  /// Adds `w` spread over `b` in proportion to the volume of each cell it overlaps.
  void addBox(const Box3d& b, double w);
  /// The cells, x fastest (for summing grids across ranks).
  std::vector<double>& cells() { return cells_; }
  const std::vector<double>& cells() const { return cells_; }
  double total() const;

 private:
  std::array<int, 3> cellOf(const Vec3d& p) const;
  Box3d box_;
  int res_;
  std::vector<double> cells_;
};

/// @brief The k-d partition (see the file comment).
class KdBricks {
 public:
  /// Splits `bounds` into n bricks: each node splits its longest axis so that its children's
  /// shares of the work (uniform within a cell) are in proportion to their brick counts,
  /// ⌊n/2⌋ and ⌈n/2⌉; where a node holds no work, by volume.
  /// @throws Error for n < 1, an empty bounds or a work grid over other bounds.
  KdBricks(const Box3d& bounds, int n, const WorkGrid& work);
  /// Halves by volume (no work estimate).
  KdBricks(const Box3d& bounds, int n);

  int size() const { return static_cast<int>(boxes_.size()); }
  /// Brick b's box (bricks on the outside reach the bounds' faces; brickOf also takes points
  /// beyond them).
  const Box3d& box(int b) const { return boxes_.at(static_cast<std::size_t>(b)); }
  /// The brick holding p.
  int brickOf(const Vec3d& p) const;
  /// Appends to `out` every brick whose box overlaps `b` (touching faces count; beyond the
  /// bounds the outer bricks reach on, as in brickOf), in the tree's order.
  void overlapping(const Box3d& b, std::vector<int>& out) const;
  /// Every brick, front to back as seen from `eye` (a perspective camera).
  std::vector<int> frontToBack(const Vec3d& eye) const;
  /// Every brick, front to back for rays along `direction` (a parallel projection).
  std::vector<int> frontToBackAlong(const Vec3d& direction) const;

 private:
  struct Node {
    int axis = -1;            ///< -1: a leaf
    double split = 0;         ///< left: p[axis] < split
    int left = 0, right = 0;  ///< children, or for a leaf left = its brick
  };
  int build(const Box3d& box, int first, int n, const WorkGrid* work);
  template <class NearLeft>
  void order(int node, const NearLeft& nearLeft, std::vector<int>& out) const;
  std::vector<Node> nodes_;
  std::vector<Box3d> boxes_;
};

}  // namespace pbvo
