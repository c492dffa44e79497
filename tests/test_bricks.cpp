// The k-d partition of distributed rendering, and partial renders: every brick's rays composited
// front to back give the whole render (checked against render() of the same scene, in one
// process, so that only the partition, the sample ownership and the compositing are tested).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "pbvo/pbvo.hpp"
#include "test_data.hpp"

namespace {

using pbvo::Box3d;
using pbvo::KdBricks;
using pbvo::Vec3d;

const Box3d kBounds{{-1, -2, 0}, {3, 1, 0.5}};

Vec3d randomIn(const Box3d& b, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  return {b.lo.x + u(rng) * (b.hi.x - b.lo.x), b.lo.y + u(rng) * (b.hi.y - b.lo.y),
          b.lo.z + u(rng) * (b.hi.z - b.lo.z)};
}

double volume(const Box3d& b) {
  const Vec3d e = b.extent();
  return e.x * e.y * e.z;
}

TEST(Bricks, EveryPointLiesInTheBoxOfItsBrickAndTheBoxesTileTheBounds) {
  std::mt19937_64 rng(1);
  for (int n = 1; n <= 9; ++n) {
    const KdBricks bricks(kBounds, n);
    ASSERT_EQ(bricks.size(), n);
    double sum = 0;
    for (int b = 0; b < n; ++b)
      sum += volume(bricks.box(b));
    EXPECT_NEAR(sum, volume(kBounds), 1e-12) << n;
    std::vector<int> hits(static_cast<std::size_t>(n), 0);
    for (int i = 0; i < 20000; ++i) {
      const Vec3d p = randomIn(kBounds, rng);
      const int b = bricks.brickOf(p);
      ASSERT_TRUE(b >= 0 && b < n);
      EXPECT_TRUE(bricks.box(b).contains(p));
      ++hits[static_cast<std::size_t>(b)];
    }
    // By volume the bricks are equal to within the split's ⌊n/2⌋ : ⌈n/2⌉ shares.
    for (int b = 0; b < n; ++b)
      EXPECT_GT(hits[static_cast<std::size_t>(b)], 20000 / (2 * n)) << n << " bricks, brick " << b;
  }
}

TEST(Bricks, AWorkGridSharesItsWorkOutEvenly) {
  // 90% of the points in a corner box, 10% over everything: equal volumes would give one brick
  // nearly all of them.
  std::mt19937_64 rng(2);
  const Box3d corner{{-1, -2, 0}, {0, -1.5, 0.25}};
  std::vector<Vec3d> points;
  for (int i = 0; i < 90000; ++i)
    points.push_back(randomIn(corner, rng));
  for (int i = 0; i < 10000; ++i)
    points.push_back(randomIn(kBounds, rng));
  pbvo::WorkGrid work(kBounds, 64);
  for (const Vec3d& p : points)
    work.add(p);
  EXPECT_DOUBLE_EQ(work.total(), 100000);
  for (const int n : {2, 3, 4, 7, 8}) {
    const KdBricks bricks(kBounds, n, work);
    std::vector<double> count(static_cast<std::size_t>(n), 0);
    for (const Vec3d& p : points)
      ++count[static_cast<std::size_t>(bricks.brickOf(p))];
    for (int b = 0; b < n; ++b)
      EXPECT_NEAR(count[static_cast<std::size_t>(b)] / 100000.0, 1.0 / n, 0.02)
          << n << " bricks, brick " << b;
  }
  // A box spread over the cells keeps its total.
  pbvo::WorkGrid spread(kBounds, 16);
  spread.addBox({{-0.3, -1.1, 0.1}, {2.2, 0.4, 0.3}}, 5.0);
  EXPECT_NEAR(spread.total(), 5.0, 1e-12);
}

TEST(Bricks, OverlappingFindsExactlyTheBricksABoxTouches) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> size(0, 1.5);
  for (const int n : {1, 2, 5, 8}) {
    const KdBricks bricks(kBounds, n);
    for (int i = 0; i < 500; ++i) {
      const Vec3d c = randomIn(kBounds, rng), h{size(rng), size(rng), 0.3 * size(rng)};
      const Box3d b{c - h, c + h};
      std::vector<int> found;
      bricks.overlapping(b, found);
      std::sort(found.begin(), found.end());
      std::vector<int> expected;
      for (int k = 0; k < n; ++k) {
        const Box3d& o = bricks.box(k);
        if (o.lo.x <= b.hi.x && b.lo.x <= o.hi.x && o.lo.y <= b.hi.y && b.lo.y <= o.hi.y &&
            o.lo.z <= b.hi.z && b.lo.z <= o.hi.z)
          expected.push_back(k);
      }
      EXPECT_EQ(found, expected) << n << " bricks, box " << i;
    }
  }
}

