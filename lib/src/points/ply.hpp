// PLY headers checked before any data is read (CGAL's reader ignores property types it does not
// know, misaligning all data after them, and reserves the declared vertex count), binary vertex
// data read in parallel, and PLY written. Private to points/.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace pbvo {
class PointSet;
}

namespace pbvo::detail {

struct PlyProperty {
  std::string name, type;
  bool isList = false;
  std::string countType;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  bool binary = false;
  bool bigEndian = false;
  std::vector<PlyElement> elements;
  std::uintmax_t dataOffset = 0;  // bytes up to and including the end_header line
  std::uintmax_t dataBytes = 0;   // bytes after end_header
};

/// Bytes of a scalar PLY type, 0 for an unknown name.
int plyTypeSize(const std::string& t);

/// Parses and checks the header: known keywords and types, counts the file's size can hold.
/// @throws Error naming the file and line:column.
PlyHeader checkPlyHeader(const std::string& path);

/// The vertex element after the checks every reader of it relies on: the first element, named
/// vertex, scalar properties with unique names, x, y, z all float or all double, fewer than
/// 2^32 - 1 vertices. @throws Error naming the file.
const PlyElement& checkVertexElement(const std::string& path, const PlyHeader& h);

/// The header and data of the vertex element alone (for CGAL's reader, see ply.cpp).
std::string vertexElementOnly(const std::string& path, const PlyHeader& h);

/// Reads the vertex properties `columns` (indices into the vertex element's properties) of a
/// binary PLY file in parallel chunks of 2^16 vertices, through pread into per-thread buffers,
/// without holding more than the chunks in flight: consume(first, count, rows) gets `count` rows of columns.size() doubles for vertices
/// first, first + 1, ...; calls for different chunks run concurrently. Of the errors thrown, the
/// one of the earliest chunk is rethrown. @throws Error naming the file when it cannot be read.
void readBinaryVertices(
    const std::string& path, const PlyHeader& h, const std::vector<std::size_t>& columns,
    const std::function<void(std::size_t first, std::size_t count, const double* rows)>& consume);
/// The same for the vertices [begin, end) only.
void readBinaryVertices(
    const std::string& path, const PlyHeader& h, const std::vector<std::size_t>& columns,
    std::size_t begin, std::size_t end,
    const std::function<void(std::size_t first, std::size_t count, const double* rows)>& consume);

/// Writes `points` as PLY to `os` (binary little-endian unless `ascii`): x, y, z, radius and value
/// as double (ASCII: the shortest digits that read back exactly) and, when present, red, green,
/// blue as uchar; a comment names pbvo as the writer.
void writePly(std::ostream& os, const PointSet& points, bool ascii);

}  // namespace pbvo::detail
