// pbvo-probe end to end: brute force and octree give byte-identical output for every kernel on
// the bunny; statistics; extreme clouds; bad options and bad files exit 2 with one line.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pbvo/pbvo.hpp"
#include "sanitized.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using pbvo::Vec3d;

struct ProbeRun {
  int status;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream is(p, std::ios::binary);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

ProbeRun probe(const fs::path& dir, const std::string& args) {
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd = std::string(PBVO_PROBE_EXE) + " " + args + " > '" + out.string() +
                          "' 2> '" + err.string() + "'";
  const int raw = std::system(cmd.c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out), slurp(err)};
}

// Queries near and between bunny points, written with a header line.
fs::path writeBunnyQueries(const fs::path& dir, std::size_t n) {
  pbvo::PointLoadOptions o;
  o.radius = pbvo::AttributeSource::constant(0.004);
  const pbvo::PointSet ps = pbvo::loadPointSet(pbvo::test::bunnyPath(), o);
  pbvo::UniformRandom rnd(2024);
  const fs::path path = dir / "queries.csv";
  std::ofstream os(path);
  os << "x,y,z\n";
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3d& p = ps.position(static_cast<std::size_t>(rnd.next() * ps.size()));
    const Vec3d q = p + Vec3d{rnd.next() - 0.5, rnd.next() - 0.5, rnd.next() - 0.5} * 0.012;
    os << pbvo::formatDouble(q.x) << "," << pbvo::formatDouble(q.y) << ","
       << pbvo::formatDouble(q.z) << "\n";
  }
  return path;
}

std::size_t countLines(const std::string& s) {
  return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n'));
}

TEST(ProbeCli, BruteAndOctreeIdenticalForEveryKernelOnTheBunny) {
  const auto dir = pbvo::test::scratchDir("probe-kernels");
  const std::string bunny = pbvo::test::bunnyPath();
  ASSERT_FALSE(bunny.empty());
  const std::size_t n = pbvo::test::sanitizedCount(20000);
  const fs::path q = writeBunnyQueries(dir, n);
  const std::string common = "--points '" + bunny + "' --queries '" + q.string() +
                             "' --radius-from confidence --radius-map 0,1,0.002,0.006";
  for (const char* kernel :
       {"blinn:beta=2", "nishimura", "wyvill", "sk97", "chen:alpha1=1.2,alpha2=3", "wendland"}) {
    SCOPED_TRACE(kernel);
    const ProbeRun brute = probe(dir, common + " --kernel " + kernel + " --index brute --gradient");
    ASSERT_EQ(brute.status, 0) << brute.err;
    EXPECT_EQ(countLines(brute.out), n + 1);
    EXPECT_EQ(brute.out.substr(0, brute.out.find('\n')), "x,y,z,V,dV/dx,dV/dy,dV/dz");
    for (const char* index : {"octree", "octree:hmax=7,pmax=10,cache=off", "octree:prune=off",
                              "octree:hmax=5,pmax=100"}) {
      const ProbeRun tree =
          probe(dir, common + " --kernel " + kernel + " --index " + index + " --gradient");
      ASSERT_EQ(tree.status, 0) << tree.err;
      EXPECT_TRUE(tree.out == brute.out) << index << " output differs from brute force";
    }
    // Sanity: the field is non-trivial and within [0, 1] (v_i = 1, Eq. 2).
    std::istringstream is(brute.out);
    std::string line;
    std::getline(is, line);
    std::size_t positive = 0;
    while (std::getline(is, line)) {
      double x, y, z, v;
      char c;
      std::istringstream ls(line);
      ls >> x >> c >> y >> c >> z >> c >> v;
      ASSERT_TRUE(v >= 0 && v <= 1) << line;
      positive += v > 0;
    }
    EXPECT_GT(positive, n / 2);
  }
}

