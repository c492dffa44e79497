// Point cloud input/output through CGAL's Point_set_3, with the header checks CGAL lacks.
#include "pbvo/points/point_io.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Point_set_3.h>
#include <CGAL/Point_set_3/IO.h>
#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <utility>

#include "pbvo/core/atomic_file.hpp"
#include "pbvo/core/error.hpp"
#include "points/attribute_plan.hpp"
#include "points/file_columns.hpp"
#include "points/periodic.hpp"
#include "points/ply.hpp"
#include "points/point_source.hpp"
#include "points/point_table.hpp"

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

using detail::AttributePlan;
using detail::checkPlyHeader;
using detail::checkVertexElement;
using detail::PlyElement;
using detail::PlyHeader;
using detail::PlyProperty;
using detail::plyTypeSize;
using detail::PointTable;
using detail::PropertyCatalog;
using detail::RawProperty;
using detail::readBinaryVertices;
using detail::vertexElementOnly;
using CgalKernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalPointSet = CGAL::Point_set_3<CgalKernel::Point_3>;

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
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

PointTable readTable(const std::string& path, const std::string& particleType,
                     const detail::Hdf5Selection& selection = {}) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(FileLoc{path},
                std::filesystem::exists(path, ec) ? "not a regular file" : "no such file");
  if (!std::ifstream(path)) throw Error(FileLoc{path}, "cannot open the file for reading");

  const std::string ext = lowerExtension(path);
  if (ext == ".vdb") return detail::readPointDataGrid(path);
  if (ext == ".csv") return detail::readCsvPoints(path);
  if (ext == ".pcd") return detail::readPcdPoints(path);
  if (ext == ".las") return detail::readLasPoints(path);
  if (ext == ".vtp" || ext == ".vtu") return detail::readVtkPoints(path);
  if (ext == ".hdf5" || ext == ".h5")
    return detail::readHdf5Snapshot(path, particleType, selection);
  if (ext == ".laz")
    throw Error(FileLoc{path}, "a LAZ (LASzip-compressed) file: not read, Debian 12 has no LASzip "
                               "library; decompress it first (laszip or pdal translate)");
  CgalPointSet ps;
  bool ok = false;
  std::uint64_t declared = 0;
  if (ext == ".ply") {
    const PlyHeader header = checkPlyHeader(path);
    const PlyElement* vertex = &checkVertexElement(path, header);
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
                "unknown point file format '" + ext +
                    "' (expected .ply, .xyz, .off, .vdb, .csv, .pcd, .las, .vtp, .vtu or .hdf5)");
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

// The vertices of a binary PLY file, decoded chunk by chunk on every pass (PointSet reads its
// source three times; from the page cache that costs less than holding the cloud in input order:
// 32 bytes per point, and at 10^8 points the random reads of it were half of the load).
class PlySource final : public detail::PointSource {
 public:
  PlySource(std::string path, PlyHeader header, std::vector<std::size_t> columns,
            AttributePlan plan)
      : path_(std::move(path)),
        header_(std::move(header)),
        columns_(std::move(columns)),
        plan_(std::move(plan)) {}
  std::size_t size() const override { return static_cast<std::size_t>(header_.elements[0].count); }
  bool hasColors() const override { return plan_.colors != AttributePlan::Colors::None; }
  bool hasWeights() const override { return plan_.weights; }
  void forEachChunk(const std::function<void(const detail::PointChunk&)>& consume) const override {
    tbb::enumerable_thread_specific<PointArrays> buffers;
    readBinaryVertices(
        path_, header_, columns_, [&](std::size_t first, std::size_t count, const double* rows) {
          PointArrays& a = buffers.local();
          plan_.allocate(count, a);
          const std::size_t width = columns_.size();
          for (std::size_t j = 0; j < count; ++j) {
            const double* row = rows + j * width;
            plan_.apply(first + j, j, Vec3d{row[0], row[1], row[2]}, row + 3, a);
          }
          consume(detail::PointChunk{first, count, a.positions.data(), a.radii.data(),
                                     a.values.data(), hasColors() ? a.colors.data() : nullptr,
                                     hasWeights() ? a.weights.data() : nullptr});
        });
  }

