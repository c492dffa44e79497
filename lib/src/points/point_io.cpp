// Point cloud input/output through CGAL's Point_set_3, with the header checks CGAL lacks.
#include "pbvo/point_io.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Point_set_3.h>
#include <CGAL/Point_set_3/IO.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <utility>

#include "pbvo/atomic_file.hpp"
#include "pbvo/error.hpp"
#include "pbvo/format.hpp"
#include "points/point_table.hpp"
#include "core/spec.hpp"

namespace pbvo {

namespace {

// CGAL's readers report problems on std::cerr; capture them so that a tool prints one line naming
// the file (and the line CGAL names) instead. The global stream is redirected under a mutex, so
// CGAL reads are serialised (see loadPointSet).
std::mutex cgalReadMutex;

class CapturedCerr {
 public:
  CapturedCerr() : lock_(cgalReadMutex), old_(std::cerr.rdbuf(text_.rdbuf())) {}
  ~CapturedCerr() { std::cerr.rdbuf(old_); }
  CapturedCerr(const CapturedCerr&) = delete;
  CapturedCerr& operator=(const CapturedCerr&) = delete;

  /// Throws the first problem CGAL reported, if it named a line: "Error line 2 of file
  /// (expected point coordinates)" -> path:2: expected point coordinates.
  void throwReported(const std::string& path) const {
    const auto [line, message] = first();
    if (line > 0) throw Error(FileLoc{path, line}, message);
  }

 private:
  std::pair<int, std::string> first() const {
    std::string line = text_.str().substr(0, text_.str().find('\n'));
    int number = 0;
    if (const auto at = line.find("line "); at != std::string::npos) {
      number = std::atoi(line.c_str() + at + 5);
      if (const auto open = line.find('('); open != std::string::npos && line.back() == ')')
        line = line.substr(open + 1, line.size() - open - 2);
    }
    return {number, line};
  }

