/// @file point_set.hpp
/// @brief A point cloud with per-point radius of influence, value and optional colour.
///
/// A PointSet is the data of a point-based volume object (PBVO, Chen 2005 section 3.1): points
/// p_i with radius of influence r_i > 0 and a value v_i (later mapped to opacity), optionally an
/// RGB colour. Attributes are stored structure-of-arrays, one contiguous array per attribute.
///
/// Its data coordinate domain is exactly the paper's (section 4.1):
/// [min_i(p_i - r_i), max_i(p_i + r_i)] per axis.
///
/// Lifetime and thread safety: a PointSet is validated when constructed and immutable afterwards;
/// any number of threads may read it concurrently. Indexes and fields hold it by shared_ptr.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "pbvo/color.hpp"
#include "pbvo/math.hpp"

namespace pbvo {

/// @brief Validated, immutable point cloud (see the file comment).
class PointSet {
 public:
  /// Takes the attribute arrays and validates them.
  /// @param colors empty, or one colour per point.
  /// @param source names the data in error messages (usually the file name).
  /// @throws Error naming `source` and the offending point index: sizes differ, no points, more
  ///         than 2^32 - 1 points, a non-finite coordinate/radius/value, r_i <= 0, or a colour
  ///         component outside [0, 1].
  PointSet(std::vector<Vec3d> positions, std::vector<double> radii, std::vector<double> values,
           std::vector<Rgb> colors = {}, std::string source = {});

  std::size_t size() const { return positions_.size(); }
  const std::vector<Vec3d>& positions() const { return positions_; }
  const std::vector<double>& radii() const { return radii_; }
  const std::vector<double>& values() const { return values_; }
  /// Empty when the set has no per-point colour.
  const std::vector<Rgb>& colors() const { return colors_; }
  bool hasColors() const { return !colors_.empty(); }
  const std::string& source() const { return source_; }

  /// The data coordinate domain [min(p - r), max(p + r)] per axis.
  const Box3d& domain() const { return domain_; }
  double minRadius() const { return minRadius_; }
  double maxRadius() const { return maxRadius_; }
  /// Bytes held by the attribute arrays.
  std::size_t memoryBytes() const;

 private:
  std::vector<Vec3d> positions_;
  std::vector<double> radii_;
  std::vector<double> values_;
  std::vector<Rgb> colors_;
  std::string source_;
  Box3d domain_;
  double minRadius_ = 0, maxRadius_ = 0;
};

}  // namespace pbvo
