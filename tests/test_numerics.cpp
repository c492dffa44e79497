// The stiff and extreme numerics grid of docs/numerics.md: kernels over their parameter ranges up
// to u = 1 - 2^-52, Eq. (2) at w_sum = 0, subnormal, 1 ± 1 ulp and 10^6 overlapping points,
// clouds with radii over ten decades, far from the origin, coincident, collinear, coplanar or a
// single point, and renders with steep transfer functions, O = 1, the camera inside, rays along
// box faces and scales 1e-6 / 1e6. Each case asserts finite output in its mathematical range
// against an independent reference (asymptotic forms, long double, brute force, analytic images).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "pbvo/pbvo.hpp"
#include "sanitized.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using pbvo::Vec3d;

// u from 0 through tiny values to 1 - 2^-k (k up to 52) and 1, ascending.
std::vector<double> extremeU() {
  std::vector<double> u = {
      0.0, std::numeric_limits<double>::denorm_min(), 1e-300, 1e-150, 1e-8, 1e-3, 0.25};
  for (int k = 1; k <= 52; ++k)
    u.push_back(1.0 - std::ldexp(1.0, -k));
  u.push_back(1.0);
  return u;
}

TEST(Numerics, ChenKernelGrid) {
  for (const double a1 : {0.5, 1.0, 5.0, 50.0})
    for (const double a2 : {0.0, 1.0, 3.0, 20.0, 1000.0}) {
      const pbvo::ChenKernel k(a1, a2);
      double previous = 1.0;
      for (const double u : extremeU()) {
        const pbvo::KernelSample s = k.sample(u);
        ASSERT_TRUE(std::isfinite(s.value) && std::isfinite(s.derivative))
            << a1 << " " << a2 << " u=" << u;
        ASSERT_GE(s.value, 0.0);
        ASSERT_LE(s.value, 1.0);
        // The base 1 - 2u^(2α1)/(1 + u²) decreases on [0, 1] for α1 >= 0.5, so ωC does too.
        ASSERT_LE(s.value, previous) << a1 << " " << a2 << " u=" << u;
        previous = s.value;
        if (u < 1 - 1.0 / 1024) {  // well conditioned: long double reference
          const long double lu = u;
          const long double base =
              1 - 2 * std::pow(lu, 2 * static_cast<long double>(a1)) / (1 + lu * lu);
          EXPECT_NEAR(k.base(u), static_cast<double>(base), 1e-14) << a1 << " u=" << u;
        }
      }
      EXPECT_EQ(k.value(1.0), 0.0);
      // Near u = 1 with ε = 1 - u: base = (2α1 - 1) ε + O(ε²) for α1 > 1/2, and exactly
      // ε² / (1 + u²) for α1 = 1/2; the relative error of these forms is O(ε).
      for (int e = 20; e <= 52; e += 4) {
        const double eps = std::ldexp(1.0, -e), u = 1 - eps;
        const double expected = a1 == 0.5 ? eps * eps / (1 + u * u) : (2 * a1 - 1) * eps;
        EXPECT_NEAR(k.base(u) / expected, 1.0, 1e-4 + 200 * a1 * a1 * eps) << a1 << " eps=2^-" << e;
      }
    }
}

TEST(Numerics, BlinnKernelGrid) {
  for (const double beta : {1e-3, 2.0, 6.0, 100.0}) {
    const pbvo::BlinnKernel k(beta);
    for (const double u : extremeU()) {
      const pbvo::KernelSample s = k.sample(u);
      ASSERT_TRUE(std::isfinite(s.value) && std::isfinite(s.derivative)) << beta << " " << u;
      if (u < 1) {
        const long double ref = std::exp(-static_cast<long double>(beta) * u * u);
        // β u² carries ~2 ulp of rounding, which exp turns into a relative error of 2 ulp · β u².
        const double bound = 4e-16 * (1 + beta * u * u);
        EXPECT_NEAR(s.value / static_cast<double>(ref), 1.0, bound) << beta << " " << u;
      } else {
        EXPECT_EQ(s.value, 0.0);
      }
    }
  }
}