  std::lock_guard<std::mutex> lock_;
  std::ostringstream text_;
  std::streambuf* old_;
};

// The vertex count an OFF header declares ("OFF", "COFF", "NOFF", ... then nv nf ne, comments
// with #), so that a truncated file is refused: CGAL's reader stops quietly at the end.
std::uint64_t offVertexCount(const std::string& path) {
  std::ifstream is(path);
  std::string token;
  int line = 1;
  const auto next = [&]() -> bool {
    for (;;) {
      int c = is.peek();
      while (c != EOF && std::isspace(c)) {
        if (c == '\n') ++line;
        is.get();
        c = is.peek();
      }
      if (c == '#') {
        std::string skip;
        std::getline(is, skip);
        ++line;
        continue;
      }
      return static_cast<bool>(is >> token);
    }
  };
  if (!next() || token.size() < 3 || token.compare(token.size() - 3, 3, "OFF") != 0)
    throw Error(FileLoc{path, line}, "not an OFF file (expected OFF, COFF, NOFF, ... first)");
  if (!next()) throw Error(FileLoc{path, line}, "missing the vertex count after " + token);
  char* end = nullptr;
  const unsigned long long n = std::strtoull(token.c_str(), &end, 10);
  if (*end != '\0' || token[0] == '-')
    throw Error(FileLoc{path, line}, "expected the vertex count, got '" + token + "'");
  return n;
}

using detail::PointTable;
using detail::RawProperty;
using CgalKernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalPointSet = CGAL::Point_set_3<CgalKernel::Point_3>;

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// ---------------------------------------------------------------------------------------------
// PLY header check. CGAL's reader ignores property types it does not know (misaligning all data
// after them) and reserves the declared vertex count, so the header is validated here first.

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
  std::vector<PlyElement> elements;
  std::uintmax_t dataBytes = 0;  // bytes after end_header
};

int plyTypeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32")
    return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

PlyHeader checkPlyHeader(const std::string& path) {
  std::ifstream is(path, std::ios::binary);
  PlyHeader h;
  std::string line;
  int lineNo = 0;
  bool sawFormat = false, sawEnd = false;
  constexpr int kMaxHeaderLines = 10000;
  auto fail = [&](int column, const std::string& msg) -> void {
    throw Error(FileLoc{path, lineNo, column}, msg);
  };
  while (lineNo < kMaxHeaderLines && std::getline(is, line)) {
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (const auto nul = line.find('\0'); nul != std::string::npos)
      fail(static_cast<int>(nul) + 1, "NUL byte in the PLY header");
    std::istringstream ls(line);
    std::string keyword;
    ls >> keyword;
    const int keywordColumn = static_cast<int>(line.find_first_not_of(" \t")) + 1;
    if (lineNo == 1) {
      if (keyword != "ply") fail(1, "not a PLY file (the first line must be 'ply')");
      continue;
    }
    if (keyword == "format") {
      std::string fmt, version;
      ls >> fmt >> version;
      if (fmt == "ascii")
        h.binary = false;
      else if (fmt == "binary_little_endian" || fmt == "binary_big_endian")
        h.binary = true;
      else
        fail(keywordColumn + 7, "unknown PLY format '" + fmt + "'");
      sawFormat = true;
    } else if (keyword == "element") {
      PlyElement e;
      std::string count;
      ls >> e.name >> count;
      double n = 0;
      if (e.name.empty() || !parseDouble(count, n) || n < 0 || n != std::floor(n))
        fail(keywordColumn, "expected 'element NAME COUNT'");
      if (n > 1e15)
        fail(keywordColumn, "element '" + e.name + "' declares an absurd count " + count);
      e.count = static_cast<std::uint64_t>(n);
      h.elements.push_back(std::move(e));
    } else if (keyword == "property") {
      if (h.elements.empty()) fail(keywordColumn, "property before any element");
      PlyProperty p;
      ls >> p.type;
      if (p.type == "list") {
        p.isList = true;
        std::string itemType;
        ls >> p.countType >> itemType >> p.name;
        if (plyTypeSize(p.countType) == 0 || plyTypeSize(itemType) == 0 || p.name.empty())
          fail(keywordColumn,
               "expected 'property list COUNT_TYPE ITEM_TYPE NAME' with known types");
        p.type = itemType;
      } else {
        const int typeColumn = static_cast<int>(line.find(p.type, keywordColumn + 8)) + 1;
        ls >> p.name;
        if (plyTypeSize(p.type) == 0)
          fail(typeColumn, "unknown property type '" + p.type +
                               "' (expected char, uchar, short, ushort, int, uint, float, double)");
        if (p.name.empty()) fail(static_cast<int>(line.size()) + 1, "property without a name");
      }
      h.elements.back().properties.push_back(std::move(p));
    } else if (keyword == "comment" || keyword == "obj_info" || keyword.empty()) {
      continue;
    } else if (keyword == "end_header") {
      sawEnd = true;
      break;
    } else {
      fail(keywordColumn, "unknown PLY header keyword '" + keyword + "'");
    }
  }
  if (lineNo == 0) throw Error(FileLoc{path}, "the file is empty");
  if (!sawEnd) throw Error(FileLoc{path, lineNo}, "PLY header has no end_header line");
  if (!sawFormat) throw Error(FileLoc{path, 2}, "PLY header has no format line");
  const std::uintmax_t headerBytes = static_cast<std::uintmax_t>(is.tellg());
  const std::uintmax_t size = std::filesystem::file_size(path);
  h.dataBytes = size > headerBytes ? size - headerBytes : 0;

  // The least number of bytes the declared elements can occupy: binary, the fixed sizes (a list
  // at least its count); ascii, one digit and one separator per value.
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

// ---------------------------------------------------------------------------------------------
// A CGAL point set, whose property types are only known at run time, as a PointTable.

template <class T>
bool fetchProperty(const CgalPointSet& ps, const std::string& name, RawProperty& out) {
  const auto [map, found] = ps.template property_map<T>(name);
  if (!found) return false;
  out.values.resize(ps.size());
  std::size_t i = 0;
  for (auto it = ps.begin(); it != ps.end(); ++it, ++i)
    out.values[i] = static_cast<double>(map[*it]);
  if constexpr (std::numeric_limits<T>::is_integer)
    out.integerMax = static_cast<double>(std::numeric_limits<T>::max());
  return true;
}

PointTable toTable(const CgalPointSet& ps, const std::string& path) {
  PointTable t;
  t.positions.resize(ps.size());
  std::size_t i = 0;
  for (auto it = ps.begin(); it != ps.end(); ++it, ++i) {
    const auto& p = ps.point(*it);
    t.positions[i] = Vec3d{p.x(), p.y(), p.z()};
    if (!isFinite(t.positions[i]))
      throw Error(FileLoc{path}, "vertex " + std::to_string(i) + ": non-finite coordinate");
  }
  for (const std::string& name : ps.properties()) {
    if (name == "index" || name == "point" || name == "normal") continue;
    RawProperty p;
    if (fetchProperty<float>(ps, name, p) || fetchProperty<double>(ps, name, p) ||
        fetchProperty<std::uint8_t>(ps, name, p) || fetchProperty<std::int8_t>(ps, name, p) ||
        fetchProperty<std::uint16_t>(ps, name, p) || fetchProperty<std::int16_t>(ps, name, p) ||
        fetchProperty<std::uint32_t>(ps, name, p) || fetchProperty<std::int32_t>(ps, name, p))
      t.properties.emplace(name, std::move(p));
  }
  return t;
}

// ---------------------------------------------------------------------------------------------
// Attribute mapping, the same for every format.

std::string availableProperties(const PointTable& t) {
  std::string list = "x, y, z";
  for (const auto& [name, p] : t.properties)
    list += ", " + name;
  return list;
}

const RawProperty& requireProperty(const PointTable& t, const std::string& path,
                                   const std::string& name, const char* role) {
  const auto it = t.properties.find(name);
  if (it == t.properties.end())
    throw Error(FileLoc{path}, std::string("no vertex property '") + name + "' for the " + role +
                                   " (available: " + availableProperties(t) + ")");
  return it->second;
}

// Unset attributes take the property names pbvo-extract (and Houdini) write, if present.
AttributeSource withDefault(const PointTable& t, const AttributeSource& src,
                            std::initializer_list<const char*> names, bool constantOne) {
  if (src.kind() != AttributeSource::Kind::Unset) return src;
  for (const char* n : names)
    if (t.properties.count(n)) return AttributeSource::property(n);
  return constantOne ? AttributeSource::constant(1.0) : src;
}

std::vector<double> resolveAttribute(const PointTable& t, const std::string& path,
                                     const AttributeSource& src, const char* role) {
  switch (src.kind()) {
    case AttributeSource::Kind::Unset:
      throw Error(FileLoc{path}, std::string("no ") + role +
                                     " given: use a constant or a vertex property (available: " +
                                     availableProperties(t) + ")");
    case AttributeSource::Kind::Constant:
      return std::vector<double>(t.positions.size(), src.constantValue());
    case AttributeSource::Kind::Property: {
      std::vector<double> v = requireProperty(t, path, src.propertyName(), role).values;
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (!std::isfinite(v[i]))
          throw Error(FileLoc{path}, "vertex " + std::to_string(i) + ": property '" +
                                         src.propertyName() + "' is " + formatDouble(v[i]));
        if (src.hasMap()) v[i] = src.map()(v[i]);
      }
      return v;
    }
  }
  return {};
}

std::vector<Rgb> resolveColors(const PointTable& t, const std::string& path,
                               const ColorSource& src) {
  using K = ColorSource::Kind;
  if (src.kind == K::None) return {};
  if (src.kind == K::Constant) return std::vector<Rgb>(t.positions.size(), src.constant);
  const bool all =
      t.properties.count(src.red) && t.properties.count(src.green) && t.properties.count(src.blue);
  if (src.kind == K::Auto && !all) return {};
  const RawProperty* channels[3] = {&requireProperty(t, path, src.red, "colour"),
                                    &requireProperty(t, path, src.green, "colour"),
                                    &requireProperty(t, path, src.blue, "colour")};
  std::vector<Rgb> colors(t.positions.size());
  for (std::size_t i = 0; i < colors.size(); ++i) {
    float c[3];
    for (int k = 0; k < 3; ++k) {
      const RawProperty& p = *channels[k];
      const double v = p.integerMax > 0 ? p.values[i] / p.integerMax : p.values[i];
      if (!(v >= 0.0 && v <= 1.0))
        throw Error(FileLoc{path}, "vertex " + std::to_string(i) + ": colour component " +
                                       formatDouble(v) + " outside [0, 1]");
      c[k] = static_cast<float>(v);
    }
    colors[i] = Rgb{c[0], c[1], c[2]};
  }
  return colors;
}

}  // namespace

