// pbvo-make-cloud's streamed kinds end to end, against references known in closed form: a box
// mesh whose face areas are known (points on its surface, counts by area, outward normals as
// colours), the uniform ball (E|p|^3 = 1/2), log-uniform radii; byte-identical files for one
// seed whatever the thread count; bad arguments exit 2 with one line naming the problem.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "pbvo/pbvo.hpp"
#include "test_data.hpp"
#include "tool_run.hpp"

namespace {

namespace fs = std::filesystem;
using pbvo::Vec3d;

using pbvo::test::slurp;
using pbvo::test::ToolRun;

ToolRun makeCloud(const fs::path& dir, const std::string& args) {
  return pbvo::test::runTool(PBVO_MAKE_CLOUD_EXE, args, dir);
}

struct Point {
  Vec3d p;
  double radius, value;
  std::array<int, 3> rgb;
};

// Reads the file with its own parser (not the library's): the exact header the tool promises,
// then 23-byte little-endian records.
std::vector<Point> readCloud(const fs::path& path) {
  std::ifstream is(path, std::ios::binary);
  std::string line;
  std::vector<std::string> properties;
  std::size_t n = 0;
  std::getline(is, line);
  EXPECT_EQ(line, "ply");
  std::getline(is, line);
  EXPECT_EQ(line, "format binary_little_endian 1.0");
  while (std::getline(is, line) && line != "end_header") {
    if (line.rfind("element vertex ", 0) == 0) n = std::stoul(line.substr(15));
    if (line.rfind("property ", 0) == 0) properties.push_back(line.substr(9));
  }
  EXPECT_EQ(properties,
            (std::vector<std::string>{"float x", "float y", "float z", "float radius",
                                      "float value", "uchar red", "uchar green", "uchar blue"}));
  std::vector<Point> points(n);
  std::array<unsigned char, 23> r;
  auto f = [&](int at) {
    std::uint32_t bits = 0;
    for (int k = 3; k >= 0; --k)
      bits = (bits << 8) | r[static_cast<std::size_t>(at + k)];
    return static_cast<double>(std::bit_cast<float>(bits));
  };
  for (Point& p : points) {
    is.read(reinterpret_cast<char*>(r.data()), r.size());
    p = {{f(0), f(4), f(8)}, f(12), f(16), {r[20], r[21], r[22]}};
  }
  EXPECT_TRUE(is) << "fewer records than the header declares";
  EXPECT_EQ(is.peek(), std::char_traits<char>::eof()) << "data after the records";
  return points;
}

// Runs `pbvo-make-cloud cloud ARGS -o DIR/cloud.ply` in a fresh scratch folder and reads the
// cloud back; a failed run fails the test and gives no points.
std::vector<Point> generate(const std::string& scratch, const std::string& args) {
  const auto dir = pbvo::test::scratchDir(scratch);
  const fs::path out = dir / "cloud.ply";
  const ToolRun r = makeCloud(dir, "cloud " + args + " -o '" + out.string() + "'");
  EXPECT_EQ(r.status, 0) << r.err;
  return r.status == 0 ? readCloud(out) : std::vector<Point>{};
}

// The box [0,1] x [0,2] x [0,3] as six outward quads (the tool triangulates them): area 22.
constexpr Vec3d kBox{1, 2, 3};
fs::path writeBox(const fs::path& dir) {
  const fs::path path = dir / "box.off";
  std::ofstream os(path);
  os << "OFF\n8 6 0\n";
  // Corner v has bits x, y, z of v; each face is listed counter-clockwise seen from outside.
  for (int v = 0; v < 8; ++v)
    os << (v & 1) * kBox.x << " " << (v >> 1 & 1) * kBox.y << " " << (v >> 2 & 1) * kBox.z << "\n";
  os << "4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 0 4 6 2\n4 1 3 7 5\n";
  return path;
}

double chiSquare(const std::vector<double>& counts, const std::vector<double>& expected) {
  double c2 = 0;
  for (std::size_t i = 0; i < counts.size(); ++i)
    c2 += pbvo::sqr(counts[i] - expected[i]) / expected[i];
  return c2;
}

TEST(MakeCloud, MeshPointsLieOnTheBoxWithCountsByAreaAndNormalColours) {
  const auto dir = pbvo::test::scratchDir("make-cloud-mesh");
  const fs::path box = writeBox(dir), out = dir / "box.ply";
  constexpr std::size_t n = 150000;
  const ToolRun r = makeCloud(dir, "cloud --kind mesh --mesh '" + box.string() + "' --n " +
                                       std::to_string(n) + " --seed 5 -o '" + out.string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::vector<Point> points = readCloud(out);
  ASSERT_EQ(points.size(), n);

  const double area = 2 * (kBox.x * kBox.y + kBox.y * kBox.z + kBox.x * kBox.z);
  const auto radius = static_cast<float>(std::sqrt(13 * area / (std::numbers::pi * n)));
  // Faces -x, +x, -y, +y, -z, +z, each cut into a 3 x 3 grid of equal cells.
  std::vector<double> faceCounts(6), cellCounts(54), faceExpected(6), cellExpected(54);
  for (int f = 0; f < 6; ++f) {
    const int a = f / 2;
    faceExpected[static_cast<std::size_t>(f)] = n * kBox[(a + 1) % 3] * kBox[(a + 2) % 3] / area;
    for (int c = 0; c < 9; ++c)
      cellExpected[static_cast<std::size_t>(9 * f + c)] =
          faceExpected[static_cast<std::size_t>(f)] / 9;
  }
  for (const Point& p : points) {
    int face = -1;
    double distance = 1e9;
    // The outward colours, (normal + 1) / 2 * 255 rounded, of the faces the point is on: two or
    // three within float rounding of an edge or corner.
    std::vector<std::array<int, 3>> colours;
    for (int a = 0; a < 3; ++a) {
      ASSERT_TRUE(p.p[a] >= -1e-6 && p.p[a] <= kBox[a] + 1e-6) << p.p[a];
      for (int side = 0; side < 2; ++side) {
        const double d = std::abs(p.p[a] - side * kBox[a]);
        if (d < distance) {
          distance = d;
          face = 2 * a + side;
        }
        if (d < 1e-6) {
          std::array<int, 3> c{128, 128, 128};
          c[static_cast<std::size_t>(a)] = side ? 255 : 0;
          colours.push_back(c);
        }
      }
    }
    ASSERT_LT(distance, 1e-6) << "off the surface: " << p.p.x << " " << p.p.y << " " << p.p.z;
    ASSERT_NE(std::find(colours.begin(), colours.end(), p.rgb), colours.end())
        << "colour " << p.rgb[0] << " " << p.rgb[1] << " " << p.rgb[2] << " on face " << face;
    const int a = face / 2, u = (a + 1) % 3, v = (a + 2) % 3;
    ASSERT_FLOAT_EQ(static_cast<float>(p.radius), radius);
    ASSERT_TRUE(p.value >= 0.5 && p.value <= 1) << p.value;
    const int cu = std::min(2, static_cast<int>(3 * p.p[u] / kBox[u]));
    const int cv = std::min(2, static_cast<int>(3 * p.p[v] / kBox[v]));
    faceCounts[static_cast<std::size_t>(face)] += 1;
    cellCounts[static_cast<std::size_t>(9 * face + 3 * cu + cv)] += 1;
  }
  // Bounds at p = 1e-6 of chi-square with 5 and 53 degrees of freedom.
  EXPECT_LT(chiSquare(faceCounts, faceExpected), 37.5);
  EXPECT_LT(chiSquare(cellCounts, cellExpected), 117);

  // The library reads the same file: positions, radius and colour properties by their names.
  // Compared as a whole (domain, radius range, colour counts): the loader may reorder points.
  const pbvo::PointSet ps = pbvo::loadPointSet(out.string(), {});
  ASSERT_EQ(ps.size(), n);
  EXPECT_FLOAT_EQ(static_cast<float>(ps.minRadius()), radius);
  EXPECT_FLOAT_EQ(static_cast<float>(ps.maxRadius()), radius);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(ps.domain().lo[a], -radius, 1e-3 * radius);
    EXPECT_NEAR(ps.domain().hi[a], kBox[a] + radius, 1e-3 * radius);
  }
  ASSERT_TRUE(ps.hasColors());
  std::map<std::array<int, 3>, std::size_t> written, loaded;
  for (const Point& p : points)
    ++written[p.rgb];
  for (const pbvo::Rgb& c : ps.copyColors())
    ++loaded[{static_cast<int>(std::lround(c.r * 255)), static_cast<int>(std::lround(c.g * 255)),
              static_cast<int>(std::lround(c.b * 255))}];
  EXPECT_EQ(loaded, written);
}

TEST(MakeCloud, VolumeIsUniformInTheUnitBall) {
  constexpr std::size_t n = 200000;
  const std::vector<Point> points =
      generate("make-cloud-volume", "--kind volume --n " + std::to_string(n) + " --neighbours 20");
  ASSERT_EQ(points.size(), n);
  double cubes = 0;
  Vec3d mean;
  for (const Point& p : points) {
    ASSERT_LE(pbvo::length(p.p), 1 + 1e-6);
    ASSERT_FLOAT_EQ(static_cast<float>(p.radius), static_cast<float>(std::cbrt(20.0 / n)));
    cubes += std::pow(pbvo::length(p.p), 3);
    mean += p.p;
  }
  // |p|^3 is uniform on [0, 1] (variance 1/12); each coordinate has mean 0, variance 1/5.
  EXPECT_NEAR(cubes / n, 0.5, 5 * std::sqrt(1.0 / 12 / n));
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(mean[a] / n, 0.0, 5 * std::sqrt(0.2 / n));
}

TEST(MakeCloud, SpreadRadiiAreLogUniformAroundTheDensityRadius) {
  constexpr std::size_t n = 100000;
  const std::vector<Point> points =
      generate("make-cloud-spread", "--kind spread --n " + std::to_string(n) + " --spread 9");
  ASSERT_EQ(points.size(), n);
  const double r0 = std::sqrt(4.0 * 13 / n), half = std::log(9.0) / 2;
  double sum = 0, lo = 1e9, hi = -1e9;
  for (const Point& p : points) {
    ASSERT_NEAR(pbvo::length(p.p), 1, 1e-6);
    const double l = std::log(p.radius / r0);
    ASSERT_TRUE(l >= -half - 1e-6 && l <= half + 1e-6) << p.radius;
    sum += l;
    lo = std::min(lo, l);
    hi = std::max(hi, l);
  }
  // log(r / r0) uniform on [-half, half]: mean 0, standard deviation 2 half / sqrt(12).
  EXPECT_NEAR(sum / n, 0, 5 * 2 * half / std::sqrt(12.0 * n));
  EXPECT_LT(lo, -half + 1e-3);
  EXPECT_GT(hi, half - 1e-3);
}

TEST(MakeCloud, SameSeedSameBytesWhateverTheThreadCount) {
  const auto dir = pbvo::test::scratchDir("make-cloud-seed");
  const fs::path box = writeBox(dir);
  for (const std::string& kind : {"--kind mesh --mesh '" + box.string() + "'",
                                  std::string("--kind volume"), std::string("--kind spread")}) {
    SCOPED_TRACE(kind);
    // 200000 points span four chunks, so two threads do interleave them.
    auto file = [&](const std::string& name, const std::string& extra) {
      const fs::path out = dir / name;
      const ToolRun r =
          makeCloud(dir, "cloud " + kind + " --n 200000 " + extra + " -o '" + out.string() + "'");
      EXPECT_EQ(r.status, 0) << r.err;
      return slurp(out);
    };
    const std::string one = file("a.ply", "--seed 3 --threads 1");
    EXPECT_EQ(file("b.ply", "--seed 3 --threads 2"), one);
    EXPECT_NE(file("c.ply", "--seed 4 --threads 2"), one);
  }
}

TEST(MakeCloud, TableKindsMatchTheLibraryGenerators) {
  const auto dir = pbvo::test::scratchDir("make-cloud-table");
  const fs::path out = dir / "sphere.ply", expected = dir / "expected.ply";
  const ToolRun r = makeCloud(
      dir, "cloud --kind sphere --n 1000 --seed 2 --radius 0.1 -o '" + out.string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  pbvo::writePointSetPly(expected.string(), pbvo::PointSet(pbvo::randomPointsOnSphere(1000, 2),
                                                           std::vector<double>(1000, 0.1),
                                                           std::vector<double>(1000, 1.0)));
  EXPECT_EQ(slurp(out), slurp(expected));
}

TEST(MakeCloud, BadArgumentsExitTwoWithOneLineNamingTheProblem) {
  const auto dir = pbvo::test::scratchDir("make-cloud-errors");
  const fs::path box = writeBox(dir), empty = dir / "empty.off", out = dir / "out.ply";
  std::ofstream(empty) << "OFF\n0 0 0\n";
  const std::string mesh = "cloud --kind mesh -o '" + out.string() + "' ";
  const std::pair<std::string, std::string> cases[] = {
      {mesh + "--mesh '" + (dir / "missing.off").string() + "'",
       "missing.off: --mesh: no such file"},
      {mesh, "--kind mesh needs --mesh"},
      {mesh + "--mesh '" + empty.string() + "'", "empty.off"},
      {mesh + "--mesh '" + box.string() + "' --n 0", "--n must be in [1,"},
      {mesh + "--mesh '" + box.string() + "' --neighbours 0", "--neighbours must be a number > 0"},
      {mesh + "--mesh '" + box.string() + "' --neighbours -3", "--neighbours must be"},
      {mesh + "--mesh '" + box.string() + "' --radius 0.1", "--radius applies to --kind"},
      {"cloud --kind spread --spread 0.5 -o '" + out.string() + "'",
       "--spread must be a number >= 1"},
      {"cloud --kind volume --spread 2 -o '" + out.string() + "'",
       "--spread applies to --kind spread"},
      {"cloud --kind cube -o '" + out.string() + "'", "--kind must be sphere, ball"},
      {"cloud --kind volume --n many -o '" + out.string() + "'", "--n"},
  };
  for (const auto& [args, message] : cases) {
    SCOPED_TRACE(args);
    const ToolRun r = makeCloud(dir, args);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("pbvo-make-cloud: error: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
}

}  // namespace