TEST(ProbeCli, StatsJson) {
  const auto dir = pbvo::test::scratchDir("probe-stats");
  const fs::path q = writeBunnyQueries(dir, 1000);
  const ProbeRun r =
      probe(dir, "--points '" + pbvo::test::bunnyPath() + "' --queries '" + q.string() +
                     "' --radius-from confidence --radius-map 0,1,0.002,0.006 --index "
                     "octree:hmax=7,pmax=50 --stats '" +
                     (dir / "s.json").string() + "' --out '" + (dir / "o.csv").string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  EXPECT_EQ(countLines(slurp(dir / "o.csv")), 1001u);
  const auto j = nlohmann::json::parse(slurp(dir / "s.json"));
  EXPECT_EQ(j["points"]["count"], 35947);
  const auto& index = j["index"]["built"].at(0);
  EXPECT_EQ(index["name"], "octree");
  EXPECT_EQ(index["height"], 7);
  EXPECT_GE(index["min_points_per_leaf"].get<int>(), 1);
  EXPECT_GT(index["bytes"].get<double>(), 0);
  EXPECT_EQ(j["work"]["queries"], 1000);
  EXPECT_GE(j["work"]["candidates_tested"].get<double>(),
            j["work"]["kernel_evaluations"].get<double>());
  // The layout every tool shares (docs/stats.md).
  EXPECT_EQ(j["tool"], "pbvo-probe");
  EXPECT_TRUE(j["timings"].contains("total_seconds"));
  EXPECT_GT(j["peak_memory_bytes"].get<double>(), 0);
}

TEST(ProbeCli, ExtremeCloudsFinishWithFiniteOutput) {
  const auto dir = pbvo::test::scratchDir("probe-extreme");
  // 10^5 coincident points; v = 0.75, exact in the float storage of values.
  const std::size_t n = 100000;
  pbvo::writePointSetPly((dir / "coincident.ply").string(),
                         pbvo::PointSet(std::vector<Vec3d>(n, Vec3d{0.5, 0.5, 0.5}),
                                        std::vector<double>(n, 0.01), std::vector<double>(n, 0.75)));
  std::ofstream(dir / "q1.csv") << "0.5,0.5,0.5\n0.5,0.5,0.505\n0.5,0.5,0.52\n";
  const ProbeRun a =
      probe(dir, "--points '" + (dir / "coincident.ply").string() + "' --queries '" +
                     (dir / "q1.csv").string() + "' --radius-from radius --value-from value");
  ASSERT_EQ(a.status, 0) << a.err;
  EXPECT_EQ(a.out, "x,y,z,V\n0.5,0.5,0.5,0.75\n0.5,0.5,0.505,0.75\n0.5,0.5,0.52,0\n");
  // The paper's rule without pruning copies every index into each node down to h_max: refused.
  const ProbeRun b = probe(dir, "--points '" + (dir / "coincident.ply").string() + "' --queries '" +
                                    (dir / "q1.csv").string() +
                                    "' --radius-from radius --index octree:prune=off,memory=256M");
  EXPECT_EQ(b.status, 2);
  EXPECT_NE(b.err.find("exceed the memory limit"), std::string::npos) << b.err;

  // Radii from 1e-8 to 1e-1 in one cloud; brute force and octree agree.
  pbvo::UniformRandom rnd(3);
  std::vector<Vec3d> p(20000);
  std::vector<double> r(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    p[i] = {rnd.next(), rnd.next(), rnd.next()};
    r[i] = std::pow(10.0, -8.0 + 7.0 * rnd.next());
  }
  pbvo::writePointSetPly((dir / "radii.ply").string(),
                         pbvo::PointSet(p, r, std::vector<double>(p.size(), 1)));
  {
    std::ofstream qs(dir / "q2.csv");
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vec3d q = p[i] + Vec3d{rnd.next() - 0.5, rnd.next() - 0.5, rnd.next() - 0.5} * r[i];
      qs << pbvo::formatDouble(q.x) << "," << pbvo::formatDouble(q.y) << ","
         << pbvo::formatDouble(q.z) << "\n";
    }
  }
  const std::string args = "--points '" + (dir / "radii.ply").string() + "' --queries '" +
                           (dir / "q2.csv").string() + "' --radius-from radius --gradient --index ";
  const ProbeRun c1 = probe(dir, args + "brute");
  const ProbeRun c2 = probe(dir, args + "octree");
  ASSERT_EQ(c1.status, 0) << c1.err;
  ASSERT_EQ(c2.status, 0) << c2.err;
  EXPECT_TRUE(c1.out == c2.out);
  EXPECT_EQ(c1.out.find("nan"), std::string::npos);
  EXPECT_EQ(c1.out.find("inf"), std::string::npos);
}