LinearMap LinearMap::make(double inLo, double inHi, double outLo, double outHi) {
  for (const double v : {inLo, inHi, outLo, outHi})
    if (!std::isfinite(v)) throw Error("map: all four bounds must be finite numbers");
  if (!(inLo < inHi))
    throw Error("map: IN_LO must be < IN_HI, got [" + formatDouble(inLo) + ", " +
                formatDouble(inHi) + "]");
  return LinearMap{inLo, inHi, outLo, outHi};
}

LinearMap LinearMap::parse(std::string_view text, std::string_view what) {
  double v[4];
  std::string_view rest = text;
  for (int i = 0; i < 4; ++i) {
    const auto comma = rest.find(',');
    if ((i < 3) == (comma == std::string_view::npos) || !parseDouble(rest.substr(0, comma), v[i]))
      throw Error(std::string(what) + " '" + std::string(text) +
                  "': expected four finite numbers IN_LO,IN_HI,OUT_LO,OUT_HI");
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
  }
  try {
    return make(v[0], v[1], v[2], v[3]);
  } catch (const Error& e) {
    throw Error(std::string(what) + " '" + std::string(text) + "': " + e.message());
  }
}

AttributeSource AttributeSource::constant(double v) {
  if (!std::isfinite(v)) throw Error("constant attribute must be finite, got " + formatDouble(v));
  AttributeSource s;
  s.kind_ = Kind::Constant;
  s.constant_ = v;
  return s;
}