 private:
  std::string path_;
  PlyHeader header_;
  std::vector<std::size_t> columns_;
  AttributePlan plan_;
};

// What reading a binary PLY file's vertices needs: its header, the vertex properties read (x, y,
// z, then the plan's) and the attribute plan. Other formats, and ASCII PLY, give nothing.
struct BinaryPly {
  PlyHeader header;
  std::vector<std::size_t> columns;
  AttributePlan plan;
};

// The bounds of a binary PLY file's positions (columns x, y, z), in one parallel pass; a
// non-finite coordinate is left for the load to report at its vertex.
Box3d binaryPlyBounds(const std::string& path, const PlyHeader& header,
                      const std::vector<std::size_t>& xyz) {
  tbb::enumerable_thread_specific<Box3d> boxes;
  readBinaryVertices(path, header, xyz, [&](std::size_t, std::size_t count, const double* rows) {
    Box3d& b = boxes.local();
    for (std::size_t j = 0; j < count; ++j)
      if (isFinite(Vec3d{rows[3 * j], rows[3 * j + 1], rows[3 * j + 2]}))
        b.expand({rows[3 * j], rows[3 * j + 1], rows[3 * j + 2]});
  });
  Box3d all;
  for (const Box3d& b : boxes)
    if (!b.empty()) {
      all.expand(b.lo);
      all.expand(b.hi);
    }
  return all;
}

std::optional<BinaryPly> planBinaryPly(const std::string& path, const PointLoadOptions& options) {
  if (lowerExtension(path) != ".ply") return std::nullopt;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;  // readTable says why
  PlyHeader header = checkPlyHeader(path);
  if (!header.binary) return std::nullopt;
  const PlyElement& vertex = checkVertexElement(path, header);
  if (vertex.count == 0) throw Error(FileLoc{path}, "the file holds no points");
  PropertyCatalog catalog;
  std::map<std::string, std::size_t> column;
  for (std::size_t k = 0; k < vertex.properties.size(); ++k) {
    const PlyProperty& p = vertex.properties[k];
    column[p.name] = k;
    if (p.name == "x" || p.name == "y" || p.name == "z") continue;
    const bool isFloat =
        p.type == "float" || p.type == "float32" || p.type == "double" || p.type == "float64";
    const int bits = 8 * plyTypeSize(p.type);
    const bool isSigned = p.type == "char" || p.type == "short" || p.type.rfind("int", 0) == 0;
    catalog[p.name] = isFloat ? 0.0 : std::ldexp(1.0, isSigned ? bits - 1 : bits) - 1;
  }
  AttributePlan plan(catalog, path, options);
  std::vector<std::size_t> columns = {column.at("x"), column.at("y"), column.at("z")};
  if (plan.needsSpacing()) plan.useSpacing(binaryPlyBounds(path, header, columns), vertex.count);
  for (const std::string& name : plan.properties)
    columns.push_back(column.at(name));
  return BinaryPly{std::move(header), std::move(columns), std::move(plan)};
}

// A binary PLY file straight into a PointSet, in parallel and without a copy of the cloud in
// input order (no CGAL point set, no table of doubles, no PointArrays): at 10^7-10^8 points the
// CGAL path needs several times the cloud's size. Other formats, and ASCII PLY, return nothing.
std::optional<PointSet> readBinaryPly(const std::string& path, const PointLoadOptions& options) {
  std::optional<BinaryPly> ply = planBinaryPly(path, options);
  if (!ply) return std::nullopt;
  return PointSet(
      PlySource(path, std::move(ply->header), std::move(ply->columns), std::move(ply->plan)), path);
}