// --field delaunay: f = 3x - 2y + 5z + 7 at random points with 10 fractional bits (exact in the
// file and the store, values exact in float) comes back as f and its gradient (3, -2, 5) at
// interior queries (--max-edge 10: the whole hull), outside the hull as 0, from a file without
// radii too; the RBF options and too few points exit 2.
TEST(ProbeCli, DelaunayFieldValuesAndGradients) {
  const auto dir = pbvo::test::scratchDir("probe-delaunay");
  pbvo::UniformRandom rnd(17);
  const auto f = [](const Vec3d& x) { return 3 * x.x - 2 * x.y + 5 * x.z + 7; };
  std::vector<Vec3d> p(2000);
  std::vector<double> v(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    p[i] = Vec3d{std::floor(rnd.next() * 1025), std::floor(rnd.next() * 1025),
                 std::floor(rnd.next() * 1025)} *
           (1.0 / 1024);
    v[i] = f(p[i]);
  }
  const std::string ply = (dir / "linear.ply").string();
  pbvo::writePointSetPly(ply, pbvo::PointSet(p, std::vector<double>(p.size(), 0.01), v));
  std::vector<Vec3d> q;
  {
    std::ofstream qs(dir / "q.csv");
    for (int i = 0; i < 1000; ++i) {
      q.push_back({0.2 + 0.6 * rnd.next(), 0.2 + 0.6 * rnd.next(), 0.2 + 0.6 * rnd.next()});
      qs << pbvo::formatDouble(q.back().x) << "," << pbvo::formatDouble(q.back().y) << ","
         << pbvo::formatDouble(q.back().z) << "\n";
    }
    qs << "2,2,2\n";  // outside the hull
  }
  const std::string args =
      "--points '" + ply + "' --queries '" + (dir / "q.csv").string() +
      "' --radius-from radius --value-from value --field delaunay --max-edge 10";
  const ProbeRun r = probe(dir, args + " --gradient --stats '" + (dir / "s.json").string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  std::istringstream lines(r.out);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "x,y,z,V,dV/dx,dV/dy,dV/dz");
  double worst = 0, worstGradient = 0;
  for (std::size_t i = 0; i <= q.size(); ++i) {
    ASSERT_TRUE(std::getline(lines, line));
    std::vector<double> c;
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');)
      c.push_back(std::stod(cell));
    ASSERT_EQ(c.size(), 7u) << line;
    if (i == q.size()) {
      EXPECT_EQ(line, "2,2,2,0,0,0,0");
      break;
    }
    worst = std::max(worst, std::abs(c[3] - f(q[i])) / f(q[i]));
    worstGradient = std::max(worstGradient, length(Vec3d{c[4], c[5], c[6]} - Vec3d{3, -2, 5}));
  }
  EXPECT_LE(worst, 1e-12);
  EXPECT_LE(worstGradient, 1e-8);
  {  // The same points in a file without radii: none is needed (the values, bit for bit).
    std::ofstream os(dir / "linear.csv");
    os << "x,y,z,value\n";
    for (std::size_t i = 0; i < p.size(); ++i)
      os << pbvo::formatDouble(p[i].x) << "," << pbvo::formatDouble(p[i].y) << ","
         << pbvo::formatDouble(p[i].z) << "," << pbvo::formatDouble(v[i]) << "\n";
  }
  const ProbeRun noRadius =
      probe(dir, "--points '" + (dir / "linear.csv").string() + "' --queries '" +
                     (dir / "q.csv").string() + "' --field delaunay --max-edge 10 --gradient");
  ASSERT_EQ(noRadius.status, 0) << noRadius.err;
  EXPECT_EQ(noRadius.out, r.out);
  const auto stats = nlohmann::json::parse(slurp(dir / "s.json"));
  EXPECT_EQ(stats["field"]["kind"], "delaunay");
  EXPECT_EQ(stats["field"]["points"], 2000);
  EXPECT_GT(stats["work"]["delaunay_cells_visited"].get<double>(), 1001);
  for (const auto& [extra, message] : std::vector<std::pair<std::string, std::string>>{
           {" --kernel wendland", "--kernel does not apply to --field delaunay"},
           {" --index brute", "--index does not apply to --field delaunay"}}) {
    const ProbeRun bad = probe(dir, args + extra);
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.err.find(message), std::string::npos) << bad.err;
  }
  const std::string three = (dir / "three.ply").string();
  pbvo::writePointSetPly(three, pbvo::PointSet({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}},
                                               std::vector<double>(3, 0.1), {1, 2, 3}));
  const ProbeRun few = probe(dir, "--points '" + three + "' --queries '" +
                                      (dir / "q.csv").string() + "' --field delaunay");
  EXPECT_EQ(few.status, 2);
  EXPECT_NE(few.err.find(three + ": delaunay: 3 distinct point position(s); a tetrahedralisation "
                                 "needs at least 4"),
            std::string::npos)
      << few.err;
}

