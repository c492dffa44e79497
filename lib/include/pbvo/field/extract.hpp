/// @file extract.hpp
/// @brief Point sets extracted from volume datasets near an iso-surface (Chen 2005 section 4.3).
///
/// For an iso value τ and a margin ε, the voxels with values in [τ, τ + ε] (direction `above`, for
/// volumes whose inside is greater than outside) or [τ - ε, τ] (`below`) become points at their
/// voxel coordinates, each with the voxel's value and one radius of influence. ε is a percentage
/// of the volume's value range [min, max]; τ is absolute or a percentage of the range.
///
/// Rules for the automatic choices (documented for reproducibility):
/// - direction `auto`: the median m of the voxels on the outermost layer of the volume (its six
///   faces) is taken as "outside"; m < τ means the inside is greater, hence `above`, else `below`.
/// - radius `auto`: with N extracted voxels whose bounding box holds V voxels, their mean spacing
///   is s = (V / N)^(1/3) and r = max(4, 2 s) voxels: 2 s closes the gaps of a sparse shell, and
///   the paper found radii below 4 voxels to alias.
///
/// The work runs in parallel over the grid's leaf nodes (TBB), and memory grows with the number of
/// extracted voxels, not with the dense volume (only if the range contains the background value 0
/// are the inactive voxels of the domain visited too).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "pbvo/points/point_set.hpp"
#include "pbvo/volume/volume.hpp"

namespace pbvo {

/// @brief Parameters of extractPoints.
struct ExtractOptions {
  enum class Direction { Above, Below, Auto };
  double iso = 0;  ///< τ, absolute or (isoPercent) a percentage of [min, max]
  bool isoPercent = false;
  double epsilonPercent = 1;  ///< ε as a percentage of max - min, in [0, 100]
  Direction direction = Direction::Auto;
  std::optional<double> radius;  ///< in voxels; unset = the automatic rule
  bool normalizedValue = false;  ///< value (v - min) / (max - min) instead of the raw value
  bool world = false;            ///< positions index × voxel size instead of voxel indices
  /// Positions at the file's own placement, VolumeData::fileFrame() (scanner millimetres for a
  /// NIfTI file), the radius times |det A|^(1/3) of its linear part A; excludes `world`.
  bool fileFrame = false;
};

/// @brief The extracted points and how they were chosen.
struct ExtractResult {
  PointSet points;
  double tau = 0, epsilon = 0;  ///< absolute
  double lo = 0, hi = 0;        ///< the selected value range [lo, hi]
  ExtractOptions::Direction direction = ExtractOptions::Direction::Above;
  bool directionAutomatic = false;
  double boundaryMedian = 0;  ///< the auto rule's m (when used)
  double radiusVoxels = 0;
  bool radiusAutomatic = false;
  double spacingVoxels = 0;  ///< the auto rule's s (when used)
  std::uint64_t voxelsVisited = 0;
  double seconds = 0;
};

/// @brief An iso or epsilon as pbvo-extract and the Python module take it: "40%" is (40, true),
/// "0.5" is (0.5, false). @throws Error "WHAT must be a number or a percentage such as 40%, got
/// 'TEXT'".
std::pair<double, bool> parseNumberOrPercent(const std::string& text, const std::string& what);
/// @brief "above", "below" or "auto". @throws Error "WHAT must be above, below or auto, got
/// 'TEXT'".
ExtractOptions::Direction parseExtractDirection(const std::string& text, const std::string& what);

/// @brief Extracts the voxels near the iso-surface (see the file comment).
/// @throws Error for parameters out of range, an empty selection, or (fileFrame) a file whose
///         placement is not affine.
ExtractResult extractPoints(const VolumeData& volume, const ExtractOptions& options);

}  // namespace pbvo
