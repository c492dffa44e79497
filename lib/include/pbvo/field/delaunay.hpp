/// @file delaunay.hpp
/// @brief The other field of Chen 2005 section 3.1: a 3D Delaunay tetrahedralisation of the
/// points (CGAL, built in parallel) with the values and colours interpolated barycentrically in
/// the tetrahedron that contains q, as finite element analysis interpolates its nodes.
///
/// - **Exactness.** Inside a tetrahedron (p0, p1, p2, p3) with values v0..v3, V(q) = v0 + g·(q −
///   p0) where g solves (p_i − p0)·g = v_i − v0 (i = 1, 2, 3): the linear function through the
///   four values. A field linear in x, y, z is therefore reproduced to rounding, and V(p_i) = v_i.
///   The gradient is g, constant per tetrahedron (the plane of the four values).
/// - **Support.** A tetrahedralisation fills the convex hull, which would bridge concavities with
///   material. A tetrahedron belongs to the support when its longest edge is at most
///   DelaunayOptions::maxEdge or, unset, at most spacingFactor times the largest nearest-neighbour
///   distance among its four vertices (the local spacing, measured on the triangulation's own
///   edges). Outside the support, and outside the hull, the point is `outside`: value 0, and a
///   scene gives it O = 0. The local rule suits lattices and even samplings (voxels extracted
///   from a volume); on irregular ones it also drops some interior tetrahedra (8% for uniform
///   random points), where an explicit maxEdge fits better.
/// - **Location.** Each sample walks from the cell of the previous sample of the same Walk (a
///   visibility walk with CGAL's exact orientation predicate), so consecutive samples along a ray
///   visit a few cells instead of searching; a Walk's first sample starts from a coarse grid of
///   cells over the domain. Walk counts the cells it visits.
/// - **Points.** The stored positions of the PointSet (kPositionTolerance of their radii).
///   Points at one position are merged: the first in input order keeps its value and colour.
///   Fewer than 4 distinct points, or all of them coplanar (no tetrahedra), is an Error.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>

#include "pbvo/field/blend.hpp"
#include "pbvo/core/color.hpp"
#include "pbvo/core/math.hpp"
#include "pbvo/points/point_set.hpp"

namespace pbvo {

/// @brief How a DelaunayField is built (see the file comment).
struct DelaunayOptions {
  std::optional<double> maxEdge;  ///< the support's longest edge in data units, > 0; unset: auto
  double spacingFactor = 3;       ///< auto: this many local spacings, > 0
  std::size_t memoryLimit = std::size_t{4} << 30;  ///< refused above it before building
};

/// @brief What building a DelaunayField did.
struct DelaunayStats {
  std::size_t points = 0;            ///< distinct positions triangulated
  std::size_t mergedDuplicates = 0;  ///< points merged into an earlier one at the same position
  std::size_t tetrahedra = 0;        ///< finite cells
  std::size_t supportTetrahedra = 0;
  std::size_t bytes = 0;  ///< the triangulation, the vertex data and the start grid
  double buildSeconds = 0;
  /// The median over the distinct points of the distance to their nearest neighbour (the local
  /// spacing): the field's feature size, from which a scene's default step comes.
  double medianSpacing = 0;
};

/// @brief Barycentric interpolation on the Delaunay tetrahedralisation of a point set (see the
/// file comment). Immutable after construction; sample() may run on many threads, each with its
/// own Walk.
class DelaunayField {
 public:
  /// @throws Error naming the cause: fewer than 4 distinct points, all points coplanar or
  ///         collinear, a bad option, or an estimated size above options.memoryLimit.
  explicit DelaunayField(std::shared_ptr<const PointSet> points,
                         const DelaunayOptions& options = {});
  ~DelaunayField();
  DelaunayField(const DelaunayField&) = delete;
  DelaunayField& operator=(const DelaunayField&) = delete;

  /// @brief One thread's place in the triangulation (the cell of its last sample) and counters.
  struct Walk {
    const void* cell = nullptr;
    std::uint64_t samples = 0, cellsVisited = 0;
  };

  struct Sample {
    double value = 0;
    Vec3d gradient;       ///< constant per tetrahedron
    Rgbd color;           ///< interpolated likewise, when asked for and the points have colours
    bool inside = false;  ///< in a tetrahedron of the support
  };

  Sample sample(const Vec3d& q, Walk& walk, bool color = false) const;
  /// The stored point indices of the tetrahedron containing q (support or not), or nullopt
  /// outside the convex hull.
  std::optional<std::array<std::uint32_t, 4>> tetrahedron(const Vec3d& q, Walk& walk) const;
  /// V at every q (0 outside), in parallel, each thread walking from its previous query.
  void values(std::span<const Vec3d> q, std::span<double> out) const;
  /// The same with the gradients.
  void valueGradients(std::span<const Vec3d> q, std::span<ValueGradient> out) const;
  /// The whole samples (value, gradient, inside and, with `color`, the colour) likewise.
  void samples(std::span<const Vec3d> q, std::span<Sample> out, bool color) const;
  /// The samples and cells visited of the batches so far (values, valueGradients).
  std::uint64_t batchSamples() const;
  std::uint64_t batchCellsVisited() const;

  const PointSet& points() const;
  const DelaunayStats& stats() const;
  /// The support's bound on a tetrahedron's longest edge when DelaunayOptions::maxEdge is set,
  /// else 0 (the local rule).
  double maxEdge() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbvo
