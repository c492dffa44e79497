// The correctness gate of every acceleration structure: exactly the brute-force influence set
// (indices and u, bit for bit, in index order) for >= 10^5 queries on every benchmark workload,
// and renders bit-identical to brute force.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "pbvo/pbvo.hpp"
#include "project_scenes.hpp"
#include "sanitized.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using pbvo::Vec3d;

// Every registered structure (`auto` included), so that registering one puts it under the gate.
std::vector<std::string> registeredNames() {
  std::vector<std::string> names;
  for (const pbvo::IndexType& t : pbvo::indexTypes())
    names.push_back(t.name);
  return names;
}

// The structures compared with brute force: every registered one but the reference itself, and
// parameterised variants.
std::vector<std::string> structuresUnderTest() {
  std::vector<std::string> specs;
  for (const std::string& name : registeredNames())
    if (name != "brute") specs.push_back(name);
  for (const char* variant : {"octree:hmax=7,pmax=10,cache=off,prune=off", "vdb-grid:voxel=0.5",
                              "particle-atlas:mode=iterator",
                              "particle-atlas:mode=iterator,search=1", "kdtree:ratio=1.5"})
    specs.push_back(variant);
  return specs;
}

struct Workload {
  std::string name;
  std::shared_ptr<const pbvo::PointSet> points;
};

std::shared_ptr<const pbvo::PointSet> cloud(std::vector<Vec3d> p, double r) {
  const std::size_t n = p.size();
  return std::make_shared<const pbvo::PointSet>(std::move(p), std::vector<double>(n, r),
                                                std::vector<double>(n, 1));
}

std::vector<Workload> workloads() {
  std::vector<Workload> w;
  for (const std::size_t n : {10, 100, 1000, 10000}) {
    w.push_back({"sphere-" + std::to_string(n), cloud(pbvo::randomPointsOnSphere(n, n), 0.1)});
    w.push_back({"ball-" + std::to_string(n), cloud(pbvo::randomPointsInBall(n, n + 1), 0.1)});
  }
  pbvo::PointLoadOptions o;
  o.radius =
      pbvo::AttributeSource::property("confidence", pbvo::LinearMap::make(0, 1, 0.002, 0.006));
  w.push_back({"bunny", std::make_shared<const pbvo::PointSet>(
                            pbvo::loadPointSet(pbvo::test::bunnyPath(), o))});
  const auto skull = pbvo::VolumeData::load(pbvo::test::dataFile("cgal/images/skull_2.9.inr"));
  pbvo::ExtractOptions e;
  e.iso = 40;
  e.isoPercent = true;
  e.epsilonPercent = 10;
  w.push_back({"skull-extracted",
               std::make_shared<const pbvo::PointSet>(pbvo::extractPoints(*skull, e).points)});
  // Radii from 1e-6 to 1e-1 in one cloud.
  pbvo::UniformRandom rnd(12);
  std::vector<Vec3d> p(5000);
  std::vector<double> r(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    p[i] = {rnd.next(), rnd.next(), rnd.next()};
    r[i] = std::pow(10.0, -6 + 5 * rnd.next());
  }
  w.push_back({"wild-radii",
               std::make_shared<const pbvo::PointSet>(p, r, std::vector<double>(p.size(), 1))});
  return w;
}

// Queries: inside balls, at points, uniform in the domain, and on voxel-grid planes (x/h integer).
std::vector<Vec3d> queries(const pbvo::PointSet& ps, std::size_t n) {
  pbvo::UniformRandom rnd(77);
  const pbvo::Box3d& d = ps.domain();
  std::vector<Vec3d> q;
  while (q.size() < n) {
    const double k = rnd.next();
    const std::size_t i = static_cast<std::size_t>(rnd.next() * ps.size());
    const Vec3d& p = ps.position(i);
    const double r = ps.radius(i);
    if (k < 0.45) {
      q.push_back(p + Vec3d{rnd.next() - 0.5, rnd.next() - 0.5, rnd.next() - 0.5} * (2 * r));
    } else if (k < 0.5) {
      q.push_back(p);
    } else if (k < 0.8) {
      q.push_back(d.lo + Vec3d{rnd.next() * (d.hi.x - d.lo.x), rnd.next() * (d.hi.y - d.lo.y),
                               rnd.next() * (d.hi.z - d.lo.z)});
    } else {
      Vec3d x = p + Vec3d{rnd.next() - 0.5, rnd.next() - 0.5, rnd.next() - 0.5} * (2 * r);
      const double h = ps.radius(i);
      x.x = std::round(x.x / h) * h;  // on a plane of a grid of cell size r
      q.push_back(x);
    }
  }
  return q;
}

/// Every structure under test against brute force on `count` queries of the workload.
void expectEveryStructureMatchesBruteForce(const Workload& w, std::size_t count) {
  {
    const auto q = queries(*w.points, count);
    const pbvo::BruteForceIndex brute(w.points);
    std::vector<std::vector<pbvo::Influence>> expected(q.size());
    pbvo::QueryContext ctx;
    std::size_t nonEmpty = 0;
    for (std::size_t k = 0; k < q.size(); ++k) {
      brute.query(q[k], ctx);
      expected[k] = ctx.result;
      nonEmpty += !ctx.result.empty();
    }
    EXPECT_GT(nonEmpty, q.size() / 3) << w.name;
    for (const std::string& spec : structuresUnderTest()) {
      if (spec == "vdb-grid:voxel=0.5" && w.name != "wild-radii" && w.name.rfind("sphere", 0) != 0)
        continue;
      // A positive iterator radius makes the fine levels enumerate huge voxel regions when radii
      // span five decades (hours here); exact but skipped there, radius 0 covers that workload.
      if (spec == "particle-atlas:mode=iterator,search=1" && w.name == "wild-radii") continue;
      const auto index = pbvo::makeIndex(w.points, spec);
      pbvo::QueryContext c;
      std::size_t mismatches = 0, first = q.size(), found = 0;
      for (std::size_t k = 0; k < q.size(); ++k) {
        index->query(q[k], c);
        found += c.result.size();
        if (c.result != expected[k]) {
          if (first == q.size()) first = k;
          ++mismatches;
        }
      }
      EXPECT_EQ(mismatches, 0u) << w.name << " " << spec << ": first at query " << first << " ("
                                << (first < q.size() ? q[first].x : 0) << ", "
                                << (first < q.size() ? q[first].y : 0) << ", "
                                << (first < q.size() ? q[first].z : 0) << ")";
      // Every reported influencer passed the exact test, so was counted as a candidate.
      EXPECT_EQ(c.queries, q.size()) << w.name << " " << spec;
      EXPECT_GE(c.candidates, found) << w.name << " " << spec;
    }
  }
}

TEST(Indexes, EveryStructureReturnsTheBruteForceSet) {
  for (const Workload& w : workloads())
    expectEveryStructureMatchesBruteForce(w, pbvo::test::sanitizedCount(100000));
}

// The gate at scale: 10^6 points on the unit sphere, r giving about 13 influencers on the surface
// (r^2 = 4 * 13 / n), as the scale benchmarks use.
TEST(Indexes, EveryStructureReturnsTheBruteForceSetOnAMillionPoints) {
#ifdef PBVO_TEST_SANITIZED
  GTEST_SKIP() << "10^6 points under every structure are left to the unsanitized suite";
#endif
  const std::size_t n = 1000000;
  expectEveryStructureMatchesBruteForce(
      {"sphere-1e6", cloud(pbvo::randomPointsOnSphere(n, 11), std::sqrt(52.0 / n))}, 3000);
}