TEST(ProbeCli, FarTranslatedBunnyGivesTheSameField) {
  const auto dir = pbvo::test::scratchDir("probe-translate");
  pbvo::PointLoadOptions o;
  o.radius =
      pbvo::AttributeSource::property("confidence", pbvo::LinearMap::make(0, 1, 0.002, 0.006));
  const pbvo::PointSet ps = pbvo::loadPointSet(pbvo::test::bunnyPath(), o);
  std::vector<Vec3d> moved = ps.copyPositions();
  const Vec3d t{1e6, 1e6, 1e6};
  for (Vec3d& p : moved)
    p += t;
  pbvo::writePointSetPly((dir / "far.ply").string(),
                         pbvo::PointSet(moved, ps.copyRadii(), ps.copyValues()));
  pbvo::writePointSetPly((dir / "near.ply").string(), ps);
  const fs::path q = writeBunnyQueries(dir, 5000);
  {
    std::ifstream is(q);
    std::ofstream os(dir / "far.csv");
    std::string line;
    std::getline(is, line);
    while (std::getline(is, line)) {
      double x, y, z;
      char c;
      std::istringstream(line) >> x >> c >> y >> c >> z;
      os << pbvo::formatDouble(x + 1e6) << "," << pbvo::formatDouble(y + 1e6) << ","
         << pbvo::formatDouble(z + 1e6) << "\n";
    }
  }
  const ProbeRun a = probe(dir, "--points '" + (dir / "near.ply").string() + "' --queries '" +
                                    q.string() + "' --radius-from radius");
  const ProbeRun b = probe(dir, "--points '" + (dir / "far.ply").string() + "' --queries '" +
                                    (dir / "far.csv").string() + "' --radius-from radius");
  ASSERT_EQ(a.status, 0) << a.err;
  ASSERT_EQ(b.status, 0) << b.err;
  std::istringstream sa(a.out), sb(b.out);
  std::string la, lb;
  std::getline(sa, la);
  std::getline(sb, lb);
  double worst = 0;
  std::size_t compared = 0;
  while (std::getline(sa, la) && std::getline(sb, lb)) {
    double va = std::stod(la.substr(la.rfind(',') + 1)),
           vb = std::stod(lb.substr(lb.rfind(',') + 1));
    if (va > 1e-3) {
      worst = std::max(worst, std::fabs(va - vb) / va);
      ++compared;
    }
  }
  std::cout << "far-translated bunny: " << compared
            << " values > 1e-3 compared, worst relative difference " << worst << "\n";
  EXPECT_GT(compared, 2500u);
  EXPECT_LT(worst, 1e-5);
}

