// DelaunayField against independent references: a linear field at random points is reproduced
// to rounding (positions and values chosen exact in the store), vertex values at vertices, the
// containing tetrahedron checked by brute force (q inside it, no point inside its circumsphere),
// the support on a concave cloud, and each degenerate input's message.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <string>

#include "pbvo/field/delaunay.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/points/point_io.hpp"
#include "pbvo/points/point_set.hpp"
#include "pbvo/scene/scene.hpp"
#include "test_data.hpp"

namespace {

using pbvo::Vec3d;

std::shared_ptr<const pbvo::PointSet> cloud(const std::vector<Vec3d>& p,
                                            const std::vector<double>& v) {
  return std::make_shared<const pbvo::PointSet>(p, std::vector<double>(p.size(), 0.01), v);
}

// f = 3x - 2y + 5z + 7 at random points of [0, 1]³ drawn with 10 fractional bits: the store
// keeps such positions exactly and every value (a multiple of 2^-10 below 16) is exact in float,
// so the stored values are f's own and the interpolant must be f itself. 2^30 possible positions:
// the 3000 drawn are in general position as random reals would be.
double linear(const Vec3d& p) {
  return 3 * p.x - 2 * p.y + 5 * p.z + 7;
}

// n random points of [0, 1]³ with 10 fractional bits (exact in the store, see above).
std::vector<Vec3d> dyadicPoints(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> k(0, 1024);
  std::vector<Vec3d> p(n);
  for (Vec3d& x : p)
    x = {k(rng) / 1024.0, k(rng) / 1024.0, k(rng) / 1024.0};
  return p;
}

TEST(Delaunay, ALinearFieldIsReproducedToRounding) {
  std::mt19937_64 rng(11);  // the queries (the points draw from their own seed)
  const std::vector<Vec3d> p = dyadicPoints(3000, 1);
  std::vector<double> v;
  for (const Vec3d& x : p)
    v.push_back(linear(x));
  pbvo::DelaunayOptions o;
  o.maxEdge = 10;  // the whole hull
  const pbvo::DelaunayField f(cloud(p, v), o);
  for (std::size_t i = 0; i < f.points().size(); ++i) {
    ASSERT_EQ(f.points().position(i), p[f.points().inputIndex(i)]);  // stored exactly
    ASSERT_EQ(f.points().value(i), v[f.points().inputIndex(i)]);
  }
  std::uniform_real_distribution<double> u(0.15, 0.85);  // well inside the hull
  pbvo::DelaunayField::Walk w;
  double worst = 0, worstGradient = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3d q{u(rng), u(rng), u(rng)};
    const auto s = f.sample(q, w);
    ASSERT_TRUE(s.inside) << q.x << " " << q.y << " " << q.z;
    worst = std::max(worst, std::abs(s.value - linear(q)) / std::abs(linear(q)));
    worstGradient =
        std::max(worstGradient, length(s.gradient - Vec3d{3, -2, 5}) / length(Vec3d{3, -2, 5}));
  }
  std::printf("[ delaunay ] linear field: worst relative error %.3g, gradient %.3g (%zu tets)\n",
              worst, worstGradient, f.stats().tetrahedra);
  EXPECT_LE(worst, 1e-12);
  EXPECT_LE(worstGradient, 1e-9);  // slivers amplify the gradient's rounding
}

// Colours linear in x, y, z (r = x, g = y, b = z at the same exact points) come back as q itself:
// they take the values' barycentric weights.
TEST(Delaunay, ColoursAreInterpolatedWithTheSameWeights) {
  std::mt19937_64 rng(17);  // the queries
  const std::vector<Vec3d> p = dyadicPoints(2000, 7);
  std::vector<pbvo::Rgb> colors;
  for (const Vec3d& x : p)
    colors.push_back({static_cast<float>(x.x), static_cast<float>(x.y), static_cast<float>(x.z)});
  pbvo::DelaunayOptions o;
  o.maxEdge = 10;
  const pbvo::DelaunayField f(
      std::make_shared<const pbvo::PointSet>(p, std::vector<double>(p.size(), 0.01),
                                             std::vector<double>(p.size(), 1.0), colors),
      o);
  std::uniform_real_distribution<double> u(0.15, 0.85);
  pbvo::DelaunayField::Walk w;
  double worst = 0;
  for (int i = 0; i < 5000; ++i) {
    const Vec3d q{u(rng), u(rng), u(rng)};
    const auto s = f.sample(q, w, true);
    ASSERT_TRUE(s.inside);
    worst = std::max(
        {worst, std::abs(s.color.r - q.x), std::abs(s.color.g - q.y), std::abs(s.color.b - q.z)});
  }
  EXPECT_LE(worst, 1e-12);
}