TEST(Numerics, OtherKernelsFiniteAndInRangeUpToOne) {
  for (const char* spec : {"nishimura", "wyvill", "sk97", "wendland", "chen:alpha1=1.2,alpha2=3"}) {
    const pbvo::Kernel k = pbvo::Kernel::parse(spec);
    for (const double u : extremeU()) {
      const pbvo::KernelSample s = k.sample(u);
      ASSERT_TRUE(std::isfinite(s.value) && std::isfinite(s.derivative)) << spec << " " << u;
      ASSERT_GE(s.value, 0.0) << spec << " " << u;
      ASSERT_LE(s.value, 1.0) << spec << " " << u;
    }
    EXPECT_EQ(k.value(1.0), 0.0) << spec;
  }
}

TEST(Numerics, Eq2AtTheLimitsOfWsum) {
  const double tiny = std::numeric_limits<double>::denorm_min();
  const double below = std::nextafter(1.0, 0.0), above = std::nextafter(1.0, 2.0);
  for (const double eta : {0.0, 0.5, 1.0}) {
    for (const double v : {-3.0, 0.25, 7.0}) {
      for (const double w : {tiny, 1e-300, 1e-10, below, 1.0, above}) {
        pbvo::BlendSums s;
        s.add(w, v);
        const double V = pbvo::blendEq2(s, eta);
        ASSERT_TRUE(std::isfinite(V)) << eta << " " << v << " " << w;
        ASSERT_GE(V, std::min(0.0, v));
        ASSERT_LE(V, std::max(0.0, v));
        // Eq. (2) for one point: v·w^η below w = 1, v from there on (|w^η - 1| <= 1 ulp there).
        const double expected = w >= 1 ? v : v * std::pow(w, eta);
        EXPECT_NEAR(V, expected, 4e-16 * std::abs(v)) << eta << " " << v << " " << w;
      }
      pbvo::BlendSums none;
      EXPECT_EQ(pbvo::blendEq2(none, eta), 0.0);
      none.add(0.0, v);
      EXPECT_EQ(pbvo::blendEq2(none, eta), 0.0);
    }
  }
}

TEST(Numerics, Eq2WithAMillionOverlappingPointsAndCancellingValues) {
  // 10^6 weights in (0, 1] with values ±1e16 and 1: w_sum >> 1 and Σωv cancels; V stays in
  // [min v, max v] and near the exactly known mean of the pattern.
  pbvo::BlendSums s;
  for (int i = 0; i < 1000000; ++i) {
    const double v = i % 3 == 0 ? 1e16 : (i % 3 == 1 ? -1e16 : 1.0);
    s.add(0.5, v);
  }
  for (const double eta : {0.0, 0.5, 1.0}) {
    const double V = pbvo::blendEq2(s, eta);
    ASSERT_TRUE(std::isfinite(V));
    EXPECT_GE(V, -1e16);
    EXPECT_LE(V, 1e16);
    // The exact mean is (1e16·333334 - 1e16·333333 + 333333) / 10^6 ≈ 1e10: rounding of the sum
    // may lose up to ~1e16·1e6·2^-53 ≈ 1e9 of Σωv, i.e. 1e3 in V.
    EXPECT_NEAR(V, (1e16 + 333333.0) / 1e6, 2e3) << eta;
  }
}

std::shared_ptr<const pbvo::PointSet> cloud(std::vector<Vec3d> p, std::vector<double> r) {
  const std::size_t n = p.size();
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i)
    v[i] = 0.1 + 0.8 * static_cast<double>(i % 7) / 6.0;
  return std::make_shared<const pbvo::PointSet>(std::move(p), std::move(r), std::move(v));
}

// Every structure returns the brute-force set on `queries`; structures refusing the cloud with a
// resource-limit Error are reported (that is a clear refusal, not a wrong answer).
void expectStructuresExact(const std::shared_ptr<const pbvo::PointSet>& ps,
                           const std::vector<Vec3d>& queries, const std::string& what) {
  const pbvo::BruteForceIndex brute(ps);
  for (const pbvo::IndexType& type : pbvo::indexTypes()) {
    if (type.name == "brute") continue;  // the reference
    const std::string& spec = type.name;
    std::unique_ptr<pbvo::InfluenceIndex> index;
    try {
      index = pbvo::makeIndex(ps, spec);
    } catch (const pbvo::Error& e) {
      EXPECT_NE(std::string(e.what()).find("memory"), std::string::npos)
          << what << " " << spec << ": " << e.what();
      continue;
    }
    pbvo::QueryContext a, b;
    std::size_t mismatches = 0;
    for (const Vec3d& q : queries) {
      brute.query(q, a);
      index->query(q, b);
      mismatches += a.result != b.result;
    }
    EXPECT_EQ(mismatches, 0u) << what << " " << spec;
  }
}

