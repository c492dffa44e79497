// Points as read from a file, before attribute mapping: positions and named per-point properties.
// Shared by the CGAL readers (point_io.cpp), the OpenVDB PointDataGrid reader (point_vdb.cpp) and
// pbvo's own readers of CSV, PCD and LAS files.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "pbvo/points/point_set.hpp"

namespace pbvo::detail {

struct RawProperty {
  std::vector<double> values;
  double integerMax = 0;  ///< > 0 for integer types: the type's maximum (for colour scaling)
};

/// Numbers stored plainly in a file (an HDF5 snapshot's contiguous datasets): row r's value at
/// byte offset + (r · columns + column) · size, a little-endian IEEE float of `size` 4 or 8
/// bytes; size 0: `constant` in every row (Gadget's MassTable masses).
struct FileColumn {
  std::uint64_t offset = 0;
  std::uint32_t size = 0, columns = 1, column = 0;
  double constant = 0;
};

/// One file's share of a table left in its files: the table's rows [first, first + rows), their
/// coordinates (x, y, z, of the dataset named `coordinatesName`) and properties by name.
struct FileShare {
  std::string path, coordinatesName;
  std::size_t first = 0, rows = 0;
  std::array<FileColumn, 3> coordinates;
  std::map<std::string, FileColumn> properties;
};

struct PointTable {
  std::vector<Vec3d> positions;
  std::map<std::string, RawProperty> properties;
  /// Properties the file has but the reader was asked not to read (HDF5 snapshots: their
  /// datasets cost nothing), by name, with RawProperty::integerMax: for catalogues and messages.
  std::map<std::string, double> unread;
  /// An HDF5 snapshot's Header/BoxSize (one value or three), the side of its box [0, BoxSize].
  std::optional<Vec3d> boxSize;
  /// An HDF5 snapshot's Header/Code ("SWIFT" for SWIFT's files), else empty.
  std::string code;
  /// What the file states about its points (PointSet::metadata).
  PointMetadata metadata;
  /// A table left in its files (Hdf5Selection::inPlace): where its rows are, positions and
  /// property values then being empty (the properties keep their names).
  std::vector<FileShare> inPlace;
  std::size_t rows() const {
    return inPlace.empty() ? positions.size() : inPlace.back().first + inPlace.back().rows;
  }
};

/// The point files pbvo reads itself, one reader per format (csv_reader.cpp, pcd_reader.cpp,
/// las_reader.cpp; each file's comment says what it reads), and through VTK (.vtp, .vtu:
/// vtk_points.cpp). @throws Error naming the file (and line:column for text).
PointTable readCsvPoints(const std::string& path);
PointTable readPcdPoints(const std::string& path);
PointTable readLasPoints(const std::string& path);
PointTable readVtkPoints(const std::string& path);
/// Which of a snapshot's properties to read: all of them, those named (the others listed in
/// PointTable::unread), or none and no positions either (the file's catalogue: names, Code).
struct Hdf5Selection {
  const std::set<std::string>* wanted = nullptr;  ///< null: every property
  bool namesOnly = false;
  /// Leave the datasets in the files (PointTable::inPlace) when every one the load reads is
  /// stored plainly (contiguous little-endian IEEE floats within the file); else read them.
  bool inPlace = false;
};
/// A particle type's particles of an HDF5 snapshot in the Gadget/SWIFT layout (hdf5_reader.cpp),
/// of all its files; "" reads PartType0.
PointTable readHdf5Snapshot(const std::string& path, const std::string& particleType,
                            const Hdf5Selection& selection = {});

/// Reads the PointDataGrid named "points" (or the first one) of a .vdb file: P in world space
/// (the grid's transform applied), pscale, value and any other float/int attributes by name, and
/// Cd as red/green/blue. @throws Error naming the file.
PointTable readPointDataGrid(const std::string& path);

/// Writes `points` as a PointDataGrid named "points": P (positions, exact), pscale (radius),
/// value, and Cd when the set has colours; blosc compression when OpenVDB has it.
void writePointDataGrid(const std::string& path, const PointSet& points);

}  // namespace pbvo::detail