AttributeSource AttributeSource::property(std::string name) {
  AttributeSource s;
  s.kind_ = Kind::Property;
  s.property_ = std::move(name);
  return s;
}

AttributeSource AttributeSource::property(std::string name, const LinearMap& map) {
  AttributeSource s = property(std::move(name));
  s.hasMap_ = true;
  s.map_ = map;
  return s;
}

std::string AttributeSource::describe() const {
  switch (kind_) {
    case Kind::Unset:
      return "unset";
    case Kind::Constant:
      return "constant " + formatDouble(constant_);
    case Kind::Property:
      return "property '" + property_ + "'" +
             (hasMap_
                  ? " mapped [" + formatDouble(map_.inLo) + ", " + formatDouble(map_.inHi) +
                        "] -> [" + formatDouble(map_.outLo) + ", " + formatDouble(map_.outHi) + "]"
                  : std::string());
  }
  return {};
}

namespace {

PointTable readTable(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(FileLoc{path},
                std::filesystem::exists(path, ec) ? "not a regular file" : "no such file");
  if (!std::ifstream(path)) throw Error(FileLoc{path}, "cannot open the file for reading");

  const std::string ext = lowerExtension(path);
  if (ext == ".vdb") return detail::readPointDataGrid(path);
  CgalPointSet ps;
  bool ok = false;
  std::uint64_t declared = 0;
  if (ext == ".ply") {
    const PlyHeader header = checkPlyHeader(path);
    const PlyElement* vertex = nullptr;
    for (const PlyElement& e : header.elements)
      if (e.name == "vertex" || e.name == "vertices") {
        // CGAL reads the first: two would let this check and CGAL see different elements.
        if (vertex) throw Error(FileLoc{path}, "PLY header defines the vertex element twice");
        vertex = &e;
      }
    if (!vertex) throw Error(FileLoc{path}, "PLY file has no vertex element");
    // Only the vertex element is handed to CGAL (vertexElementOnly): it must come first and hold
    // scalar properties, whose records have a known size.
    if (vertex != &header.elements.front() || vertex->name != "vertex")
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
    declared = vertex->count;
    const CapturedCerr cgal;
    std::istringstream in(vertexElementOnly(path, header), std::ios::binary);
    ok = CGAL::IO::read_PLY(in, ps);
  } else if (ext == ".xyz" || ext == ".pwn") {
    const CapturedCerr cgal;
    ok = CGAL::IO::read_XYZ(path, ps);
    if (!ok) cgal.throwReported(path);
  } else if (ext == ".off") {
    declared = offVertexCount(path);
    const CapturedCerr cgal;
    ok = CGAL::IO::read_OFF(path, ps);
    if (!ok) cgal.throwReported(path);
    ok = ps.size() == declared;
  } else {
    throw Error(FileLoc{path},
                "unknown point file format '" + ext + "' (expected .ply, .xyz, .off or .vdb)");
  }
  if (!ok) {
    std::string msg = "truncated or malformed data at vertex " + std::to_string(ps.size());
    if (declared > 0) msg += " of " + std::to_string(declared);
    if (declared > 0 && ps.size() == declared)
      msg = "truncated or malformed data after the vertices";
    throw Error(FileLoc{path}, msg);
  }
  return toTable(ps, path);
}

}  // namespace