TEST(Indexes, RendersAreBitIdenticalToBruteForce) {
  const auto dir = pbvo::test::scratchDir("indexes-render");
  // Every 19th bunny point (1892, about the size of Stanford's decimated bun_zipper_res3), so that
  // brute force renders in a second.
  {
    pbvo::PointLoadOptions lo;
    lo.radius =
        pbvo::AttributeSource::property("confidence", pbvo::LinearMap::make(0, 1, 0.004, 0.009));
    const pbvo::PointSet all = pbvo::loadPointSet(pbvo::test::bunnyPath(), lo);
    std::vector<Vec3d> p;
    std::vector<double> r, v;
    for (std::size_t i = 0; i < all.size(); i += 19) {
      p.push_back(all.position(i));
      r.push_back(all.radius(i));
      v.push_back(all.value(i));
    }
    pbvo::writePointSetPly((dir / "bunny-19.ply").string(),
                           pbvo::PointSet(std::move(p), std::move(r), std::move(v)));
  }
  // The object settings each render mode is checked with; a mode without an entry fails here.
  const std::map<std::string, std::string> objectSettings = {{"dvr", "opacity: [[0, 0], [1, 0.4]]"},
                                                             {"iso", "color: [1, 0.8, 0.6]"}};
  for (const std::string& mode : pbvo::test::rayMarchedModeNames()) {
    ASSERT_TRUE(objectSettings.count(mode)) << "no settings for render mode " << mode;
    const std::string& extra = objectSettings.at(mode);
    pbvo::Image reference;
    std::vector<std::string> specs = {"brute"};  // the reference first
    for (const std::string& name : registeredNames())
      if (name != "brute") specs.push_back(name);
    for (const std::string& spec : specs) {
      const std::string yaml =
          "objects:\n  b: {type: points, file: bunny-19.ply, index: \"" + spec + "\", " + extra +
          "}\nscene: b\ncamera: {eye: [-0.017, 0.11, 0.4], at: [-0.017, 0.11, 0], fov: 28, width: "
          "48, height: 48}\n"
          "render: {mode: " +
          mode + ", step: 0.001, iso: 0.5}\n";
      std::ofstream(dir / "s.yaml") << yaml;
      const auto scene = pbvo::Scene::load((dir / "s.yaml").string());
      const pbvo::Image im = pbvo::render(*scene, pbvo::RenderSettings::from(*scene));
      if (spec == "brute") {
        reference = im;
        double covered = 0;
        for (std::size_t i = 3; i < im.rgba.size(); i += 4)
          covered += im.rgba[i];
        EXPECT_GT(covered, 50.0) << mode;
        continue;
      }
      EXPECT_EQ(std::memcmp(im.rgba.data(), reference.rgba.data(), im.rgba.size() * 4), 0)
          << mode << " " << spec;
      if (!im.depth.empty()) {
        EXPECT_EQ(std::memcmp(im.depth.data(), reference.depth.data(), im.depth.size() * 4), 0)
            << spec;
      }
    }
  }
}

TEST(Indexes, ParametersAreValidated) {
  const auto ps = cloud({{0, 0, 0}, {1, 1, 1}}, 0.5);
  for (const char* bad : {"vdb-grid:voxel=0", "vdb-grid:size=3", "particle-atlas:search=-1",
                          "point-index-grid:voxel=abc", "kdtree:ratio=1", "embree-bvh:x=1"})
    EXPECT_THROW(pbvo::makeIndex(ps, bad), pbvo::Error) << bad;
  for (const std::string& s : structuresUnderTest()) {
    const pbvo::IndexStats st = pbvo::makeIndex(ps, s)->stats();
    EXPECT_FALSE(st.name.empty());
    EXPECT_GE(st.buildSeconds, 0.0);
  }
}

// Each registered parameter is read by its factory (a malformed value is its error, not "unknown
// parameter"), and the registered defaults are the ones the factory uses: the spec written out
// with every default builds the same structure as the bare name.
TEST(Indexes, RegistryParametersAreTheFactoriesParameters) {
  const auto ps = cloud({{0, 0, 0}, {1, 1, 1}}, 0.5);
  // The symbolic defaults, as their meanings define them (both radii are 0.5).
  const std::map<std::string, std::string> symbols = {{"r_mean", "0.5"}, {"r_max", "0.5"}};
  for (const pbvo::IndexType& t : pbvo::indexTypes()) {
    SCOPED_TRACE(t.name);
    EXPECT_FALSE(t.synopsis.empty());
    std::string withDefaults = t.name;
    for (const pbvo::IndexParameter& p : t.parameters) {
      EXPECT_FALSE(p.meaning.empty()) << p.name;
      try {
        pbvo::makeIndex(ps, t.name + ":" + p.name + "=@");
        ADD_FAILURE() << p.name << "=@ accepted";
      } catch (const pbvo::Error& e) {
        EXPECT_EQ(std::string(e.what()).find("unknown parameter"), std::string::npos) << e.what();
      }
      const auto symbol = symbols.find(p.defaultValue);
      withDefaults += (withDefaults == t.name ? ":" : ",") + p.name + "=" +
                      (symbol == symbols.end() ? p.defaultValue : symbol->second);
    }
    EXPECT_EQ(pbvo::makeIndex(ps, withDefaults)->stats().parameters,
              pbvo::makeIndex(ps, t.name)->stats().parameters)
        << withDefaults;
  }
  EXPECT_EQ(pbvo::indexTypes().front().name, "auto");
}

