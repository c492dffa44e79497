// Several properties of one cloud at once: the opacity from one property and the colour from
// another through a map and a colour map, blended with the value's kernel weights in the same
// pass, in scenes and in pbvo-probe, against brute force over every point.
#include <gtest/gtest.h>
#include <openvdb/openvdb.h>
#include <openvdb/points/PointConversion.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "pbvo/core/format.hpp"
#include "pbvo/core/generators.hpp"
#include "pbvo/field/kernel.hpp"
#include "pbvo/points/point_io.hpp"
#include "pbvo/scene/scene.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using pbvo::Vec3d;

constexpr double kRadius = 0.3;

struct Cloud {
  std::vector<Vec3d> p;
  std::vector<double> t, q;  // two properties: t gives the colour, q the value
};

// 400 points on a 1/64 lattice in [0, 1]^3 (exact in float), t in [-2, 4], q in [0, 1].
Cloud writeCloud(const fs::path& path) {
  Cloud c;
  pbvo::UniformRandom rnd(31);
  std::ofstream os(path);
  os << "ply\nformat ascii 1.0\nelement vertex 400\nproperty float x\nproperty float y\n"
        "property float z\nproperty float t\nproperty float q\nend_header\n";
  for (int i = 0; i < 400; ++i) {
    const Vec3d p{std::floor(rnd.next() * 64) / 64, std::floor(rnd.next() * 64) / 64,
                  std::floor(rnd.next() * 64) / 64};
    const double t = std::floor(rnd.next() * 96) / 16 - 2, q = std::floor(rnd.next() * 64) / 64;
    c.p.push_back(p), c.t.push_back(t), c.q.push_back(q);
    os << pbvo::formatDouble(p.x) << " " << pbvo::formatDouble(p.y) << " "
       << pbvo::formatDouble(p.z) << " " << pbvo::formatDouble(t) << " " << pbvo::formatDouble(q)
       << "\n";
  }
  return c;
}

// The colour map of the tests, piecewise linear: red at 0, green at 0.5, blue at 1.
pbvo::Rgbd colormap(double s) {
  s = std::clamp(s, 0.0, 1.0);
  if (s <= 0.5) return {1 - 2 * s, 2 * s, 0};
  return {0, 2 - 2 * s, 2 * s - 1};
}

// Σ ω_i c_i / Σ ω_i over every point, c_i = colormap(map(t_i)) with map [-1, 3] -> [0, 1].
pbvo::Rgbd bruteColour(const Cloud& c, const pbvo::Kernel& k, const Vec3d& x, double& wSum) {
  pbvo::Rgbd sum{0, 0, 0};
  wSum = 0;
  for (std::size_t i = 0; i < c.p.size(); ++i) {
    const double u = pbvo::length(x - c.p[i]) / kRadius;
    if (u >= 1) continue;
    const double w = k.value(u);
    sum = sum + colormap((std::clamp(c.t[i], -1.0, 3.0) + 1) / 4) * w;
    wSum += w;
  }
  return wSum > 0 ? sum * (1 / wSum) : pbvo::Rgbd{0, 0, 0};
}

std::vector<Vec3d> queries(std::size_t n) {
  pbvo::UniformRandom rnd(5);
  std::vector<Vec3d> q;
  for (std::size_t i = 0; i < n; ++i)
    q.push_back({rnd.next() * 1.2 - 0.1, rnd.next() * 1.2 - 0.1, rnd.next() * 1.2 - 0.1});
  return q;
}

const char* kObject =
    "{type: points, file: cloud.ply, radius: 0.3, index: octree, "
    "value: {from: q, map: [0, 1, 0, 1]}";
const char* kColor =
    "color: {from: t, map: [-1, 3, 0, 1], colormap: [[0, 1, 0, 0], [0.5, 0, 1, 0], [1, 0, 0, 1]]}";

TEST(Attributes, ColourFromASecondPropertyIsTheKernelWeightedMeanOfItsColours) {
  const auto dir = pbvo::test::scratchDir("attributes-scene");
  const Cloud cloud = writeCloud(dir / "cloud.ply");
  {
    std::ofstream(dir / "both.yaml")
        << "objects:\n  c: " << kObject << ", " << kColor << "}\nscene: c\n";
    std::ofstream(dir / "value.yaml") << "objects:\n  c: " << kObject << "}\nscene: c\n";
  }
  const auto both = pbvo::Scene::load((dir / "both.yaml").string());
  const auto value = pbvo::Scene::load((dir / "value.yaml").string());
  // One load of the file and one index serve the value and the colour.
  ASSERT_EQ(both->stats().files.size(), 1u);
  EXPECT_EQ(both->stats().indexes.size(), 1u);
  const pbvo::Kernel kernel = pbvo::Kernel::parse("chen:alpha1=1.2,alpha2=3");
  auto ctx = both->makeContext();
  auto vctx = value->makeContext();
  int covered = 0;
  double worst = 0;
  for (const Vec3d& x : queries(3000)) {
    double wSum = 0;
    const pbvo::Rgbd want = bruteColour(cloud, kernel, x, wSum);
    const pbvo::VolumeSample s = both->evaluate(x, pbvo::kEvalColor, *ctx);
    if (wSum > 0) {
      ++covered;
      for (const double d : {s.color.r - want.r, s.color.g - want.g, s.color.b - want.b})
        worst = std::max(worst, std::fabs(d));
      ASSERT_NEAR(s.color.r, want.r, 1e-6) << x.x << ", " << x.y << ", " << x.z;
      ASSERT_NEAR(s.color.g, want.g, 1e-6);
      ASSERT_NEAR(s.color.b, want.b, 1e-6);
    }
    // The colour leaves the opacity exactly as the value alone gives it.
    ASSERT_EQ(s.opacity, value->evaluate(x, 0, *vctx).opacity);
  }
  EXPECT_GT(covered, 1000);
  std::cout << "[          ] " << covered
            << " covered queries: largest colour difference from brute force " << worst << "\n";
}