// Random points with random values: at each vertex its value; elsewhere the tetrahedron found
// contains q and is Delaunay (its circumsphere holds no point), checked over every point.
TEST(Delaunay, TheTetrahedronFoundContainsTheQueryAndIsDelaunay) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec3d> p;
  std::vector<double> v;
  for (int i = 0; i < 400; ++i) {
    p.push_back({u(rng), u(rng), u(rng)});
    v.push_back(u(rng));
  }
  pbvo::DelaunayOptions o;
  o.maxEdge = 10;
  const pbvo::DelaunayField f(cloud(p, v), o);
  const pbvo::PointSet& ps = f.points();
  pbvo::DelaunayField::Walk w;
  // At a vertex the interpolant is its value, to the rounding of v0 + g·(q - p0).
  for (std::size_t i = 0; i < ps.size(); ++i)
    EXPECT_NEAR(f.sample(ps.position(i), w).value, ps.value(i), 1e-14);
  for (int n = 0; n < 300; ++n) {
    const Vec3d q{0.2 + 0.6 * u(rng), 0.2 + 0.6 * u(rng), 0.2 + 0.6 * u(rng)};
    const auto t = f.tetrahedron(q, w);
    ASSERT_TRUE(t);
    Vec3d x[4];
    for (int k = 0; k < 4; ++k)
      x[k] = ps.position((*t)[k]);
    // Barycentric coordinates by Cramer's rule, independently of the field's own solve.
    const Vec3d e1 = x[1] - x[0], e2 = x[2] - x[0], e3 = x[3] - x[0], d = q - x[0];
    const double det = dot(e1, cross(e2, e3));
    const double l1 = dot(d, cross(e2, e3)) / det, l2 = dot(e1, cross(d, e3)) / det,
                 l3 = dot(e1, cross(e2, d)) / det, l0 = 1 - l1 - l2 - l3;
    for (double l : {l0, l1, l2, l3})
      EXPECT_GE(l, -1e-12);
    // Circumcentre c: |c - x0| = |c - xk| for k = 1..3.
    const Vec3d c = x[0] + (cross(e2, e3) * dot(e1, e1) + cross(e3, e1) * dot(e2, e2) +
                            cross(e1, e2) * dot(e3, e3)) *
                               (0.5 / det);
    const double r2 = dot(c - x[0], c - x[0]);
    for (std::size_t i = 0; i < ps.size(); ++i)
      EXPECT_GE(dot(ps.position(i) - c, ps.position(i) - c), r2 * (1 - 1e-9));
    const double ref = l0 * ps.value((*t)[0]) + l1 * ps.value((*t)[1]) + l2 * ps.value((*t)[2]) +
                       l3 * ps.value((*t)[3]);
    EXPECT_NEAR(f.sample(q, w).value, ref, 1e-12);
  }
  std::printf("[ delaunay ] %llu samples visited %llu cells (%.2f per sample)\n",
              static_cast<unsigned long long>(w.samples),
              static_cast<unsigned long long>(w.cellsVisited),
              static_cast<double>(w.cellsVisited) / static_cast<double>(w.samples));
}

// A U of lattice points (two arms joined at the bottom, spacing 0.05): the hull bridges the gap
// between the arms, the support does not.
TEST(Delaunay, TheSupportLeavesAConcavityEmpty) {
  std::vector<Vec3d> p;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> jitter(-0.005, 0.005);
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 20; ++j)
      for (int k = 0; k <= 4; ++k) {
        const double x = i * 0.05, y = j * 0.05;
        if (x > 0.25 && x < 0.75 && y > 0.25) continue;  // the gap between the arms
        p.push_back({x + jitter(rng), y + jitter(rng), k * 0.05 + jitter(rng)});
      }
  const pbvo::DelaunayField f(cloud(p, std::vector<double>(p.size(), 1.0)));
  pbvo::DelaunayField::Walk w;
  int gapInside = 0, armsInside = 0, gapInHull = 0;
  for (int n = 0; n < 2000; ++n) {
    const double a = (n % 40) / 40.0, b = (n / 40) / 50.0;
    const Vec3d gap{0.35 + 0.3 * a, 0.4 + 0.55 * b, 0.1};
    const Vec3d arm{0.05 + 0.15 * a, 0.05 + 0.9 * b, 0.1};
    gapInside += f.sample(gap, w).inside;
    gapInHull += f.tetrahedron(gap, w).has_value();
    armsInside += f.sample(arm, w).inside;
  }
  std::printf(
      "[ delaunay ] U cloud: %zu of %zu tetrahedra in the support; gap %d of 2000 in the "
      "hull, %d inside; arms %d of 2000 inside\n",
      f.stats().supportTetrahedra, f.stats().tetrahedra, gapInHull, gapInside, armsInside);
  EXPECT_EQ(gapInHull, 2000);  // the hull does bridge the gap
  EXPECT_EQ(gapInside, 0);
  EXPECT_EQ(armsInside, 2000);
  // Outside the hull: not inside, value 0.
  const auto s = f.sample({2, 2, 2}, w);
  EXPECT_FALSE(s.inside);
  EXPECT_EQ(s.value, 0);
  EXPECT_FALSE(f.tetrahedron({-1, 0.5, 0.1}, w));
}

