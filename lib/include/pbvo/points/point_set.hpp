/// @file point_set.hpp
/// @brief A point cloud with per-point radius of influence, value and optional colour, stored
/// compactly in Morton order.
///
/// A PointSet is the data of a point-based volume object (PBVO, Chen 2005 section 3.1): points
/// p_i with radius of influence r_i > 0 and a value v_i (later mapped to opacity), optionally an
/// RGB colour. Its data coordinate domain is exactly the paper's (section 4.1):
/// [min_i(p_i - r_i), max_i(p_i + r_i)] per axis, over the stored positions and radii.
///
/// Storage (about 20.6 bytes per point, 32.6 with colour, plus 4 for inputIndex, instead of
/// 40 / 52 in doubles):
/// - Points are reordered along a Morton (Z-order) curve of their positions, so that nearby
///   points are nearby in memory: point i of the set is input point inputIndex(i) (4 bytes per
///   point, so that results can be mapped back to the caller's own arrays).
/// - Positions are 32-bit fixed-point offsets from a double origin shared by each block of
///   kBlockPoints consecutive points: p = origin + k * quantum with integer k and quantum =
///   2^(E-30), 2^E the power of two at least the block's extent. Because Morton blocks are
///   spatially compact, the rounding (at most quantum / 2 per axis) is relative to the block's
///   extent, not to the distance from the coordinate origin or to the cloud's extent: a cloud at
///   1e7 keeps the precision it has at 0. Construction measures each point's error relative to its
///   own radius; a block where it exceeds kPositionTolerance (a block straddling a jump of the
///   Morton curve between distant clusters, or with tiny radii) keeps its positions exactly, in
///   double, so the bound always holds. Float input coordinates are stored exactly whenever the
///   block's extent is at most 128 times the coordinate (both are then multiples of the quantum).
/// - Radius and value are float (relative rounding 2^-24), colours float RGB.
/// Every structure, field and renderer reads the stored values, so all of them agree exactly.
///
/// Lifetime and thread safety: a PointSet is validated when constructed and immutable afterwards;
/// any number of threads may read it concurrently. Indexes and fields hold it by shared_ptr.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pbvo/core/color.hpp"
#include "pbvo/core/math.hpp"