// The bricks a ray passes, in order along it, from points 1e-4 apart.
std::vector<int> bricksAlong(const KdBricks& bricks, const Vec3d& o, const Vec3d& d) {
  std::vector<int> seen;
  double t0 = 0, t1 = 1e9;
  if (!pbvo::clipRayToBox(kBounds, o, d, t0, t1)) return seen;
  for (double t = t0; t <= t1; t += 1e-4) {
    const int b = bricks.brickOf(o + d * t);
    if (seen.empty() || seen.back() != b) seen.push_back(b);
  }
  return seen;
}

bool isSubsequence(const std::vector<int>& seen, const std::vector<int>& order) {
  auto at = order.begin();
  for (const int b : seen) {
    at = std::find(at, order.end(), b);
    if (at == order.end()) return false;
  }
  return true;
}

TEST(Bricks, TheFrontToBackOrderIsEveryRaysOrder) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 1);
  const Box3d around{{-3, -4, -2}, {5, 3, 2.5}};
  for (int trial = 0; trial < 40; ++trial) {
    const KdBricks bricks(kBounds, 2 + trial % 7);
    // From an eye inside or outside the bounds, towards points of the bounds.
    const Vec3d eye = randomIn(around, rng);
    const std::vector<int> order = bricks.frontToBack(eye);
    for (int r = 0; r < 20; ++r) {
      const Vec3d d = randomIn(kBounds, rng) - eye;
      const std::vector<int> seen = bricksAlong(bricks, eye, d * (1.0 / pbvo::length(d)));
      EXPECT_TRUE(isSubsequence(seen, order)) << "perspective, trial " << trial;
    }
    // Parallel rays of one direction from anywhere.
    Vec3d d{g(rng), g(rng), g(rng)};
    d = d * (1.0 / pbvo::length(d));
    const std::vector<int> along = bricks.frontToBackAlong(d);
    for (int r = 0; r < 20; ++r) {
      const Vec3d o = randomIn(kBounds, rng) - d * 10.0;
      EXPECT_TRUE(isSubsequence(bricksAlong(bricks, o, d), along)) << "parallel, trial " << trial;
    }
  }
}

// The scene of the distributed tests with the settings of one case, rendered whole and as n
// bricks composited front to back.
struct Split {
  pbvo::Image whole, parts;
};

Split renderSplit(const pbvo::Scene& scene, pbvo::RenderSettings s, int n) {
  Split out;
  out.whole = pbvo::render(scene, s);
  auto bricks = std::make_shared<const KdBricks>(scene.bounds(), n);
  std::vector<pbvo::RayImage> parts(static_cast<std::size_t>(n));
  for (int b = 0; b < n; ++b) {
    pbvo::RenderSettings p = s;
    p.part = pbvo::BrickPart{bricks, b};
    parts[static_cast<std::size_t>(b)] = pbvo::renderRays(scene, p);
  }
  std::vector<pbvo::RayImage> ordered;
  for (const int b : s.camera.type == pbvo::CameraSpec::Type::Perspective
                         ? bricks->frontToBack(s.camera.eye)
                         : bricks->frontToBackAlong(s.camera.at - s.camera.eye))
    ordered.push_back(parts[static_cast<std::size_t>(b)]);
  out.parts = pbvo::resolvePixels(pbvo::compositeRays(ordered));
  return out;
}