TEST(Attributes, ProbePrintsTheMappedColourColumns) {
  const auto dir = pbvo::test::scratchDir("attributes-probe");
  const Cloud cloud = writeCloud(dir / "cloud.ply");
  const std::vector<Vec3d> qs = queries(500);
  {
    std::ofstream os(dir / "q.csv");
    for (const Vec3d& q : qs)
      os << pbvo::formatDouble(q.x) << "," << pbvo::formatDouble(q.y) << ","
         << pbvo::formatDouble(q.z) << "\n";
  }
  const std::string cmd = std::string(PBVO_PROBE_EXE) + " --points '" +
                          (dir / "cloud.ply").string() + "' --queries '" +
                          (dir / "q.csv").string() +
                          "' --radius 0.3 --value-from q --color-from t --color-map -1,3,0,1 "
                          "--colormap 0,1,0,0,0.5,0,1,0,1,0,0,1 --out '" +
                          (dir / "out.csv").string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream is(dir / "out.csv");
  std::string line;
  std::getline(is, line);
  EXPECT_EQ(line, "x,y,z,V,R,G,B");
  const pbvo::Kernel kernel = pbvo::Kernel::parse("chen:alpha1=1.2,alpha2=3");
  std::size_t n = 0;
  while (std::getline(is, line)) {
    std::vector<double> col;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');)
      col.push_back(std::stod(f));
    ASSERT_EQ(col.size(), 7u) << line;
    double wSum = 0;
    const pbvo::Rgbd want = bruteColour(cloud, kernel, qs[n++], wSum);
    EXPECT_NEAR(col[4], want.r, 1e-6) << line;
    EXPECT_NEAR(col[5], want.g, 1e-6) << line;
    EXPECT_NEAR(col[6], want.b, 1e-6) << line;
  }
  EXPECT_EQ(n, qs.size());
  // A missing property is named with the available ones, exit 2.
  const std::string bad = std::string(PBVO_PROBE_EXE) + " --points '" +
                          (dir / "cloud.ply").string() + "' --queries '" +
                          (dir / "q.csv").string() + "' --radius 0.3 --color-from temp 2> '" +
                          (dir / "err.txt").string() + "' > /dev/null";
  const int raw = std::system(bad.c_str());
  EXPECT_EQ(WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, 2);
  std::ifstream es(dir / "err.txt");
  std::getline(es, line);
  EXPECT_NE(line.find("cloud.ply: no vertex property 'temp' for the colour (available: x, y, z, "
                      "q, t)"),
            std::string::npos)
      << line;
}

