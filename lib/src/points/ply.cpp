#include "points/ply.hpp"

#include <fcntl.h>
#include <tbb/enumerable_thread_specific.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <limits>
#include <sstream>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "pbvo/points/point_set.hpp"
#include "pbvo/version.hpp"
#include "points/point_source.hpp"

namespace pbvo::detail {

int plyTypeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32")
    return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

namespace {

// A line of a PLY header after its keyword: where it is, for messages, and the words left.
struct HeaderLine {
  const std::string& path;
  const std::string& text;
  int number;
  int keywordColumn;
  std::istringstream& words;

  [[noreturn]] void fail(int column, const std::string& msg) const {
    throw Error(FileLoc{path, number, column}, msg);
  }
};

void parseFormat(const HeaderLine& l, PlyHeader& h) {
  std::string fmt, version;
  l.words >> fmt >> version;
  if (fmt == "ascii") {
    h.binary = false;
  } else if (fmt == "binary_little_endian" || fmt == "binary_big_endian") {
    h.binary = true;
    h.bigEndian = fmt == "binary_big_endian";
  } else {
    l.fail(l.keywordColumn + 7, "unknown PLY format '" + fmt + "'");
  }
}

void parseElement(const HeaderLine& l, PlyHeader& h) {
  PlyElement e;
  std::string count;
  l.words >> e.name >> count;
  double n = 0;
  if (e.name.empty() || !parseDouble(count, n) || n < 0 || n != std::floor(n))
    l.fail(l.keywordColumn, "expected 'element NAME COUNT'");
  if (n > 1e15)
    l.fail(l.keywordColumn, "element '" + e.name + "' declares an absurd count " + count);
  e.count = static_cast<std::uint64_t>(n);
  h.elements.push_back(std::move(e));
}

void parseProperty(const HeaderLine& l, PlyHeader& h) {
  if (h.elements.empty()) l.fail(l.keywordColumn, "property before any element");
  PlyProperty p;
  l.words >> p.type;
  if (p.type == "list") {
    p.isList = true;
    std::string itemType;
    l.words >> p.countType >> itemType >> p.name;
    if (plyTypeSize(p.countType) == 0 || plyTypeSize(itemType) == 0 || p.name.empty())
      l.fail(l.keywordColumn,
             "expected 'property list COUNT_TYPE ITEM_TYPE NAME' with known types");
    p.type = itemType;
  } else {
    const int typeColumn = static_cast<int>(l.text.find(p.type, l.keywordColumn + 8)) + 1;
    l.words >> p.name;
    if (plyTypeSize(p.type) == 0)
      l.fail(typeColumn, "unknown property type '" + p.type +
                             "' (expected char, uchar, short, ushort, int, uint, float, double)");
    if (p.name.empty()) l.fail(static_cast<int>(l.text.size()) + 1, "property without a name");
  }
  h.elements.back().properties.push_back(std::move(p));
}

// Refuses a file too short for the elements its header declares: the least number of bytes they
// can occupy is, binary, the fixed sizes (a list at least its count); ascii, one digit and one
// separator per value.
void checkDeclaredSize(const std::string& path, const PlyHeader& h) {
  long double minimum = 0;
  for (const PlyElement& e : h.elements) {
    long double perItem = 0;
    for (const PlyProperty& p : e.properties)
      perItem += h.binary ? (p.isList ? plyTypeSize(p.countType) : plyTypeSize(p.type)) : 2;
    minimum += perItem * static_cast<long double>(e.count);
  }
  if (!h.binary && minimum > 0) minimum -= 1;  // the last value needs no separator
  if (minimum > static_cast<long double>(h.dataBytes)) {
    std::ostringstream msg;
    msg << "truncated file: the header declares";
    for (const PlyElement& e : h.elements)
      msg << " " << e.count << " " << e.name;
    msg << ", which need at least " << static_cast<std::uintmax_t>(minimum) << " bytes, but only "
        << h.dataBytes << " bytes follow the header";
    throw Error(FileLoc{path}, msg.str());
  }
}

}  // namespace

PlyHeader checkPlyHeader(const std::string& path) {
  std::ifstream is(path, std::ios::binary);
  PlyHeader h;
  std::string line;
  int lineNo = 0;
  bool sawFormat = false, sawEnd = false;
  constexpr int kMaxHeaderLines = 10000;
  while (!sawEnd && lineNo < kMaxHeaderLines && std::getline(is, line)) {
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    const HeaderLine l{path, line, lineNo, static_cast<int>(line.find_first_not_of(" \t")) + 1,
                       words};
    if (const auto nul = line.find('\0'); nul != std::string::npos)
      l.fail(static_cast<int>(nul) + 1, "NUL byte in the PLY header");
    if (lineNo == 1) {
      if (keyword != "ply") l.fail(1, "not a PLY file (the first line must be 'ply')");
    } else if (keyword == "format") {
      parseFormat(l, h);
      sawFormat = true;
    } else if (keyword == "element") {
      parseElement(l, h);
    } else if (keyword == "property") {
      parseProperty(l, h);
    } else if (keyword == "end_header") {
      sawEnd = true;
    } else if (keyword != "comment" && keyword != "obj_info" && !keyword.empty()) {
      l.fail(l.keywordColumn, "unknown PLY header keyword '" + keyword + "'");
    }
  }
  if (lineNo == 0) throw Error(FileLoc{path}, "the file is empty");
  if (!sawEnd) throw Error(FileLoc{path, lineNo}, "PLY header has no end_header line");
  if (!sawFormat) throw Error(FileLoc{path, 2}, "PLY header has no format line");
  const std::uintmax_t headerBytes = static_cast<std::uintmax_t>(is.tellg());
  const std::uintmax_t size = std::filesystem::file_size(path);
  h.dataOffset = headerBytes;
  h.dataBytes = size > headerBytes ? size - headerBytes : 0;
  checkDeclaredSize(path, h);
  return h;
}

// The header and data of the vertex element alone: CGAL then never parses the other elements,
// whose list counts are bounded by nothing (a face claiming 2^31 indices made CGAL's reader loop
// for seconds past the end of the file, found by fuzz_points). The header check guarantees that
// the vertex element comes first and has no list properties.
std::string vertexElementOnly(const std::string& path, const PlyHeader& h) {
  const PlyElement& v = h.elements.front();
  std::size_t record = 0;
  for (const PlyProperty& p : v.properties)
    record += static_cast<std::size_t>(plyTypeSize(p.type));
  std::ifstream is(path, std::ios::binary);
  std::string out, line;
  bool inVertex = false;
  while (std::getline(is, line)) {
    std::istringstream ls(line);
    std::string keyword;
    ls >> keyword;
    if (keyword == "element") {
      std::string name;
      ls >> name;
      inVertex = name == "vertex";
    }
    if (keyword == "end_header") {
      out += line + "\n";
      break;
    }
    if ((keyword != "element" && keyword != "property") || inVertex) out += line + "\n";
  }
  if (h.binary) {
    // At most what the file holds: a header may claim far more than that.
    const std::size_t bytes = static_cast<std::size_t>(
        std::min<std::uintmax_t>(static_cast<std::uintmax_t>(v.count) * record, h.dataBytes));
    const std::size_t at = out.size();
    out.resize(at + bytes);
    is.read(out.data() + at, static_cast<std::streamsize>(bytes));
    out.resize(at + static_cast<std::size_t>(is.gcount()));
  } else {
    for (std::uint64_t k = 0; k < v.count && std::getline(is, line); ++k)
      out += line + "\n";
  }
  return out;
}

const PlyElement& checkVertexElement(const std::string& path, const PlyHeader& h) {
  const PlyElement* vertex = nullptr;
  for (const PlyElement& e : h.elements)
    if (e.name == "vertex" || e.name == "vertices") {
      // CGAL reads the first: two would let this check and CGAL see different elements.
      if (vertex) throw Error(FileLoc{path}, "PLY header defines the vertex element twice");
      vertex = &e;
    }
  if (!vertex) throw Error(FileLoc{path}, "PLY file has no vertex element");
  // Only the vertex element is handed to CGAL (vertexElementOnly): it must come first and hold
  // scalar properties, whose records have a known size.
  if (vertex != &h.elements.front() || vertex->name != "vertex")
    throw Error(FileLoc{path}, "the PLY vertex element must be the first element, named vertex");
  for (const PlyProperty& p : vertex->properties)
    if (p.isList)
      throw Error(FileLoc{path}, "PLY vertex property " + p.name +
                                     " is a list; pbvo reads scalar vertex properties only");
  // CGAL dereferences a null pointer when two vertex properties share a name (fuzz_points).
  for (std::size_t a = 0; a < vertex->properties.size(); ++a)
    for (std::size_t b = a + 1; b < vertex->properties.size(); ++b)
      if (vertex->properties[a].name == vertex->properties[b].name)
        throw Error(FileLoc{path}, "PLY vertex property " + vertex->properties[a].name +
                                       " appears more than once");
  // CGAL reads coordinates only as three float or three double properties (any other type
  // makes its reader dereference a null pointer, found by fuzzing): check that here.
  std::string coordinateType;
  for (const char* axis : {"x", "y", "z"}) {
    bool found = false;
    for (const PlyProperty& p : vertex->properties) {
      if (p.name != axis) continue;
      found = true;
      const std::string t = p.isList                                    ? "list"
                            : p.type == "float" || p.type == "float32"  ? "float"
                            : p.type == "double" || p.type == "float64" ? "double"
                                                                        : p.type;
      if (t != "float" && t != "double")
        throw Error(FileLoc{path}, std::string("PLY vertex property ") + axis + " has type " + t +
                                       "; coordinates must be float or double");
      if (!coordinateType.empty() && t != coordinateType)
        throw Error(FileLoc{path}, "PLY vertex properties x, y, z mix float and double");
      coordinateType = t;
    }
    if (!found)
      throw Error(FileLoc{path}, std::string("PLY vertex element has no property ") + axis);
  }
  if (vertex->count >= std::numeric_limits<std::uint32_t>::max())
    throw Error(FileLoc{path},
                std::to_string(vertex->count) + " vertices exceed the limit of 2^32 - 2");
  return *vertex;
}

namespace {

/// One column of a record: where it starts, its type, whether to swap bytes.
struct Column {
  std::size_t offset = 0;
  int size = 0;
  enum class Kind { Signed, Unsigned, Float } kind = Kind::Float;
};

template <class T>
T load(const unsigned char* p, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

double decode(const unsigned char* p, const Column& c, bool swap) {
  switch (c.kind) {
    case Column::Kind::Float:
      return c.size == 4 ? load<float>(p, swap) : load<double>(p, swap);
    case Column::Kind::Signed:
      return c.size == 1   ? load<std::int8_t>(p, swap)
             : c.size == 2 ? load<std::int16_t>(p, swap)
                           : load<std::int32_t>(p, swap);
    case Column::Kind::Unsigned:
      return c.size == 1   ? load<std::uint8_t>(p, swap)
             : c.size == 2 ? load<std::uint16_t>(p, swap)
                           : load<std::uint32_t>(p, swap);
  }
  return 0;
}

/// Closes a file descriptor on every path out.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

void readBinaryVertices(
    const std::string& path, const PlyHeader& h, const std::vector<std::size_t>& columns,
    const std::function<void(std::size_t first, std::size_t count, const double* rows)>& consume) {
  readBinaryVertices(path, h, columns, 0, static_cast<std::size_t>(h.elements.front().count),
                     consume);
}

void readBinaryVertices(
    const std::string& path, const PlyHeader& h, const std::vector<std::size_t>& columns,
    std::size_t begin, std::size_t end,
    const std::function<void(std::size_t first, std::size_t count, const double* rows)>& consume) {
  const PlyElement& v = h.elements.front();
  std::vector<std::size_t> offsets;
  std::size_t record = 0;
  for (const PlyProperty& p : v.properties) {
    offsets.push_back(record);
    record += static_cast<std::size_t>(plyTypeSize(p.type));
  }
  std::vector<Column> cols;
  for (const std::size_t k : columns) {
    const std::string& t = v.properties[k].type;
    Column c;
    c.offset = offsets[k];
    c.size = plyTypeSize(t);
    c.kind = t == "float" || t == "float32" || t == "double" || t == "float64" ? Column::Kind::Float
             : t == "char" || t == "short" || t == "int" || t.rfind("int", 0) == 0
                 ? Column::Kind::Signed
                 : Column::Kind::Unsigned;
    cols.push_back(c);
  }
  const bool swap = h.bigEndian != (std::endian::native == std::endian::big);
  const Fd file{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (file.fd < 0) throw Error(FileLoc{path}, "cannot open the file for reading");
  const std::size_t n = static_cast<std::size_t>(v.count);
  if (begin > end || end > n)
    throw Error(FileLoc{path}, "vertices " + std::to_string(begin) + " to " + std::to_string(end) +
                                   " are not within the file's " + std::to_string(n));
  // Buffers per thread, not per chunk: fresh memory costs a page fault per 4 KiB page.
  struct Buffers {
    std::vector<unsigned char> bytes;
    std::vector<double> rows;
  };
  tbb::enumerable_thread_specific<Buffers> buffers;
  forEachChunkInOrder((end - begin + kChunkPoints - 1) / kChunkPoints, [&](std::size_t c) {
    const std::size_t first = begin + c * kChunkPoints, count = std::min(kChunkPoints, end - first);
    Buffers& b = buffers.local();
    b.bytes.resize(count * record);
    std::size_t done = 0;
    while (done < b.bytes.size()) {
      const ssize_t got = ::pread(file.fd, b.bytes.data() + done, b.bytes.size() - done,
                                  static_cast<off_t>(h.dataOffset + first * record + done));
      if (got <= 0)
        throw Error(FileLoc{path}, "truncated or unreadable data at vertex " +
                                       std::to_string(first + done / record) + " of " +
                                       std::to_string(n));
      done += static_cast<std::size_t>(got);
    }
    b.rows.resize(count * cols.size());
    for (std::size_t i = 0; i < count; ++i)
      for (std::size_t k = 0; k < cols.size(); ++k)
        b.rows[i * cols.size() + k] =
            decode(b.bytes.data() + i * record + cols[k].offset, cols[k], swap);
    consume(first, count, b.rows.data());
  });
}

namespace {

// A double or uchar appended as little-endian bytes.
template <class T>
void appendLittleEndian(std::string& out, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
  out.append(reinterpret_cast<const char*>(b), sizeof(T));
}

}  // namespace

void writePly(std::ostream& os, const PointSet& points, bool ascii) {
  const bool colors = points.hasColors();
  os << "ply\nformat " << (ascii ? "ascii" : "binary_little_endian") << " 1.0\n"
     << "comment written by pbvo " << PBVO_VERSION_STRING << "\n"
     << "element vertex " << points.size() << "\n"
     << "property double x\nproperty double y\nproperty double z\n"
     << "property double radius\nproperty double value\n";
  if (colors) os << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  os << "end_header\n";
  std::string chunk;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3d p = points.position(i);
    const double numbers[5] = {p.x, p.y, p.z, points.radius(i), points.value(i)};
    unsigned char rgb[3] = {0, 0, 0};
    if (colors) {
      const Rgb& c = points.color(i);
      const float ch[3] = {c.r, c.g, c.b};
      for (int k = 0; k < 3; ++k)
        rgb[k] = static_cast<unsigned char>(std::lround(ch[k] * 255.0f));
    }
    if (ascii) {
      for (int k = 0; k < 5; ++k)
        chunk += (k ? " " : "") + formatDouble(numbers[k]);
      if (colors)
        for (const unsigned char c : rgb)
          chunk += " " + std::to_string(c);
      chunk += '\n';
    } else {
      for (const double x : numbers)
        appendLittleEndian(chunk, x);
      if (colors)
        for (const unsigned char c : rgb)
          appendLittleEndian(chunk, c);
    }
    if (chunk.size() >= (std::size_t{1} << 20)) {
      os.write(chunk.data(), static_cast<std::streamsize>(chunk.size()));
      chunk.clear();
    }
  }
  os.write(chunk.data(), static_cast<std::streamsize>(chunk.size()));
}

}  // namespace pbvo::detail
