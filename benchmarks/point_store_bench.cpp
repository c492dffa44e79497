// pbvo-point-store-bench: two compact stores of a point cloud's positions (float), radii and
// values (float), measured in one run on the same seeded sphere cloud, as evidence for the choice
// of the point storage at 10^8 points:
//   - OpenVDB's PointDataGrid (tools::createPointIndexGrid, points::createPointDataGrid, float
//     attributes appended and populated), positions with NullCodec (float) or
//     FixedPointCodec<false> (16 bits), voxel chosen for ~8 points per active voxel;
//   - pbvo::PointSet, the store the library uses: 32-bit fixed-point offsets from a double origin
//     per block of 64 Morton-sorted points, float radius and value (point_set.hpp).
// For each: build seconds, bytes per point (the structure's own count, and the resident memory the
// build added), the cost of reading every point's world position (and radius and value) the way
// an influence query would, and the largest position error against the double input, for the
// cloud at the origin and translated by --shift along x. Plain double arrays (the layout before
// the compact store) are timed as the reference. Nothing is asserted.
#include <malloc.h>
#include <openvdb/openvdb.h>
#include <openvdb/points/PointAttribute.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointDataGrid.h>
#include <openvdb/tools/PointIndexGrid.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "pbvo/core/generators.hpp"
#include "pbvo/points/point_set.hpp"

namespace {

namespace vdb = openvdb;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// ---------------------------------------------------------------------------------------------
// Resident memory. Each build is measured from a trimmed heap with the kernel's peak counter
// reset (clear_refs 5), so its peak is its own; the process peak is the largest of them.

std::size_t statusBytes(const char* key) {
  std::ifstream is("/proc/self/status");
  std::string line;
  while (std::getline(is, line))
    if (line.rfind(key, 0) == 0) return std::stoull(line.substr(std::strlen(key))) * 1024;
  return 0;
}
std::size_t processPeak = 0;
// Starts a measured phase: returns the resident bytes it starts from.
std::size_t beginPhase() {
  processPeak = std::max(processPeak, statusBytes("VmHWM:"));
  malloc_trim(0);
  std::ofstream("/proc/self/clear_refs") << "5";
  return statusBytes("VmRSS:");
}
// The phase's peak resident bytes.
std::size_t phasePeak() {
  const std::size_t p = statusBytes("VmHWM:");
  processPeak = std::max(processPeak, p);
  return p;
}

// Keeps the timed loops from being optimised away.
volatile double sink = 0;

// ---------------------------------------------------------------------------------------------
// The cloud: positions on the unit sphere (pbvo's generator), radii around sqrt(52 / N) (~13
// balls over a surface point) varying by +-25% and values in [0, 1), both per point so that
// neither store can collapse them to a constant. `shift` is added to x when a store reads them.

struct Cloud {
  std::vector<pbvo::Vec3d> p;
  std::vector<double> r, v;
  double shift = 0;
  std::size_t size() const { return p.size(); }
  vdb::Vec3d position(std::size_t i) const { return {p[i].x + shift, p[i].y, p[i].z}; }
};

Cloud makeCloud(std::size_t n, std::uint64_t seed) {
  Cloud c;
  c.p = pbvo::randomPointsOnSphere(n, seed);
  const double mean = std::sqrt(52.0 / static_cast<double>(n));
  pbvo::UniformRandom rnd(seed + 1);
  c.r.resize(n);
  c.v.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    c.r[i] = mean * (0.75 + 0.5 * rnd.next());
    c.v[i] = rnd.next();
  }
  return c;
}

// OpenVDB's point-array interfaces over the cloud (read in place, no copies).
struct PositionList {
  using PosType = vdb::Vec3d;
  using value_type = vdb::Vec3d;
  const Cloud& c;
  std::size_t size() const { return c.size(); }
  void getPos(std::size_t n, vdb::Vec3d& xyz) const { xyz = c.position(n); }
};
struct FloatList {
  using value_type = float;
  const std::vector<double>& d;
  std::size_t size() const { return d.size(); }
  void get(float& value, std::size_t n, vdb::Index = 0) const { value = static_cast<float>(d[n]); }
};

// ---------------------------------------------------------------------------------------------
// The measurements of one store, printed as one table row.

struct Row {
  std::string store;
  double buildSeconds = NAN;
  std::string buildParts;         // e.g. "index 1.2 + data 0.8 + attributes 0.5"
  double bytesPerPoint = NAN;     // the structure's own count (memUsage, or vector sizes)
  double buildRssPerPoint = NAN;  // peak resident memory the build added over its input
  double iterPositions = NAN;     // ns per point, world positions only
  double iterAll = NAN;           // ns per point, positions + radius + value
  double iterVoxels = NAN;        // ns per point, voxel by voxel as a query would
  double errOrigin = NAN, errShifted = NAN;  // max |stored - input| over points and axes
  std::string note;                          // printed under the table
};

// Best of `repeat` single-threaded runs of f(), in ns per point.
template <class F>
double timeLoop(int repeat, std::size_t n, F&& f) {
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < repeat; ++k) {
    const auto t = Clock::now();
    sink = sink + f();
    best = std::min(best, since(t));
  }
  return best * 1e9 / static_cast<double>(n);
}

double maxAbsError(const vdb::Vec3d& stored, const vdb::Vec3d& input) {
  return std::max({std::fabs(stored.x() - input.x()), std::fabs(stored.y() - input.y()),
                   std::fabs(stored.z() - input.z())});
}

// ---------------------------------------------------------------------------------------------
// PointDataGrid.

struct VdbStore {
  vdb::points::PointDataGrid::Ptr grid;
  vdb::tools::PointIndexGrid::Ptr index;  // kept for the error check only (input order)
  double tIndex = 0, tData = 0, tAttributes = 0;
};

template <class Codec>
VdbStore buildVdb(const Cloud& c, double voxel) {
  VdbStore s;
  const vdb::math::Transform::Ptr xform = vdb::math::Transform::createLinearTransform(voxel);
  const PositionList positions{c};
  auto t = Clock::now();
  s.index = vdb::tools::createPointIndexGrid<vdb::tools::PointIndexGrid>(positions, *xform);
  s.tIndex = since(t);
  t = Clock::now();
  s.grid = vdb::points::createPointDataGrid<Codec, vdb::points::PointDataGrid>(*s.index, positions,
                                                                               *xform);
  s.tData = since(t);
  t = Clock::now();
  auto& tree = s.grid->tree();
  vdb::points::appendAttribute<float>(tree, "radius");
  vdb::points::populateAttribute(tree, s.index->tree(), "radius", FloatList{c.r});
  vdb::points::appendAttribute<float>(tree, "value");
  vdb::points::populateAttribute(tree, s.index->tree(), "value", FloatList{c.v});
  s.tAttributes = since(t);
  return s;
}

// World position of a point stored at voxel-space offset `o` in voxel `ijk`: the index-space
// position times the voxel (the transform is a uniform scale). The error check compares it with
// Transform::indexToWorld.
inline vdb::Vec3d vdbWorld(const vdb::Coord& ijk, const vdb::Vec3f& o, double h) {
  return (ijk.asVec3d() + vdb::Vec3d(o)) * h;
}

template <class Codec>
double vdbIterate(const vdb::points::PointDataGrid& g, double h, bool attributes) {
  using namespace vdb::points;
  const auto leaf0 = g.tree().cbeginLeaf();
  const auto& desc = leaf0->attributeSet().descriptor();
  const std::size_t iP = desc.find("P"), iR = desc.find("radius"), iV = desc.find("value");
  double sum = 0;
  for (auto leaf = g.tree().cbeginLeaf(); leaf; ++leaf) {
    AttributeHandle<vdb::Vec3f, Codec> P(leaf->constAttributeArray(iP));
    AttributeHandle<float> R(leaf->constAttributeArray(iR)), V(leaf->constAttributeArray(iV));
    for (auto idx = leaf->beginIndexOn(); idx; ++idx) {
      const vdb::Vec3d w = vdbWorld(idx.getCoord(), P.get(*idx), h);
      sum += w.x() + w.y() + w.z();
      if (attributes) sum += R.get(*idx) + V.get(*idx);
    }
  }
  return sum;
}

// Voxel by voxel, each voxel's leaf found through an accessor and its handles made afresh, as a
// query visiting the voxels around a position would.
template <class Codec>
double vdbIterateVoxels(const vdb::points::PointDataGrid& g, double h) {
  using namespace vdb::points;
  const auto leaf0 = g.tree().cbeginLeaf();
  const auto& desc = leaf0->attributeSet().descriptor();
  const std::size_t iP = desc.find("P"), iR = desc.find("radius"), iV = desc.find("value");
  vdb::tree::ValueAccessor<const PointDataTree> acc(g.tree());
  double sum = 0;
  for (auto leafIt = g.tree().cbeginLeaf(); leafIt; ++leafIt)
    for (auto vox = leafIt->cbeginValueOn(); vox; ++vox) {
      const vdb::Coord ijk = vox.getCoord();
      const PointDataTree::LeafNodeType* leaf = acc.probeConstLeaf(ijk);
      AttributeHandle<vdb::Vec3f, Codec> P(leaf->constAttributeArray(iP));
      AttributeHandle<float> R(leaf->constAttributeArray(iR)), V(leaf->constAttributeArray(iV));
      for (auto idx = leaf->beginIndexVoxel(ijk); idx; ++idx) {
        const vdb::Vec3d w = vdbWorld(ijk, P.get(*idx), h);
        sum += w.x() + w.y() + w.z() + R.get(*idx) + V.get(*idx);
      }
    }
  return sum;
}

// Largest position error, and checks that radius and value are the input's floats and that
// vdbWorld agrees with the transform. The points of a data leaf are in the order of its index
// leaf's indices (as populateAttribute relies on).
template <class Codec>
double vdbError(const VdbStore& s, const Cloud& c, double h) {
  using namespace vdb::points;
  double err = 0, transformDiff = 0, attributeDiff = 0;
  std::size_t seen = 0;
  const auto& xf = s.grid->transform();
  for (auto leaf = s.grid->tree().cbeginLeaf(); leaf; ++leaf) {
    const auto* indexLeaf = s.index->tree().probeConstLeaf(leaf->origin());
    const auto& ids = indexLeaf->indices();
    AttributeHandle<vdb::Vec3f, Codec> P(leaf->constAttributeArray("P"));
    AttributeHandle<float> R(leaf->constAttributeArray("radius")),
        V(leaf->constAttributeArray("value"));
    for (auto idx = leaf->beginIndexOn(); idx; ++idx) {
      const std::size_t i = ids[*idx];
      const vdb::Vec3f o = P.get(*idx);
      const vdb::Vec3d w = vdbWorld(idx.getCoord(), o, h);
      err = std::max(err, maxAbsError(w, c.position(i)));
      transformDiff = std::max(
          transformDiff, maxAbsError(w, xf.indexToWorld(idx.getCoord().asVec3d() + vdb::Vec3d(o))));
      attributeDiff =
          std::max({attributeDiff, double(std::fabs(R.get(*idx) - static_cast<float>(c.r[i]))),
                    double(std::fabs(V.get(*idx) - static_cast<float>(c.v[i])))});
      ++seen;
    }
  }
  if (seen != c.size() || transformDiff != 0 || attributeDiff != 0)
    std::cerr << "WARNING: PointDataGrid check: " << seen << " of " << c.size()
              << " points, vdbWorld vs indexToWorld " << transformDiff << ", attributes "
              << attributeDiff << "\n";
  return err;
}

