// Eq.(1) and Eq.(2) of Chen 2005 at the limits the issue names, against the printed cases
// evaluated in long double, and the range guarantee on random inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "pbvo/field/blend.hpp"
#include "pbvo/core/error.hpp"

namespace {

using LD = long double;
using pbvo::BlendSums;

// Eq.(2) exactly as printed, in long double.
LD eq2Printed(LD w, LD s, LD eta) {
  if (w > 1) return s / w;
  if (w == 1) return s;
  if (w > 0) return s / std::pow(w, 1 - eta);
  return 0;
}

BlendSums sums(double w, double average, double vmin, double vmax) {
  BlendSums s;
  s.w = w;
  s.wv = w * average;
  s.vmin = vmin;
  s.vmax = vmax;
  return s;
}

TEST(Blend, Eq2AtLimits) {
  const double tiny38 = 1e-38, tiny300 = 1e-300;
  const double below = std::nextafter(1.0, 0.0), above = std::nextafter(1.0, 2.0);
  for (const double eta : {0.0, 0.5, 1.0}) {
    for (const double w : {0.0, tiny38, tiny300, 0.25, below, 1.0, above, 3.0, 1e6, 1e300}) {
      SCOPED_TRACE("eta=" + std::to_string(eta) + " w=" + std::to_string(w));
      const double avg = 0.7;
      const BlendSums s = sums(w, avg, 0.2, 0.9);
      const double v = pbvo::blendEq2(s, eta);
      const LD ref = eq2Printed(w, static_cast<LD>(s.wv), eta);
      ASSERT_TRUE(std::isfinite(v));
      if (ref == 0)
        EXPECT_EQ(v, 0.0);
      else
        EXPECT_NEAR(v / static_cast<double>(ref), 1.0, 1e-14);
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, 0.9);
    }
  }
}

TEST(Blend, Eq2ContinuousAcrossOne) {
  for (const double eta : {0.0, 0.5, 1.0}) {
    const double below = std::nextafter(1.0, 0.0), above = std::nextafter(1.0, 2.0);
    const double v0 = pbvo::blendEq2(sums(below, 0.4, 0.1, 0.8), eta);
    const double v1 = pbvo::blendEq2(sums(1.0, 0.4, 0.1, 0.8), eta);
    const double v2 = pbvo::blendEq2(sums(above, 0.4, 0.1, 0.8), eta);
    EXPECT_EQ(v1, 0.4);  // w_sum = 1: V = S exactly
    EXPECT_NEAR(v0, v1, 1e-15);
    EXPECT_NEAR(v2, v1, 1e-15);
  }
}

// A real accumulation: 10^6 overlapping contributions (w_sum >> 1) give the weighted mean.
TEST(Blend, ManyOverlappingPoints) {
  BlendSums s;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> wd(0.0, 1.0), vd(0.2, 0.9);
  LD sw = 0, swv = 0;
  for (int i = 0; i < 1000000; ++i) {
    const double w = wd(rng), v = vd(rng);
    s.add(w, v);
    sw += w;
    swv += static_cast<LD>(w) * v;
  }
  for (const double eta : {0.0, 0.5, 1.0}) {
    const double v = pbvo::blendEq2(s, eta);
    EXPECT_NEAR(v, static_cast<double>(swv / sw), 1e-9);
    EXPECT_GE(v, s.vmin);
    EXPECT_LE(v, s.vmax);
  }
}

// Eq.(2) lies in [min(0, v_i), max(0, v_i)] over the contributing points, and within the
// paper's [min(0, v_i), max(v_i)] whenever some v_i >= 0 (see blend.hpp).
TEST(Blend, RangeOnRandomInputs) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> wd(0.0, 1.0), vd(-2.0, 2.0), ed(0.0, 1.0);
  std::uniform_int_distribution<int> nd(1, 12), scale(-300, 2);
  for (int trial = 0; trial < 100000; ++trial) {
    BlendSums s;
    const int n = nd(rng);
    const double sc = std::pow(10.0, scale(rng));
    const bool allPositive = trial % 3 == 0, allNegative = trial % 3 == 1;
    for (int i = 0; i < n; ++i) {
      double v = vd(rng);
      if (allPositive) v = std::fabs(v);
      if (allNegative) v = -std::fabs(v) - 1e-3;
      s.add(wd(rng) * sc, v);
    }
    const double eta = trial % 4 == 0 ? 0.0 : (trial % 4 == 1 ? 1.0 : ed(rng));
    const double v = pbvo::blendEq2(s, eta);
    ASSERT_TRUE(std::isfinite(v));
    if (s.w == 0) {
      ASSERT_EQ(v, 0.0);
      continue;
    }
    ASSERT_GE(v, std::min(0.0, s.vmin)) << trial;
    ASSERT_LE(v, std::max(0.0, s.vmax)) << trial;
    if (s.vmax >= 0) {
      ASSERT_LE(v, s.vmax) << trial;
    }
    if (s.w >= 1) {
      ASSERT_GE(v, s.vmin);
    }
  }
}

TEST(Blend, Eq1IsThePlainSum) {
  BlendSums s;
  s.add(0.75, 0.8);
  s.add(0.75, 0.6);
  EXPECT_DOUBLE_EQ(pbvo::Blend::sum().value(s), 0.75 * 0.8 + 0.75 * 0.6);  // may exceed max v_i
  EXPECT_GT(pbvo::Blend::sum().value(s), 0.8);
  EXPECT_DOUBLE_EQ(pbvo::Blend::normalized(1.0).value(s), (0.75 * 0.8 + 0.75 * 0.6) / 1.5);
}

TEST(Blend, EtaValidated) {
  for (const double bad : {-0.1, 1.1, std::numeric_limits<double>::quiet_NaN()}) {
    try {
      pbvo::Blend::normalized(bad);
      ADD_FAILURE() << bad;
    } catch (const pbvo::Error& e) {
      EXPECT_NE(std::string(e.what()).find("eta must be in [0, 1]"), std::string::npos);
    }
  }
}

// The gradient formula of each branch against a central difference of blendEq2 along a line
// w(t) = w0 + t·a, S(t) = S0 + t·b (so ∇w = a, ∇S = b in one dimension).
TEST(Blend, GradientMatchesDifferenceQuotients) {
  for (const double eta : {0.0, 0.3, 0.5, 1.0}) {
    for (const double w0 : {1e-3, 0.2, 0.7, 1.5, 40.0}) {
      const double a = 0.37 * w0, b = -0.21 * w0;
      auto at = [&](double t) {
        BlendSums s;
        s.w = w0 + t * a;
        s.wv = 0.5 * w0 + t * b;
        s.vmin = -10;
        s.vmax = 10;
        return s;
      };
      pbvo::BlendGradients g;
      g.w = {a, 0, 0};
      g.wv = {b, 0, 0};
      const pbvo::ValueGradient vg = pbvo::blendEq2Gradient(at(0), g, eta);
      const double h = 1e-7;
      const double fd = (pbvo::blendEq2(at(h), eta) - pbvo::blendEq2(at(-h), eta)) / (2 * h);
      EXPECT_DOUBLE_EQ(vg.value, pbvo::blendEq2(at(0), eta));
      EXPECT_NEAR(vg.gradient.x, fd, 1e-6 * std::max(1.0, std::fabs(fd))) << eta << " " << w0;
    }
  }
}

}  // namespace