TEST(Indexes, UnknownNamesListTheRegistry) {
  const auto ps = cloud({{0, 0, 0}}, 1);
  for (const auto& [spec, suggestion] :
       std::vector<std::pair<std::string, std::string>>{{"octre", "octree"},
                                                        {"kd-tree:ratio=2", "kdtree"},
                                                        {"vdbgrid", "vdb-grid"},
                                                        {"quadtree", ""}}) {
    try {
      pbvo::makeIndex(ps, spec);
      ADD_FAILURE() << spec << " accepted";
    } catch (const pbvo::Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("index '" + spec + "': unknown structure"), std::string::npos) << m;
      for (const std::string& name : registeredNames())
        EXPECT_NE(m.find(name), std::string::npos) << name << " missing in: " << m;
      if (suggestion.empty())
        EXPECT_EQ(m.find("did you mean"), std::string::npos) << m;
      else
        EXPECT_NE(m.find("did you mean '" + suggestion + "'?"), std::string::npos) << m;
    }
  }
}

// The registry's rows are found by name and declare the range of every parameter their factory
// checks.
TEST(Indexes, RegistryRowsAreFoundByNameAndDeclareTheirRanges) {
  for (const pbvo::IndexType& t : pbvo::indexTypes()) {
    EXPECT_EQ(pbvo::indexTypes().find(t.name), &t);
    for (const pbvo::Parameter& p : t.parameters)
      EXPECT_FALSE(p.range.empty()) << t.name << ": " << p.name;
  }
  EXPECT_EQ(pbvo::indexTypes().find("quadtree"), nullptr);
  EXPECT_EQ(pbvo::indexTypes().size(), registeredNames().size());
}

// A scene's memory cap is a default of the structures that declare `memory`: a spec without one
// is the spec written with the cap (so it shares the index of that spec, and messages quote it
// so), a spec with its own keeps it, and the other structures are built as written.
TEST(Indexes, TheScenesMemoryCapIsADefaultOfTheStructuresThatDeclareIt) {
  const auto dir = pbvo::test::scratchDir("index-memory-cap");
  pbvo::writePointSetPly((dir / "p.ply").string(),
                         pbvo::PointSet({{0, 0, 0}, {0.5, 0, 0}}, {0.5, 0.5}, {1, 1}));
  std::ofstream(dir / "s.yaml") << R"(objects:
  a: {type: points, file: p.ply, radius: 0.5, index: octree}
  b: {type: points, file: p.ply, radius: 0.5, index: "octree:memory=67108864"}
  c: {type: points, file: p.ply, radius: 0.5, index: "octree:memory=1G"}
  d: {type: points, file: p.ply, radius: 0.5, index: vdb-grid}
  e: {type: points, file: p.ply, radius: 0.5, index: kdtree}
scene: union(a, b, c, d, e)
)";
  pbvo::SceneOptions options;
  options.indexMemoryLimit = std::size_t{64} << 20;
  const auto scene = pbvo::Scene::load((dir / "s.yaml").string(), options);
  const auto& built = scene->stats().indexes;
  ASSERT_EQ(built.size(), 4u);
  EXPECT_EQ(built[0].objects, (std::vector<std::string>{"a", "b"}));
  EXPECT_NE(built[0].stats.parameters.find(",memory=67108864"), std::string::npos)
      << built[0].stats.parameters;
  EXPECT_EQ(built[1].objects, (std::vector<std::string>{"c"}));
  EXPECT_NE(built[1].stats.parameters.find(",memory=1073741824"), std::string::npos)
      << built[1].stats.parameters;
  EXPECT_EQ(built[2].stats.name, "vdb-grid");
  EXPECT_EQ(built[3].stats.parameters, "kdtree:ratio=2");

  std::ofstream(dir / "bad.yaml") << R"(objects:
  a: {type: points, file: p.ply, radius: 0.5, index: "octree:pmax=0"}