template <class Codec>
Row measureVdb(const std::string& name, Cloud& c, double voxel, double shift, int repeat,
               std::size_t& activeVoxels) {
  Row row;
  row.store = name;
  const std::size_t n = c.size();
  for (const double dx : {0.0, shift}) {
    c.shift = dx;
    const std::size_t rss0 = beginPhase();
    VdbStore s = buildVdb<Codec>(c, voxel);
    const std::size_t peak = phasePeak();
    if (dx == 0) {
      row.buildSeconds = s.tIndex + s.tData + s.tAttributes;
      char parts[128];
      std::snprintf(parts, sizeof parts, "index %.2f + data %.2f + attr %.2f", s.tIndex, s.tData,
                    s.tAttributes);
      row.buildParts = parts;
      row.bytesPerPoint = static_cast<double>(s.grid->memUsage()) / static_cast<double>(n);
      row.buildRssPerPoint = static_cast<double>(peak - rss0) / static_cast<double>(n);
      activeVoxels = s.grid->tree().activeVoxelCount();
      char note[200];
      std::snprintf(note, sizeof note,
                    "%s: %zu leaves, %.1f points per leaf; PointIndexGrid %.2f B/pt (build only)",
                    name.c_str(), std::size_t(s.grid->tree().leafCount()),
                    double(n) / double(s.grid->tree().leafCount()),
                    double(s.index->memUsage()) / double(n));
      row.note = note;
      row.iterPositions =
          timeLoop(repeat, n, [&] { return vdbIterate<Codec>(*s.grid, voxel, false); });
      row.iterAll = timeLoop(repeat, n, [&] { return vdbIterate<Codec>(*s.grid, voxel, true); });
      row.iterVoxels = timeLoop(repeat, n, [&] { return vdbIterateVoxels<Codec>(*s.grid, voxel); });
      row.errOrigin = vdbError<Codec>(s, c, voxel);
    } else {
      row.errShifted = vdbError<Codec>(s, c, voxel);
    }
  }
  c.shift = 0;
  return row;
}

// ---------------------------------------------------------------------------------------------
// pbvo::PointSet itself: Morton order, 32-bit fixed-point offsets per block of 64 points, float
// radius and value (point_set.hpp).

pbvo::PointSet buildPointSet(const Cloud& c) {
  pbvo::PointArrays a;
  a.positions.resize(c.size());
  a.radii.resize(c.size());
  a.values.resize(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    const vdb::Vec3d p = c.position(i);
    a.positions[i] = {p.x(), p.y(), p.z()};
    a.radii[i] = static_cast<float>(c.r[i]);
    a.values[i] = static_cast<float>(c.v[i]);
  }
  return pbvo::PointSet(std::move(a), "sphere cloud");
}

double pointSetIterate(const pbvo::PointSet& s, bool attributes) {
  double sum = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const pbvo::Vec3d p = s.position(i);
    sum += p.x + p.y + p.z;
    if (attributes) sum += s.radius(i) + s.value(i);
  }
  return sum;
}

double pointSetError(const pbvo::PointSet& s, const Cloud& c) {
  double err = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const pbvo::Vec3d p = s.position(i);
    err = std::max(err, maxAbsError(vdb::Vec3d(p.x, p.y, p.z), c.position(s.inputIndex(i))));
  }
  return err;
}

Row measurePointSet(Cloud& c, double shift, int repeat) {
  Row row;
  row.store = "pbvo::PointSet (fixed-point offsets / block of 64)";
  const std::size_t n = c.size();
  for (const double dx : {0.0, shift}) {
    c.shift = dx;
    const std::size_t rss0 = beginPhase();
    const auto t = Clock::now();
    const pbvo::PointSet s = buildPointSet(c);
    const double build = since(t);
    const std::size_t peak = phasePeak();
    if (dx == 0) {
      row.buildSeconds = build;
      row.bytesPerPoint = static_cast<double>(s.memoryBytes()) / static_cast<double>(n);
      row.buildRssPerPoint = static_cast<double>(peak - rss0) / static_cast<double>(n);
      row.iterPositions = timeLoop(repeat, n, [&] { return pointSetIterate(s, false); });
      row.iterAll = timeLoop(repeat, n, [&] { return pointSetIterate(s, true); });
      row.errOrigin = pointSetError(s, c);
      char note[200];
      std::snprintf(note, sizeof note,
                    "PointSet: %zu points in exact (double) blocks; largest error over the "
                    "radius %.3g (bound 2^-24 = %.3g); its bytes include the 4-byte input index",
                    s.exactPoints(), s.positionError(), pbvo::kPositionTolerance);
      row.note = note;
    } else {
      row.errShifted = pointSetError(s, c);
    }
  }
  c.shift = 0;
  return row;
}