// Points within 1e-6 of a plane (slivers everywhere) with values in [0, 1]: every sample is
// finite and within the values' range, as a convex combination of four of them must be.
TEST(Delaunay, SliversGiveFiniteValuesWithinTheVertexRange) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(0, 1), thin(-1e-6, 1e-6);
  std::vector<Vec3d> p;
  std::vector<double> v;
  for (int i = 0; i < 3000; ++i) {
    p.push_back({u(rng), u(rng), 0.5 + thin(rng)});
    v.push_back(u(rng));
  }
  pbvo::DelaunayOptions o;
  o.maxEdge = 10;
  const pbvo::DelaunayField f(cloud(p, v), o);
  const double lo = *std::min_element(v.begin(), v.end()),
               hi = *std::max_element(v.begin(), v.end());
  pbvo::DelaunayField::Walk w;
  int inside = 0;
  for (int i = 0; i < 20000; ++i) {
    const auto s = f.sample({0.1 + 0.8 * u(rng), 0.1 + 0.8 * u(rng), 0.5 + thin(rng) * 0.5}, w);
    inside += s.inside;
    ASSERT_TRUE(std::isfinite(s.value) && std::isfinite(s.gradient.x) &&
                std::isfinite(s.gradient.y) && std::isfinite(s.gradient.z));
    ASSERT_GE(s.value, s.inside ? lo : 0.0);
    ASSERT_LE(s.value, hi);
  }
  EXPECT_GT(inside, 10000);
}

std::string error(const std::vector<Vec3d>& p) {
  try {
    pbvo::DelaunayField f(cloud(p, std::vector<double>(p.size(), 1.0)));
  } catch (const pbvo::Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Delaunay, DegenerateInputsAreRefusedOrMerged) {
  EXPECT_EQ(error({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}),
            "delaunay: 3 distinct point position(s); a tetrahedralisation needs at least 4");
  EXPECT_EQ(error({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 0}}),
            "delaunay: 3 distinct point position(s); a tetrahedralisation needs at least 4");
  std::vector<Vec3d> plane, line;
  for (int i = 0; i < 100; ++i) {
    plane.push_back({i % 10 * 0.1, i / 10 * 0.1, 0.5});
    line.push_back({i * 0.125, 0.5, 0.25});  // exact in the store, so exactly collinear
  }
  EXPECT_EQ(error(plane), "delaunay: all 100 points are coplanar: no tetrahedra");
  EXPECT_EQ(error(line), "delaunay: all 100 points are collinear: no tetrahedra");
  // Duplicates: merged, the first in input order keeps its value.
  const std::vector<Vec3d> p{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 0}};
  pbvo::DelaunayOptions o;
  o.maxEdge = 10;
  const pbvo::DelaunayField f(cloud(p, {1, 2, 3, 4, 5}), o);
  EXPECT_EQ(f.stats().points, 4u);
  EXPECT_EQ(f.stats().mergedDuplicates, 1u);
  EXPECT_EQ(f.stats().tetrahedra, 1u);
  pbvo::DelaunayField::Walk w;
  EXPECT_EQ(f.sample({1, 0, 0}, w).value, 2);
  EXPECT_NEAR(f.sample({0.25, 0.25, 0.25}, w).value, 0.25 * (1 + 2 + 3 + 4), 1e-15);
  // Options and the memory cap.
  o.maxEdge = -1;
  EXPECT_THROW(pbvo::DelaunayField(cloud(p, {1, 2, 3, 4, 5}), o), pbvo::Error);
  pbvo::DelaunayOptions small;
  small.memoryLimit = 100;
  try {
    pbvo::DelaunayField g(cloud(p, {1, 2, 3, 4, 5}), small);
    ADD_FAILURE() << "no error";
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("would exceed the memory limit of 100 bytes"),
              std::string::npos)
        << e.what();
  }
}

