// CVG operators, procedural fields, transfer functions, transforms and coordinate maps against
// values computed by hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "pbvo/core/coordinates.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/generators.hpp"
#include "pbvo/core/transfer.hpp"
#include "pbvo/core/transform.hpp"
#include "pbvo/field/procedural.hpp"
#include "pbvo/scene/cvg.hpp"

namespace {

using pbvo::Rgbd;
using pbvo::Vec3d;
using pbvo::VolumeSample;

const Rgbd red{1, 0, 0}, blue{0, 0, 1};

VolumeSample sample(double o, Rgbd c, Vec3d g = {}) {
  return VolumeSample{o, c, g};
}

TEST(Cvg, UnionIsMaxWithSelect) {
  EXPECT_EQ(pbvo::cvgUnion(sample(0.3, red), sample(0.7, blue)), sample(0.7, blue));
  EXPECT_EQ(pbvo::cvgUnion(sample(0.9, red), sample(0.7, blue)), sample(0.9, red));
  // SELECT tie O1 = O2: the first operand's colour.
  EXPECT_EQ(pbvo::cvgUnion(sample(0.5, red), sample(0.5, blue)).color, red);
  EXPECT_EQ(pbvo::cvgUnion(sample(0, red), sample(0, blue)).color, red);
}

TEST(Cvg, IntersectionIsMinWithSelect) {
  const VolumeSample s =
      pbvo::cvgIntersection(sample(0.3, red, {1, 0, 0}), sample(0.7, blue, {0, 2, 0}));
  EXPECT_EQ(s.opacity, 0.3);
  EXPECT_EQ(s.color, blue);  // SELECT(O1 = 0.3, C1, O2 = 0.7, C2) = C2: colour of the larger
  EXPECT_EQ(s.gradient, (Vec3d{1, 0, 0}));  // gradient of the minimum
  const VolumeSample t = pbvo::cvgIntersection(sample(0.8, red), sample(0.2, blue));
  EXPECT_EQ(t.opacity, 0.2);
  EXPECT_EQ(t.color, red);
  const VolumeSample tie = pbvo::cvgIntersection(sample(0.4, red), sample(0.4, blue));
  EXPECT_EQ(tie.opacity, 0.4);
  EXPECT_EQ(tie.color, red);
}

TEST(Cvg, DifferenceSubtractsAndKeepsTheMinuendColour) {
  const VolumeSample s =
      pbvo::cvgDifference(sample(0.75, red, {1, 1, 1}), sample(0.25, blue, {0, 1, 0}));
  EXPECT_EQ(s.opacity, 0.5);
  EXPECT_EQ(s.color, red);
  EXPECT_EQ(s.gradient, (Vec3d{1, 0, 1}));
  const VolumeSample z = pbvo::cvgDifference(sample(0.25, red, {1, 1, 1}), sample(0.75, blue));
  EXPECT_EQ(z.opacity, 0.0);  // max(0, O1 - O2)
  EXPECT_EQ(z.color, red);
  EXPECT_EQ(z.gradient, (Vec3d{}));
  EXPECT_EQ(pbvo::cvgDifference(sample(0.6, red), sample(0.6, blue)).opacity, 0.0);
}

TEST(Cvg, BlendAddsAndMixesColours) {
  const VolumeSample s = pbvo::cvgBlend(sample(0.25, red), sample(0.5, blue));
  EXPECT_DOUBLE_EQ(s.opacity, 0.75);
  EXPECT_DOUBLE_EQ(s.color.r, 0.25 / 0.75);
  EXPECT_DOUBLE_EQ(s.color.b, 0.5 / 0.75);
  EXPECT_EQ(s.color.g, 0.0);
  EXPECT_EQ(pbvo::cvgBlend(sample(0.75, red), sample(0.5, blue)).opacity, 1.0);  // min(1, O1 + O2)
  EXPECT_EQ(pbvo::cvgBlend(sample(0, red), sample(0, blue)).color, red);         // O1 + O2 = 0: C1
  const VolumeSample tie = pbvo::cvgBlend(sample(0.3, red), sample(0.3, blue));
  EXPECT_DOUBLE_EQ(tie.color.r, 0.5);
  EXPECT_DOUBLE_EQ(tie.color.b, 0.5);
}

TEST(CvgOperatorTable, EveryRowIsFoundByItsNameAndItsOperator) {
  for (const pbvo::CvgOperatorRule& row : pbvo::kCvgOperators) {
    EXPECT_EQ(pbvo::findCvgOperator(row.name), &row) << row.name;
    EXPECT_EQ(&pbvo::cvgOperatorRule(row.op), &row) << row.name;
    EXPECT_LE(row.minOperands, row.maxOperands) << row.name;
  }
  EXPECT_EQ(pbvo::findCvgOperator("unite"), nullptr);
  EXPECT_EQ(pbvo::cvgOperatorNames(),
            (std::vector<std::string>{"union", "intersection", "difference", "blend"}));
}

// The registry is the table: the same rows in the same order, each with a synopsis, and its
// message for an unknown name lists them and suggests the nearest.
TEST(CvgOperatorTable, TheRegistryHoldsTheTableAndNamesItsRows) {
  const auto& registry = pbvo::cvgOperators();
  ASSERT_EQ(registry.size(), pbvo::kCvgOperators.size());
  for (std::size_t i = 0; i < registry.size(); ++i) {
    EXPECT_EQ(registry.rows()[i].name, pbvo::kCvgOperators[i].name);
    EXPECT_EQ(registry.rows()[i].op, pbvo::kCvgOperators[i].op);
    EXPECT_FALSE(registry.rows()[i].synopsis.empty()) << registry.rows()[i].name;
  }
  EXPECT_EQ(registry.names(), pbvo::cvgOperatorNames());
  EXPECT_EQ(registry.unknownMessage("unite"),
            "unknown operator 'unite' (expected union, intersection, difference or blend); did "
            "you mean 'union'?");
  EXPECT_EQ(registry.unknownMessage("xor"),
            "unknown operator 'xor' (expected union, intersection, difference or blend)");
}

// What a node OP(o1, ..., on) is, as its row's absent rule and combine function define it:
// std::nullopt where the node is absent; operands[i] is std::nullopt where operand i is.
std::optional<VolumeSample> evaluateRow(const pbvo::CvgOperatorRule& row,
                                        const std::vector<std::optional<VolumeSample>>& operands) {
  std::optional<VolumeSample> s;
  for (std::size_t i = 0; i < operands.size(); ++i) {
    if (!operands[i]) {
      if (row.absent == pbvo::CvgAbsentRule::Empties ||
          (row.absent == pbvo::CvgAbsentRule::FirstDecides && i == 0))
        return std::nullopt;
      continue;
    }
    s = s ? row.combine(*s, *operands[i]) : *operands[i];
    if (row.stopsAtZero && s->opacity == 0.0) break;
  }
  return s;
}

// Every row on random operand boxes and positions (an operand is absent where its box does not
// contain the position): operands that are all absent or have O = 0 give O = 0 exactly when the
// row says it preserves "O = 0 outside every terminal", and wherever the node has O > 0 the
// position lies in the box the row's box rule gives.
TEST(CvgOperatorTable, EveryRowKeepsZeroOutsideTerminalsAndOpacityInsideItsBox) {
  pbvo::UniformRandom rnd(12);
  const auto vec = [&](double lo, double width) {
    return Vec3d{lo + width * rnd.next(), lo + width * rnd.next(), lo + width * rnd.next()};
  };
  for (const pbvo::CvgOperatorRule& row : pbvo::kCvgOperators) {
    bool zeroFromZeros = true;
    int visible = 0, outsideTheBox = 0;
    for (int trial = 0; trial < 40000; ++trial) {
      const bool zeroOperands = trial % 2 == 1;
      const std::size_t n =
          std::clamp<std::size_t>(2 + trial % 4, row.minOperands, row.maxOperands);
      const Vec3d p = vec(-0.5, 5);
      std::vector<pbvo::Box3d> boxes;
      std::vector<std::optional<VolumeSample>> operands;
      for (std::size_t i = 0; i < n; ++i) {
        const Vec3d lo = vec(0, 1.5);
        boxes.push_back({lo, lo + vec(1.5, 2)});
        const double o = zeroOperands || rnd.next() < 0.2 ? 0.0 : rnd.next();
        operands.push_back(
            boxes.back().contains(p)
                ? std::optional(sample(o, Rgbd{rnd.next(), rnd.next(), rnd.next()}, vec(-1, 2)))
                : std::nullopt);
      }
      const std::optional<VolumeSample> s = evaluateRow(row, operands);
      const double o = s ? s->opacity : 0.0;
      if (zeroOperands) {
        zeroFromZeros = zeroFromZeros && o == 0.0;
      } else if (o > 0.0) {
        ++visible;
        if (!row.box(boxes).contains(p)) ++outsideTheBox;
      }
    }
    EXPECT_GT(visible, 200) << row.name;
    EXPECT_EQ(outsideTheBox, 0) << row.name;
    EXPECT_EQ(zeroFromZeros, row.preservesZeroOutside) << row.name;
  }
}

TEST(Procedural, FieldsMatchTheirFormulas) {
  const auto sphere = pbvo::ProceduralField::sphere();
  EXPECT_EQ(sphere.value({0.5, 0.5, 0.5}), 1.0);
  EXPECT_DOUBLE_EQ(sphere.value({0.75, 0.5, 0.5}), 0.5);  // 1 - 2·0.25
  EXPECT_DOUBLE_EQ(sphere.value({0.6, 0.6, 0.5}), 1 - 2 * std::sqrt(0.02));
  EXPECT_EQ(sphere.value({1, 0.5, 0.5}), 0.0);
  EXPECT_EQ(sphere.value({0, 0, 0}), 0.0);  // max(0, ·)

  const auto cyl = pbvo::ProceduralField::cylinder();
  EXPECT_DOUBLE_EQ(cyl.value({0.5, 0.7, 0.0}), 0.6);  // independent of z
  EXPECT_DOUBLE_EQ(cyl.value({0.5, 0.7, 0.9}), 0.6);
  EXPECT_DOUBLE_EQ(cyl.value({0.8, 0.9, 0.3}), 0.0);  // 1 - 2·0.5 = 0

  const auto par = pbvo::ProceduralField::parabolic();
  EXPECT_DOUBLE_EQ(par.value({0.5, 0.5, 0.7}), 0.7);
  EXPECT_DOUBLE_EQ(par.value({0.6, 0.5, 0.7}), 0.7 - 4 * 0.01);
  EXPECT_EQ(par.value({0.9, 0.9, 0.2}), 0.0);
  EXPECT_EQ(par.value({0.5, 0.5, 1.0}), 1.0);

  const auto hyp = pbvo::ProceduralField::hyperbolic();
  EXPECT_EQ(hyp.value({0.5, 0.5, 0.5}), 1.0);
  EXPECT_DOUBLE_EQ(hyp.value({0.7, 0.5, 0.5}), 1 - 4 * 0.04);
  EXPECT_DOUBLE_EQ(hyp.value({0.7, 0.5, 0.8}), 1 - 4 * std::fabs(0.04 - 0.09));
  EXPECT_EQ(hyp.value({1, 1, 0.5}), 0.0);      // clamp01(1 - 4·0.5) = 0
  EXPECT_EQ(hyp.value({0.8, 0.5, 0.8}), 1.0);  // on the cone

  EXPECT_EQ(pbvo::ProceduralField::constant(0.37).value({0.1, 0.9, 0.4}), 0.37);
}

TEST(Procedural, RandomLatticeInterpolatesTheSeededValues) {
  pbvo::RandomFieldParams p;
  p.resolution = 4;
  p.seed = 9;
  const auto f = pbvo::ProceduralField::random(p);
  // Reproduce the lattice: values drawn in x-fastest order from the same generator.
  pbvo::UniformRandom rnd(9);
  std::vector<double> L(64);
  for (double& v : L)
    v = static_cast<float>(rnd.next());
  auto at = [&](int i, int j, int k) { return L[static_cast<std::size_t>((k * 4 + j) * 4 + i)]; };
  // Lattice points sit at x = i / (R - 1).
  EXPECT_DOUBLE_EQ(f.value({1.0 / 3, 2.0 / 3, 0}), at(1, 2, 0));
  EXPECT_DOUBLE_EQ(f.value({1, 1, 1}), at(3, 3, 3));
  // Halfway between two lattice points along x: their mean.
  EXPECT_NEAR(f.value({0.5 / 3, 0, 1.0 / 3}), 0.5 * (at(0, 0, 1) + at(1, 0, 1)), 1e-12);
  // fBm stays in [0, 1], is reproducible, and its gradient matches finite differences.
  p.octaves = 5;
  const auto g = pbvo::ProceduralField::random(p), g2 = pbvo::ProceduralField::random(p);
  pbvo::UniformRandom pos(1);
  for (int i = 0; i < 1000; ++i) {
    const Vec3d x{pos.next(), pos.next(), pos.next()};
    const double v = g.value(x);
    ASSERT_GE(v, 0.0);
    ASSERT_LE(v, 1.0);
    ASSERT_EQ(v, g2.value(x));
  }
  const Vec3d x{0.413, 0.271, 0.619};
  const pbvo::ValueGradient vg = g.valueGradient(x);
  for (int a = 0; a < 3; ++a) {
    Vec3d xp = x, xm = x;
    xp[a] += 1e-7;
    xm[a] -= 1e-7;
    EXPECT_NEAR(vg.gradient[a], (g.value(xp) - g.value(xm)) / 2e-7,
                1e-4 * std::max(1.0, std::fabs(vg.gradient[a])));
  }
  EXPECT_THROW(pbvo::ProceduralField::random({.resolution = 1}), pbvo::Error);
  EXPECT_THROW(pbvo::ProceduralField::random({.octaves = 0}), pbvo::Error);
}

TEST(Procedural, AnalyticGradients) {
  const std::vector<pbvo::ProceduralField> fields = {
      pbvo::ProceduralField::sphere(), pbvo::ProceduralField::cylinder(),
      pbvo::ProceduralField::parabolic(), pbvo::ProceduralField::hyperbolic()};
  pbvo::UniformRandom rnd(3);
  for (const auto& f : fields) {
    for (int i = 0; i < 500; ++i) {
      const Vec3d x{rnd.next(), rnd.next(), rnd.next()};
      const pbvo::ValueGradient vg = f.valueGradient(x);
      if (vg.value < 1e-3 || vg.value > 1 - 1e-3) continue;  // clamped: kinks
      for (int a = 0; a < 3; ++a) {
        Vec3d xp = x, xm = x;
        xp[a] += 1e-7;
        xm[a] -= 1e-7;
        EXPECT_NEAR(vg.gradient[a], (f.value(xp) - f.value(xm)) / 2e-7, 1e-5) << f.name();
      }
    }
  }
}

// maxOver, the bound behind value-range skipping, against a dense scan of the function (10^4
// values per interval, endpoints included, and both sides of the step at 60): never below, and
// no more than the scan's maximum, which by linearity is the supremum.
TEST(Transfer, MaxOverAnIntervalBoundsEveryValueInIt) {
  const pbvo::TransferFunction tf({{0, 0}, {35, 0}, {60, 1}, {60, 0.2}, {90, 0.2}, {100, 0}});
  for (const auto& [a, b] : std::vector<std::pair<double, double>>{{-10, 0},
                                                                   {0, 35},
                                                                   {0, 34.999},
                                                                   {35, 35},
                                                                   {30, 36},
                                                                   {59, 61},
                                                                   {61, 95},
                                                                   {95, 200},
                                                                   {100, 1e9},
                                                                   {-1e9, 1e9}}) {
    double scanned = 0;
    for (int i = 0; i <= 10000; ++i)
      scanned = std::max(scanned, tf(a + (b - a) * i / 10000.0));
    for (const auto& [s, o] : tf.points())  // both sides of the step at 60: its supremum is 1
      if (s >= a && s <= b) scanned = std::max(scanned, o);
    EXPECT_GE(tf.maxOver(a, b), scanned) << a << " " << b;
    EXPECT_LE(tf.maxOver(a, b), scanned + 1e-12) << a << " " << b;
  }
  EXPECT_EQ(tf.maxOver(0, 35), 0.0);  // exactly 0 where the function is: a cell that is skipped
  EXPECT_GT(tf.maxOver(0, 35.0001), 0.0);
}

TEST(Transfer, PiecewiseLinearAndClamped) {
  const pbvo::TransferFunction tf({{0, 0}, {60, 0}, {120, 1}});
  EXPECT_EQ(tf(-10), 0.0);  // below the first point
  EXPECT_EQ(tf(0), 0.0);
  EXPECT_EQ(tf(30), 0.0);
  EXPECT_DOUBLE_EQ(tf(90), 0.5);
  EXPECT_EQ(tf(120), 1.0);
  EXPECT_EQ(tf(500), 1.0);  // above the last point
  EXPECT_DOUBLE_EQ(tf.slope(90), 1.0 / 60);
  EXPECT_EQ(tf.slope(130), 0.0);
  // The example's translucent shell and solid core, with a near-step at 0.5..0.51.
  const pbvo::TransferFunction shell({{0, 0}, {0.01, 0.3}, {0.5, 0.3}, {0.51, 1}, {1, 1}});
  EXPECT_DOUBLE_EQ(shell(0.005), 0.15);
  EXPECT_DOUBLE_EQ(shell(0.25), 0.3);
  EXPECT_NEAR(shell(0.505), 0.65, 1e-12);
  EXPECT_EQ(shell(0.8), 1.0);
  // A true step: equal scalars, the value right of the step is the second.
  const pbvo::TransferFunction step({{0.5, 0}, {0.5, 1}});
  EXPECT_EQ(step(0.4999), 0.0);
  EXPECT_EQ(step(0.5), 1.0);
  EXPECT_EQ(pbvo::TransferFunction({{2, 0.4}})(-7), 0.4);  // one point: constant

  const pbvo::ColorTransferFunction ctf({{0, {1, 0, 0}}, {1, {0, 0, 1}}});
  EXPECT_EQ(ctf(-1), (Rgbd{1, 0, 0}));
  EXPECT_EQ(ctf(2), (Rgbd{0, 0, 1}));
  EXPECT_DOUBLE_EQ(ctf(0.25).r, 0.75);
  EXPECT_DOUBLE_EQ(ctf(0.25).b, 0.25);

  EXPECT_THROW(pbvo::TransferFunction({}), pbvo::Error);
  EXPECT_THROW(pbvo::TransferFunction({{1, 0}, {0, 1}}), pbvo::Error);  // decreasing s
  EXPECT_THROW(pbvo::TransferFunction({{0, 1.5}}), pbvo::Error);        // opacity > 1
  EXPECT_THROW(pbvo::ColorTransferFunction({{0, {0, -0.1, 0}}}), pbvo::Error);
}

TEST(Transform, ComposeInvertAndRefuseSingular) {
  const pbvo::Affine3 t = pbvo::Affine3::translation({1, 2, 3});
  const pbvo::Affine3 r = pbvo::Affine3::rotation({0, 0, 1}, 90);
  const pbvo::Affine3 s = pbvo::Affine3::scaling({2, 3, 4});
  const Vec3d p{1, 1, 1};
  const Vec3d q = (t * r * s).apply(p);  // scale, then rotate, then translate
  EXPECT_NEAR(q.x, 1 - 3, 1e-15);        // R(2, 3, 4) = (-3, 2, 4)
  EXPECT_NEAR(q.y, 2 + 2, 1e-15);
  EXPECT_NEAR(q.z, 3 + 4, 1e-15);
  const Vec3d back = (t * r * s).inverse().apply(q);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(back[a], p[a], 1e-14);
  EXPECT_NEAR(pbvo::Affine3::rotation({1, 1, 1}, 120).apply({1, 0, 0}).y, 1.0, 1e-15);  // x -> y
  EXPECT_NEAR((t * r * s).determinant(), 24.0, 1e-12);
  // Tiny and huge scales are fine; singular maps are refused.
  EXPECT_NO_THROW(pbvo::Affine3::scaling({1e-6, 1e-6, 1e-6}).inverse());
  EXPECT_NO_THROW(pbvo::Affine3::scaling({1e6, 1e6, 1e6}).inverse());
  const double singular[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {1, 1, 0, 0}, {0, 0, 0, 1}};
  EXPECT_THROW(pbvo::Affine3::fromMatrix(singular).inverse(), pbvo::Error);
  const double notAffine[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 1, 1}};
  EXPECT_THROW(pbvo::Affine3::fromMatrix(notAffine), pbvo::Error);
  EXPECT_THROW(pbvo::Affine3::scaling({1, 0, 1}), pbvo::Error);
  EXPECT_THROW(pbvo::Affine3::rotation({0, 0, 0}, 10), pbvo::Error);
  // Boxes map to the box enclosing the image.
  const pbvo::Box3d b = r.applyToBox({{0, 0, 0}, {1, 2, 3}});
  EXPECT_NEAR(b.lo.x, -2, 1e-15);
  EXPECT_NEAR(b.hi.y, 1, 1e-15);
  EXPECT_NEAR(b.hi.z, 3, 1e-15);
}