std::vector<Vec3d> queriesAround(const pbvo::PointSet& ps, std::size_t n, std::uint64_t seed) {
  pbvo::UniformRandom rnd(seed);
  std::vector<Vec3d> q;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = static_cast<std::size_t>(rnd.next() * static_cast<double>(ps.size()));
    const double r = ps.radius(i) * 1.2;
    q.push_back(k % 5 == 0 ? ps.position(i)
                           : ps.position(i) +
                                 Vec3d{rnd.next() - 0.5, rnd.next() - 0.5, rnd.next() - 0.5} * r);
  }
  return q;
}

TEST(Numerics, RadiiOverTenDecadesInOneCloud) {
  pbvo::UniformRandom rnd(9);
  // Under the sanitizers a third of the points (still 100 per decade of radii): 173 s there
  // instead of 206 s, most of it the octree's build over balls up to 1e2.
  std::vector<Vec3d> p(pbvo::test::kSanitized ? 1000 : 3000);
  std::vector<double> r(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    p[i] = {rnd.next(), rnd.next(), rnd.next()};
    r[i] = std::pow(10.0, -8 + 10 * rnd.next());  // 1e-8 .. 1e2
  }
  const auto ps = cloud(p, r);
  expectStructuresExact(ps, queriesAround(*ps, pbvo::test::sanitizedCount(20000), 3), "radii 1e-8..1e2");
}

TEST(Numerics, DegenerateClouds) {
  pbvo::UniformRandom rnd(4);
  std::vector<Vec3d> line, plane, coincident(100000, Vec3d{0.3, -0.2, 0.7});
  for (int i = 0; i < 2000; ++i) {
    const double t = rnd.next();
    line.push_back({t, 2 * t, -t});
    plane.push_back({rnd.next(), rnd.next(), 0.5});
  }
  for (const auto& [what, pts, radius] :
       std::vector<std::tuple<std::string, std::vector<Vec3d>, double>>{
           {"collinear", line, 0.02},
           {"coplanar", plane, 0.03},
           {"single point", {{1, 2, 3}}, 0.5},
           {"10^5 coincident", coincident, 0.01}}) {
    const auto ps = cloud(pts, std::vector<double>(pts.size(), radius));
    // Each query near the coincident points has 10^5 influencers: fewer queries there.
    expectStructuresExact(ps, queriesAround(*ps, pts.size() > 10000 ? 100 : 5000, 8), what);
  }
  // At the common centre of 10^5 coincident points every kernel weight is 1: V is the plain mean
  // of the values (w_sum >= 1), exactly what the pattern of values gives.
  const auto ps = cloud(coincident, std::vector<double>(coincident.size(), 0.01));
  const pbvo::PointField f(pbvo::makeIndex(ps, "auto"), pbvo::Kernel{}, pbvo::Blend{});
  double mean = 0;
  for (const double v : ps->copyValues())
    mean += v;
  mean /= static_cast<double>(ps->size());
  pbvo::QueryContext c;
  EXPECT_NEAR(f.value({0.3, -0.2, 0.7}, c), mean, 1e-12);
}

TEST(Numerics, FarFromTheOriginTheFieldIsUnchanged) {
  pbvo::UniformRandom rnd(6);
  std::vector<Vec3d> p(2000), far(2000);
  const Vec3d offset{1e7, -1e7, 1e7};
  for (std::size_t i = 0; i < p.size(); ++i) {
    p[i] = {rnd.next(), rnd.next(), rnd.next()};
    far[i] = p[i] + offset;
  }
  const auto near = cloud(p, std::vector<double>(p.size(), 0.1));
  const auto away = cloud(far, std::vector<double>(p.size(), 0.1));
  const pbvo::PointField a(pbvo::makeIndex(near, "auto"), pbvo::Kernel{}, pbvo::Blend{});
  const pbvo::PointField b(pbvo::makeIndex(away, "auto"), pbvo::Kernel{}, pbvo::Blend{});
  pbvo::QueryContext ca, cb;
  double worst = 0;
  for (const Vec3d& q : queriesAround(*near, 20000, 1)) {
    const double va = a.value(q, ca), vb = b.value(q + offset, cb);
    ASSERT_TRUE(std::isfinite(vb));
    worst = std::max(worst, std::abs(va - vb));
  }
  // Coordinates near 1e7 carry 1e7·2^-53 ≈ 1.1e-9 of rounding: u moves by ~1e-8 (r = 0.1), the
  // kernel (slope <= 4 here) by ~4e-8.
  EXPECT_LT(worst, 1e-7);
}