// field: delaunay in a scene: the object's values are the field's (through the opacity transfer
// function), O = 0 outside the support even where opacity(0) > 0, and the RBF keys are refused.
// A Delaunay object's default step is half the median nearest-neighbour distance, whatever its
// radii (which it does not use): on a lattice of spacing h, h / 2 exactly.
TEST(Delaunay, TheStepComesFromThePointSpacingNotTheRadii) {
  const auto dir = pbvo::test::scratchDir("delaunay-spacing");
  {
    std::ofstream os(dir / "lattice.csv");
    os << "x,y,z,v\n";
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 5; ++j)
        for (int k = 0; k < 4; ++k)
          os << 0.25 * i << "," << 0.25 * j << "," << 0.25 * k << "," << 0.1 * (i + j + k) << "\n";
  }
  const auto scene = pbvo::Scene::fromYaml(
      "objects:\n  c: {type: points, file: " + (dir / "lattice.csv").string() +
      ", field: delaunay, radius: 0.001, value: {from: v}}\nscene: c\n");
  EXPECT_EQ(scene->smallestFeature(), 0.25);
  EXPECT_EQ(scene->smallestFeatureOrigin(),
            "object 'c': median point spacing of the Delaunay field");
  auto ctx = scene->makeContext();
  // The lattice's linear field, reproduced inside the hull: 0.1 (i + j + k) at (i, j, k) / 4
  // (to the float storage of the values, a relative 6e-8).
  EXPECT_NEAR(scene->evaluate({0.6, 0.4, 0.3}, pbvo::kEvalOpacity, *ctx).opacity, 0.4 * 1.3,
              1e-7);
}

// pbvo::pointSpacing against its closed form, at the extremes of scale and dimension.
TEST(Delaunay, PointSpacingIsTheMeanSpacingOfTheBox) {
  const auto box = [](Vec3d lo, Vec3d hi) {
    pbvo::Box3d b;
    b.expand(lo);
    b.expand(hi);
    return b;
  };
  EXPECT_DOUBLE_EQ(pbvo::pointSpacing(box({0, 0, 0}, {4, 2, 1}), 8), 1.0);       // 8 = 8 cells
  EXPECT_DOUBLE_EQ(pbvo::pointSpacing(box({0, 5, 0}, {2, 5, 8}), 4), 2.0);       // flat: √(16/4)
  EXPECT_DOUBLE_EQ(pbvo::pointSpacing(box({1, 1, 1}, {1, 1, 7}), 3), 2.0);       // a line
  EXPECT_DOUBLE_EQ(pbvo::pointSpacing(box({3, 3, 3}, {3, 3, 3}), 10), 1.0);      // no scale
  EXPECT_NEAR(pbvo::pointSpacing(box({0, 0, 0}, {1e300, 1e300, 1e300}), 8), 5e299, 1e285);
  EXPECT_NEAR(pbvo::pointSpacing(box({0, 0, 0}, {1e-300, 1e-300, 1e-300}), 8), 5e-301, 1e-315);
}

