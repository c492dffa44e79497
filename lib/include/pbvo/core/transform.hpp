/// @file transform.hpp
/// @brief Affine maps x -> A x + t, the geometric transformations of scene-graph nodes.
///
/// Thread safety: immutable value type.
#pragma once

#include "pbvo/core/math.hpp"

namespace pbvo {

/// @brief An affine map of 3D space, x -> A x + t (double precision).
class Affine3 {
 public:
  /// The identity.
  Affine3() = default;
  static Affine3 translation(const Vec3d& t);
  /// @throws Error unless every factor is finite and non-zero.
  static Affine3 scaling(const Vec3d& s);
  /// Rotation by `degrees` about `axis` (right-handed). @throws Error for a zero or non-finite
  /// axis.
  static Affine3 rotation(const Vec3d& axis, double degrees);
  /// From a row-major 4x4 matrix whose last row must be 0 0 0 1. @throws Error otherwise.
  static Affine3 fromMatrix(const double m[4][4]);

  /// Composition: (this * o)(x) = this(o(x)).
  Affine3 operator*(const Affine3& o) const;
  Vec3d apply(const Vec3d& p) const {
    return {a_[0][0] * p.x + a_[0][1] * p.y + a_[0][2] * p.z + t_.x,
            a_[1][0] * p.x + a_[1][1] * p.y + a_[1][2] * p.z + t_.y,
            a_[2][0] * p.x + a_[2][1] * p.y + a_[2][2] * p.z + t_.z};
  }
  Vec3d applyLinear(const Vec3d& v) const {
    return {a_[0][0] * v.x + a_[0][1] * v.y + a_[0][2] * v.z,
            a_[1][0] * v.x + a_[1][1] * v.y + a_[1][2] * v.z,
            a_[2][0] * v.x + a_[2][1] * v.y + a_[2][2] * v.z};
  }
  /// Aᵀ v: maps a gradient taken in this map's output space back to its input space.
  Vec3d applyLinearTransposed(const Vec3d& v) const {
    return {a_[0][0] * v.x + a_[1][0] * v.y + a_[2][0] * v.z,
            a_[0][1] * v.x + a_[1][1] * v.y + a_[2][1] * v.z,
            a_[0][2] * v.x + a_[1][2] * v.y + a_[2][2] * v.z};
  }
  /// The axis-aligned box enclosing the image of `b` (its eight corners).
  Box3d applyToBox(const Box3d& b) const;

  double determinant() const;
  /// @throws Error if the map is singular: det(A) = 0, or |det A| below 1e-12 of the product of
  ///         the row norms (numerically rank deficient), or a non-finite inverse.
  Affine3 inverse() const;
  bool isIdentity() const;
  double linear(int row, int col) const { return a_[row][col]; }
  const Vec3d& offset() const { return t_; }

 private:
  double a_[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  Vec3d t_;
};

}  // namespace pbvo
