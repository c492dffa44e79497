/// @file point_io.hpp
/// @brief Reading point clouds (PLY ascii/binary, XYZ, OFF, OpenVDB points, CSV, PCD, LAS, VTK's
/// .vtp/.vtu) into a PointSet, and writing PLY and OpenVDB PointDataGrids.
///
/// Per-point radius and value come from an AttributeSource: a constant, or a named per-vertex
/// property of the file passed through an optional linear map [in_lo, in_hi] -> [out_lo, out_hi]
/// (the input is clamped to [in_lo, in_hi] first). The paper maps the bunny's `confidence` to the
/// radius and its `intensity` to opacity this way. Colours come from `red`/`green`/`blue`
/// properties (integer types are divided by their maximum, e.g. uchar by 255; float as is), a
/// constant, or any one property through a linear map and a colour map (ColorSource::Kind::Mapped:
/// a cloud's opacity and colour from two different properties in one load). PLY properties and
/// OpenVDB PointDataGrid attributes are named alike.
///
/// PLY files are parsed by CGAL (Point_set_3 + IO::read_PLY) after pbvo has checked the header
/// itself: CGAL silently skips unknown property types and reserves whatever vertex count a header
/// claims, so pbvo rejects unknown types (with line:column) and counts that the file's size cannot
/// hold before any allocation.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pbvo/points/point_set.hpp"
#include "pbvo/core/transfer.hpp"

namespace pbvo {

/// @brief The linear map [inLo, inHi] -> [outLo, outHi]; input is clamped to [inLo, inHi] first.
struct LinearMap {
  double inLo = 0, inHi = 1, outLo = 0, outHi = 1;

  /// @throws Error unless all four are finite and inLo < inHi.
  static LinearMap make(double inLo, double inHi, double outLo, double outHi);
  /// Parses "IN_LO,IN_HI,OUT_LO,OUT_HI". @throws Error naming `what` on bad syntax or values.
  static LinearMap parse(std::string_view text, std::string_view what);

  double operator()(double x) const {
    const double t = (std::clamp(x, inLo, inHi) - inLo) / (inHi - inLo);
    return outLo + t * (outHi - outLo);
  }
};

/// @brief Where a scalar per-point attribute (radius or value) comes from.
class AttributeSource {
 public:
  enum class Kind { Unset, Constant, Property };

  AttributeSource() = default;
  /// @throws Error unless v is finite.
  static AttributeSource constant(double v);
  static AttributeSource property(std::string name);
  static AttributeSource property(std::string name, const LinearMap& map);

  Kind kind() const { return kind_; }
  double constantValue() const { return constant_; }
  const std::string& propertyName() const { return property_; }
  bool hasMap() const { return hasMap_; }
  const LinearMap& map() const { return map_; }
  /// A human-readable description, e.g. "property 'confidence' mapped [0, 1] -> [0.002, 0.006]".
  std::string describe() const;

 private:
  Kind kind_ = Kind::Unset;
  double constant_ = 0;
  std::string property_;
  bool hasMap_ = false;
  LinearMap map_;
};

/// @brief Where per-point colours come from.
struct ColorSource {
  enum class Kind {
    Auto,        ///< from red/green/blue properties when the file has them, else no colour
    None,        ///< no per-point colour
    Constant,    ///< every point gets `constant`
    Properties,  ///< from the named properties (an error when they are missing)
    Mapped       ///< colormap(property through its map): `mapped` and `colormap`
  };
  Kind kind = Kind::Auto;
  Rgb constant;
  std::string red = "red", green = "green", blue = "blue";
  AttributeSource mapped;  ///< Mapped: a property, with an optional linear map
  /// Mapped: the colour of the mapped property's value; unset: grey, black at 0 to white at 1.
  std::optional<ColorTransferFunction> colormap;