// CGAL's readers can throw standard exceptions on hostile data (a list property claiming 2^32
// entries throws std::length_error, found by fuzz_points): report them as errors naming the file,
// as is a file that holds no points.
PointTable readTableOrError(const std::string& path, const std::string& particleType,
                            const detail::Hdf5Selection& selection = {}) {
  try {
    PointTable t = readTable(path, particleType, selection);
    if (t.rows() == 0) throw Error(FileLoc{path}, "the file holds no points");
    return t;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(FileLoc{path}, std::string("malformed data (") + e.what() + ")");
  }
}

// The options with the support convention the file states, for `support: auto`: SWIFT's files
// store h = H / gamma.
PointLoadOptions withFileSupport(const PointLoadOptions& options, const PointTable& table,
                                 const std::string& path) {
  if (!options.supportFromFile || table.code != "SWIFT") return options;
  if (!(options.kernelGamma > 0))
    throw Error(FileLoc{path}, "a SWIFT snapshot stores h = H / gamma, and this kernel has no "
                               "gamma: use an SPH kernel (m4, ...) or say support: h, 2h or a factor");
  PointLoadOptions o = options;
  o.supportScale = options.kernelGamma;
  return o;
}

// What a table's properties offer the attribute plan: the ones read and the ones listed unread.
PropertyCatalog catalogOf(const PointTable& table) {
  PropertyCatalog catalog(table.unread.begin(), table.unread.end());
  for (const auto& [name, p] : table.properties)
    catalog.emplace(name, p.integerMax);
  return catalog;
}

// The properties a load of an HDF5 snapshot reads: those the options' plan takes, resolved
// against the file's catalogue (its names, read without their values), so that the snapshot's
// other datasets (velocities, ids, ...) are never read. Other formats: all (null).
std::optional<std::set<std::string>> wantedProperties(const std::string& path,
                                                      const PointLoadOptions& options) {
  const std::string ext = lowerExtension(path);
  if (ext != ".hdf5" && ext != ".h5") return std::nullopt;
  const PointTable names = readTable(path, options.particleType, {nullptr, true});
  const AttributePlan plan(catalogOf(names), path, withFileSupport(options, names, path));
  return std::set<std::string>(plan.properties.begin(), plan.properties.end());
}

// The attribute plan of a table's points (`path` names it in messages) under the options.
AttributePlan planOf(const PointTable& table, const std::string& path,
                     const PointLoadOptions& options) {
  AttributePlan plan(catalogOf(table), path, withFileSupport(options, table, path));
  if (plan.needsSpacing()) {
    Box3d bounds = detail::inPlaceBounds(table);
    for (const Vec3d& p : table.positions)
      if (isFinite(p)) bounds.expand(p);
    plan.useSpacing(bounds, table.rows());
  }
  return plan;
}

// Points [first, first + count) of a table mapped by the plan into a (from index 0).
void applyPlan(const PointTable& table, const AttributePlan& plan, std::size_t first,
               std::size_t count, PointArrays& a) {
  std::vector<const RawProperty*> columns;
  for (const std::string& name : plan.properties)
    columns.push_back(&table.properties.at(name));
  plan.allocate(count, a);
  std::vector<double> raw(columns.size());
  for (std::size_t j = 0; j < count; ++j) {
    for (std::size_t k = 0; k < columns.size(); ++k)
      raw[k] = columns[k]->values[first + j];
    plan.apply(first + j, j, table.positions[first + j], raw.data(), a);
  }
}

// The attributes of every point of a table (`path` names it in messages) as options map them.
PointArrays arraysOf(const PointTable& table, const std::string& path,
                     const PointLoadOptions& options) {
  PointArrays a;
  applyPlan(table, planOf(table, path, options), 0, table.positions.size(), a);
  return a;
}