// World -> normalised -> data and back, through a transform, within 1e-12 (double).
TEST(Coordinates, RoundTripWorldNormalisedData) {
  const pbvo::Box3d world{{-0.09, 0.03, -0.06}, {0.06, 0.19, 0.06}};
  const pbvo::Box3d data{{0, 0, 0}, {180, 216, 180}};  // a 181 x 217 x 181 volume
  const pbvo::BoxMap toNormalised(world, pbvo::unitBox()), toData(pbvo::unitBox(), data);
  const pbvo::Affine3 xf = pbvo::Affine3::translation({0.2, -1, 3}) *
                           pbvo::Affine3::rotation({1, 2, 3}, 33) *
                           pbvo::Affine3::scaling({2, 0.5, 1.5});
  const pbvo::Affine3 inv = xf.inverse();
  pbvo::UniformRandom rnd(5);
  double worst = 0;
  for (int i = 0; i < 100000; ++i) {
    const Vec3d local{world.lo.x + rnd.next() * 0.15, world.lo.y + rnd.next() * 0.16,
                      world.lo.z + rnd.next() * 0.12};
    const Vec3d w = xf.apply(local);                   // node frame -> world
    const Vec3d n = toNormalised.apply(inv.apply(w));  // world -> normalised
    const Vec3d d = toData.apply(n);                   // normalised -> data
    const Vec3d w2 = xf.apply(toNormalised.applyInverse(toData.applyInverse(d)));
    for (int a = 0; a < 3; ++a) {
      ASSERT_GE(n[a], -1e-12);
      ASSERT_LE(n[a], 1 + 1e-12);
      worst = std::max(worst, std::fabs(w2[a] - w[a]));
    }
  }
  EXPECT_LT(worst, 1e-12);
  // Corners map onto corners; equal boxes map exactly (the default world box of a point set).
  EXPECT_EQ(toData.apply({1, 1, 1}), (Vec3d{180, 216, 180}));
  const pbvo::BoxMap same(world, world);
  EXPECT_EQ(same.apply({0.0123456789, 0.1, -0.02}), (Vec3d{0.0123456789, 0.1, -0.02}));
  EXPECT_THROW(pbvo::BoxMap(pbvo::Box3d{{0, 0, 0}, {1, 0, 1}}, pbvo::unitBox()), pbvo::Error);
}

}  // namespace