// ------------------------------------------------------------------ rendering extremes
std::unique_ptr<pbvo::Scene> scene(const std::string& name, const std::string& text) {
  const auto dir = pbvo::test::scratchDir("numerics-" + name);
  std::ofstream(dir / name) << text;
  return pbvo::Scene::load((dir / name).string());
}

void expectFiniteInUnitRange(const pbvo::Image& im, const std::string& what) {
  for (const float c : im.rgba) {
    ASSERT_TRUE(std::isfinite(c)) << what;
    ASSERT_GE(c, 0.0f) << what;
    ASSERT_LE(c, 1.0f) << what;
  }
}

const char* kCamera =
    "camera: {type: orthographic, eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], up: [0, 1, 0], "
    "view_height: 2, width: 32, height: 32}\n";

TEST(Numerics, OpacityOneEverywhereGivesTheObjectColourExactly) {
  const auto s = scene("one.yaml",
                       "objects:\n  c: {type: procedural, field: constant, value: 1, opacity: [[0, "
                       "1], [1, 1]], color: [0.2, 0.4, 0.6]}\nscene: c\n" +
                           std::string(kCamera) + "render: {mode: dvr, step: 0.01}\n");
  const pbvo::Image im = pbvo::render(*s, pbvo::RenderSettings::from(*s));
  expectFiniteInUnitRange(im, "O = 1");
  // The centre pixel's ray crosses the unit cube: the first sample is opaque.
  const float* c = im.pixel(16, 16);
  EXPECT_FLOAT_EQ(c[3], 1.0f);
  EXPECT_FLOAT_EQ(c[0], 0.2f);
  EXPECT_FLOAT_EQ(c[1], 0.4f);
  EXPECT_FLOAT_EQ(c[2], 0.6f);
  // A corner pixel's ray (x, y = -0.5) misses the cube.
  EXPECT_EQ(im.pixel(0, 0)[3], 0.0f);
}

TEST(Numerics, SteepTransferFunctionCameraInsideAndRaysAlongFaces) {
  // A step from 0 to 1 in opacity at F = 0.5 (a jump over 1e-9).
  const std::string steep =
      "objects:\n  s: {type: procedural, field: sphere, opacity: [[0, 0], [0.5, 0], [0.500000001, "
      "1], [1, 1]], color: [1, 1, 1]}\nscene: s\n";
  {
    const auto s = scene("steep.yaml", steep + kCamera + "render: {mode: dvr, step: 0.001}\n");
    const pbvo::Image im = pbvo::render(*s, pbvo::RenderSettings::from(*s));
    expectFiniteInUnitRange(im, "steep");
    EXPECT_FLOAT_EQ(im.pixel(16, 16)[3], 1.0f);  // through F > 0.5: fully opaque
  }
  {
    // Perspective camera at the sphere's centre.
    const auto s = scene("inside.yaml",
                         steep +
                             "camera: {eye: [0.5, 0.5, 0.5], at: [0.5, 0.5, 0], fov: 60, width: "
                             "16, height: 16}\nrender: {mode: dvr, step: 0.001}\n");
    const pbvo::Image im = pbvo::render(*s, pbvo::RenderSettings::from(*s));
    expectFiniteInUnitRange(im, "inside");
    EXPECT_FLOAT_EQ(im.pixel(8, 8)[3], 1.0f);  // starts inside F > 0.5
  }
  {
    // Orthographic rays along z, exactly on the planes x = 0, x = 1, y = 0, y = 1 of the box for
    // the pixel centres of a 3 x 3 image spanning [-0.5, 1.5].
    const auto s = scene("faces.yaml",
                         "objects:\n  c: {type: procedural, field: constant, value: 1, opacity: "
                         "[[0, 0.5], [1, 0.5]], color: [1, 1, 1]}\nscene: c\ncamera: {type: "
                         "orthographic, eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], up: [0, 1, 0], "
                         "view_height: 3, width: 3, height: 3}\nrender: {mode: dvr, step: 0.01, "
                         "reference_step: 0.01}\n");
    const pbvo::Image im = pbvo::render(*s, pbvo::RenderSettings::from(*s));
    expectFiniteInUnitRange(im, "faces");
    EXPECT_GT(im.pixel(1, 1)[3], 0.99f);  // 100 samples of opacity 0.5
  }
}