namespace {

// CGAL's readers can throw standard exceptions on hostile data (a list property claiming 2^32
// entries throws std::length_error, found by fuzz_points): report them as errors naming the file.
PointTable readTableOrError(const std::string& path) {
  try {
    return readTable(path);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(FileLoc{path}, std::string("malformed data (") + e.what() + ")");
  }
}

}  // namespace

PointSet loadPointSet(const std::string& path, const PointLoadOptions& options) {
  const PointTable table = readTableOrError(path);
  if (table.positions.empty()) throw Error(FileLoc{path}, "the file holds no points");
  const AttributeSource radius = withDefault(table, options.radius, {"pscale", "radius"}, false);
  std::vector<double> radii = resolveAttribute(table, path, radius, "radius");
  for (std::size_t k = 0; k < radii.size(); ++k)
    if (!(radii[k] > 0))
      throw Error(FileLoc{path}, "vertex " + std::to_string(k) + ": radius " +
                                     formatDouble(radii[k]) + " (" + radius.describe() +
                                     ") must be > 0");
  std::vector<double> values =
      resolveAttribute(table, path, withDefault(table, options.value, {"value"}, true), "value");
  std::vector<Rgb> colors = resolveColors(table, path, options.color);
  std::vector<Vec3d> positions = table.positions;
  return PointSet(std::move(positions), std::move(radii), std::move(values), std::move(colors),
                  path);
}

void writePointSetPly(const std::string& path, const PointSet& points, bool ascii) {
  CgalPointSet ps;
  ps.reserve(points.size());
  auto radius = ps.add_property_map<double>("radius", 0.0).first;
  auto value = ps.add_property_map<double>("value", 0.0).first;
  CgalPointSet::Property_map<unsigned char> rgb[3];
  if (points.hasColors())
    for (int k = 0; k < 3; ++k)
      rgb[k] =
          ps.add_property_map<unsigned char>(k == 0 ? "red" : (k == 1 ? "green" : "blue"), 0).first;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3d& p = points.positions()[i];
    const auto it = ps.insert(CgalKernel::Point_3(p.x, p.y, p.z));
    radius[*it] = points.radii()[i];
    value[*it] = points.values()[i];
    if (points.hasColors()) {
      const Rgb& c = points.colors()[i];
      const float ch[3] = {c.r, c.g, c.b};
      for (int k = 0; k < 3; ++k)
        rgb[k][*it] = static_cast<unsigned char>(std::lround(ch[k] * 255.0f));
    }
  }
  writeFileAtomically(
      path,
      [&](std::ostream& os) {
        if (!ascii) CGAL::IO::set_binary_mode(os);
        os.precision(17);
        if (!CGAL::IO::write_PLY(os, ps))
          throw Error(FileLoc{path}, "CGAL could not write the PLY data");
      },
      !ascii);
}

void writePointSetVdb(const std::string& path, const PointSet& points) {
  detail::writePointDataGrid(path, points);
}

}  // namespace pbvo