// A table's points mapped by its plan a chunk at a time, the chunks in parallel: the store is
// built from them without the mapped copy of the whole cloud that arraysOf makes.
class TableSource final : public detail::PointSource {
 public:
  TableSource(const PointTable& table, AttributePlan plan) : table_(table), plan_(std::move(plan)) {}
  std::size_t size() const override { return table_.positions.size(); }
  bool hasColors() const override { return plan_.colors != AttributePlan::Colors::None; }
  bool hasWeights() const override { return plan_.weights; }
  void forEachChunk(const std::function<void(const detail::PointChunk&)>& consume) const override {
    tbb::enumerable_thread_specific<PointArrays> buffers;
    const std::size_t chunks = (size() + detail::kChunkPoints - 1) / detail::kChunkPoints;
    detail::forEachChunkInOrder(chunks, [&](std::size_t c) {
      const std::size_t first = c * detail::kChunkPoints;
      const std::size_t count = std::min(detail::kChunkPoints, size() - first);
      PointArrays& a = buffers.local();
      applyPlan(table_, plan_, first, count, a);
      consume(detail::PointChunk{first, count, a.positions.data(), a.radii.data(),
                                 a.values.data(), hasColors() ? a.colors.data() : nullptr,
                                 hasWeights() ? a.weights.data() : nullptr});
    });
  }

 private:
  const PointTable& table_;
  AttributePlan plan_;
};

// The attributes of every vertex of a file that CGAL reads (every format but binary PLY).
PointArrays readArrays(const std::string& path, const PointLoadOptions& options) {
  const PointTable table = readTableOrError(path, options.particleType);
  return arraysOf(table, path, options);
}

// The point set of mapped arrays, with the images of a periodic box when asked (its box given,
// or [0, BoxSize] from the file).
PointSet pointSetOf(PointArrays a, const std::string& path, const PointLoadOptions& options,
                    const std::optional<Vec3d>& boxSize) {
  if (!options.periodic) return PointSet(std::move(a), path);
  Box3d box;
  if (options.periodicBox) box = *options.periodicBox;
  else if (boxSize) box = Box3d{{0, 0, 0}, *boxSize};
  else
    throw Error(FileLoc{path}, "periodic: no box given, and the file states none (an HDF5 "
                               "snapshot's Header/BoxSize)");
  const PointSetFrame frame = detail::addPeriodicImages(a, box, path);
  return PointSet(std::move(a), path, frame);
}

}  // namespace

namespace {

// A particle type names a group of an HDF5 snapshot: for any other file it is a mistake.
void checkParticleType(const std::string& path, const PointLoadOptions& options) {
  const std::string ext = lowerExtension(path);
  if (!options.particleType.empty() && ext != ".hdf5" && ext != ".h5")
    throw Error(FileLoc{path}, "a particle type (" + options.particleType +
                                   ") applies to HDF5 snapshots (.hdf5, .h5) only");
}

}  // namespace

PointSet loadPointSet(const std::string& path, const PointLoadOptions& options) {
  checkParticleType(path, options);
  if (!options.periodic)
    if (std::optional<PointSet> s = readBinaryPly(path, options)) return std::move(*s);
  const std::optional<std::set<std::string>> wanted = wantedProperties(path, options);
  // A periodic set is made from whole arrays (its images are added to them): read into memory.
  const PointTable table = readTableOrError(
      path, options.particleType, {wanted ? &*wanted : nullptr, false, !options.periodic});
  PointSet s = options.periodic ? pointSetOf(arraysOf(table, path, options), path, options,
                                             table.boxSize)
               : table.inPlace.empty()
                   ? PointSet(TableSource(table, planOf(table, path, options)), path)
                   : PointSet(*detail::inPlaceSource(table, planOf(table, path, options)), path);
  detail::attachMetadata(s, table.metadata);
  return s;
}

PointSet loadPointProperties(const PointProperties& records, const PointLoadOptions& options) {
  PointTable table;
  table.positions = records.positions;
  for (const auto& [name, values] : records.properties) {
    if (values.size() != records.positions.size())
      throw Error(FileLoc{records.source},
                  "property '" + name + "' has " + std::to_string(values.size()) +
                      " values for " + std::to_string(records.positions.size()) + " points");
    table.properties[name].values = values;
  }
  if (table.positions.empty()) throw Error(FileLoc{records.source}, "no points");
  return pointSetOf(arraysOf(table, records.source, options), records.source, options, {});
}