  /// @brief Colours from property `name` through `map` (if any) and `colormap` (if any).
  static ColorSource fromProperty(AttributeSource property,
                                  std::optional<ColorTransferFunction> colormap = {});
};

/// @brief How to turn a file's vertices into a PointSet.
///
/// Unset attributes take the names pbvo-extract writes (the Houdini conventions): the radius from
/// a `pscale` or else a `radius` property (an error if neither exists), the value from a `value`
/// property or else v_i = 1.
struct PointLoadOptions {
  AttributeSource radius;
  AttributeSource value;
  ColorSource color;
  /// With no radius given and none in the file: every point's radius is the cloud's mean spacing
  /// (pointSpacing), for fields that use no radius (Delaunay). It still sets the store's
  /// fixed-point precision (relative to the radius) and the domain's margin, so it follows the
  /// data's scale where a constant could not.
  bool radiusFromSpacing = false;
  /// HDF5 snapshots (.hdf5, .h5; the Gadget/SWIFT layout): the group of the particles to read,
  /// PartType0 to PartType5; empty: PartType0 (gas, the SPH particles).
  std::string particleType;
  /// The smoothing-length convention: each point's radius (its kernel's support H) is this times
  /// what `radius` gives (1: the file stores H, as Gadget does; 2: it stores h with H = 2h, as
  /// SPLASH and Monaghan write it; the kernel's γ for SWIFT's h). Must be finite and > 0.
  double supportScale = 1;
  /// `support: auto` (setSupport, kernel.hpp): supportScale holds unless the file states its
  /// convention; an HDF5 snapshot written by SWIFT (Header/Code "SWIFT") stores h = H/γ, and its
  /// radii are scaled by kernelGamma (an error when it is 0: the kernel has no γ).
  bool supportFromFile = false;
  double kernelGamma = 0;
  /// Read each particle's weight m / (ρ H³) (PointSet::weight), which the `sph` blends need, from
  /// `mass` and `density`; unset ones take the datasets Masses or mass, and Density, Densities or
  /// density. Both must be finite and > 0.
  bool particleWeights = false;
  AttributeSource mass, density;
  /// A periodic box: each particle's ball reaches across the faces (PointSet::period); the box is
  /// periodicBox, or for an HDF5 snapshot [0, BoxSize] from its header. Off unless asked: Gadget
  /// writes a BoxSize for every run. Every radius must be below the box's smallest side.
  bool periodic = false;
  std::optional<Box3d> periodicBox;
};

/// @brief The mean spacing of n points within `bounds`: (extent product / n)^(1/d) over the d
/// axes with a nonzero extent; 1 when every extent is 0 (coincident points have no scale).
double pointSpacing(const Box3d& bounds, std::size_t n);

/// @brief Loads a point cloud; the format comes from the extension: .ply, .xyz, .off, .csv, .pcd,
/// .las, .vtp, .vtu, .hdf5/.h5 (a particle snapshot: PointLoadOptions::particleType; each
/// reader's file says what it reads), or .vdb
/// (an OpenVDB PointDataGrid named "points", or the first one: P with the grid's transform, its
/// attributes by name, Cd as red/green/blue).
/// @throws Error naming the file (and the vertex index or header line:column): missing or
///         unreadable file, unknown format, bad header, truncated or malformed data, a missing
///         property (the message lists the available ones), a non-finite coordinate or
///         property, r <= 0 after mapping, an empty set.
/// Thread-safe. CGAL's PLY/XYZ/OFF readers write their diagnostics to std::cerr, which pbvo
/// captures into the Error: those reads are serialised process-wide, and while one runs, other
/// threads' output to std::cerr is captured (and dropped) with it.
PointSet loadPointSet(const std::string& path, const PointLoadOptions& options);

/// @brief Points in memory as a point file holds them, before attribute mapping: positions and
/// named per-point properties (a scene's PointObject::properties, Python's
/// `PointSet(..., properties=...)`).
struct PointProperties {
  std::string source;  ///< what messages and stats call them
  std::vector<Vec3d> positions;
  std::map<std::string, std::vector<double>> properties;  ///< one value per position each
};

/// @brief The point set of `points`, radius, value and colour from its properties exactly as
/// loadPointSet maps a file's (per-point colour properties in [0, 1]).
/// @throws Error naming points.source: a property of another length, and loadPointSet's
///         errors of the mapping and the values.
PointSet loadPointProperties(const PointProperties& points, const PointLoadOptions& options);

/// @brief One of `parts` consecutive, nearly equal parts of a point file's vertices (distributed
/// loading: each process reads its own and sends the points on to where they are needed).
struct PointSlice {
  PointArrays points;
  std::uint64_t first = 0;  ///< the file's index of points[0]
  std::uint64_t total = 0;  ///< vertices in the whole file
};

/// @brief The number of points in a point file (a binary PLY file's header; the other formats
/// are read). @throws Error as loadPointSet does for the header and the attribute options.
std::uint64_t countPoints(const std::string& path, const PointLoadOptions& options);

/// @brief Vertices [total·part/parts, total·(part+1)/parts) of a point file, with the attributes
/// loadPointSet gives them and its checks (errors name the file's vertex index). A binary PLY
/// file is read only there; the other formats are read whole and cut.
/// @throws Error as loadPointSet does, or for part >= parts.
PointSlice readPointSlice(const std::string& path, const PointLoadOptions& options,
                          std::uint64_t part, std::uint64_t parts);

/// @brief Writes x, y, z (double), radius, value (double) and, when present, red, green, blue
/// (uchar) as a PLY file, binary little-endian unless `ascii`; atomically (temporary + rename).
void writePointSetPly(const std::string& path, const PointSet& points, bool ascii = false);

/// @brief Writes an OpenVDB PointDataGrid named "points" with attributes P, pscale (the radius),
/// value and, when present, Cd; blosc-compressed when OpenVDB has blosc; atomically. Positions
/// round-trip exactly when they are dyadic at the grid's power-of-two voxel size (integer voxel
/// coordinates are).
void writePointSetVdb(const std::string& path, const PointSet& points);

}  // namespace pbvo