namespace pbvo {

/// @brief The largest stored-position error PointSet allows, relative to the point's radius:
/// |stored p_i - given p_i| <= kPositionTolerance * r_i, so u_i moves by at most this much.
inline constexpr double kPositionTolerance = 0x1p-24;  // ≈ 6e-8
/// @brief Points per block origin (see the file comment).
inline constexpr std::size_t kBlockPoints = 64;

namespace detail {
/// The frame of a block of kBlockPoints stored points (PointSet's layout, inline for position()).
struct PointBlock {
  Vec3d origin;
  double quantum = 1;       ///< 0: the block's positions are exact ones, from `exact` on
  std::uint32_t exact = 0;  ///< first entry in the exact positions when quantum is 0
};
/// A stored position: origin + quantum x (x, y, z).
struct PointOffset {
  std::int32_t x = 0, y = 0, z = 0;
};
/// The compact store of a PointSet's points, in stored order (see the file comment).
struct PointStore {
  std::vector<PointBlock> blocks;
  std::vector<PointOffset> offsets;
  std::vector<Vec3d> exact;  ///< the positions of the blocks whose quantum is 0, in block order
  std::vector<float> radii;
  std::vector<float> values;
  std::vector<Rgb> colors;
  std::vector<std::uint32_t> inputIndex;
  std::vector<float> weights;
};
class PointSource;
}  // namespace detail

/// @brief Per-point attributes as a loader produces them (one entry per point; colours empty or
/// one per point). Radius and value are already float: the precision the set stores.
struct PointArrays {
  std::vector<Vec3d> positions;
  std::vector<float> radii;
  std::vector<float> values;
  std::vector<Rgb> colors;
  /// Empty or one per point: the particle weights m / (ρ H³) of SPH particles (PointSet::weight).
  std::vector<float> weights;
};

/// @brief What a part of a larger cloud keeps of the whole (distributed rendering: a process's
/// brick of a cloud, with its ghosts): the bounds of the whole's positions, which order the Morton
/// curve, so that the part's points are stored in the whole's order (its arrays given in the
/// whole's input order), its domain and smallest radius, which the part reports as its own, so
/// that the scene's bounds, lattice step and object boxes are the whole's.
struct PointSetFrame {
  Box3d positions;
  Box3d domain;
  double minRadius = 0;
  /// A periodic cloud's box (its images across the faces are among the points): PointSet::period.
  std::optional<Box3d> period;
};

/// @brief How a PointRecords record holds one point: x, y, z (float when every coordinate of the
/// cloud is one, else double), radius and value (float), and an RGB colour (float) when the
/// cloud has colours.
struct PointRecordLayout {
  bool floatPositions = false;
  bool colors = false;
  std::size_t bytes() const { return (floatPositions ? 12 : 24) + 8 + (colors ? 12 : 0); }
  /// Writes a record at `out`; `color` is read only with colours. Positions must be floats when
  /// floatPositions (they are stored as such).
  void pack(const Vec3d& p, float radius, float value, const Rgb& color, unsigned char* out) const;
  /// Reads the record at `in`; `color` is written only with colours.
  void unpack(const unsigned char* in, Vec3d& p, float& radius, float& value, Rgb& color) const;
};

/// @brief Points packed one record each (the form in which distributed rendering sends points
/// between processes, and builds a PointSet from them without an array per attribute).
struct PointRecords {
  PointRecordLayout layout;
  std::vector<unsigned char> bytes;
  std::size_t size() const { return bytes.size() / layout.bytes(); }
};

/// @brief One attribute of n points in someone else's memory (a NumPy array, a file mapping):
/// component c of point i is the float or double at data + i * stride + c * componentStride
/// bytes. A null data stands for `constant` at every point.
struct StridedAttribute {
  enum class Type { Float32, Float64 };
  const void* data = nullptr;
  Type type = Type::Float64;
  std::ptrdiff_t stride = 0, componentStride = 0;
  double constant = 0;
};

/// @brief Points read in place from strided arrays (PointSet copies each point once, into its own
/// store, and keeps no reference): positions (3 components), radii and values (1; null data: the
/// constant), colours (3 in [0, 1]; null data: none).
struct PointViews {
  std::size_t size = 0;
  StridedAttribute positions, radii, values, colors;
};

/// @brief What a file states about its points, by name: an HDF5 snapshot's header
/// attributes ("Header/BoxSize": "1") and units ("Units/Unit length in cgs (U_L)": ...).
using PointMetadata = std::vector<std::pair<std::string, std::string>>;

class PointSet;
namespace detail {
/// Gives a loaded set what its file states (the loaders' step after construction).
void attachMetadata(PointSet& points, PointMetadata metadata);
}  // namespace detail

/// @brief Validated, immutable point cloud in compact Morton-ordered storage (see the file
/// comment).
class PointSet {
 public:
  /// Takes the attribute arrays, validates them and stores them (see the file comment).
  /// @param source names the data in error messages (usually the file name).
  /// @throws Error naming `source` and the offending input point index: sizes differ, no points,
  ///         more than 2^32 - 2 points, a non-finite coordinate/radius/value, r_i <= 0, a radius
  ///         or value outside float's normal range, or a colour component outside [0, 1].
  explicit PointSet(PointArrays arrays, std::string source = {});
  /// A part of a larger cloud (see PointSetFrame).
  /// @throws Error as above, or for positions outside frame.positions.
  PointSet(PointArrays arrays, std::string source, const PointSetFrame& frame);
  /// The same from records, in input order.
  PointSet(const PointRecords& records, std::string source, const PointSetFrame& frame);
  /// The same from double attributes (rounded to float after validation).
  PointSet(std::vector<Vec3d> positions, std::vector<double> radii, std::vector<double> values,
           std::vector<Rgb> colors = {}, std::string source = {});
  /// The same read in place from strided arrays; double radii and values are checked against the
  /// float range like the double constructor's.
  PointSet(const PointViews& views, std::string source);
  /// The same from a source read in chunks (the library's loaders stream files through it).
  PointSet(const detail::PointSource& points, std::string source);