// max over pixels and channels of parts - whole (signed extremes).
std::pair<double, double> differenceRange(const Split& s) {
  double lo = 0, hi = 0;
  for (std::size_t i = 0; i < s.whole.rgba.size(); ++i) {
    const double d = static_cast<double>(s.parts.rgba[i]) - s.whole.rgba[i];
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  return {lo, hi};
}

class PartialRenders : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = pbvo::Scene::load(
        (std::filesystem::path(PBVO_SOURCE_DIR) / "scenes" / "distributed.yaml").string());
  }
  static void TearDownTestSuite() { scene_.reset(); }
  pbvo::RenderSettings settings() const {
    pbvo::RenderSettings s = pbvo::RenderSettings::from(*scene_);
    s.camera.width = s.camera.height = 48;
    return s;
  }
  static std::unique_ptr<pbvo::Scene> scene_;
};
std::unique_ptr<pbvo::Scene> PartialRenders::scene_;

TEST_F(PartialRenders, DvrBricksCompositeToTheWholeImage) {
  for (const bool refine : {false, true})
    for (const int n : {2, 3, 4}) {
      pbvo::RenderSettings s = settings();
      if (refine) s.render.refineThreshold = 0.02;
      const Split split = renderSplit(*scene_, s, n);
      const auto [lo, hi] = differenceRange(split);
      EXPECT_LE(std::max(-lo, hi), 1e-6) << n << " bricks, refine " << refine;
      double alpha = 0;
      for (std::size_t i = 3; i < split.whole.rgba.size(); i += 4)
        alpha += split.whole.rgba[i];
      EXPECT_GT(alpha, 100) << "the view shows the scene";
    }
}

TEST_F(PartialRenders, RefinementAtABrickFaceSeesTheSampleBeyondIt) {
  // Orthographic views along each axis put brick faces across every ray; the refined segments
  // next to a face need the neighbour in the other brick.
  for (int axis = 0; axis < 3; ++axis) {
    pbvo::RenderSettings s = settings();
    s.camera.type = pbvo::CameraSpec::Type::Orthographic;
    s.camera.viewHeight = 0.2;
    Vec3d d{0, 0, 0};
    d[axis] = 1;
    s.camera.at = Vec3d{-0.015, 0.11, 0};
    s.camera.eye = s.camera.at - d;
    s.camera.up = axis == 1 ? Vec3d{0, 0, 1} : Vec3d{0, 1, 0};
    s.render.refineThreshold = 0.02;
    const auto [lo, hi] = differenceRange(renderSplit(*scene_, s, 4));
    EXPECT_LE(std::max(-lo, hi), 1e-6) << "along axis " << axis;
  }
}

TEST_F(PartialRenders, IsoBricksGiveTheNearestHitWithItsDepth) {
  for (const int n : {2, 3, 4}) {
    pbvo::RenderSettings s = settings();
    s.render.mode = pbvo::RenderSpec::Mode::Iso;
    const Split split = renderSplit(*scene_, s, n);
    ASSERT_EQ(split.parts.depth.size(), split.whole.depth.size());
    std::size_t hits = 0;
    for (std::size_t i = 0; i < split.whole.depth.size(); ++i) {
      EXPECT_EQ(split.parts.depth[i], split.whole.depth[i]) << "pixel " << i;
      hits += std::isfinite(split.whole.depth[i]);
    }
    EXPECT_GT(hits, 300u);
    const auto [lo, hi] = differenceRange(split);
    EXPECT_LE(std::max(-lo, hi), 1e-6) << n << " bricks";
  }
}

TEST_F(PartialRenders, EarlyTerminationAddsAtMostOneMinusItsThreshold) {
  // Each brick stops where its own alpha reaches τ_e, never before the whole ray: 0 <= D - S <=
  // 1 - τ_e (render.hpp).
  for (const double et : {0.5, 0.9, 0.99}) {
    pbvo::RenderSettings s = settings();
    s.render.earlyTermination = et;
    const auto [lo, hi] = differenceRange(renderSplit(*scene_, s, 4));
    EXPECT_GE(lo, -1e-6) << et;
    EXPECT_LE(hi, 1 - et + 1e-6) << et;
    if (et == 0.5) {
      EXPECT_GT(hi, 1e-3) << "the bound is approached, not vacuous";
    }
  }
}

}  // namespace
