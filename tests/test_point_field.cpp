// The PBVO field V(q): direct sums by hand, analytic gradient against central differences,
// batch versus single evaluation, and invariance under a far translation (1e6).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <memory>

#include "pbvo/pbvo.hpp"
#include "test_data.hpp"

namespace {

using pbvo::Vec3d;

std::shared_ptr<const pbvo::PointSet> randomCloud(std::size_t n, std::uint64_t seed, double rmin,
                                                  double rmax, double vmin = 0.2,
                                                  double vmax = 1.0) {
  pbvo::UniformRandom rnd(seed);
  std::vector<Vec3d> p(n);
  std::vector<double> r(n), v(n);
  for (std::size_t i = 0; i < n; ++i) {
    p[i] = {rnd.next(), rnd.next(), rnd.next()};
    r[i] = rmin + (rmax - rmin) * rnd.next();
    v[i] = vmin + (vmax - vmin) * rnd.next();
  }
  return std::make_shared<const pbvo::PointSet>(std::move(p), std::move(r), std::move(v));
}

TEST(PointField, TwoPointsByHand) {
  // p0 at the origin r = 1, p1 at (1, 0, 0) r = 2; q = (0.5, 0, 0): u0 = 0.5, u1 = 0.25. The
  // values are stored as float: the closed forms below use the stored 0.4f and 0.8f.
  auto ps = std::make_shared<const pbvo::PointSet>(std::vector<Vec3d>{{0, 0, 0}, {1, 0, 0}},
                                                   std::vector<double>{1, 2},
                                                   std::vector<double>{0.4, 0.8});
  const double v0 = 0.4f, v1 = 0.8f;
  auto index = std::make_shared<pbvo::BruteForceIndex>(ps);
  pbvo::QueryContext ctx;
  const Vec3d q{0.5, 0, 0};
  const double w0 = 1 - (4 * std::pow(0.5, 6) - 17 * std::pow(0.5, 4) + 22 * 0.25) / 9;
  const double w1 = 1 - (4 * std::pow(0.25, 6) - 17 * std::pow(0.25, 4) + 22 * 0.0625) / 9;
  const double s = w0 * v0 + w1 * v1, w = w0 + w1;
  ASSERT_GT(w, 1.0);
  EXPECT_NEAR(pbvo::PointField(index, pbvo::WyvillKernel{}).value(q, ctx), s / w, 1e-15);
  EXPECT_NEAR(pbvo::PointField(index, pbvo::WyvillKernel{}, pbvo::Blend::sum()).value(q, ctx), s,
              1e-15);
  // Far from both: 0; at 0.99 of p0's radius only p1 remains... q = (-0.9, 0, 0): u0 = 0.9,
  // u1 = 0.95, w < 1, η = 0.5: V = S / w^0.5.
  const Vec3d q2{-0.9, 0, 0};
  const double a0 = 1 - (4 * std::pow(0.9, 6) - 17 * std::pow(0.9, 4) + 22 * 0.81) / 9;
  const double a1 = 1 - (4 * std::pow(0.95, 6) - 17 * std::pow(0.95, 4) + 22 * 0.9025) / 9;
  const double s2 = a0 * v0 + a1 * v1, wsum2 = a0 + a1;
  ASSERT_LT(wsum2, 1.0);
  EXPECT_NEAR(
      pbvo::PointField(index, pbvo::WyvillKernel{}, pbvo::Blend::normalized(0.5)).value(q2, ctx),
      s2 / std::sqrt(wsum2), 1e-14);
  EXPECT_EQ(pbvo::PointField(index, pbvo::WyvillKernel{}).value(Vec3d{5, 5, 5}, ctx), 0.0);
}

// ∇V against central differences for every kernel and blend rule, away from the places where V
// is not differentiable (support boundaries, ωB's jump, ωN's 1/3, Eq.(2)'s w_sum = 1).
TEST(PointField, GradientMatchesCentralDifferences) {
  auto ps = randomCloud(300, 3, 0.08, 0.2);
  auto index = std::make_shared<pbvo::BruteForceIndex>(ps);
  const std::vector<std::string> kernels = {"blinn:beta=2",
                                            "nishimura",
                                            "wyvill",
                                            "sk97",
                                            "chen:alpha1=1.2,alpha2=3",
                                            "chen:alpha1=1,alpha2=20",
                                            "wendland"};
  const std::vector<pbvo::Blend> blends = {pbvo::Blend::sum(), pbvo::Blend::normalized(1.0),
                                           pbvo::Blend::normalized(0.5),
                                           pbvo::Blend::normalized(0.0)};
  pbvo::UniformRandom rnd(99);
  int compared = 0;
  for (const auto& kspec : kernels) {
    for (const pbvo::Blend& blend : blends) {
      const pbvo::PointField field(index, pbvo::Kernel::parse(kspec), blend);
      pbvo::QueryContext ctx;
      for (int t = 0; t < 200; ++t) {
        const Vec3d q{rnd.next(), rnd.next(), rnd.next()};
        const double h = 1e-7;
        index->query(q, ctx);
        bool smooth = !ctx.result.empty();
        double wsum = 0;
        const pbvo::Kernel k = pbvo::Kernel::parse(kspec);
        for (const pbvo::Influence& inf : ctx.result) {
          wsum += k.value(inf.u);
          smooth &= inf.u < 0.999 && inf.u > 1e-3 && std::fabs(inf.u - 1.0 / 3.0) > 1e-3;
        }
        if (!smooth || std::fabs(wsum - 1.0) < 1e-3 || wsum < 1e-3) continue;
        const pbvo::ValueGradient g = field.valueGradient(q, ctx);
        EXPECT_EQ(g.value, field.value(q, ctx));
        for (int a = 0; a < 3; ++a) {
          Vec3d qp = q, qm = q;
          qp[a] += h;
          qm[a] -= h;
          const double fd = (field.value(qp, ctx) - field.value(qm, ctx)) / (2 * h);
          EXPECT_NEAR(g.gradient[a], fd, 2e-5 * std::max(1.0, std::fabs(fd)))
              << kspec << " axis " << a << " q=(" << q.x << "," << q.y << "," << q.z << ")";
        }
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 2000);
}

TEST(PointField, BatchEqualsSingleEvaluation) {
  auto ps = randomCloud(2000, 5, 0.02, 0.06);
  auto index = std::shared_ptr<const pbvo::InfluenceIndex>(pbvo::makeIndex(ps, "octree"));
  const pbvo::PointField field(index, pbvo::ChenKernel(1.2, 3));
  pbvo::UniformRandom rnd(1);
  std::vector<Vec3d> q(20000);
  for (Vec3d& x : q)
    x = {rnd.next(), rnd.next(), rnd.next()};
  std::vector<double> batch(q.size());
  field.values(q, batch);
  std::vector<pbvo::ValueGradient> grads(q.size());
  field.valueGradients(q, grads);
  pbvo::QueryContext ctx;
  for (std::size_t i = 0; i < q.size(); ++i) {
    ASSERT_EQ(batch[i], field.value(q[i], ctx));
    ASSERT_EQ(grads[i].value, batch[i]);
  }
  EXPECT_EQ(field.batchCounters().queries, 2 * q.size());
}

// The bunny moved by (1e6, 1e6, 1e6): positions are doubles, so the field is unchanged within
// rounding of the translated coordinates (|Δu| ≈ 1e6 · 2^-53 / r ≈ 1e-7 for r = 2e-3).
TEST(PointField, FarTranslationOfTheBunny) {
  pbvo::PointLoadOptions opts;
  opts.radius =
      pbvo::AttributeSource::property("confidence", pbvo::LinearMap::make(0, 1, 0.002, 0.006));
  const std::string path = pbvo::test::bunnyPath();
  ASSERT_FALSE(path.empty());
  auto original = std::make_shared<const pbvo::PointSet>(pbvo::loadPointSet(path, opts));
  const Vec3d t{1e6, 1e6, 1e6};
  std::vector<Vec3d> moved = original->copyPositions();
  for (Vec3d& p : moved)
    p += t;
  auto translated = std::make_shared<const pbvo::PointSet>(std::move(moved), original->copyRadii(),
                                                           original->copyValues());
  for (const char* k : {"chen:alpha1=1.2,alpha2=3", "wyvill", "blinn:beta=2", "wendland"}) {
    const pbvo::PointField f0(
        std::shared_ptr<const pbvo::InfluenceIndex>(pbvo::makeIndex(original, "octree")),
        pbvo::Kernel::parse(k));
    const pbvo::PointField f1(
        std::shared_ptr<const pbvo::InfluenceIndex>(pbvo::makeIndex(translated, "octree")),
        pbvo::Kernel::parse(k));
    pbvo::QueryContext c0, c1;
    pbvo::UniformRandom rnd(4);
    int nonzero = 0;
    double worst = 0;
    for (int i = 0; i < 20000; ++i) {
      const Vec3d& p = original->position(i % original->size());
      const Vec3d q = p + Vec3d{rnd.next() - 0.5, rnd.next() - 0.5, rnd.next() - 0.5} * 0.008;
      const double v0 = f0.value(q, c0), v1 = f1.value(q + t, c1);
      ASSERT_TRUE(std::isfinite(v1));
      if (v0 > 1e-3) {
        ++nonzero;
        worst = std::max(worst, std::fabs(v1 - v0) / v0);
      }
    }
    std::cout << k << ": " << nonzero << " values > 1e-3, worst relative difference " << worst
              << "\n";
    EXPECT_GT(nonzero, 10000) << k;
    EXPECT_LT(worst, 1e-5) << k;
  }
}

// rasterize(): vertex values are V rounded to float, and between vertices the sampler is the
// trilinear interpolant of V at the eight corners (computed here independently).
TEST(PointField, RasterIsTheTrilinearInterpolantOfVAtTheVertices) {
  auto ps = randomCloud(300, 9, 0.05, 0.12);
  auto index = std::shared_ptr<const pbvo::InfluenceIndex>(pbvo::makeIndex(ps, "brute"));
  const pbvo::PointField field(index, pbvo::WendlandKernel{});
  const double h = 0.037;
  const auto raster = pbvo::rasterize(field, h);
  const pbvo::Box3d& d = ps->domain();
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(raster->dims()[a], static_cast<std::int64_t>(std::ceil((d.hi[a] - d.lo[a]) / h)) + 1);
    EXPECT_GE(d.lo[a] + static_cast<double>(raster->dims()[a] - 1) * h, d.hi[a]);
  }
  pbvo::VolumeSampler sampler(*raster);
  pbvo::QueryContext ctx;
  const auto vertex = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return static_cast<double>(static_cast<float>(field.value(
        d.lo + Vec3d{static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)} * h,
        ctx)));
  };
  pbvo::UniformRandom rnd(3);
  int nonzero = 0;
  for (int n = 0; n < 5000; ++n) {
    const Vec3d g{rnd.next() * static_cast<double>(raster->dims()[0] - 1),
                  rnd.next() * static_cast<double>(raster->dims()[1] - 1),
                  rnd.next() * static_cast<double>(raster->dims()[2] - 1)};
    const auto i = static_cast<std::int64_t>(g.x), j = static_cast<std::int64_t>(g.y),
               k = static_cast<std::int64_t>(g.z);
    const double fx = g.x - i, fy = g.y - j, fz = g.z - k;
    double ref = 0;
    for (int c = 0; c < 8; ++c) {
      const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
      ref += (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * (dz ? fz : 1 - fz) *
             vertex(i + dx, j + dy, k + dz);
    }
    nonzero += ref > 0;
    ASSERT_NEAR(sampler.sample(g), ref, 1e-6) << g.x << " " << g.y << " " << g.z;
    if (n % 10 == 0) {
      ASSERT_EQ(sampler.sample(
                    Vec3d{static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)}),
                vertex(i, j, k));
    }
  }
  EXPECT_GT(nonzero, 2000);
  EXPECT_THROW(pbvo::rasterize(field, 0.0), pbvo::Error);
  EXPECT_THROW(pbvo::rasterize(field, -1.0), pbvo::Error);
  EXPECT_THROW(pbvo::rasterize(field, std::nan("")), pbvo::Error);
  EXPECT_THROW(pbvo::rasterize(field, 1e-4, 1000000), pbvo::Error);  // ~10^12 vertices refused
}

}  // namespace