scene: a
)";
  try {
    pbvo::Scene::load((dir / "bad.yaml").string(), options);
    ADD_FAILURE() << "pmax=0 accepted";
  } catch (const pbvo::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad.yaml:2:"), std::string::npos) << m;
    EXPECT_NE(m.find("object 'a': index 'octree:pmax=0,memory=67108864': pmax must be"),
              std::string::npos)
        << m;
  }
}

// docs/scene-format.md's `index` row is written by hand: it must show every registered structure
// with its parameters and defaults, and the `auto` rule as the registry states it.
TEST(Indexes, SceneFormatDocumentsEveryRegisteredStructure) {
  std::ifstream is(fs::path(PBVO_SOURCE_DIR) / "docs" / "scene-format.md");
  std::string line, row;
  while (std::getline(is, line))
    if (line.rfind("| `index` |", 0) == 0) row = line;
  ASSERT_FALSE(row.empty()) << "no `index` row in docs/scene-format.md";
  for (const pbvo::IndexType& t : pbvo::indexTypes())
    EXPECT_NE(row.find("`" + t.usage() + "`"), std::string::npos) << t.usage();
  EXPECT_NE(row.find(pbvo::indexTypes().front().synopsis), std::string::npos);
}

// The rule's limits, each found in the measured table independently of the rule's search: one
// query never pays for a build (brute force), 10^13 queries cost the sample time alone, and in
// between the rule is the least of build + queries x sample over the rows at that size.
TEST(Indexes, AutoWeighsTheBuildAgainstTheJob) {
  const auto costs = pbvo::autoCosts();
  ASSERT_FALSE(costs.empty());
  const auto pick = [](std::size_t n, double spread, double queries) {
    auto p = pbvo::randomPointsInBall(n, 3);
    std::vector<double> r(n, 0.01);
    r[0] = 0.01 * spread;
    auto ps = std::make_shared<const pbvo::PointSet>(std::move(p), std::move(r),
                                                     std::vector<double>(n, 1));
    const std::string spec = "auto:queries=" + pbvo::formatDouble(queries);
    const std::string viaRegistry = pbvo::makeIndex(ps, spec)->stats().name;
    EXPECT_EQ(viaRegistry, pbvo::autoIndexName(*ps, queries)) << spec;
    return viaRegistry;
  };
  for (const double n : {1e4, 1e5, 1e6}) {
#ifdef PBVO_TEST_SANITIZED
    if (n > 1e5) continue;  // 10^6-point builds are left to the unsanitized suite
#endif
    const double brute = 1e-9 * costs.front().sampleNs * n / costs.front().points;
    ASSERT_EQ(costs.front().structure, "brute");
    // The least modelled cost of 10^7 queries over this size's rows, brute force included.
    std::string middle = "brute", fastestSample, fastestNarrow;
    double middleCost = 1e7 * brute / pbvo::kAutoCostThreads, sample = INFINITY, narrow = INFINITY;
    for (const pbvo::AutoCost& c : costs) {
      if (c.points != n || c.structure == "brute") continue;
      const double cost =
          1e-9 * (c.buildNsPerPoint * n + c.sampleNs * 1e7 / pbvo::kAutoCostThreads);
      if (cost < middleCost) middleCost = cost, middle = c.structure;
      if (c.sampleNs < sample) sample = c.sampleNs, fastestSample = c.structure;
      if (c.structure != "vdb-grid" && c.sampleNs < narrow)
        narrow = c.sampleNs, fastestNarrow = c.structure;
    }
    ASSERT_FALSE(fastestSample.empty()) << "no row at n = " << n;
    const auto points = static_cast<std::size_t>(n);
    EXPECT_EQ(pick(points, 1, 1), "brute") << n;
    EXPECT_EQ(pick(points, 1, 1e7), middle) << n;
    EXPECT_EQ(pick(points, 1, 1e13), fastestSample) << n;
    // Radii spread beyond the factor: never the VDB grid, whatever the job.
    EXPECT_EQ(pick(points, 1.01 * pbvo::kAutoGridMaxRadiusRatio, 1e13), fastestNarrow) << n;
  }
  // At each measured size the modelled cost is the row itself: build n x ns + queries x ns /
  // threads.
  for (const pbvo::AutoCost& c : costs) {
    if (c.structure == "brute") continue;
    const auto cost = pbvo::autoCostSeconds(c.structure, c.points, 1e7);
    ASSERT_TRUE(cost) << c.structure << " " << c.points;
    EXPECT_NEAR(*cost,
                1e-9 * (c.buildNsPerPoint * c.points + c.sampleNs * 1e7 / pbvo::kAutoCostThreads),
                1e-9 * *cost);
  }
  // Brute force tests n points per sample: its cost grows exactly with n.
  EXPECT_NEAR(*pbvo::autoCostSeconds("brute", 2e4, 1e6),
              2 * *pbvo::autoCostSeconds("brute", 1e4, 1e6), 1e-12);
  EXPECT_FALSE(pbvo::autoCostSeconds("no-such-structure", 1e4, 1));
  EXPECT_THROW(pbvo::makeIndex(cloud({{0, 0, 0}}, 1), "auto:x=1"), pbvo::Error);
  EXPECT_THROW(pbvo::makeIndex(cloud({{0, 0, 0}}, 1), "auto:queries=-1"), pbvo::Error);
}