// The layout PointSet had before the compact store (Vec3d positions, double radii and values),
// and the error of plain float coordinates, as references.
Row measureDoubles(Cloud& c, double shift, int repeat) {
  Row row;
  row.store = "reference: double arrays";
  const std::size_t n = c.size();
  row.bytesPerPoint = sizeof(pbvo::Vec3d) + 2 * sizeof(double);
  row.iterPositions = timeLoop(repeat, n, [&] {
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i)
      sum += c.p[i].x + c.p[i].y + c.p[i].z;
    return sum;
  });
  row.iterAll = timeLoop(repeat, n, [&] {
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i)
      sum += c.p[i].x + c.p[i].y + c.p[i].z + c.r[i] + c.v[i];
    return sum;
  });
  row.errOrigin = row.errShifted = 0;
  (void)shift;
  return row;
}

// x rounded to float and back. Through a volatile: GCC 12 at -O2 dropped the double -> float ->
// double round trip of a Vec3 here (its SLP vectorizer; -O1 or -fno-tree-slp-vectorize kept it),
// which made the float rows' errors those of doubles.
double throughFloat(double x) {
  volatile float f = static_cast<float>(x);
  return f;
}

Row measureFloats(Cloud& c, double shift) {
  Row row;
  row.store = "reference: float xyz, absolute";
  row.bytesPerPoint = 3 * sizeof(float) + 2 * sizeof(float);
  for (const double dx : {0.0, shift}) {
    c.shift = dx;
    double err = 0;
    for (std::size_t i = 0; i < c.size(); ++i) {
      const vdb::Vec3d p = c.position(i);
      err = std::max(
          err, maxAbsError(
                   vdb::Vec3d(throughFloat(p.x()), throughFloat(p.y()), throughFloat(p.z())), p));
    }
    (dx == 0 ? row.errOrigin : row.errShifted) = err;
  }
  c.shift = 0;
  return row;
}

// ---------------------------------------------------------------------------------------------

