// Kernels against the closed forms of Chen 2005 section 3.2 (evaluated independently in long
// double from the formulas as printed), derivatives against hand-derived closed forms and
// central differences, parameter validation, and the [0, 1] / no-NaN guarantees.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "pbvo/core/error.hpp"
#include "pbvo/core/generators.hpp"
#include "pbvo/field/kernel.hpp"
#include "pbvo/field/line_integral.hpp"

namespace {

using LD = long double;
using pbvo::Kernel;

// ≥ 20 values of u, including those the issue names: 0, 1/3, 1 - 2^-24, 1 - 2^-52, 1, 1.5.
std::vector<double> sampleU() {
  std::vector<double> u = {0.0,           1e-300,
                           1e-8,          0.01,
                           0.05,          0.1,
                           0.2,           0.25,
                           0.3,           std::nextafter(1.0 / 3.0, 0.0),
                           1.0 / 3.0,     std::nextafter(1.0 / 3.0, 1.0),
                           0.4,           0.5,
                           0.6,           2.0 / 3.0,
                           0.75,          0.8,
                           0.9,           0.95,
                           0.99,          0.999,
                           1.0 - 0x1p-24, 1.0 - 0x1p-40,
                           1.0 - 0x1p-52, 1.0 - 0x1p-53,
                           1.0,           1.0 + 0x1p-52,
                           1.5,           2.0,
                           1e300,         std::numeric_limits<double>::infinity()};
  return u;
}

struct Reference {
  LD value, derivative;
};

// The printed formulas, in long double, inside the support (u < 1).
Reference blinnRef(LD u, LD beta) {
  const LD w = std::exp(-beta * u * u);
  return {w, -2 * beta * u * w};
}
Reference nishimuraRef(LD u) {
  // ‖q - p‖ < r/3 in the paper: u < 1/3 exactly (compare 3u < 1 in long double).
  if (3 * u < 1) return {1 - 3 * u * u, -6 * u};
  return {3 * (1 - u) * (1 - u) / 2, -3 * (1 - u)};
}
Reference wyvillRef(LD u) {
  const LD u2 = u * u, u4 = u2 * u2, u6 = u4 * u2;
  return {1 - (4 * u6 - 17 * u4 + 22 * u2) / 9, -(24 * u4 * u - 68 * u2 * u + 44 * u) / 9};
}
// [SK97] as printed, with a real distance d and radius r: (d² - r²)⁴ / r⁸.
Reference sk97Ref(LD u) {
  const LD r = 0.37L, d = u * r, r8 = std::pow(r, 8);
  const LD t = d * d - r * r;
  // d/du = d/dd · r = 4 (d² - r²)³ · 2d / r⁸ · r
  return {t * t * t * t / r8, 8 * t * t * t * d * r / r8};
}
Reference chenRef(LD u, LD a1, LD a2) {
  const LD s = 1 + u * u;
  const LD base = 1 - 2 * std::pow(u, 2 * a1) / s;
  // d/du [2u^(2α1) / (1 + u²)] by the quotient rule, not simplified
  const LD dq = (4 * a1 * std::pow(u, 2 * a1 - 1) * s - 2 * std::pow(u, 2 * a1) * 2 * u) / (s * s);
  const LD w = a2 == 0 ? 1 : std::pow(base, a2);
  const LD dw = a2 == 0 ? 0 : a2 * std::pow(base, a2 - 1) * -dq;
  return {w, dw};
}
Reference wendlandRef(LD u) {
  const LD t = 1 - u;
  return {t * t * t * t * (4 * u + 1), -4 * t * t * t * (4 * u + 1) + 4 * t * t * t * t};
}

// The SPH kernels as the literature prints them, in q = r/h with support κh (Monaghan's M4, M5,
// M6 with κ = 2, 2.5, 3; Dehnen & Aly's Wendland functions in r/H), normalised here to 1 at 0
// and written in u = r/H through q = κu, dq/du = κ.
Reference splineRef(LD u, LD kappa, const std::vector<std::pair<LD, LD>>& terms, int power) {
  LD w = 0, dw = 0, w0 = 0;
  for (const auto& [edge, coeff] : terms) {  // Σ coeff (edge - q)^power over edge - q > 0
    const LD q = kappa * u;
    if (edge - q > 0) {
      w += coeff * std::pow(edge - q, power);
      dw -= coeff * power * std::pow(edge - q, power - 1) * kappa;
    }
    w0 += coeff * std::pow(edge, power);
  }
  return {w / w0, dw / w0};
}
Reference m4Ref(LD u) { return splineRef(u, 2, {{2, 0.25L}, {1, -1}}, 3); }
Reference m5Ref(LD u) { return splineRef(u, 2.5L, {{2.5L, 1}, {1.5L, -5}, {0.5L, 10}}, 4); }
Reference m6Ref(LD u) { return splineRef(u, 3, {{3, 1}, {2, -6}, {1, 15}}, 5); }
Reference wendlandC4Ref(LD u) {
  const LD t = 1 - u, p = 1 + 6 * u + 35 * u * u / 3;
  return {std::pow(t, 6) * p, -6 * std::pow(t, 5) * p + std::pow(t, 6) * (6 + 70 * u / 3)};
}
Reference wendlandC6Ref(LD u) {
  const LD t = 1 - u, p = 1 + 8 * u + 25 * u * u + 32 * u * u * u;
  return {std::pow(t, 8) * p, -8 * std::pow(t, 7) * p + std::pow(t, 8) * (8 + 50 * u + 96 * u * u)};
}

struct Case {
  const char* name;
  Kernel kernel;
  std::function<Reference(LD)> reference;
};

std::vector<Case> cases() {
  std::vector<Case> c;
  for (double beta : {0.5, 2.0, 6.0, 100.0})
    c.push_back(
        {"blinn", Kernel(pbvo::BlinnKernel(beta)), [beta](LD u) { return blinnRef(u, beta); }});
  c.push_back({"nishimura", Kernel(pbvo::NishimuraKernel()), nishimuraRef});
  c.push_back({"wyvill", Kernel(pbvo::WyvillKernel()), wyvillRef});
  c.push_back({"sk97", Kernel(pbvo::SK97Kernel()), sk97Ref});
  c.push_back({"wendland", Kernel(pbvo::WendlandKernel()), wendlandRef});
  c.push_back({"m4", Kernel(pbvo::M4Kernel()), m4Ref});
  c.push_back({"m5", Kernel(pbvo::M5Kernel()), m5Ref});
  c.push_back({"m6", Kernel(pbvo::M6Kernel()), m6Ref});
  c.push_back({"wendland-c4", Kernel(pbvo::WendlandC4Kernel()), wendlandC4Ref});
  c.push_back({"wendland-c6", Kernel(pbvo::WendlandC6Kernel()), wendlandC6Ref});
  for (auto [a1, a2] : std::vector<std::pair<double, double>>{{1.2, 3},
                                                              {1, 20},
                                                              {0.5, 1},
                                                              {0.5, 0.5},
                                                              {0.75, 0},
                                                              {2, 2.5},
                                                              {1.5, 1},
                                                              {5, 1000},
                                                              {0.6, 7.25}})
    c.push_back({"chen", Kernel(pbvo::ChenKernel(a1, a2)),
                 [a1 = a1, a2 = a2](LD u) { return chenRef(u, a1, a2); }});
  return c;
}

TEST(Kernels, MatchPrintedClosedFormsAndDerivatives) {
  for (const Case& c : cases()) {
    for (const double u : sampleU()) {
      SCOPED_TRACE(c.kernel.spec() + " u=" + std::to_string(u));
      const pbvo::KernelSample s = c.kernel.sample(u);
      EXPECT_EQ(s.value, c.kernel.value(u)) << "sample() and value() disagree";
      if (!(u < 1.0)) {
        EXPECT_EQ(s.value, 0.0);
        EXPECT_EQ(s.derivative, 0.0);
        continue;
      }
      const Reference ref = c.reference(u);
      EXPECT_GE(s.value, 0.0);
      EXPECT_LE(s.value, 1.0);
      EXPECT_TRUE(std::isfinite(s.derivative));
      // Within 1e-6 of the boundary the printed ωC cancels even in long double (its base is
      // ~(1-u)² for α1 = 0.5); RelativeAccuracyNearTheBoundary covers that range instead.
      if (c.kernel.type() == pbvo::KernelType::Chen && u > 1 - 1e-6) continue;
      // Absolute tolerance: the printed forms subtract terms of size ~1, so 1e-14 is what they
      // can resolve; the derivative of ωC with α1 = 0.5 is -2α2 at 0 and steep for α2 = 1000.
      // ωC^α2 amplifies the base's rounding α2-fold.
      const double vtol =
          1e-14 *
          (c.kernel.type() == pbvo::KernelType::Chen
               ? std::max(1.0, c.kernel.visit([](const auto& k) {
                   if constexpr (std::is_same_v<std::decay_t<decltype(k)>, pbvo::ChenKernel>)
                     return k.alpha2();
                   return 1.0;
                 }))
               : 1.0);
      EXPECT_NEAR(s.value, static_cast<double>(ref.value), vtol);
      if (u > 0.999) continue;  // the printed derivative is ill-conditioned there, see above
      const double dtol = 1e-12 * std::max<LD>(1, std::fabs(ref.derivative));
      EXPECT_NEAR(s.derivative, static_cast<double>(ref.derivative), dtol);
    }
  }
}

TEST(Kernels, DerivativesMatchCentralDifferences) {
  for (const Case& c : cases()) {
    for (double u = 0.013; u < 0.99; u += 0.0371) {
      SCOPED_TRACE(c.kernel.spec() + " u=" + std::to_string(u));
      if (std::fabs(u - 1.0 / 3.0) < 1e-3) continue;  // ωN's second derivative jumps there
      const double h = 1e-6;
      const double fd = (c.kernel.value(u + h) - c.kernel.value(u - h)) / (2 * h);
      const double d = c.kernel.sample(u).derivative;
      EXPECT_NEAR(d, fd, 1e-6 * std::max(1.0, std::fabs(d)));
    }
  }
}

TEST(Kernels, ExactlyZeroAtAndBeyondSupportAndForNaN) {
  for (const Case& c : cases()) {
    for (const double u : {1.0, 1.0 + 1e-16, 1.5, 1e10, std::numeric_limits<double>::infinity(),
                           std::numeric_limits<double>::quiet_NaN()}) {
      EXPECT_EQ(c.kernel.value(u), 0.0) << c.kernel.spec();
      EXPECT_EQ(c.kernel.sample(u).derivative, 0.0) << c.kernel.spec();
    }
    EXPECT_EQ(c.kernel.value(0.0), 1.0) << c.kernel.spec();
  }
}

// The factored forms are exact rewrites of the printed ones: agree in long double at moderate u,
// then serve as accurate references where the printed forms cancel catastrophically (u -> 1).
TEST(Kernels, RelativeAccuracyNearTheBoundary) {
  auto wyvillFactored = [](LD u) {
    const LD t = (1 - u) * (1 + u);  // exact factors in long double for double u
    return t * t * (9 - 4 * u * u) / 9;
  };
  auto chenBaseHalf = [](LD u) { return (1 - u) * (1 - u) / (1 + u * u); };  // α1 = 0.5
  for (LD u = 0.05L; u < 0.9L; u += 0.05L) {
    EXPECT_NEAR(static_cast<double>(wyvillFactored(u)), static_cast<double>(wyvillRef(u).value),
                1e-17);
    EXPECT_NEAR(static_cast<double>(chenBaseHalf(u)), static_cast<double>(1 - 2 * u / (1 + u * u)),
                1e-17);
  }
  const pbvo::WyvillKernel w;
  const pbvo::ChenKernel c(0.5, 1.0);
  const pbvo::ChenKernel c25(0.5, 2.5);
  for (int k = 1; k <= 53; ++k) {
    const double u = 1.0 - std::ldexp(1.0, -k);
    SCOPED_TRACE("u = 1 - 2^-" + std::to_string(k));
    const double wv = w.value(u);
    EXPECT_GT(wv, 0.0);
    EXPECT_NEAR(wv / static_cast<double>(wyvillFactored(u)), 1.0, 1e-14);
    const double cv = c.value(u);
    EXPECT_GT(cv, 0.0) << "ωC(α1 = 0.5) must stay positive inside the support";
    EXPECT_NEAR(cv / static_cast<double>(chenBaseHalf(u)), 1.0, 1e-14);
    const double cv25 = c25.value(u);
    EXPECT_TRUE(std::isfinite(cv25));
    EXPECT_GE(cv25, 0.0);
    EXPECT_TRUE(std::isfinite(c25.sample(u).derivative));
  }
}

// ωC base for non-integer 2α1 uses expm1/log; it must stay in [0, 1] and monotone near 1.
TEST(Kernels, ChenNonIntegerExponentNearBoundary) {
  for (const double a1 : {0.5000001, 0.6, 1.2, 3.3, 50.0}) {
    const pbvo::ChenKernel k(a1, 2.5);
    double previous = 1.0;
    for (int j = 1; j <= 53; ++j) {
      const double u = 1.0 - std::ldexp(1.0, -j);
      const double b = k.base(u);
      ASSERT_GE(b, 0.0);
      ASSERT_LE(b, 1.0);
      const LD ref = 1 - 2 * std::pow(static_cast<LD>(u), 2 * static_cast<LD>(a1)) /
                             (1 + static_cast<LD>(u) * u);
      EXPECT_NEAR(b, static_cast<double>(ref), 1e-17 + 1e-12 * static_cast<double>(ref));
      EXPECT_LE(b, previous);  // non-increasing towards the boundary
      previous = b;
      EXPECT_TRUE(std::isfinite(k.value(u)));
      EXPECT_TRUE(std::isfinite(k.sample(u).derivative));
    }
  }
}

TEST(Kernels, ValueInUnitIntervalOnDenseGrid) {
  for (const Case& c : cases()) {
    for (int i = 0; i <= 100000; ++i) {
      const double u = i / 100000.0;
      const double v = c.kernel.value(u);
      ASSERT_TRUE(v >= 0.0 && v <= 1.0) << c.kernel.spec() << " u=" << u << " v=" << v;
    }
  }
}

TEST(Kernels, ChenIntegerFastPathsAgreeWithPow) {
  // α2 = 3 (integer) and 3 + 1e-12 (pow path) must give almost the same curve; likewise 2α1 = 2.
  const pbvo::ChenKernel fast(1.0, 3.0), slow(1.0 + 1e-13, 3.0 + 1e-12);
  for (double u = 0; u < 1; u += 0.01)
    EXPECT_NEAR(fast.value(u), slow.value(u), 1e-11);
}

TEST(Kernels, InvalidParametersAreRejectedWithTheirName) {
  auto expectError = [](auto make, const std::string& needle) {
    try {
      make();
      ADD_FAILURE() << "no error for " << needle;
    } catch (const pbvo::Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  expectError([] { pbvo::BlinnKernel k(0.0); }, "beta must be a finite number > 0");
  expectError([] { pbvo::BlinnKernel k(-1.0); }, "beta");
  expectError([&] { pbvo::BlinnKernel k(nan); }, "beta");
  expectError([&] { pbvo::BlinnKernel k(inf); }, "beta");
  expectError([] { pbvo::ChenKernel k(0.49, 3); }, "alpha1 must be a finite number >= 0.5");
  expectError([&] { pbvo::ChenKernel k(nan, 3); }, "alpha1");
  expectError([] { pbvo::ChenKernel k(1.2, -0.1); }, "alpha2 must be a finite number >= 0");
  expectError([&] { pbvo::ChenKernel k(1.2, inf); }, "alpha2");
  expectError([] { Kernel::parse("gauss"); }, "unknown name");
  expectError([] { Kernel::parse("chen:alpha=1"); }, "unknown parameter(s) alpha");
  expectError([] { Kernel::parse("blinn:beta=abc"); }, "'beta' must be a finite number");
  expectError([] { Kernel::parse("wyvill:beta=2"); }, "unknown parameter(s) beta");
  expectError([] { Kernel::parse("chen:alpha1=1,alpha1=2"); }, "given twice");
}

TEST(Kernels, SpecRoundTrips) {
  for (const char* spec : {"blinn:beta=2", "nishimura", "wyvill", "sk97",
                           "chen:alpha1=1.2,alpha2=3", "wendland", "chen:alpha1=0.5,alpha2=0.1",
                           "m4", "m5", "m6", "wendland-c4", "wendland-c6"}) {
    const Kernel k = Kernel::parse(spec);
    EXPECT_EQ(k.spec(), spec);
    EXPECT_EQ(Kernel::parse(k.spec()).spec(), spec);
  }
  EXPECT_EQ(Kernel::parse("chen").spec(), "chen:alpha1=1.2,alpha2=3");
  EXPECT_EQ(Kernel::parse("blinn").spec(), "blinn:beta=2");
}

}  // namespace

namespace {

// The SPH kernels' constants against quadrature: σ 4π ∫₀¹ ω(u) u² du = 1 (W has unit integral)
// and γ = H / (2 σ_r) with σ_r² = ∫ W x² d³x the kernel's variance per axis, as Dehnen & Aly and
// SWIFT define it (SWIFT prints γ to 7 digits). Gauss-Legendre on panels split where the
// M-splines' pieces meet, in long double: exact for these piecewise polynomials up to rounding.
TEST(Kernels, SphNormalisationsAndGammasMatchQuadrature) {
  const LD nodes[] = {-0.9491079123427585245L, -0.7415311855993944399L, -0.4058451513773971669L, 0,
                      0.4058451513773971669L,  0.7415311855993944399L,  0.9491079123427585245L};
  const LD weights[] = {0.1294849661688696933L, 0.2797053914892766679L, 0.3818300505051189449L,
                        0.4179591836734693878L, 0.3818300505051189449L, 0.2797053914892766679L,
                        0.1294849661688696933L};
  int checked = 0;
  for (const pbvo::KernelRow& row : pbvo::kernels()) {
    if (!row.sph) continue;
    const Kernel k = Kernel::parse(row.name);
    ASSERT_EQ(k.sph(), &*row.sph) << row.name;
    LD mass = 0, second = 0;
    constexpr int kPanels = 60;  // edges at multiples of 1/60: 1/5, 1/3, 1/2, 3/5, 2/3 among them
    for (int p = 0; p < kPanels; ++p) {
      const LD a = LD(p) / kPanels, h = LD(1) / kPanels;
      for (int j = 0; j < 7; ++j) {
        const LD u = a + h * (nodes[j] + 1) / 2;
        const LD w = weights[j] * h / 2 * k.value(static_cast<double>(u));
        mass += w * u * u;
        second += w * u * u * u * u;
      }
    }
    const LD pi = 3.141592653589793238462643383279503L;
    const LD sigma = 1 / (4 * pi * mass);
    EXPECT_NEAR(row.sph->sigma / static_cast<double>(sigma), 1.0, 1e-13) << row.name;
    const LD variance = sigma * 4 * pi * second / 3;  // ∫ W x² d³x = ⟨r²⟩ / 3
    EXPECT_NEAR(row.sph->gamma, static_cast<double>(1 / (2 * std::sqrt(variance))), 1e-6)
        << row.name;
    ++checked;
  }
  EXPECT_EQ(checked, 6);  // m4, m5, m6 and Wendland C2, C4, C6
  for (const char* other : {"chen", "blinn", "nishimura", "wyvill", "sk97", "m4:table=512"})
    EXPECT_EQ(Kernel::parse(other).sph(), nullptr) << other;
}

TEST(Kernels, SupportConventionsScaleTheStoredSmoothingLength) {
  const Kernel m4 = Kernel::parse("m4");
  EXPECT_EQ(pbvo::supportScale("h", m4), 1.0);
  EXPECT_EQ(pbvo::supportScale("auto", m4), 1.0);  // unless the file says (setSupport)
  EXPECT_EQ(pbvo::supportScale("2h", m4), 2.0);
  EXPECT_EQ(pbvo::supportScale("gamma", m4), 1.825742);
  EXPECT_EQ(pbvo::supportScale("gamma", Kernel::parse("wendland-c6")), 2.449490);
  EXPECT_EQ(pbvo::supportScale("2.5", m4), 2.5);
  for (const char* bad : {"H", "0", "-1", "nan", "inf", "3h", ""})
    EXPECT_THROW(pbvo::supportScale(bad, m4), pbvo::Error) << bad;
  try {
    pbvo::supportScale("gamma", Kernel::parse("chen"));
    ADD_FAILURE() << "gamma of chen";
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("has no SPH gamma"), std::string::npos) << e.what();
  }
}

// ωW'' and ωWendland'' in closed form, to state the interpolation bound h² max|ω''| / 8.
double maxSecondDerivativeWendland() {
  return 20.0;
}  // 20 (1-u)² (4u-1), largest at u = 0

// The line integral through a kernel's ball: the adaptive quadrature against closed forms and
// a fixed composite rule, and the projection tables against the quadrature (their stated bound).
TEST(Kernels, LineIntegralTablesMatchQuadrature) {
  using pbvo::KernelLineTable;
  using pbvo::kernelChordIntegral;
  // Wendland C2 through the centre: ω(u) = 1 − 10u² + 20u³ − 15u⁴ + 4u⁵ integrates in closed form.
  const Kernel c2 = Kernel::parse("wendland"), m4 = Kernel::parse("m4");
  const auto c2Antiderivative = [](double s) {
    return s - 10 * s * s * s / 3 + 5 * std::pow(s, 4) - 3 * std::pow(s, 5) + 2 * std::pow(s, 6) / 3;
  };
  for (const double s : {0.1, 0.37, 0.5, 0.99, 1.0})
    EXPECT_NEAR(kernelChordIntegral(c2, 0, 0, s), c2Antiderivative(s), 1e-14) << s;
  EXPECT_NEAR(kernelChordIntegral(c2, 0, -1, 1), 2.0 / 3, 1e-14);
  // M4 through the centre: 2 ∫ 2(1 − u)³ − (1 − 2u)³₊ du = 2 (1/2 − 1/8).
  EXPECT_NEAR(kernelChordIntegral(m4, 0, -1, 1), 0.75, 1e-14);
  EXPECT_EQ(kernelChordIntegral(m4, 1.0, -1, 1), 0.0);
  EXPECT_EQ(kernelChordIntegral(m4, 0.3, 0.5, 0.5), 0.0);
  // Off the centre: a fixed 7-point Gauss–Legendre rule on 20000 panels of the chord.
  const double nodes[] = {-0.9491079123427585, -0.7415311855993945, -0.4058451513773972, 0,
                          0.4058451513773972,  0.7415311855993945,  0.9491079123427585};
  const double weights[] = {0.1294849661688697, 0.2797053914892767, 0.3818300505051189,
                            0.4179591836734694, 0.3818300505051189, 0.2797053914892767,
                            0.1294849661688697};
  const auto composite = [&](const Kernel& k, double b, double s0, double s1) {
    constexpr int kPanels = 20000;
    double sum = 0;
    for (int p = 0; p < kPanels; ++p) {
      const double a = s0 + (s1 - s0) * p / kPanels, h = (s1 - s0) / kPanels;
      for (int j = 0; j < 7; ++j) {
        const double s = a + h * (nodes[j] + 1) / 2;
        sum += weights[j] * h / 2 * k.value(std::sqrt(b * b + s * s));
      }
    }
    return sum;
  };
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0, 1);
  for (const char* name : {"m4", "m5", "m6", "wendland", "wendland-c4", "wendland-c6"}) {
    const Kernel k = Kernel::parse(name);
    const KernelLineTable table(k);
    for (int i = 0; i < 4; ++i) {
      const double b = unit(rng), end = std::sqrt(1 - b * b);
      EXPECT_NEAR(kernelChordIntegral(k, b, -1, 1), composite(k, b, -end, end), 1e-12)
          << name << " b " << b;
    }
    // ∫ W d³x = 1 seen from the side: 2π σ ∫ F(b) b db = 1.
    double mass = 0;
    constexpr int kPanels = 2000;
    for (int p = 0; p < kPanels; ++p)
      for (int j = 0; j < 7; ++j) {
        const double b = (p + (nodes[j] + 1) / 2) / kPanels;
        mass += weights[j] / 2 / kPanels * table.full(b) * b;
      }
    EXPECT_NEAR(2 * 3.141592653589793 * k.sph()->sigma * mass, 1.0, 1e-8) << name;
    // The tables against the quadrature, relative to F(0).
    const double f0 = kernelChordIntegral(k, 0, -1, 1);
    double fullError = 0, partialError = 0;
    for (int i = 0; i < 20000; ++i) {
      const double b = unit(rng);
      fullError = std::max(fullError, std::fabs(table.full(b) - kernelChordIntegral(k, b, -1, 1)));
      if (i % 10 == 0) {
        double s0 = 2 * unit(rng) - 1, s1 = 2 * unit(rng) - 1;
        if (s0 > s1) std::swap(s0, s1);
        partialError = std::max(
            partialError, std::fabs(table.partial(b, s0, s1) - kernelChordIntegral(k, b, s0, s1)));
      }
    }
    std::printf("%-12s F table max error %.2e, partial table %.2e (relative to F(0) = %.6f)\n",
                name, fullError / f0, partialError / f0, f0);
    EXPECT_LT(fullError / f0, 2e-8) << name;
    EXPECT_LT(partialError / f0, 1e-8) << name;
    EXPECT_EQ(table.full(1.0), 0.0);
    EXPECT_NEAR(table.partial(0.2, -1, 1), table.full(0.2), 2e-8 * f0) << name;
  }
}

TEST(TabulatedKernel, ErrorWithinTheInterpolationBoundAndReportedMaximum) {
  const Kernel exact(pbvo::WendlandKernel{});
  pbvo::UniformRandom rnd(7);
  double previous = 1;
  for (std::size_t n : {256u, 1024u, 4096u, 65536u}) {
    const pbvo::TabulatedKernel table(exact, n);
    const double h = 1.0 / static_cast<double>(n - 1);
    const double bound = h * h * maxSecondDerivativeWendland() / 8;
    EXPECT_LE(table.maxError(), bound * (1 + 1e-9) + 1e-16) << n;
    double worst = 0;
    for (int i = 0; i < 200000; ++i) {
      const double u = rnd.next();
      const double e = std::abs(table.value(u) - exact.value(u));
      worst = std::max(worst, e);
      const pbvo::KernelSample s = table.sample(u);
      ASSERT_EQ(s.value, table.value(u));
      ASSERT_GE(s.value, 0.0);
      ASSERT_LE(s.value, 1.0);
    }
    EXPECT_LE(worst, bound * (1 + 1e-9) + 1e-16) << n;
    // The reported maximum is attained to within a few percent by random probing.
    EXPECT_GE(worst, 0.5 * table.maxError()) << n;
    // Quadratic convergence: ×4 the entries gives about 1/16 of the error.
    EXPECT_LT(table.maxError(), previous / 8) << n;
    previous = table.maxError();
    EXPECT_EQ(table.value(1.0), 0.0);
    EXPECT_EQ(table.value(std::nan("")), 0.0);
    EXPECT_EQ(table.value(0.0), 1.0);
  }
}

TEST(TabulatedKernel, KeepsBlinnsJumpAndChensSteepBoundary) {
  const Kernel blinn = Kernel::parse("blinn:beta=2,table=1024");
  EXPECT_NEAR(blinn.value(std::nextafter(1.0, 0.0)), std::exp(-2.0), 1e-12);
  EXPECT_EQ(blinn.value(1.0), 0.0);
  const Kernel chen = Kernel::parse("chen:alpha1=5,alpha2=20,table=65536");
  const Kernel chenExact = Kernel::parse("chen:alpha1=5,alpha2=20");
  for (double u = 0; u < 1; u += 1.0 / 4099) {
    const double v = chen.value(u);
    ASSERT_TRUE(v >= 0 && v <= 1) << u;
    ASSERT_NEAR(v, chenExact.value(u), 1e-3) << u;
  }
}

TEST(TabulatedKernel, SpecRoundTripsAndSizeIsValidated) {
  for (const char* spec :
       {"chen:alpha1=1.2,alpha2=3,table=4096", "wyvill:table=256", "blinn:beta=6,table=65536"}) {
    EXPECT_EQ(Kernel::parse(spec).spec(), spec);
  }
  EXPECT_EQ(Kernel::parse("chen:table=300").spec(), "chen:alpha1=1.2,alpha2=3,table=300");
  for (const char* bad : {"wyvill:table=1", "wyvill:table=2.5", "wyvill:table=-4",
                          "wyvill:table=1e9", "wyvill:table=x"})
    EXPECT_THROW(Kernel::parse(bad), pbvo::Error) << bad;
}

// table= is read from the parsed spec wherever it stands; the rest is the base kernel's spec,
// checked as that kernel's (a key that merely contains "table" is no table).
TEST(TabulatedKernel, TheBaseKernelIsTheRestOfTheSameSpec) {
  EXPECT_EQ(Kernel::parse("chen:table=64,alpha1=1").spec(), "chen:alpha1=1,alpha2=3,table=64");
  EXPECT_EQ(Kernel::parse("chen:alpha1=1,table=64").spec(), "chen:alpha1=1,alpha2=3,table=64");
  EXPECT_EQ(Kernel::parse("chen:table=0").spec(), "chen:alpha1=1.2,alpha2=3");
  for (const auto& [bad, needle] : std::vector<std::pair<std::string, std::string>>{
           {"chen:xtable=5,table=3", "unknown parameter(s) xtable for 'chen'"},
           {"wyvill:beta=2,table=8", "kernel 'wyvill:beta=2,table=8': unknown parameter(s) beta"},
           {"gauss:table=8", "kernel 'gauss:table=8': unknown name"},
           {"wyvill:table=1", "kernel 'wyvill:table=1': table must be an integer in [2, 2^24]"}}) {
    try {
      Kernel::parse(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const pbvo::Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
}

// The registry: every row builds its kernel from the bare name, its declared defaults are the
// ones the factory uses (the spec written out with every default is the bare name's kernel),
// every declared parameter is read (an unparsable value is refused as that parameter's), and an
// unknown name gets the registry's list and nearest name.
TEST(KernelRegistry, RowsDeclareTheParametersAndDefaultsTheirFactoriesUse) {
  ASSERT_EQ(pbvo::kernels().size(), 11u);
  for (const pbvo::KernelRow& row : pbvo::kernels()) {
    SCOPED_TRACE(row.name);
    EXPECT_FALSE(row.synopsis.empty());
    const Kernel bare = Kernel::parse(row.name);
    EXPECT_EQ(bare.spec().substr(0, bare.spec().find(':')), row.name);
    std::string withDefaults = row.name;
    for (const pbvo::Parameter& p : row.parameters) {
      EXPECT_FALSE(p.meaning.empty()) << p.name;
      EXPECT_FALSE(p.range.empty()) << p.name;
      withDefaults += (withDefaults == row.name ? ":" : ",") + p.name + "=" + p.defaultValue;
      try {
        Kernel::parse(row.name + ":" + p.name + "=@");
        ADD_FAILURE() << p.name << "=@ accepted";
      } catch (const pbvo::Error& e) {
        EXPECT_NE(std::string(e.what()).find("'" + p.name + "' must be"), std::string::npos)
            << e.what();
      }
    }
    EXPECT_EQ(Kernel::parse(withDefaults).spec(), bare.spec()) << withDefaults;
    EXPECT_EQ(pbvo::usage(row.name, row.parameters),
              row.parameters.empty() ? row.name
                                     : row.name + "[" + withDefaults.substr(row.name.size()) + "]");
  }
  EXPECT_EQ(pbvo::kernelTableParameter().defaultValue, "0");
  try {
    Kernel::parse("chenn");
    ADD_FAILURE() << "chenn accepted";
  } catch (const pbvo::Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "kernel 'chenn': unknown name (expected blinn, nishimura, wyvill, sk97, chen, "
              "wendland, m4, m5, m6, wendland-c4 or wendland-c6); did you mean 'chen'?");
  }
}

// docs/scene-format.md's `kernel` row is written by hand: it must name every registered kernel
// and its parameters.
TEST(KernelRegistry, SceneFormatNamesEveryKernel) {
  std::ifstream is(std::filesystem::path(PBVO_SOURCE_DIR) / "docs" / "scene-format.md");
  std::string line, row;
  while (std::getline(is, line))
    if (line.rfind("| `kernel` |", 0) == 0) row = line;
  ASSERT_FALSE(row.empty()) << "no `kernel` row in docs/scene-format.md";
  for (const pbvo::KernelRow& k : pbvo::kernels()) {
    EXPECT_NE(row.find(k.name), std::string::npos) << k.name;
    for (const pbvo::Parameter& p : k.parameters)
      EXPECT_NE(row.find(p.name), std::string::npos) << k.name << ": " << p.name;
  }
}

}  // namespace

// ωC with non-integer 2α1 evaluates ln and expm1 of its own (src/field/lanes.hpp) four lanes at a
// time. The batch must give the bits of one-at-a-time calls (pbvo-probe prints the renderer's
// values), and both must hold the accuracy of the factored form against long double:
// base <= 8 ulp, value <= (6 α2 + 4) ulp where it is a normal number, derivative <= (3 α2 + 8) ulp
// of max(|ω'|, 4 α1 α2) (the derivative's u^(2α1 - 1) = 1 + (u^(2α1 - 1) - 1) is only absolutely
// accurate where it is tiny, as the kernel's comment states).
TEST(Kernels, ChenBatchGivesTheScalarBitsWithLongDoubleAccuracy) {
  std::vector<double> us;
  for (int i = 0; i <= 100000; ++i)
    us.push_back(i / 100000.0);
  for (int e = 1; e <= 53; ++e) {
    us.push_back(1 - std::ldexp(1.0, -e));
    us.push_back(std::ldexp(1.0, -19 * e));
  }
  const double edge[] = {0.0,
                         -0.0,
                         1.0,
                         1.5,
                         4.9e-324,
                         0x1p-1022,
                         std::nextafter(1.0, 0.0),
                         std::numeric_limits<double>::quiet_NaN(),
                         std::numeric_limits<double>::infinity(),
                         -1.0};
  us.insert(us.end(), std::begin(edge), std::end(edge));
  const double ulp = std::ldexp(1.0, -53);
  for (const double a1 : {0.5000001, 0.6, 1.2, 3.3, 50.0})
    for (const double a2 : {0.0, 2.5, 3.0, 20.0}) {
      const pbvo::ChenKernel k(a1, a2);
      // Odd offsets and lengths exercise partly filled lanes.
      std::vector<pbvo::KernelSample> out(us.size());
      for (std::size_t start = 0; start < us.size(); start += 61)
        k.sample(us.data() + start, std::min<std::size_t>(61, us.size() - start),
                 out.data() + start);
      double worstBase = 0, worstValue = 0, worstDerivative = 0;
      for (std::size_t i = 0; i < us.size(); ++i) {
        const double u = us[i];
        const pbvo::KernelSample one = k.sample(u);
        ASSERT_EQ(std::memcmp(&one, &out[i], sizeof one), 0) << a1 << " " << a2 << " u=" << u;
        if (!(u > 0 && u < 1)) continue;
        const LD lu = u, em1 = std::expm1((2 * static_cast<LD>(a1) - 1) * std::log(lu));
        const LD b = ((1 - lu) * (1 - lu) - 2 * lu * em1) / (1 + lu * lu);
        const LD value = a2 == 0 ? 1 : std::pow(b, static_cast<LD>(a2));
        const LD d = 1 + lu * lu;
        const LD derivative = a2 == 0 ? 0
                                      : a2 * std::pow(b, static_cast<LD>(a2) - 1) * -4 * (1 + em1) *
                                            (a1 + (a1 - 1) * lu * lu) / (d * d);
        worstBase = std::max(worstBase, static_cast<double>(std::fabs(k.base(u) - b) / b));
        if (value > 1e-300)
          worstValue =
              std::max(worstValue, static_cast<double>(std::fabs(one.value - value) / value));
        worstDerivative = std::max(
            worstDerivative,
            static_cast<double>(std::fabs(one.derivative - derivative) /
                                std::max(std::fabs(derivative), 4 * a1 * a2 + LD(1e-300))));
      }
      EXPECT_LE(worstBase, 8 * ulp) << a1 << " " << a2;
      EXPECT_LE(worstValue, (6 * a2 + 4) * ulp) << a1 << " " << a2;
      EXPECT_LE(worstDerivative, (3 * a2 + 8) * ulp) << a1 << " " << a2;
    }
}