// Beyond the largest measured size only the structures measured there remain candidates.
TEST(Indexes, AutoBeyondTheTableKeepsOnlyStructuresMeasuredAtItsEnd) {
  double largest = 0;
  for (const pbvo::AutoCost& c : pbvo::autoCosts())
    largest = std::max(largest, c.points);
  for (const pbvo::AutoCost& c : pbvo::autoCosts()) {
    if (c.structure == "brute") continue;
    double last = 0;
    for (const pbvo::AutoCost& d : pbvo::autoCosts())
      if (d.structure == c.structure) last = std::max(last, d.points);
    EXPECT_EQ(pbvo::autoCostSeconds(c.structure, 10 * largest, 1e9).has_value(), last == largest)
        << c.structure;
  }
}

// docs/scene-format.md's table of the rule's measurements (the rows under "### The `auto`
// table") is the table the rule uses, row for row.
TEST(Indexes, SceneFormatDocumentsTheAutoTable) {
  std::ifstream is(fs::path(PBVO_SOURCE_DIR) / "docs" / "scene-format.md");
  std::string line;
  while (std::getline(is, line) && line != "### The `auto` table") {
  }
  ASSERT_EQ(line, "### The `auto` table");
  std::vector<std::string> documented, used;
  while (std::getline(is, line) && line.rfind("#", 0) != 0) {
    std::vector<std::string> cells;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, '|');)
      if (cell.find_first_not_of(' ') != std::string::npos)
        cells.push_back(cell.substr(cell.find_first_not_of(' '),
                                    cell.find_last_not_of(' ') - cell.find_first_not_of(' ') + 1));
    double v[3];
    if (cells.size() != 4 || !pbvo::parseDouble(cells[1], v[0]) ||
        !pbvo::parseDouble(cells[2], v[1]) || !pbvo::parseDouble(cells[3], v[2]))
      continue;  // the header and the separator
    documented.push_back(cells[0] + " " + pbvo::formatDouble(v[0]) + " " +
                         pbvo::formatDouble(v[1]) + " " + pbvo::formatDouble(v[2]));
  }
  for (const pbvo::AutoCost& c : pbvo::autoCosts())
    used.push_back(std::string(c.structure) + " " + pbvo::formatDouble(c.points) + " " +
                   pbvo::formatDouble(c.buildNsPerPoint) + " " + pbvo::formatDouble(c.sampleNs));
  EXPECT_EQ(documented, used);
}

}  // namespace