TEST(Numerics, ScalesOfOneMillionthAndOneMillionRenderTheSameImage) {
  const auto at = [](double k) {
    const std::string f = pbvo::formatDouble(k);
    const auto s = scene(
        "scaled.yaml",
        "objects:\n  s: {type: procedural, field: sphere, opacity: [[0, 0], [1, 0.3]], color: [1, "
        "0.5, 0.2], transform: {scale: " +
            f + "}}\nscene: s\ncamera: {type: orthographic, eye: [" + pbvo::formatDouble(0.5 * k) +
            ", " + pbvo::formatDouble(0.5 * k) + ", " + pbvo::formatDouble(3 * k) + "], at: [" +
            pbvo::formatDouble(0.5 * k) + ", " + pbvo::formatDouble(0.5 * k) + ", " +
            pbvo::formatDouble(0.5 * k) +
            "], up: [0, 1, 0], view_height: " + pbvo::formatDouble(1.2 * k) +
            ", width: 24, height: 24}\nrender: {mode: dvr, step: " + pbvo::formatDouble(0.01 * k) +
            ", reference_step: " + pbvo::formatDouble(0.01 * k) + "}\n");
    return pbvo::render(*s, pbvo::RenderSettings::from(*s));
  };
  const pbvo::Image one = at(1), small = at(1e-6), large = at(1e6);
  expectFiniteInUnitRange(small, "1e-6");
  expectFiniteInUnitRange(large, "1e6");
  double worst = 0, covered = 0;
  for (std::size_t i = 0; i < one.rgba.size(); ++i) {
    worst = std::max({worst, std::abs(double(one.rgba[i]) - small.rgba[i]),
                      std::abs(double(one.rgba[i]) - large.rgba[i])});
    covered += i % 4 == 3 ? one.rgba[i] : 0;
  }
  EXPECT_GT(covered, 10.0);
  // Same samples up to rounding of positions (relative 1e-16 of the scale): the only differences
  // come from samples landing on the other side of a rounding boundary of the step count.
  EXPECT_LT(worst, 1e-4);
}

// A steep transfer function (O jumps from 0 to 0.3 at F = 0.5, i.e. on the sphere r = 1/4 about
// (½, ½, ½)) under orthographic rays along z: the exact accumulated alpha of a ray at distance d
// from the centre is 1 - 0.7^(L/Δref) with the chord L = 2 sqrt(1/16 - d²). The midpoint rule
// misplaces each end of the chord by at most half a (sub-)segment h, so |ΔL| <= h and |ΔA| <=
// ln(1/0.7) h / Δref; without refinement h = Δ, with refinement h = Δ/n wherever a sample lies
// inside the ball (L > Δ), so that both jumps are seen.
TEST(Numerics, AdaptiveRefinementMeetsTheClosedFormBoundForASteepTransferFunction) {
  const double step = 0.01, chordMin = step;
  const auto s = scene("refine.yaml",
                       "objects:\n  s: {type: procedural, field: sphere, opacity: [[0, 0], [0.5, "
                       "0], [0.500000001, 0.3], [1, 0.3]], color: [1, 1, 1]}\nscene: s\ncamera: "
                       "{type: orthographic, eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], up: [0, 1, "
                       "0], view_height: 0.6, width: 48, height: 48}\nrender: {mode: dvr, step: "
                       "0.01, reference_step: 0.01, early_termination: 1}\n");
  const pbvo::RenderSettings base = pbvo::RenderSettings::from(*s);
  const pbvo::Camera camera(base.camera);
  // Worst |ΔA| over the pixels whose chord is longer than chordMin.
  const auto worstError = [&](const pbvo::Image& im) {
    double worst = 0;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        const pbvo::Ray r = camera.ray(x + 0.5, y + 0.5);
        const double d2 = pbvo::sqr(r.origin.x - 0.5) + pbvo::sqr(r.origin.y - 0.5);
        const double chord = d2 < 1.0 / 16 ? 2 * std::sqrt(1.0 / 16 - d2) : 0;
        if (chord <= chordMin) continue;
        worst = std::max(worst, std::abs(im.pixel(x, y)[3] - (1 - std::pow(0.7, chord / step))));
      }
    return worst;
  };
  const double slope = std::log(1 / 0.7) / step;
  // The opacity ramp is 1e-9 wide in F (5e-10 in r); float pixels round by 6e-8.
  const double slack = slope * 2e-9 + 1e-7;
  pbvo::RenderStats plain;
  const pbvo::Image unrefined = pbvo::render(*s, base, &plain);
  const double unrefinedError = worstError(unrefined);
  EXPECT_LE(unrefinedError, slope * step + slack);
  EXPECT_EQ(plain.refinedSegments, 0u);
  for (const int n : {4, 16, 64}) {
    pbvo::RenderSettings r = base;
    r.render.refineThreshold = 0.1;
    r.render.refineFactor = n;
    pbvo::RenderStats st;
    const pbvo::Image im = pbvo::render(*s, r, &st);
    expectFiniteInUnitRange(im, "refined");
    const double error = worstError(im);
    EXPECT_LE(error, slope * step / n + slack) << "n = " << n;
    EXPECT_LT(error, unrefinedError / (n / 2.0)) << "n = " << n;
    // Two segments around each of the two jumps on the rays through the ball (fewer on grazing
    // rays); nothing else changes by more than the threshold.
    EXPECT_GT(st.refinedSegments, 0u);
    EXPECT_LE(st.refinedSegments, 4u * 48 * 48);
    EXPECT_EQ(st.refinementSamples, st.refinedSegments * n);
    EXPECT_EQ(st.samples, plain.samples);
  }
  // A threshold no change of O can exceed refines nothing: the image is bit-identical.
  pbvo::RenderSettings never = base;
  never.render.refineThreshold = 1.0;
  pbvo::RenderStats st;
  EXPECT_EQ(pbvo::render(*s, never, &st).rgba, unrefined.rgba);
  EXPECT_EQ(st.refinedSegments, 0u);
}