TEST(ProbeCli, SceneMode) {
  const auto dir = pbvo::test::scratchDir("probe-scene");
  std::ofstream(dir / "q.csv") << "x,y,z\n-0.0378297,0.12794,0.00447467\n5,5,5\n";
  const std::string scene = (fs::path(PBVO_SOURCE_DIR) / "scenes" / "example.yaml").string();
  const ProbeRun r = probe(dir, "--scene '" + scene + "' --queries '" + (dir / "q.csv").string() +
                                    "' --stats '" + (dir / "s.json").string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, "x,y,z,O,R,G,B\n-0.0378297,0.12794,0.00447467,1,0.9,0.75,0.6\n5,5,5,0,0,0,0\n");
  const auto j = nlohmann::json::parse(slurp(dir / "s.json"));
  EXPECT_EQ(j["scene"]["files_loaded"].size(), 2u);
  EXPECT_EQ(j["index"]["built"].size(), 1u);
  EXPECT_EQ(j["work"]["scene_evaluations"], 2);
  const ProbeRun bad = probe(
      dir, "--scene '" + scene + "' --queries '" + (dir / "q.csv").string() + "' --kernel wyvill");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("--kernel applies to --points"), std::string::npos) << bad.err;
  const ProbeRun both = probe(
      dir, "--scene '" + scene + "' --points x.ply --queries '" + (dir / "q.csv").string() + "'");
  EXPECT_EQ(both.status, 2);
}

TEST(ProbeCli, BadInputExitsTwoWithOneLine) {
  const auto dir = pbvo::test::scratchDir("probe-errors");
  std::ofstream(dir / "q.csv") << "x,y,z\n0,0,0\n0.1,abc,0\n";
  std::ofstream(dir / "ok.csv") << "0,0,0\n";
  std::ofstream(dir / "p.xyz") << "0 0 0\n1 1 1\n";
  const std::string pts = "--points '" + (dir / "p.xyz").string() + "' ";
  const std::string ok = "--queries '" + (dir / "ok.csv").string() + "' ";
  struct Case {
    std::string args, needle;
  };
  const std::vector<Case> cases = {
      {pts + ok + "--radius 0.1 --bogus", "not expected: --bogus"},
      {ok, "give exactly one of --points FILE or --scene FILE"},
      {pts + ok, "no radius given"},
      {pts + ok + "--radius 0.1 --kernel gauss", "kernel 'gauss': unknown name"},
      {pts + ok + "--radius 0.1 --kernel chen:alpha1=0.2", "alpha1 must be a finite number >= 0.5"},
      {pts + ok + "--radius 0.1 --eta 2", "eta must be in [0, 1]"},
      {pts + ok + "--radius 0.1 --blend avg", "--blend must be eq2"},
      {pts + ok + "--radius 0.1 --index kd", "unknown structure"},
      {pts + ok + "--radius 0.1 --radius-from r", "exclude each other"},
      {pts + ok + "--radius-from r", "no vertex property 'r' for the radius"},
      {pts + ok + "--radius -1", "radius -1"},
      {pts + ok + "--radius 0.1 --radius-map 0,1,2,3", "--radius-map needs --radius-from"},
      {pts + "--radius 0.1 --queries '" + (dir / "q.csv").string() + "'",
       "q.csv:3:5: expected a finite number, got 'abc'"},
      {pts + "--radius 0.1 --queries '" + (dir / "none.csv").string() + "'",
       "none.csv: cannot open"},
      {"--points '" + (dir / "nope.ply").string() + "' " + ok + "--radius 1",
       "nope.ply: no such file"},
      {pts + ok + "--radius 0.1 --out '" + (dir / "no-such-dir" / "o.csv").string() + "'",
       "cannot create"},
  };
  for (const Case& c : cases) {
    const ProbeRun r = probe(dir, c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << c.args << "\nstderr: " << r.err;
    EXPECT_EQ(countLines(r.err), 1u) << r.err;
    EXPECT_EQ(r.err.rfind("pbvo-probe: error: ", 0), 0u) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "no-such-dir"));
  const ProbeRun help = probe(dir, "--help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("Example"), std::string::npos);
}

}  // namespace
