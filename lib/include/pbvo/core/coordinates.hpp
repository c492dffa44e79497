/// @file coordinates.hpp
/// @brief The three coordinate systems of Chen 2005 section 4.1 and the maps between them.
///
/// - World coordinates: where every object of a scene is placed.
/// - Normalised coordinates: the unit cube [0, 1]³ of a terminal object.
/// - Data coordinates: the object's own domain, [0, N-1] per axis for a volume of N voxels,
///   [min(p - r), max(p + r)] for a point cloud, the unit cube for procedural fields.
/// A terminal's normalised cube maps onto its world box (its `bbox`, by default the data domain
/// for points, [0, N-1]·voxel size for volumes, the unit cube for procedural fields), and the
/// node's transforms then apply on top. Each map is a per-axis affine map between boxes.
#pragma once

#include "pbvo/core/math.hpp"

namespace pbvo {

/// @brief The per-axis affine map taking box `from` onto box `to` (corners onto corners).
class BoxMap {
 public:
  BoxMap() = default;
  /// @throws Error if either box is empty or flat on an axis, or not finite.
  BoxMap(const Box3d& from, const Box3d& to);

  Vec3d apply(const Vec3d& p) const {
    if (identity_) return p;
    return {to_.lo.x + (p.x - from_.lo.x) * scale_.x, to_.lo.y + (p.y - from_.lo.y) * scale_.y,
            to_.lo.z + (p.z - from_.lo.z) * scale_.z};
  }
  Vec3d applyInverse(const Vec3d& q) const {
    if (identity_) return q;
    return {from_.lo.x + (q.x - to_.lo.x) / scale_.x, from_.lo.y + (q.y - to_.lo.y) / scale_.y,
            from_.lo.z + (q.z - to_.lo.z) / scale_.z};
  }
  /// d(to)/d(from) per axis; exactly 1 where the two boxes have the same extent.
  const Vec3d& scale() const { return scale_; }
  const Box3d& from() const { return from_; }
  const Box3d& to() const { return to_; }

 private:
  Box3d from_{{0, 0, 0}, {1, 1, 1}}, to_{{0, 0, 0}, {1, 1, 1}};
  Vec3d scale_{1, 1, 1};
  bool identity_ = true;  ///< from == to: the map is exactly the identity
};

/// @brief The unit cube, the normalised domain of every terminal object.
inline Box3d unitBox() {
  return Box3d{{0, 0, 0}, {1, 1, 1}};
}

}  // namespace pbvo