std::string fmt(double v, const char* f) {
  if (std::isnan(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

void printTable(const std::vector<Row>& rows, double shift) {
  std::printf(
      "| store | build s | build parts (s) | B/pt (structure) | B/pt (build RSS) | "
      "iterate P ns/pt | P+r+v ns/pt | per voxel P+r+v ns/pt | max err at origin | "
      "max err at +%g |\n|---|---|---|---|---|---|---|---|---|---|\n",
      shift);
  for (const Row& r : rows)
    std::printf("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", r.store.c_str(),
                fmt(r.buildSeconds, "%.2f").c_str(),
                r.buildParts.empty() ? "-" : r.buildParts.c_str(),
                fmt(r.bytesPerPoint, "%.2f").c_str(), fmt(r.buildRssPerPoint, "%.1f").c_str(),
                fmt(r.iterPositions, "%.2f").c_str(), fmt(r.iterAll, "%.2f").c_str(),
                fmt(r.iterVoxels, "%.2f").c_str(), fmt(r.errOrigin, "%.3g").c_str(),
                fmt(r.errShifted, "%.3g").c_str());
}

json toJson(const Row& r) {
  auto num = [](double v) { return std::isnan(v) ? json(nullptr) : json(v); };
  return {{"store", r.store},
          {"build_seconds", num(r.buildSeconds)},
          {"build_parts", r.buildParts},
          {"bytes_per_point", num(r.bytesPerPoint)},
          {"build_rss_bytes_per_point", num(r.buildRssPerPoint)},
          {"iterate_positions_ns_per_point", num(r.iterPositions)},
          {"iterate_all_ns_per_point", num(r.iterAll)},
          {"iterate_voxels_ns_per_point", num(r.iterVoxels)},
          {"max_error_origin", num(r.errOrigin)},
          {"max_error_shifted", num(r.errShifted)}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "pbvo-point-store-bench: OpenVDB PointDataGrid (float or 16-bit fixed-point positions) "
      "against pbvo::PointSet (fixed-point offsets per block of 64 Morton-sorted points), as point stores: build time, "
      "bytes per point, position access time and precision, on a seeded unit-sphere cloud"};
  std::vector<std::size_t> sizes = {1000000, 10000000};
  double pointsPerVoxel = 8, shift = 1e6;
  int repeat = 3, threads = 0;
  std::uint64_t seed = 1;
  std::string jsonPath;
  app.add_option("--n", sizes, "Cloud sizes")->capture_default_str();
  app.add_option("--points-per-voxel", pointsPerVoxel,
                 "Target points per active voxel of the PointDataGrid")
      ->capture_default_str();
  app.add_option("--shift", shift, "Translation along x of the second cloud")
      ->capture_default_str();
  app.add_option("--repeat", repeat, "Timed iterations (the best is kept)")->capture_default_str();
  app.add_option("--threads", threads, "Worker threads of the builds (default: all cores)");
  app.add_option("--seed", seed, "Random seed")->capture_default_str();
  app.add_option("--json", jsonPath, "Also write the rows as JSON");
  CLI11_PARSE(app, argc, argv);

  vdb::initialize();
  const int workers = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, workers);
  json out = json::array();
  for (const std::size_t n : sizes) {
    Cloud c = makeCloud(n, seed);
    // A plane through a lattice of voxel h crosses on average 3/2 voxels per h^2 of its area (the
    // cube's mean width), so a surface of area A holds n points in about 1.5 A / h^2 voxels.
    const double area = 4 * std::numbers::pi;
    const double voxel = std::sqrt(pointsPerVoxel * 1.5 * area / static_cast<double>(n));
    std::vector<Row> rows;
    std::size_t activeNull = 0, activeFixed = 0;
    rows.push_back(measureVdb<vdb::points::NullCodec>("PointDataGrid, P NullCodec (float)", c,
                                                      voxel, shift, repeat, activeNull));
    rows.push_back(measureVdb<vdb::points::FixedPointCodec<false>>(
        "PointDataGrid, P FixedPointCodec<false> (16 bit)", c, voxel, shift, repeat, activeFixed));
    rows.push_back(measurePointSet(c, shift, repeat));
    rows.push_back(measureDoubles(c, shift, repeat));
    rows.push_back(measureFloats(c, shift));
    processPeak = std::max(processPeak, statusBytes("VmHWM:"));
    std::printf(
        "\nN = %zu sphere points, radius %.3g +-25%%; voxel %.4g: %.2f points per active "
        "voxel; build threads %d (machine: %u hardware threads, shared); iteration "
        "single-threaded, best of %d; input (double) %.1f MB; process peak RSS so far "
        "%.2f GB\n\n",
        n, std::sqrt(52.0 / static_cast<double>(n)), voxel,
        static_cast<double>(n) / static_cast<double>(activeNull), workers,
        std::thread::hardware_concurrency(), repeat,
        static_cast<double>(n) * (sizeof(pbvo::Vec3d) + 16) / 1e6,
        static_cast<double>(processPeak) / 1e9);
    printTable(rows, shift);
    for (const Row& r : rows)
      if (!r.note.empty()) std::printf("- %s\n", r.note.c_str());
    std::fflush(stdout);
    json rs = json::array();
    for (const Row& r : rows)
      rs.push_back(toJson(r));
    out.push_back({{"n", n},
                   {"voxel", voxel},
                   {"points_per_active_voxel", static_cast<double>(n) / activeNull},
                   {"build_threads", workers},
                   {"rows", rs}});
  }
  std::printf("\nprocess peak RSS %.2f GB\n", static_cast<double>(processPeak) / 1e9);
  if (!jsonPath.empty()) std::ofstream(jsonPath) << out.dump(2) << "\n";
  return 0;
}