  std::size_t size() const { return store_.offsets.size(); }
  /// The stored position of point i (block origin + float offset).
  Vec3d position(std::size_t i) const {
    const Block& b = store_.blocks[i / kBlockPoints];
    if (b.quantum == 0) [[unlikely]]
      return store_.exact[b.exact + i % kBlockPoints];
    const Offset& k = store_.offsets[i];
    return {b.origin.x + k.x * b.quantum, b.origin.y + k.y * b.quantum,
            b.origin.z + k.z * b.quantum};
  }
  /// The stored positions of block b's points, [b kBlockPoints, min(n, (b + 1) kBlockPoints)),
  /// into x, y and z, room for the block's count each (the values of position(), by coordinate
  /// so that loops over whole blocks vectorise); returns their count.
  std::size_t blockPositions(std::size_t b, double* x, double* y, double* z) const;
  double radius(std::size_t i) const { return store_.radii[i]; }
  double value(std::size_t i) const { return store_.values[i]; }
  /// The index of point i in the arrays the set was constructed from.
  std::uint32_t inputIndex(std::size_t i) const { return store_.inputIndex[i]; }
  /// Requires hasColors().
  const Rgb& color(std::size_t i) const { return store_.colors[i]; }
  bool hasColors() const { return !store_.colors.empty(); }
  /// The particle weight m_i / (ρ_i r_i³) of an SPH particle of mass m_i, density ρ_i and support
  /// radius r_i: dimensionless (of order 1 / neighbours), so float keeps it to 2^-24 relative.
  /// The `sph` blends multiply it by the kernel's σ (blend.hpp). Requires hasWeights().
  double weight(std::size_t i) const { return store_.weights[i]; }
  /// Only sets built from PointArrays with weights have them (loaders fill them for SPH blends).
  bool hasWeights() const { return !store_.weights.empty(); }
  const std::string& source() const { return source_; }

  /// The data coordinate domain [min(p - r), max(p + r)] per axis.
  const Box3d& domain() const { return domain_; }
  double minRadius() const { return minRadius_; }
  /// A periodic cloud's box (PointLoadOptions::periodic): the points include the images of those
  /// whose balls cross its faces, so sums at positions inside the closed box are periodic sums;
  /// PointField wraps positions outside it into it. Unset for other clouds.
  const std::optional<Box3d>& period() const { return period_; }
  /// What the file the points were loaded from states about them (empty for most formats).
  const PointMetadata& metadata() const { return metadata_; }
  double maxRadius() const { return maxRadius_; }
  /// max_i |stored p_i - given p_i| / r_i, at most kPositionTolerance. Storing stored positions
  /// again (e.g. after writing and reading a file) moves them by at most this much once more.
  double positionError() const { return positionError_; }
  /// Points kept exactly in double (their block's fixed-point error would exceed the tolerance).
  std::size_t exactPoints() const { return store_.exact.size(); }
  /// Copies of the stored attributes in stored order (for writers, bindings and tests; O(n)).
  std::vector<Vec3d> copyPositions() const;
  std::vector<double> copyRadii() const { return {store_.radii.begin(), store_.radii.end()}; }
  std::vector<double> copyValues() const { return {store_.values.begin(), store_.values.end()}; }
  std::vector<Rgb> copyColors() const { return store_.colors; }

  /// Bytes held by the attribute arrays and block origins.
  std::size_t memoryBytes() const;

 private:
  void store(const detail::PointSource& points, const PointSetFrame* frame = nullptr);
  using Block = detail::PointBlock;
  using Offset = detail::PointOffset;
  detail::PointStore store_;
  std::string source_;
  Box3d domain_;
  double minRadius_ = 0, maxRadius_ = 0, positionError_ = 0;
  std::optional<Box3d> period_;
  PointMetadata metadata_;
  friend void detail::attachMetadata(PointSet& points, PointMetadata metadata);
};

}  // namespace pbvo