// OpenVDB PointDataGrid attributes are named like PLY properties: the same cloud with t and q as
// float attributes of a .vdb (written here with OpenVDB's own API) loads into the same points,
// values and colours as the PLY file (matched by position: the grid reorders the points), the
// colours those of the tests' own colour map.
TEST(Attributes, VdbPointAttributesAreNamedLikePlyProperties) {
  const auto dir = pbvo::test::scratchDir("attributes-vdb");
  const Cloud cloud = writeCloud(dir / "cloud.ply");
  openvdb::initialize();
  std::vector<openvdb::Vec3R> positions;
  std::vector<float> t, q;
  for (std::size_t i = 0; i < cloud.p.size(); ++i) {
    positions.emplace_back(cloud.p[i].x, cloud.p[i].y, cloud.p[i].z);
    t.push_back(static_cast<float>(cloud.t[i]));
    q.push_back(static_cast<float>(cloud.q[i]));
  }
  const openvdb::points::PointAttributeVector<openvdb::Vec3R> wrapper(positions);
  const auto xf = openvdb::math::Transform::createLinearTransform(1.0 / 64);  // dyadic: exact
  const auto index =
      openvdb::tools::createPointIndexGrid<openvdb::tools::PointIndexGrid>(wrapper, *xf);
  auto grid =
      openvdb::points::createPointDataGrid<openvdb::points::NullCodec,
                                           openvdb::points::PointDataGrid>(*index, wrapper, *xf);
  for (const auto& [name, values] : {std::pair{"t", &t}, std::pair{"q", &q}}) {
    openvdb::points::appendAttribute<float>(grid->tree(), name);
    openvdb::points::populateAttribute(grid->tree(), index->tree(), name,
                                       openvdb::points::PointAttributeVector<float>(*values));
  }
  grid->setName("points");
  openvdb::io::File((dir / "cloud.vdb").string()).write({grid});

  pbvo::PointLoadOptions o;
  o.radius = pbvo::AttributeSource::constant(kRadius);
  o.value = pbvo::AttributeSource::property("q", pbvo::LinearMap::make(0, 1, 0, 1));
  o.color = pbvo::ColorSource::fromProperty(
      pbvo::AttributeSource::property("t", pbvo::LinearMap::make(-1, 3, 0, 1)),
      pbvo::ColorTransferFunction({{0, {1, 0, 0}}, {0.5, {0, 1, 0}}, {1, {0, 0, 1}}}));
  const pbvo::PointSet ply = pbvo::loadPointSet((dir / "cloud.ply").string(), o);
  const pbvo::PointSet vdb = pbvo::loadPointSet((dir / "cloud.vdb").string(), o);
  ASSERT_EQ(vdb.size(), ply.size());
  ASSERT_TRUE(vdb.hasColors());
  // The file's points by position (a PointSet may store them in another order); positions the
  // lattice repeats hold two points whose properties differ: compared are the rest.
  std::map<std::tuple<double, double, double>, std::vector<std::size_t>> at;
  for (std::size_t i = 0; i < cloud.p.size(); ++i)
    at[{cloud.p[i].x, cloud.p[i].y, cloud.p[i].z}].push_back(i);
  std::size_t unique = 0, compared = 0;
  for (const auto& [p, is] : at)
    unique += is.size() == 1;
  for (const pbvo::PointSet* set : {&ply, &vdb})
    for (std::size_t i = 0; i < set->size(); ++i) {
      const Vec3d p = set->position(i);
      const auto it = at.find({p.x, p.y, p.z});
      ASSERT_NE(it, at.end()) << "a point at a position the file does not hold";
      if (it->second.size() != 1) continue;
      const std::size_t j = it->second[0];
      ++compared;
      EXPECT_EQ(set->value(i), static_cast<float>(cloud.q[j]));
      const pbvo::Rgbd want = colormap((std::clamp(cloud.t[j], -1.0, 3.0) + 1) / 4);
      EXPECT_NEAR(set->color(i).r, want.r, 1e-7);
      EXPECT_NEAR(set->color(i).g, want.g, 1e-7);
      EXPECT_NEAR(set->color(i).b, want.b, 1e-7);
    }
  EXPECT_EQ(compared, 2 * unique);
  EXPECT_GT(compared, 2 * 390u);
}

// The Delaunay field takes the same property colours with its barycentric weights: in one
// tetrahedron the colour at λ0 p0 + ... + λ3 p3 is λ0 c0 + ... + λ3 c3, c_i the test's colour map
// of the mapped t_i.
TEST(Attributes, DelaunayColoursFromAPropertyAreBarycentric) {
  const auto dir = pbvo::test::scratchDir("attributes-delaunay");
  const Vec3d p[4] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const double t[4] = {-1, 0.5, 2, 3};
  {
    std::ofstream os(dir / "tet.ply");
    os << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
          "property float z\nproperty float t\nend_header\n";
    for (int i = 0; i < 4; ++i)
      os << p[i].x << " " << p[i].y << " " << p[i].z << " " << t[i] << "\n";
    std::ofstream(dir / "tet.yaml")
        << "objects:\n  c: {type: points, file: tet.ply, radius: 0.1, value: 1, field: delaunay, "
           "max_edge: 2, "
        << kColor << "}\nscene: c\n";
  }
  const auto scene = pbvo::Scene::load((dir / "tet.yaml").string());
  auto ctx = scene->makeContext();
  pbvo::UniformRandom rnd(9);
  for (int n = 0; n < 500; ++n) {
    double l[4], sum = 0;
    for (double& x : l)
      sum += (x = rnd.next() + 1e-3);
    Vec3d q{0, 0, 0};
    pbvo::Rgbd want{0, 0, 0};
    for (int i = 0; i < 4; ++i) {
      q = q + p[i] * (l[i] / sum);
      want = want + colormap((std::clamp(t[i], -1.0, 3.0) + 1) / 4) * (l[i] / sum);
    }
    const pbvo::VolumeSample s = scene->evaluate(q, pbvo::kEvalColor, *ctx);
    ASSERT_NEAR(s.color.r, want.r, 1e-6);
    ASSERT_NEAR(s.color.g, want.g, 1e-6);
    ASSERT_NEAR(s.color.b, want.b, 1e-6);
  }
}

}  // namespace