// Without a radius (none given, none in the file) a Delaunay object takes the points' mean
// spacing as radius, from a CSV file (the table path) and a binary PLY file (the parallel path),
// at scales 1e-6 (a constant radius of 1 would round the stored positions by 6e-8, a quarter of
// the spacing), 1 and 1e6, far from the origin too: the lattice's linear field is reproduced
// (closed form, to the values' float storage) and the domain's margin is the spacing.
TEST(Delaunay, NoRadiusIsNeededAtAnyScale) {
  const auto dir = pbvo::test::scratchDir("delaunay-no-radius");
  for (const double scale : {1e-6, 1.0, 1e6})
    for (const double offset : {0.0, 1e3 * scale})
      for (const bool ply : {false, true}) {
        const std::string file = (dir / (std::to_string(scale) + "-" + std::to_string(offset) +
                                         (ply ? ".ply" : ".csv"))).string();
        {
          std::ofstream os(file, std::ios::binary);
          os << (ply ? "ply\nformat binary_little_endian 1.0\nelement vertex 120\n"
                       "property double x\nproperty double y\nproperty double z\n"
                       "property double v\nend_header\n"
                     : "x,y,z,v\n");
          os.precision(17);
          for (int i = 0; i < 6; ++i)
            for (int j = 0; j < 5; ++j)
              for (int k = 0; k < 4; ++k) {
                const double row[4] = {offset + 0.25 * scale * i, offset + 0.25 * scale * j,
                                       offset + 0.25 * scale * k, 0.1 * (i + j + k)};
                if (ply)
                  os.write(reinterpret_cast<const char*>(row), sizeof row);
                else
                  os << row[0] << "," << row[1] << "," << row[2] << "," << row[3] << "\n";
              }
        }
        SCOPED_TRACE(file);
        const auto scene = pbvo::Scene::fromYaml("objects:\n  c: {type: points, file: " + file +
                                                 ", field: delaunay, value: {from: v}}\nscene: c\n");
        const double spacing = 0.25 * scale * std::cbrt(5.0 * 4 * 3 / 120);
        EXPECT_NEAR(scene->bounds().lo.x, offset - spacing, 1e-6 * spacing);
        EXPECT_NEAR(scene->bounds().hi.z, offset + 0.75 * scale + spacing, 1e-6 * spacing);
        auto ctx = scene->makeContext();
        const Vec3d q{0.6, 0.4, 0.3};
        EXPECT_NEAR(scene->evaluate(Vec3d{offset, offset, offset} + q * scale, pbvo::kEvalOpacity,
                                    *ctx).opacity,
                    0.4 * 1.3, 1e-6);
      }
}

TEST(Delaunay, AScenePointObjectTakesTheDelaunayField) {
  std::vector<Vec3d> p;
  std::vector<double> v;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 2000; ++i) {
    p.push_back({u(rng), u(rng), u(rng)});
    v.push_back(u(rng));
  }
  const auto dir = pbvo::test::scratchDir("delaunay-scene");
  const std::string ply = (dir / "c.ply").string();
  pbvo::writePointSetPly(ply, *cloud(p, v));
  const std::string objects = "objects:\n  c:\n    type: points\n    file: " + ply +
                              "\n    field: delaunay\n    max_edge: 0.5\n"
                              "    opacity: [[0, 0.25], [1, 1]]\n";
  const auto scene = pbvo::Scene::fromYaml(objects + "scene: c\n");
  ASSERT_EQ(scene->stats().indexes.size(), 1u);
  EXPECT_EQ(scene->stats().indexes[0].stats.parameters, "delaunay:max_edge=0.5");
  pbvo::PointLoadOptions lo;
  const pbvo::DelaunayField f(std::make_shared<const pbvo::PointSet>(pbvo::loadPointSet(ply, lo)),
                              pbvo::DelaunayOptions{0.5});
  auto ctx = scene->makeContext();
  pbvo::DelaunayField::Walk w;
  const pbvo::Box3d box = f.points().domain();
  int outside = 0;
  std::uint64_t inBoxes = 0;
  for (int i = 0; i < 3000; ++i) {
    // World = data (no bbox: the data box); a margin outside the hull too.
    const Vec3d q{-0.1 + 1.2 * u(rng), -0.1 + 1.2 * u(rng), -0.1 + 1.2 * u(rng)};
    const auto s = f.sample(q, w);
    const double o = scene->evaluate(q, pbvo::kEvalOpacity, *ctx).opacity;
    const bool inBox = box.contains(q);
    inBoxes += inBox;
    if (!s.inside || !inBox) {
      ++outside;
      EXPECT_EQ(o, 0) << "outside the support, O = 0 although opacity(0) = 0.25";
    } else {
      EXPECT_DOUBLE_EQ(o, 0.25 + 0.75 * std::clamp(s.value, 0.0, 1.0));
    }
  }
  EXPECT_GT(outside, 300);
  const auto counters = ctx->counters();
  EXPECT_EQ(counters.delaunaySamples, inBoxes);  // one sample per evaluation inside the box
  EXPECT_GT(counters.delaunayCells, counters.delaunaySamples);
  // Keys that do not apply.
  for (const auto& [key, message] : std::vector<std::pair<std::string, std::string>>{
           {"    kernel: wendland\n", "'kernel' does not apply to field: delaunay"},
           {"    index: brute\n", "'index' does not apply to field: delaunay"},
           {"    field: voronoi\n", "field must be rbf or delaunay, got 'voronoi'"}}) {
    std::string text = objects + key + "scene: c\n";
    if (key.find("voronoi") != std::string::npos)
      text.replace(text.find("    field: delaunay\n"), 20, "");
    try {
      pbvo::Scene::fromYaml(text);
      ADD_FAILURE() << "no error for " << key;
    } catch (const pbvo::Error& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
}

}  // namespace