std::uint64_t countPoints(const std::string& path, const PointLoadOptions& options) {
  checkParticleType(path, options);
  if (std::optional<BinaryPly> ply = planBinaryPly(path, options))
    return ply->header.elements.front().count;
  return readArrays(path, options).positions.size();
}

PointSlice readPointSlice(const std::string& path, const PointLoadOptions& options,
                          std::uint64_t part, std::uint64_t parts) {
  checkParticleType(path, options);
  if (options.periodic)
    throw Error(FileLoc{path}, "periodic boxes are not read in slices (distributed rendering)");
  if (parts < 1 || part >= parts)
    throw Error(FileLoc{path}, "slice " + std::to_string(part) + " of " + std::to_string(parts) +
                                   " does not exist");
  PointSlice slice;
  const auto bounds = [&](std::uint64_t n) {
    slice.total = n;
    // n * part / parts without overflow: n < 2^32, parts < 2^31.
    slice.first = n * part / parts;
    return std::pair{slice.first, n * (part + 1) / parts};
  };
  if (std::optional<BinaryPly> ply = planBinaryPly(path, options)) {
    const auto range = bounds(ply->header.elements.front().count);
    const std::uint64_t first = range.first, end = range.second;
    PointArrays& a = slice.points;
    ply->plan.allocate(end - first, a);
    const std::size_t width = ply->columns.size();
    detail::readBinaryVertices(
        path, ply->header, ply->columns, first, end,
        [&](std::size_t at, std::size_t count, const double* rows) {
          for (std::size_t j = 0; j < count; ++j) {
            const double* row = rows + j * width;
            ply->plan.apply(at + j, at + j - first, Vec3d{row[0], row[1], row[2]}, row + 3, a);
          }
        });
  } else {
    PointArrays all = readArrays(path, options);
    const auto range = bounds(all.positions.size());
    const std::uint64_t first = range.first, end = range.second;
    const auto cut = [&](auto& v) {
      if (v.empty()) return;
      v.erase(v.begin() + static_cast<std::ptrdiff_t>(end), v.end());
      v.erase(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(first));
      v.shrink_to_fit();
    };
    cut(all.positions);
    cut(all.radii);
    cut(all.values);
    cut(all.colors);
    cut(all.weights);
    slice.points = std::move(all);
  }
  const PointArrays& a = slice.points;
  detail::checkChunk(
      {static_cast<std::size_t>(slice.first), a.positions.size(), a.positions.data(),
       a.radii.data(), a.values.data(), a.colors.empty() ? nullptr : a.colors.data(),
       a.weights.empty() ? nullptr : a.weights.data()},
      path);
  return slice;
}

double pointSpacing(const Box3d& bounds, std::size_t n) {
  if (bounds.empty() || n == 0) return 1.0;
  const Vec3d e = bounds.extent();
  const double largest = std::max({e.x, e.y, e.z});
  if (!(largest > 0)) return 1.0;
  // Relative to the largest extent, so that huge or tiny extents cannot overflow the product.
  double product = 1;
  int axes = 0;
  for (int a = 0; a < 3; ++a)
    if (e[a] > 0) {
      product *= e[a] / largest;
      ++axes;
    }
  const double perPoint = product / static_cast<double>(n);
  const double spacing = largest * (axes == 3   ? std::cbrt(perPoint)
                                    : axes == 2 ? std::sqrt(perPoint)
                                                : perPoint);
  // A slab 1e-300 of its width thick underflows the product: its thickness is no scale.
  return spacing > 0 ? spacing : largest / static_cast<double>(n);
}

void writePointSetPly(const std::string& path, const PointSet& points, bool ascii) {
  writeFileAtomically(path, [&](std::ostream& os) { detail::writePly(os, points, ascii); }, !ascii);
}

void writePointSetVdb(const std::string& path, const PointSet& points) {
  detail::writePointDataGrid(path, points);
}

}  // namespace pbvo