// Skipped samples count as O = 0 for the refinement test, which they are: with skipping on and
// off the refined image is bit-identical, and refining a smooth transfer function is a no-op.
TEST(Numerics, AdaptiveRefinementIgnoresSkippingAndSmoothChanges) {
  const std::string objects =
      "objects:\n  a: {type: procedural, field: sphere, opacity: OPACITY, color: [1, 0.5, 0.2], "
      "transform: {scale: 0.3, translate: [0.1, 0.35, 0.35]}}\n  b: {type: procedural, field: "
      "sphere, opacity: OPACITY, color: [0.2, 0.5, 1], transform: {scale: 0.3, translate: [0.6, "
      "0.35, 0.35]}}\nscene: union(a, b)\ncamera: {type: perspective, eye: [0.5, 0.5, 2], at: "
      "[0.5, 0.5, 0.5], fov: 40, width: 40, height: 40}\nrender: {mode: dvr, step: 0.004, "
      "refine_threshold: 0.05, refine_factor: 8, shading: true}\n";
  const auto withOpacity = [&](const std::string& tf) {
    std::string text = objects;
    for (std::size_t at; (at = text.find("OPACITY")) != std::string::npos;)
      text.replace(at, 7, tf);
    return text;
  };
  const auto steep =
      scene("refine-skip.yaml", withOpacity("[[0, 0], [0.5, 0], [0.5000001, 0.6], [1, 0.6]]"));
  pbvo::RenderSettings on = pbvo::RenderSettings::from(*steep), off = on;
  off.skipping = pbvo::Skipping::None;
  pbvo::RenderStats son, soff;
  const pbvo::Image a = pbvo::render(*steep, on, &son), b = pbvo::render(*steep, off, &soff);
  EXPECT_EQ(a.rgba, b.rgba);
  EXPECT_GT(son.samplesSkipped, 0u);
  EXPECT_EQ(soff.samplesSkipped, 0u);
  EXPECT_GT(son.refinedSegments, 0u);
  EXPECT_EQ(son.refinedSegments, soff.refinedSegments);
  // Linear 0 -> 0.3 over F in [0, 1]: |∇F| = 2 in the object's frame, 2/0.3 in the world, so
  // O changes by at most 0.3 · (2/0.3) · Δ = 0.008 < 0.05 from one sample to the next.
  const auto smooth = scene("refine-smooth.yaml", withOpacity("[[0, 0], [1, 0.3]]"));
  pbvo::RenderSettings r = pbvo::RenderSettings::from(*smooth), plainSettings = r;
  plainSettings.render.refineThreshold.reset();
  pbvo::RenderStats st;
  EXPECT_EQ(pbvo::render(*smooth, r, &st).rgba, pbvo::render(*smooth, plainSettings).rgba);
  EXPECT_EQ(st.refinedSegments, 0u);
}

}  // namespace
