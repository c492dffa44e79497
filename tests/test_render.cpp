// The ray caster against analytic references (DVR of a constant-opacity sphere, iso-surface depth
// of a sphere), determinism over threads and skipping, image output, and cvg-render end to end.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <hwy/targets.h>
#include <tbb/global_control.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>

#include "pbvo/pbvo.hpp"
#include "project_scenes.hpp"
#include "sanitized.hpp"
#include "test_data.hpp"
#include "test_images.hpp"
#include "tool_run.hpp"

namespace {

namespace fs = std::filesystem;
using pbvo::Vec3d;
using pbvo::test::exrPixels;

std::unique_ptr<pbvo::Scene> sceneFrom(const fs::path& dir, const std::string& name,
                                       const std::string& text) {
  std::string t = text;
  const std::string data = (fs::path(PBVO_SOURCE_DIR) / "data").string();
  for (auto p = t.find("DATA"); p != std::string::npos; p = t.find("DATA"))
    t.replace(p, 4, data);
  std::ofstream(dir / name) << t;
  return pbvo::Scene::load((dir / name).string());
}

const char* kSphereScene = R"(
objects:
  s: {type: procedural, field: sphere, opacity: [[0, 0], [1e-12, 0.05], [1, 0.05]], color: [1, 1, 1]}
scene: s
camera: {type: orthographic, eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], up: [0, 1, 0], view_height: 1.2,
         width: 96, height: 96}
render: {mode: dvr, step: 0.02, reference_step: 0.02, early_termination: 1}
)";

// DVR of a sphere of constant opacity O0 = 0.05: alpha = 1 - (1 - O0)^(L / Δref), L the chord.
// With samples Δ apart the sampled length is within Δ of L, so |error| <= ln(1/(1 - O0)) Δ/Δref.
TEST(Render, DvrOfAConstantSphereMatchesTheChordFormula) {
  const auto dir = pbvo::test::scratchDir("render-dvr");
  const auto scene = sceneFrom(dir, "s.yaml", kSphereScene);
  const double o0 = 0.05, refStep = 0.02;
  for (const double factor : {1.0, 0.5, 0.25, 0.125}) {
    pbvo::RenderSettings s = pbvo::RenderSettings::from(*scene);
    s.render.step = refStep * factor;
    pbvo::RenderStats st;
    const auto t0 = std::chrono::steady_clock::now();
    const pbvo::Image im = pbvo::render(*scene, s, &st);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    double maxErr = 0, signedExponent = 0;
    int inside = 0;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        // The pixel centre's ray, computed here independently: orthographic, along -z.
        const double wx = 0.5 + ((x + 0.5) / im.width * 2 - 1) * 0.6,
                     wy = 0.5 + (1 - (y + 0.5) / im.height * 2) * 0.6;
        const double d2 = (wx - 0.5) * (wx - 0.5) + (wy - 0.5) * (wy - 0.5);
        const double chord = d2 < 0.25 ? 2 * std::sqrt(0.25 - d2) : 0;
        const double exact = 1 - std::pow(1 - o0, chord / refStep);
        const float* p = im.pixel(x, y);
        maxErr = std::max(maxErr, std::fabs(p[3] - exact));
        EXPECT_NEAR(p[0], p[3], 1e-6);  // white, premultiplied: colour = alpha
        if (chord == 0) {
          EXPECT_EQ(p[3], 0.0f);
        }
        if (chord > 0.1) {
          signedExponent +=
              std::log1p(-static_cast<double>(p[3])) / std::log1p(-o0) - chord / refStep;
          ++inside;
        }
      }
    const double bound = -std::log1p(-o0) * factor;
    std::cout << "DVR sphere: step = " << factor << " x reference: max |alpha error| " << maxErr
              << " (bound " << bound << "), mean sampled - exact length "
              << signedExponent / inside * refStep << ", render " << seconds << " s, " << st.samples
              << " samples\n";
    EXPECT_LE(maxErr, bound * (1 + 1e-6) + 1e-6);
    // No bias: the lattice samples the chord without a systematic offset (mean within Δ/20).
    EXPECT_LT(std::fabs(signedExponent / inside), 0.05 * factor);
  }
}

// Iso-surface O = τ of the sphere field F = 1 - 2|x - c|: a sphere of radius (1 - τ)/2. The hit
// is bisected to Δ·2⁻¹⁶; the depth is stored as float.
TEST(Render, IsoSurfaceDepthMatchesTheExactRaySphereDistance) {
  const auto dir = pbvo::test::scratchDir("render-iso");
  const auto scene = sceneFrom(dir, "s.yaml", R"(
objects:
  s: {type: procedural, field: sphere, color: [1, 1, 1]}
scene: s
camera: {type: perspective, eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], up: [0, 1, 0], fov: 20, width: 96, height: 96}
render: {mode: iso, iso: 0.5, step: 0.01}
)");
  const double radius = 0.25;
  for (const double step : {0.04, 0.02, 0.01, 0.005}) {
    pbvo::RenderSettings s = pbvo::RenderSettings::from(*scene);
    s.render.step = step;
    pbvo::RenderStats st;
    const pbvo::Image im = pbvo::render(*scene, s, &st);
    const pbvo::Camera cam(s.camera);
    double maxErr = 0;
    int hits = 0;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        const pbvo::Ray r = cam.ray(x + 0.5, y + 0.5);
        const Vec3d oc = r.origin - Vec3d{0.5, 0.5, 0.5};
        const double b = pbvo::dot(oc, r.direction), c = pbvo::dot(oc, oc) - radius * radius;
        const double disc = b * b - c;
        const float depth = im.depth[static_cast<std::size_t>(y) * im.width + x];
        if (disc <= 1e-9) {
          if (disc < -1e-9) {
            EXPECT_TRUE(std::isinf(depth));
          }
          continue;
        }
        if (std::isinf(depth)) {  // the lattice may step over a chord shorter than Δ
          EXPECT_LT(2 * std::sqrt(disc), step);
          continue;
        }
        ++hits;
        const double exact = -b - std::sqrt(disc);
        maxErr = std::max(maxErr, std::fabs(depth - exact));
        EXPECT_EQ(im.pixel(x, y)[3], 1.0f);
      }
    const double bound = step * 0x1p-16 + 2.5e-7;  // bisection + float depth (|t| < 4)
    std::cout << "iso sphere: step " << step << ": max |depth error| " << maxErr << " (bound "
              << bound << ") over " << hits << " hits, render " << st.seconds << " s, "
              << st.samples << " samples + " << st.refinements << " refinements\n";
    EXPECT_GT(hits, 1000);
    EXPECT_LE(maxErr, bound);
  }
}

TEST(Render, CameraRays) {
  pbvo::CameraSpec c;
  c.eye = {0, 0, 5};
  c.at = {0, 0, 0};
  c.fov = 90;
  c.width = 200;
  c.height = 100;
  const pbvo::Camera cam(c);
  const pbvo::Ray centre = cam.ray(100, 50);
  EXPECT_NEAR(centre.direction.z, -1, 1e-15);
  const pbvo::Ray top = cam.ray(100, 0);  // the top edge: fov/2 = 45° above the axis
  EXPECT_NEAR(std::atan2(top.direction.y, -top.direction.z) * 180 / M_PI, 45, 1e-12);
  const pbvo::Ray right = cam.ray(200, 50);  // square pixels: tan(half width) = 2 tan(45°)
  EXPECT_NEAR(right.direction.x / -right.direction.z, 2, 1e-12);
  c.up = {0, 0, 1};  // parallel to the view direction
  EXPECT_THROW(pbvo::Camera{c}, pbvo::Error);
}

// Where world point p lands on the image of camera c, in units of the half image (|u|, |v| <= 1
// inside), from the pinhole model of docs/scene-format.md, not from pbvo::Camera.
std::pair<double, double> projected(const pbvo::CameraSpec& c, const Vec3d& p) {
  const auto unit = [](const Vec3d& v) { return v * (1.0 / pbvo::length(v)); };
  const Vec3d f = unit(c.at - c.eye), r = unit(pbvo::cross(f, c.up)), u = pbvo::cross(r, f);
  const Vec3d d = p - c.eye;
  const double depth = pbvo::dot(d, f), tanV = std::tan(0.5 * c.fov * M_PI / 180);
  if (c.type == pbvo::CameraSpec::Type::Orthographic)
    return {pbvo::dot(d, r) / (0.5 * c.viewHeight * c.width / c.height),
            pbvo::dot(d, u) / (0.5 * c.viewHeight)};
  EXPECT_GT(depth, 0) << "a corner behind the eye";
  return {pbvo::dot(d, r) / depth / (tanV * c.width / c.height), pbvo::dot(d, u) / depth / tanV};
}

// framedCamera: every corner of the box inside the image with the margin, the widest one at the
// margin (the fit is tight), the eye outside the box; for flat, far-from-origin, tiny and huge
// boxes, wide and tall images, perspective and orthographic.
TEST(Render, TheFramedCameraFitsTheBoxTightly) {
  const std::vector<pbvo::Box3d> boxes{{{-1.32, -1.32, -0.32}, {1.32, 1.32, 0.32}},
                                       {{1e6, 2e6, -3e6}, {1e6 + 2, 2e6 + 1, -3e6 + 0.5}},
                                       {{0, 0, 0}, {1e-6, 2e-6, 1e-6}},
                                       {{-5e4, 0, 0}, {5e4, 1e3, 1e4}}};
  for (const pbvo::Box3d& box : boxes)
    for (const auto& [w, h] : {std::pair{512, 512}, {800, 200}, {200, 600}})
      for (const auto type : {pbvo::CameraSpec::Type::Perspective,
                              pbvo::CameraSpec::Type::Orthographic}) {
        pbvo::CameraSpec base;
        base.width = w;
        base.height = h;
        base.type = type;
        const pbvo::CameraSpec c = pbvo::framedCamera(box, base);
        EXPECT_FALSE(box.contains(c.eye));
        EXPECT_EQ(c.fov, base.fov);
        EXPECT_EQ(c.at, (box.lo + box.hi) * 0.5);
        double widest = 0;
        for (int k = 0; k < 8; ++k) {
          const Vec3d corner{(k & 1) ? box.hi.x : box.lo.x, (k & 2) ? box.hi.y : box.lo.y,
                             (k & 4) ? box.hi.z : box.lo.z};
          const auto [u, v] = projected(c, corner);
          widest = std::max({widest, std::fabs(u), std::fabs(v)});
        }
        EXPECT_LE(widest, 1 / 1.1 * (1 + 1e-7)) << w << "x" << h;
        EXPECT_GE(widest, 1 / 1.1 * (1 - 1e-7)) << w << "x" << h;
        // The 3/4 view: the eye 30° above the centre, 45° around the up axis from the front.
        // (Within the rounding of eye = at + d·direction: a few ulps of |at| over |d|.)
        const double d = pbvo::length(c.eye - c.at), tol = 1e-14 * (1 + (1 + pbvo::length(c.at)) / d);
        const Vec3d toEye = (c.eye - c.at) * (1.0 / d);
        EXPECT_NEAR(toEye.y, 0.5, tol);
        EXPECT_NEAR(toEye.x, toEye.z, tol);
      }
  pbvo::CameraSpec base;
  EXPECT_EQ(pbvo::framedCamera(pbvo::Box3d{}, base).eye, base.eye);  // empty: unchanged
}

// A scene without a camera section renders framed: the camera the stats name is the framed one
// of the scene's bounds, and the image is covered; with a camera section it is the scene's, and
// frameCamera refits it.
TEST(Render, ASceneWithoutACameraFramesItsBounds) {
  const auto scene = pbvo::Scene::fromYaml(R"(
objects:
  s: {type: procedural, field: sphere, bbox: [[1000, 2000, 3000], [1002, 2001, 3000.5]],
      opacity: [[0, 0], [1e-12, 0.5], [1, 0.5]]}
scene: s
render: {step: 0.05}
)");
  pbvo::RenderSettings s = pbvo::RenderSettings::from(*scene);
  EXPECT_TRUE(s.frameCamera);
  s.camera.width = s.camera.height = 48;
  pbvo::RenderStats st;
  const pbvo::Image image = pbvo::render(*scene, s, &st);
  EXPECT_TRUE(st.cameraFramed);
  EXPECT_EQ(st.camera.eye, pbvo::framedCamera(scene->bounds(), s.camera).eye);
  EXPECT_GT(st.coveredRays, 48u * 48 / 8);  // the ellipsoid in a flat box seen at 3/4
  EXPECT_EQ(pbvo::emptyImageReason(st, s.render), "");
  // The centre pixel sees the sphere, a corner pixel does not.
  EXPECT_GT(image.pixel(24, 24)[3], 0.5f);
  EXPECT_EQ(image.pixel(0, 0)[3], 0.0f);
}

// An image no ray covered says why: the camera looks past the scene; the rays meet no object's
// box; every sample had O = 0; the iso threshold is above the largest O met (named). A covered
// image says nothing.
TEST(Render, AnEmptyImageSaysWhy) {
  const auto scene = [](const std::string& opacity) {
    return pbvo::Scene::fromYaml(R"(
objects:
  c: {type: procedural, field: constant, value: 0.6, bbox: [[0, 0, 0], [1, 1, 1]], opacity: )" +
                                 opacity + R"(}
  far: {type: procedural, field: constant, value: 1, bbox: [[5, 5, 5], [6, 6, 6]]}
scene: union(c, far)
camera: {eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], fov: 20, width: 16, height: 16}
render: {step: 0.05}
)");
  };
  const auto reason = [](const pbvo::Scene& sc, const pbvo::RenderSettings& s) {
    pbvo::RenderStats st;
    pbvo::render(sc, s, &st);
    return pbvo::emptyImageReason(st, s.render);
  };
  const auto identity = scene("[[0, 0], [1, 1]]");
  pbvo::RenderSettings s = pbvo::RenderSettings::from(*identity);
  EXPECT_EQ(reason(*identity, s), "");
  s.render.mode = pbvo::RenderSpec::Mode::Iso;
  EXPECT_EQ(reason(*identity, s),
            "the iso threshold 0.95 is above the largest O met along the rays, 0.6: set "
            "render.iso (cvg-render --iso) below it");
  s.render.iso = 0.55;
  EXPECT_EQ(reason(*identity, s), "");
  const auto zero = scene("[[0, 0], [1, 0]]");
  pbvo::RenderSettings z = pbvo::RenderSettings::from(*zero);
  z.skipping = pbvo::Skipping::None;  // value-ranges skipping would leave no sample at all
  EXPECT_NE(reason(*zero, z).find("had O = 0 through the objects' transfer functions"),
            std::string::npos)
      << reason(*zero, z);
  z.camera.eye = {0.5, 0.5, 10};  // looking away from the scene
  z.camera.at = {0.5, 0.5, 20};
  EXPECT_NE(reason(*zero, z).find("no ray met the scene's bounds"), std::string::npos)
      << reason(*zero, z);
  // Rays through the bounds between the two boxes: no object's box on their way.
  z.skipping = pbvo::Skipping::Boxes;
  z.camera.eye = {3, 3, 10};
  z.camera.at = {3, 3, 0};
  z.camera.fov = 1;
  EXPECT_NE(reason(*zero, z).find("none met an object's box"), std::string::npos)
      << reason(*zero, z);
}

pbvo::Image renderWith(const pbvo::Scene& scene, int threads, bool skip,
                       pbvo::RenderSpec::Mode mode, pbvo::RenderStats* st = nullptr,
                       int tile = 16) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  pbvo::RenderSettings s = pbvo::RenderSettings::from(scene);
  s.camera.width = 64;
  s.camera.height = 64;
  s.skipping = skip ? pbvo::Skipping::ValueRanges : pbvo::Skipping::None;
  s.render.mode = mode;
  s.render.tileSize = tile;
  return pbvo::render(scene, s, st);
}

bool identical(const pbvo::Image& a, const pbvo::Image& b) {
  return a.rgba.size() == b.rgba.size() &&
         std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * 4) == 0 &&
         a.depth.size() == b.depth.size() &&
         (a.depth.empty() || std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * 4) == 0);
}

// The render modes as docs/scene-format.md names them, in RenderSpec::Mode's order; each name
// and its mode map to each other, and an unknown name to none.
TEST(Render, ModeNamesMatchTheDocumentedModes) {
  EXPECT_EQ(pbvo::renderModeNames(), (std::vector<std::string>{"dvr", "iso", "project"}));
  EXPECT_EQ(pbvo::parseRenderMode("dvr"), pbvo::RenderSpec::Mode::Dvr);
  EXPECT_EQ(pbvo::parseRenderMode("iso"), pbvo::RenderSpec::Mode::Iso);
  EXPECT_EQ(pbvo::parseRenderMode("project"), pbvo::RenderSpec::Mode::Project);
  for (const std::string& name : pbvo::renderModeNames()) {
    const auto mode = pbvo::parseRenderMode(name);
    ASSERT_TRUE(mode) << name;
    EXPECT_EQ(pbvo::toString(*mode), name);
  }
  EXPECT_FALSE(pbvo::parseRenderMode("fast"));
  EXPECT_FALSE(pbvo::parseRenderMode("DVR"));
}

// The mode registry lists the modes in RenderSpec::Mode's order, each with a synopsis, and every
// row has an integrator (or, object-order, its own loop): a render in each mode succeeds, on a
// procedural sphere for the ray-marched modes and on points for project.
TEST(Render, EveryRegisteredModeHasAnIntegrator) {
  EXPECT_EQ(pbvo::renderModes().names(), pbvo::renderModeNames());
  EXPECT_EQ(pbvo::renderModes().unknownMessage("dvx"),
            "unknown render mode 'dvx' (expected dvr, iso or project); did you mean 'dvr'?");
  const auto dir = pbvo::test::scratchDir("render-modes");
  const auto sphere = sceneFrom(dir, "s.yaml", kSphereScene);
  pbvo::SceneBuilder b;
  pbvo::PointObject p;
  p.points = std::make_shared<const pbvo::PointSet>(
      std::vector<pbvo::Vec3d>{{0.4, 0.5, 0.5}, {0.6, 0.5, 0.5}}, std::vector<double>{0.2, 0.2},
      std::vector<double>{1.0, 1.0});
  p.blend = pbvo::Blend::sum();
  b.points("p", p);
  b.scene("p");
  const auto points = b.build();
  int k = 0;
  for (const pbvo::RenderModeRow& row : pbvo::renderModes()) {
    SCOPED_TRACE(row.name);
    EXPECT_EQ(static_cast<int>(row.mode), k++);
    EXPECT_FALSE(row.synopsis.empty());
    const pbvo::Scene* scene = row.objectOrder ? points.get() : sphere.get();
    pbvo::RenderSettings s = pbvo::RenderSettings::from(*scene);
    s.camera.width = s.camera.height = 8;
    s.render.mode = row.mode;
    const pbvo::Image image = pbvo::render(*scene, s);
    EXPECT_EQ(image.width, 8);
  }
}

// n balls drawn from `rng`: centres uniform in [lo, hi]³, radii in [r0, r1], values in [0.5, 2].
struct RandomBalls {
  std::vector<pbvo::Vec3d> positions;
  std::vector<double> radii, values;
};
RandomBalls randomBalls(std::uint64_t seed, int n, double lo, double hi, double r0, double r1) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> at(lo, hi), radius(r0, r1), value(0.5, 2.0);
  RandomBalls balls;
  for (int i = 0; i < n; ++i) {
    balls.positions.push_back({at(rng), at(rng), at(rng)});
    balls.radii.push_back(radius(rng));
    balls.values.push_back(value(rng));
  }
  return balls;
}

// The scene of one point object (`kernel`, blend sum) seen by `camera`, and its settings in
// render mode project.
std::pair<std::unique_ptr<pbvo::Scene>, pbvo::RenderSettings> projectionScene(
    std::shared_ptr<const pbvo::PointSet> points, const char* kernel,
    const pbvo::CameraSpec& camera) {
  pbvo::PointObject p;
  p.points = std::move(points);
  p.kernel = pbvo::Kernel::parse(kernel);
  p.blend = pbvo::Blend::sum();
  pbvo::SceneBuilder b;
  b.points("p", p);
  b.scene("p");
  b.camera(camera);
  std::unique_ptr<pbvo::Scene> scene = b.build();
  pbvo::RenderSettings s = pbvo::RenderSettings::from(*scene);
  s.render.mode = pbvo::RenderSpec::Mode::Project;
  return {std::move(scene), s};
}

// Render mode project draws orthographic balls four rays at a time with the widest SIMD target
// the processor has (render/ball_rows.cpp, Highway's run-time dispatch); every target libpbvo is
// built for must give the same columns: each the closed-form total (∫ column dA = Σ A_j H_j³
// ∫ ω d³x, Wendland C2's ∫ ω d³x = 2π/21 on the unit ball) and each other's to rounding, with the
// same crossings. 150² pixels of 2 × 2 rays are 5 × 5 tiles of 64² rays: tile edges cut balls.
TEST(Render, ProjectionColumnsAgreeOnEverySimdTarget) {
  const RandomBalls balls = randomBalls(11, 300, 0.25, 0.75, 0.04, 0.09);
  const auto points = std::make_shared<const pbvo::PointSet>(balls.positions, balls.radii,
                                                             balls.values);
  double mass = 0;  // with the stored (float) radii and values
  for (std::size_t i = 0; i < points->size(); ++i)
    mass += points->value(i) * std::pow(points->radius(i), 3) * 2 * std::numbers::pi / 21;
  pbvo::CameraSpec camera;
  camera.type = pbvo::CameraSpec::Type::Orthographic;
  camera.eye = {0.5, 0.5, 3};
  camera.at = {0.5, 0.5, 0.5};
  camera.viewHeight = 1.2;
  camera.width = camera.height = 150;
  camera.spp = 4;  // 300² rays: a ball's radius is 10 to 22 of them
  const auto [scene, s] = projectionScene(points, "wendland", camera);
  std::vector<std::vector<float>> columns;
  std::vector<std::uint64_t> crossings;
  for (const std::int64_t target : {HWY_AVX2, HWY_EMU128}) {
    if (!(hwy::SupportedTargets() & target)) continue;
    SCOPED_TRACE(hwy::TargetName(target));
    hwy::SetSupportedTargetsForTest(target);
    pbvo::RenderStats stats;
    const pbvo::Image image = pbvo::render(*scene, s, &stats);
    hwy::SetSupportedTargetsForTest(0);
    double sum = 0;
    for (const float c : image.column) sum += c;
    const double pixel = camera.viewHeight / camera.height;
    EXPECT_NEAR(sum * pixel * pixel / mass, 1.0, 1e-6);
    columns.push_back(image.column);
    crossings.push_back(stats.samples);
  }
  ASSERT_FALSE(columns.empty());
  const float top = *std::max_element(columns[0].begin(), columns[0].end());
  for (std::size_t t = 1; t < columns.size(); ++t) {
    EXPECT_EQ(crossings[t], crossings[0]);
    for (std::size_t i = 0; i < columns[0].size(); ++i)
      ASSERT_NEAR(columns[t][i], columns[0][i], 1e-6 * top) << "pixel " << i;
  }
}

// Render mode project draws the balls a batch of 2^17 at a time (orthographic rays): 300,000
// balls are three batches, and a projection is linear in its balls, so the columns of two
// halves, each with batches of its own, add up to the whole's.
TEST(Render, ProjectionBatchesAddUpToTheWhole) {
  const RandomBalls balls = randomBalls(5, 300000, 0.1, 0.9, 0.01, 0.03);
  pbvo::CameraSpec camera;
  camera.type = pbvo::CameraSpec::Type::Orthographic;
  camera.eye = {0.4, 0.6, 3};
  camera.at = {0.5, 0.5, 0.5};
  camera.width = camera.height = 96;
  const auto columns = [&](std::size_t from, std::size_t to) {
    const auto part = [&](const auto& v) { return std::vector(v.begin() + from, v.begin() + to); };
    const auto [scene, s] = projectionScene(
        std::make_shared<const pbvo::PointSet>(part(balls.positions), part(balls.radii),
                                               part(balls.values)),
        "m4", camera);
    pbvo::RenderStats stats;
    pbvo::Image image = pbvo::render(*scene, s, &stats);
    return std::pair{image.column, stats.samples};
  };
  const auto whole = columns(0, 300000), first = columns(0, 140000), second = columns(140000, 300000);
  EXPECT_EQ(whole.second, first.second + second.second);  // the same crossings
  const float top = *std::max_element(whole.first.begin(), whole.first.end());
  ASSERT_GT(top, 0.0f);
  for (std::size_t i = 0; i < whole.first.size(); ++i)
    ASSERT_NEAR(first.first[i] + second.first[i], whole.first[i], 1e-6 * top) << "pixel " << i;
}

// The skipping levels as cvg-render --skip and the stats JSON name them, in Skipping's order.
TEST(Render, SkippingLevelsAreRegistryRows) {
  EXPECT_EQ(pbvo::skippingNames(),
            (std::vector<std::string>{"none", "boxes", "occupancy", "value-ranges"}));
  int k = 0;
  for (const pbvo::SkippingRow& row : pbvo::skippingLevels()) {
    SCOPED_TRACE(row.name);
    EXPECT_EQ(static_cast<int>(row.level), k++);
    EXPECT_FALSE(row.synopsis.empty());
    EXPECT_EQ(pbvo::parseSkipping(row.name), row.level);
    EXPECT_EQ(pbvo::skippingName(row.level), row.name);
  }
  EXPECT_FALSE(pbvo::parseSkipping("all"));
  EXPECT_EQ(pbvo::skippingName(pbvo::RenderSettings{}.skipping), "value-ranges");
}

// Δ: the scene's (or command line's) render.step, else half the smallest feature; the step a
// render takes and reports.
TEST(Render, TheDefaultStepIsHalfTheSmallestFeature) {
  const auto dir = pbvo::test::scratchDir("render-default-step");
  const auto scene = sceneFrom(dir, "s.yaml", kSphereScene);
  pbvo::RenderSettings s = pbvo::RenderSettings::from(*scene);
  EXPECT_EQ(pbvo::renderStep(*scene, s.render), 0.02);
  s.render.step.reset();
  s.camera.width = s.camera.height = 8;
  EXPECT_EQ(pbvo::renderStep(*scene, s.render), 0.5 * scene->smallestFeature());
  pbvo::RenderStats st;
  pbvo::render(*scene, s, &st);
  EXPECT_EQ(st.step, 0.5 * scene->smallestFeature());
  EXPECT_FALSE(st.stepFromScene);
}

// The example scene (points, procedural cylinder, MRI volume, transforms, difference and union):
// bit-identical for 1 and 2 threads, any tile size, and with skipping on or off, in every mode.
// The smallest feature and what set it: a constant clipping box sets none (the points' radius
// sets the step), a random field its finest lattice cell 1 / ((R - 1) λ^(octaves - 1)), a shape
// 1/256 of its box, each scaled to the world by its box; constants alone: 1/256 of the bounds.
TEST(Render, TheSmallestFeatureNamesTheObjectThatSetIt) {
  const auto scene = [](const std::string& objects, const std::string& root) {
    return pbvo::Scene::fromYaml("objects:\n" + objects + "scene: " + root + "\n");
  };
  const std::string clip =
      "  clip: {type: procedural, field: constant, value: 1, bbox: [[0, 0, 0], [2, 2, 2]]}\n";
  const std::string shape =
      "  ball: {type: procedural, field: sphere, bbox: [[0, 0, 0], [0.5, 0.5, 0.5]]}\n";
  const std::string noise =
      "  fbm: {type: procedural, field: random, resolution: 9, octaves: 3, lacunarity: 2, "
      "bbox: [[0, 0, 0], [4, 4, 4]]}\n";
  const auto clipped = scene(clip + shape, "intersection(ball, clip)");
  EXPECT_EQ(clipped->smallestFeature(), 0.5 / 256);
  EXPECT_EQ(clipped->smallestFeatureOrigin(), "object 'ball': 1/256 of the sphere field's box");
  const auto noisy = scene(clip + noise, "intersection(fbm, clip)");
  EXPECT_DOUBLE_EQ(noisy->smallestFeature(), 4.0 / (8 * 4));
  EXPECT_EQ(noisy->smallestFeatureOrigin(),
            "object 'fbm': finest lattice cell of the random field");
  const auto alone = scene(clip, "clip");
  EXPECT_EQ(alone->smallestFeature(), 2.0 / 256);
  EXPECT_EQ(alone->smallestFeatureOrigin(),
            "1/256 of the scene's bounds (no object has a smaller feature)");
}

TEST(Render, BitIdenticalAcrossThreadsTilesAndSkipping) {
  const auto scene =
      pbvo::Scene::load((fs::path(PBVO_SOURCE_DIR) / "scenes" / "example.yaml").string());
  for (const std::string& name : pbvo::test::rayMarchedModeNames()) {
    SCOPED_TRACE(name);
    const pbvo::RenderSpec::Mode mode = *pbvo::parseRenderMode(name);
    pbvo::RenderStats skipped, full;
    const pbvo::Image a = renderWith(*scene, 1, true, mode, &skipped);
    const pbvo::Image b = renderWith(*scene, 2, true, mode, nullptr, 7);
    const pbvo::Image c = renderWith(*scene, 2, false, mode, &full);
    EXPECT_TRUE(identical(a, b)) << "threads/tiles changed the image";
    EXPECT_TRUE(identical(a, c)) << "skipping changed the image";
    EXPECT_GT(skipped.samplesSkipped, 0u);
    EXPECT_EQ(full.samplesSkipped, 0u);
    EXPECT_LT(skipped.samples, full.samples);
    double coverage = 0;
    for (std::size_t i = 3; i < a.rgba.size(); i += 4)
      coverage += a.rgba[i];
    EXPECT_GT(coverage, 100.0) << "the image is almost empty";
  }
}

// Ray sweeps against one index query per sample, and skipping against none, on every scene of
// scenes/ in every mode: the same image bit for bit (the sweeps find exactly the influences an
// index finds, Scene:: evaluateOnRay), with the sweeps answering at least 90% of the point queries
// (all but the central differences of iso shading) and testing fewer candidates.
TEST(Render, RaySweepsGiveTheImageOfIndexQueriesOnEveryScene) {
  int swept = 0;
  std::map<std::string, int> gains;  // renders where a level evaluated fewer samples
  for (const auto& entry : fs::directory_iterator(fs::path(PBVO_SOURCE_DIR) / "scenes")) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().filename().string());
    const auto scene = pbvo::test::loadProjectScene(entry.path());
    for (const std::string& name : pbvo::test::rayMarchedModeNames()) {
      SCOPED_TRACE(name);
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
      pbvo::RenderSettings s = pbvo::RenderSettings::from(*scene);
      s.camera.width = s.camera.height = pbvo::test::kSanitized ? 24 : 40;
      s.render.mode = *pbvo::parseRenderMode(name);
      pbvo::RenderStats on, off;
      s.sweep = true;
      const pbvo::Image a = pbvo::render(*scene, s, &on);
      s.sweep = false;
      const pbvo::Image b = pbvo::render(*scene, s, &off);
      EXPECT_TRUE(identical(a, b)) << "the ray sweeps changed the image";
      // Every level of skipping (boxes, point occupancy, volume value ranges) leaves the image
      // as it is, and each level evaluates at most the samples of the one below it.
      std::uint64_t evaluated = std::numeric_limits<std::uint64_t>::max();
      for (const std::string& level : pbvo::skippingNames()) {
        SCOPED_TRACE(level);
        pbvo::RenderStats st;
        s.skipping = *pbvo::parseSkipping(level);
        EXPECT_TRUE(identical(a, pbvo::render(*scene, s, &st))) << "skipping changed the image";
        if (s.skipping == pbvo::Skipping::None) {
          EXPECT_EQ(st.samplesSkipped, 0u);
        }
        EXPECT_LE(st.samples, evaluated);
        gains[level] += st.samples < evaluated;
        evaluated = st.samples;
      }
      EXPECT_EQ(evaluated, off.samples);  // the default is the last level
      EXPECT_EQ(off.counters.sweptQueries, 0u);
      EXPECT_EQ(on.counters.pointQueries, off.counters.pointQueries);
      EXPECT_EQ(on.counters.influences, off.counters.influences);
      EXPECT_LE(on.counters.candidates, off.counters.candidates);
      if (off.counters.pointQueries > 0) {  // a scene of volumes alone has no point queries
        EXPECT_GT(on.counters.sweptQueries, on.counters.pointQueries * 9 / 10);
      }
      swept += on.counters.sweptQueries > 0;
    }
  }
  EXPECT_GE(swept, 20) << "renders with point objects";
  for (const char* level : {"boxes", "occupancy", "value-ranges"})
    EXPECT_GT(gains[level], 0) << level << " skipped nothing in any render";
}

// Runs of samples (Scene::evaluateRun) of any length, on 1 and 2 threads, give the image of one
// index query per sample bit for bit: the paper's Plate II(c) (per-point colours, shading), the
// bunny iso-surface (bisection and shading back within a run) and the DVR with refinement of
// the example scene, in every mode. A longer run takes fewer runs, so they do differ in work.
TEST(Render, RunsOfEveryLengthGiveTheImageOfIndexQueries) {
  for (const char* file : {"plate2c.yaml", "figure3.yaml", "example.yaml"}) {
    SCOPED_TRACE(file);
    const auto scene = pbvo::test::loadProjectScene(fs::path(PBVO_SOURCE_DIR) / "scenes" / file);
    for (const std::string& name : pbvo::test::rayMarchedModeNames()) {
      SCOPED_TRACE(name);
      pbvo::RenderSettings s = pbvo::RenderSettings::from(*scene);
      s.camera.width = s.camera.height = pbvo::test::kSanitized ? 16 : 32;
      s.render.mode = *pbvo::parseRenderMode(name);
      if (s.render.mode == pbvo::RenderSpec::Mode::Dvr) s.render.refineThreshold = 0.05;
      const pbvo::Image reference = pbvo::render(*scene, s);
      s.sweep = true;
      for (const std::uint32_t run : {1u, 3u, 32u, 256u})
        for (const int threads : {1, 2}) {
          SCOPED_TRACE(std::to_string(run) + " samples per run, " + std::to_string(threads) +
                       " threads");
          tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
          s.runSamples = run;
          pbvo::RenderStats st;
          EXPECT_TRUE(identical(reference, pbvo::render(*scene, s, &st)));
          // One sample per run leaves refinement's points in the segment before a run to the
          // indexes (the sweep has moved past them).
          if (run > 1) {
            EXPECT_GT(st.counters.sweptQueries, st.counters.pointQueries / 2);
          }
        }
    }
  }
  const auto scene = pbvo::test::loadProjectScene(fs::path(PBVO_SOURCE_DIR) / "scenes" / "figure3.yaml");
  pbvo::RenderSettings bad = pbvo::RenderSettings::from(*scene);
  bad.sweep = true;
  for (const std::uint32_t run : {0u, 257u}) {
    bad.runSamples = run;
    EXPECT_THROW(pbvo::render(*scene, bad), pbvo::Error);
  }
}

// Small balls get a finer occupancy grid (cells about 2 r_max wide, up to 256³): along the
// central ray of a sphere of balls of radius 0.001 (a shell crossed twice at normal incidence)
// the marked cells span at most 2r + 4 cells per shell, 0.0114 at 256 cells over the 0.6 wide
// domain; 64³ cells (0.0094 wide) mark at least 2r + 2 cells = 0.0208 per shell (40 samples of
// step 0.001 for both, measured with the rule forced to 64). The image is the one without
// skipping.
TEST(Render, SmallBallsGetAFinerOccupancyGridAndTheSameImage) {
  const auto dir = pbvo::test::scratchDir("render-fine-occupancy");
  std::vector<pbvo::Vec3d> pts = pbvo::randomPointsOnSphere(4000, 7, 0.3, {0.5, 0.5, 0.5});
  pts.push_back({0.5, 0.5, 0.8});  // the poles the central ray crosses
  pts.push_back({0.5, 0.5, 0.2});
  {
    std::ofstream os(dir / "sphere.xyz");
    os.precision(17);
    for (const pbvo::Vec3d& p : pts)
      os << p.x << " " << p.y << " " << p.z << "\n";
  }
  std::ofstream(dir / "s.yaml") << R"(
objects:
  s: {type: points, file: sphere.xyz, radius: 0.001, opacity: [[0, 0], [1, 0.5]]}
scene: s
camera: {type: orthographic, eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], up: [0, 1, 0], view_height: 0.001,
         width: 1, height: 1}
render: {mode: dvr, step: 0.001}
)";
  const auto scene = pbvo::Scene::load((dir / "s.yaml").string());
  pbvo::RenderSettings s = pbvo::RenderSettings::from(*scene);
  pbvo::RenderStats fine, none;
  const pbvo::Image a = pbvo::render(*scene, s, &fine);
  s.skipping = pbvo::Skipping::None;
  const pbvo::Image b = pbvo::render(*scene, s, &none);
  EXPECT_TRUE(identical(a, b));
  EXPECT_GT(a.pixel(0, 0)[3], 0.0f);  // the ray meets the pole balls
  EXPECT_GT(fine.samples, 0u);
  // Two shells of at most 11.4 samples each, plus one step of padding at both ends of each.
  EXPECT_LE(fine.samples, 27u);
  EXPECT_GT(none.samples, 500u);
}

// Balls wide against the grid (radius 0.1 over a 1.0 wide domain: 64 cells of 0.0156, a ball's box
// 13-16 cells per axis) are marked through the grid's difference array, small ones (0.005) cell by
// cell. Two clusters at x in [0, 0.3] and [0.7, 1] each mark at most 0.3 + 3 cells = 0.347 of a
// ray along x, so with skipping at most 0.69 of the samples of the unskipped march are taken (plus
// a step of padding per run); the images are identical, so no covered cell went unmarked.
TEST(Render, WideBallsAreMarkedInTheOccupancyGridWithoutGaps) {
  const auto dir = pbvo::test::scratchDir("render-wide-occupancy");
  {
    std::ofstream os(dir / "clusters.ply");
    os.precision(17);
    const int n = 600;
    os << "ply\nformat ascii 1.0\nelement vertex " << n << "\n";
    for (const char* name : {"x", "y", "z", "s"})
      os << "property double " << name << "\n";
    os << "end_header\n";
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < n; ++i) {
      const double x0 = i % 2 ? 0.8 : 0.1;
      const double s = i % 3 ? 0.0 : 1.0;  // every third ball is wide
      os << x0 + 0.1 * u(rng) << " " << 0.3 + 0.4 * u(rng) << " " << 0.3 + 0.4 * u(rng) << " " << s
         << "\n";
    }
  }
  const auto scene = sceneFrom(dir, "c.yaml", R"(
objects:
  c: {type: points, file: clusters.ply, radius: {from: s, map: [0, 1, 0.005, 0.1]},
      opacity: [[0, 0], [1, 0.05]]}
scene: c
camera: {type: orthographic, eye: [3, 0.5, 0.5], at: [0.5, 0.5, 0.5], up: [0, 1, 0], view_height: 0.7,
         width: 24, height: 24}
render: {mode: dvr, step: 0.005, early_termination: 1}
)");
  pbvo::RenderStats on, off;
  const pbvo::Image a = renderWith(*scene, 2, true, pbvo::RenderSpec::Mode::Dvr, &on);
  const pbvo::Image b = renderWith(*scene, 2, false, pbvo::RenderSpec::Mode::Dvr, &off);
  EXPECT_TRUE(identical(a, b));
  EXPECT_GT(a.pixel(12, 12)[3], 0.0f);
  EXPECT_LE(on.samples, 0.75 * off.samples) << on.samples << " of " << off.samples;
}

// Only the cells of the occupancy grid that balls reach are sampled: a point-only scene skips most.
TEST(Render, EmptySegmentsOfPointObjectsAreSkippedExactly) {
  const auto dir = pbvo::test::scratchDir("render-points");
  const auto scene = sceneFrom(dir, "b.yaml", R"(
data_path: [DATA]
objects:
  bunny: {type: points, file: stanford-bunny/bun_zipper.ply, radius: {from: confidence, map: [0, 1, 0.002, 0.006]},
          opacity: [[0, 0], [1, 0.3]]}
scene: bunny
camera: {eye: [-0.017, 0.11, 0.4], at: [-0.017, 0.11, 0], up: [0, 1, 0], fov: 30}
render: {mode: dvr, step: 0.001}
)");
  pbvo::RenderStats on, off;
  const pbvo::Image a = renderWith(*scene, 2, true, pbvo::RenderSpec::Mode::Dvr, &on);
  const pbvo::Image b = renderWith(*scene, 2, false, pbvo::RenderSpec::Mode::Dvr, &off);
  EXPECT_TRUE(identical(a, b));
  std::cout << "bunny DVR 64x64: samples evaluated " << on.samples << " with skipping, "
            << off.samples << " without; " << on.seconds << " s vs " << off.seconds << " s\n";
  EXPECT_LT(on.samples * 2, off.samples);
}

TEST(Render, RefusesAStepFarBelowTheSceneSize) {
  const auto dir = pbvo::test::scratchDir("render-step");
  const auto scene = sceneFrom(dir, "s.yaml", kSphereScene);
  pbvo::RenderSettings s = pbvo::RenderSettings::from(*scene);
  s.render.step = 1e-9;
  try {
    pbvo::render(*scene, s);
    ADD_FAILURE();
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("choose a larger render.step"), std::string::npos)
        << e.what();
  }
  s.render.step = 0.01;
  s.camera.spp = 3;
  EXPECT_THROW(pbvo::render(*scene, s), pbvo::Error);
}

TEST(Render, RefinementSettingsAreValidatedAndCountInTheSampleLimit) {
  const auto dir = pbvo::test::scratchDir("render-refine");
  const auto scene = sceneFrom(dir, "s.yaml", kSphereScene);
  const auto message = [&](const pbvo::RenderSettings& s) {
    try {
      pbvo::render(*scene, s);
    } catch (const pbvo::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  pbvo::RenderSettings s = pbvo::RenderSettings::from(*scene);
  s.camera.width = s.camera.height = 4;
  s.render.mode = pbvo::RenderSpec::Mode::Dvr;
  s.render.step = 0.01;
  s.render.refineThreshold = 0.0;
  EXPECT_EQ(message(s), "render: refine_threshold must be in (0, 1], got 0");
  s.render.refineThreshold = 0.1;
  s.render.refineFactor = 1;
  EXPECT_EQ(message(s), "render: refine_factor must be in [2, 1024], got 1");
  // The diagonal over the step, times refine_factor + 1, must stay within maxSamplesPerRay.
  s.render.refineFactor = 1024;
  const double diagonal = pbvo::length(scene->bounds().extent());
  s.maxSamplesPerRay = static_cast<std::uint64_t>(std::floor(diagonal / 0.01 * 1025));
  EXPECT_EQ(message(s).find("render: step 0.01 with refine_factor 1024 would take up to"), 0u)
      << message(s);
  s.maxSamplesPerRay = static_cast<std::uint64_t>(std::ceil(diagonal / 0.01 * 1025));
  EXPECT_EQ(message(s), "no error");
}

TEST(Render, ImageFiles) {
  const auto dir = pbvo::test::scratchDir("render-files");
  pbvo::Image im(3, 2, true);
  float* p = im.pixel(1, 0);
  p[0] = 0.25f, p[1] = 0.5f, p[2] = 0.0f, p[3] = 0.5f;  // premultiplied
  im.depth[1] = 2.5f;
  const pbvo::Rgbd bg{0.0, 0.0, 1.0};
  for (const char* name : {"a.png", "a.exr", "a.tif"})
    pbvo::writeImage((dir / name).string(), im, bg);
  auto in = OIIO::ImageInput::open((dir / "a.exr").string());
  ASSERT_TRUE(in);
  EXPECT_EQ(in->spec().nchannels, 5);
  EXPECT_EQ(in->spec().channelnames[4], "Z");
  std::vector<float> exr(3 * 2 * 5);
  in->read_image(0, 0, 0, 5, OIIO::TypeDesc::FLOAT, exr.data());
  EXPECT_EQ(exr[5 + 0], 0.25f);
  EXPECT_EQ(exr[5 + 3], 0.5f);
  EXPECT_EQ(exr[5 + 4], 2.5f);
  EXPECT_TRUE(std::isinf(exr[4]));
  in = OIIO::ImageInput::open((dir / "a.png").string());
  ASSERT_TRUE(in);
  std::vector<unsigned char> png(3 * 2 * 4);
  in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, png.data());
  // Composited over blue: C + (1 - A)·bg = (0.25, 0.5, 0.5), alpha 255.
  EXPECT_EQ(png[4 + 0], 64);
  EXPECT_EQ(png[4 + 1], 128);
  EXPECT_EQ(png[4 + 2], 128);
  EXPECT_EQ(png[4 + 3], 255);
  EXPECT_EQ(png[2], 255);  // an empty pixel shows the background
  // JPEG: RGB composited like PNG, lossy (within a few levels on a flat 16 x 16 image).
  pbvo::Image flat(16, 16, false);
  for (int i = 0; i < 16 * 16; ++i)
    std::copy_n(p, 4, flat.rgba.data() + 4 * i);
  pbvo::writeImage((dir / "a.jpg").string(), flat, bg);
  in = OIIO::ImageInput::open((dir / "a.jpg").string());
  ASSERT_TRUE(in);
  EXPECT_EQ(in->spec().nchannels, 3);
  std::vector<unsigned char> jpg(16 * 16 * 3);
  in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, jpg.data());
  EXPECT_NEAR(jpg[0], 64, 3);
  EXPECT_NEAR(jpg[1], 128, 3);
  EXPECT_NEAR(jpg[2], 128, 3);
  EXPECT_THROW(pbvo::writeImage((dir / "a.bmp").string(), im, bg), pbvo::Error);
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos);
}

int run(const std::string& args, std::string* err = nullptr) {
  const fs::path errFile = pbvo::test::scratchDir("cvg-render-stderr") / "stderr.txt";
  const int raw = std::system(
      (std::string(PBVO_RENDER_EXE) + " " + args + " > /dev/null 2> '" + errFile.string() + "'")
          .c_str());
  if (err) {
    std::ifstream is(errFile);
    *err = std::string((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
  }
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

TEST(RenderCli, RendersAndReportsErrors) {
  const auto dir = pbvo::test::scratchDir("render-cli");
  std::ofstream(dir / "s.yaml") << kSphereScene;
  std::string err;
  ASSERT_EQ(run("'" + (dir / "s.yaml").string() + "' -o '" + (dir / "s.png").string() +
                    "' --width 32 --height 32 --stats '" + (dir / "s.json").string() + "' --quiet",
                &err),
            0)
      << err;
  EXPECT_TRUE(fs::exists(dir / "s.png"));
  std::ifstream js(dir / "s.json");
  const auto j = nlohmann::json::parse(js);
  EXPECT_EQ(j["work"]["rays"], 32 * 32);
  for (const char* key : {"parse_seconds", "load_seconds", "index_build_seconds", "render_seconds"})
    EXPECT_TRUE(j["timings"].contains(key)) << key;
  EXPECT_GT(j["peak_memory_bytes"].get<double>(), 0);
  EXPECT_EQ(j["work"]["refined_segments"], 0);
  EXPECT_TRUE(j["render"]["refine_threshold"].is_null());
  // The sphere's opacity jumps by 0.05 at its boundary: a threshold of 0.01 refines there.
  ASSERT_EQ(run("'" + (dir / "s.yaml").string() + "' -o '" + (dir / "r.png").string() +
                    "' --width 32 --height 32 --refine-threshold 0.01 --refine-factor 4 --stats '" +
                    (dir / "r.json").string() + "' --quiet",
                &err),
            0)
      << err;
  std::ifstream rs(dir / "r.json");
  const auto r = nlohmann::json::parse(rs);
  EXPECT_EQ(r["render"]["refine_threshold"], 0.01);
  EXPECT_EQ(r["render"]["refine_factor"], 4);
  EXPECT_GT(r["work"]["refined_segments"].get<int>(), 0);
  EXPECT_EQ(r["work"]["refinement_samples"], 4 * r["work"]["refined_segments"].get<int>());
  EXPECT_EQ(run("'" + (dir / "s.yaml").string() + "' -o '" + (dir / "q.png").string() +
                    "' --refine-threshold 0.01 --refine-factor 1 --quiet",
                &err),
            2);
  EXPECT_NE(err.find("--refine-factor"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "q.png"));
  // Errors: one line each, exit 2, no output file.
  EXPECT_EQ(run("'" + (dir / "s.yaml").string() + "' -o '" + (dir / "x.bmp").string() + "'", &err),
            2);
  EXPECT_NE(err.find("unknown image format '.bmp'"), std::string::npos) << err;
  EXPECT_EQ(run("'" + (dir / "s.yaml").string() + "' -o '" + (dir / "nodir" / "x.png").string() +
                    "' --quiet",
                &err),
            2);
  EXPECT_NE(err.find("x.png"), std::string::npos) << err;
  EXPECT_EQ(
      run("'" + (dir / "none.yaml").string() + "' -o '" + (dir / "y.png").string() + "'", &err), 2);
  EXPECT_NE(err.find("none.yaml: no such file"), std::string::npos) << err;
  EXPECT_EQ(
      run("'" + (dir / "s.yaml").string() + "' -o '" + (dir / "y.png").string() + "' --mode fast",
          &err),
      2);
  EXPECT_EQ(run("'" + (dir / "s.yaml").string() + "' -o '" + (dir / "y.png").string() +
                    "' --spp 2 --quiet",
                &err),
            2);
  EXPECT_NE(err.find("spp must be a square number"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "y.png"));
  EXPECT_FALSE(fs::exists(dir / "x.bmp"));
  EXPECT_EQ(run("--help", &err), 0);
}

// A scene without a camera: cvg-render frames it and prints the camera as a section to paste;
// the pasted section renders the same bytes, as do --eye/--at/--fov; --camera auto refits a scene
// that has a camera; an empty iso image exits 0 with a warning naming the largest O.
TEST(RenderCli, FramesTheSceneAndSaysWhyAnImageIsEmpty) {
  const auto dir = pbvo::test::scratchDir("render-cli-framing");
  const std::string objects = R"(
objects:
  s: {type: procedural, field: sphere, bbox: [[10, 0, 0], [12, 1, 0.5]],
      opacity: [[0, 0], [1, 0.6]]}
scene: s
render: {step: 0.02}
)";
  std::ofstream(dir / "framed.yaml") << objects;
  const std::string size = " --width 40 --height 30 --quiet";
  std::string err;
  ASSERT_EQ(run("'" + (dir / "framed.yaml").string() + "' -o '" + (dir / "framed.exr").string() +
                    "' --width 40 --height 30",
                &err),
            0)
      << err;
  EXPECT_NE(err.find("no camera section: framing the scene's bounds"), std::string::npos) << err;
  const std::size_t at = err.find("camera: {eye: ");
  ASSERT_NE(at, std::string::npos) << err;
  const std::string section = err.substr(at, err.find('\n', at) - at);
  std::ofstream(dir / "pasted.yaml") << objects << section << "\n";
  ASSERT_EQ(run("'" + (dir / "pasted.yaml").string() + "' -o '" + (dir / "pasted.exr").string() +
                    "'" + size,
                &err),
            0)
      << err;
  const std::vector<float> framed = exrPixels(dir / "framed.exr");
  ASSERT_EQ(framed.size(), 40u * 30 * 4);
  EXPECT_GT(*std::max_element(framed.begin(), framed.end()), 0.3f);
  EXPECT_EQ(framed, exrPixels(dir / "pasted.exr"));
  // The same camera from the command line, and refitted from a scene's own camera.
  std::ofstream(dir / "other.yaml") << objects << "camera: {eye: [0, 0, 9], at: [0, 0, 0]}\n";
  ASSERT_EQ(run("'" + (dir / "other.yaml").string() + "' -o '" + (dir / "auto.exr").string() +
                    "' --camera auto" + size,
                &err),
            0)
      << err;
  EXPECT_EQ(framed, exrPixels(dir / "auto.exr"));
  const auto number = [&](const char* key) {  // "[x, y, z]" after key in the section, as X,Y,Z
    const std::size_t p = section.find(key) + std::string(key).size() + 1;
    std::string v = section.substr(p, section.find(']', p) - p);
    v.erase(std::remove(v.begin(), v.end(), ' '), v.end());
    return v;
  };
  ASSERT_EQ(run("'" + (dir / "other.yaml").string() + "' -o '" + (dir / "eye.exr").string() +
                    "' --eye " + number("eye: ") + " --at " + number("at: ") + " --fov 30" + size,
                &err),
            0)
      << err;
  EXPECT_EQ(framed, exrPixels(dir / "eye.exr"));
  // The sphere's O tops at 0.6 (its field's maximum 1 through [[0, 0], [1, 0.6]]).
  ASSERT_EQ(run("'" + (dir / "framed.yaml").string() + "' -o '" + (dir / "iso.png").string() +
                    "' --mode iso --width 40 --height 30",
                &err),
            0)
      << err;
  EXPECT_NE(err.find("warning: the image is empty: the iso threshold 0.95 is above the largest O "
                     "met along the rays, 0.5"),
            std::string::npos)
      << err;
  EXPECT_TRUE(fs::exists(dir / "iso.png"));
}

// The command line's width, height, spp and step are both the render's settings and the job the
// scene's `index: auto` is chosen for: the expected queries are those of a load with that job.
TEST(RenderCli, TheCommandLineIsTheJobOfTheAutoIndex) {
  const auto dir = pbvo::test::scratchDir("render-cli-job");
  std::ofstream(dir / "p.yaml") << "objects:\n  b: {type: points, file: '"
                                << pbvo::test::bunnyPath()
                                << "', radius: 0.004, index: auto}\nscene: b\n"
                                   "camera: {eye: [0, 0.1, 0.4], at: [0, 0.1, 0], width: 20, "
                                   "height: 20}\n";
  const std::string scene = (dir / "p.yaml").string();
  const auto stats = [&](const std::string& flags) {
    std::string err;
    EXPECT_EQ(run("'" + scene + "' -o '" + (dir / "p.png").string() + "' --stats '" +
                      (dir / "p.json").string() + "' --quiet " + flags,
                  &err),
              0)
        << err;
    return nlohmann::json::parse(std::ifstream(dir / "p.json"));
  };
  const auto expected = [&](const pbvo::RenderJob& job) {
    pbvo::SceneOptions o;
    o.job = job;
    return pbvo::Scene::load(scene, o)->stats().indexes.at(0).autoExpectedQueries;
  };
  const auto given = stats("--width 24 --height 16 --spp 4 --step 0.003");
  EXPECT_EQ(given["index"]["built"][0]["auto_expected_queries"].get<double>(),
            expected({24, 16, 4, 0.003, std::nullopt}));
  EXPECT_EQ(given["render"]["width"], 24);
  EXPECT_EQ(given["render"]["height"], 16);
  EXPECT_EQ(given["render"]["spp"], 4);
  EXPECT_EQ(given["render"]["step"], 0.003);
  const auto own = stats("");
  EXPECT_EQ(own["index"]["built"][0]["auto_expected_queries"].get<double>(), expected({}));
  EXPECT_EQ(own["render"]["width"], 20);
  EXPECT_EQ(own["render"]["step_source"], "0.5 x smallest feature");
}

// --help lists every render mode and skipping level of the registries with its synopsis.
TEST(RenderCli, HelpListsTheRegistries) {
  const fs::path out = pbvo::test::scratchDir("render-cli-help") / "help.txt";
  ASSERT_EQ(
      std::system((std::string(PBVO_RENDER_EXE) + " --help > '" + out.string() + "'").c_str()), 0);
  std::stringstream help;
  help << std::ifstream(out).rdbuf();
  // CLI11 wraps the option texts: compare with the line breaks and indents as spaces.
  std::string text;
  for (const char c : help.str())
    if (!(std::isspace(static_cast<unsigned char>(c)) && !text.empty() && text.back() == ' '))
      text += std::isspace(static_cast<unsigned char>(c)) ? ' ' : c;
  for (const pbvo::RenderModeRow& row : pbvo::renderModes())
    EXPECT_NE(text.find(row.name + " (" + row.synopsis), std::string::npos) << row.name << text;
  for (const pbvo::SkippingRow& row : pbvo::skippingLevels())
    EXPECT_NE(text.find(row.name + " (" + row.synopsis), std::string::npos) << row.name << text;
  EXPECT_NE(text.find("value-ranges (and a volume's cells of opacity 0; the default)"),
            std::string::npos)
      << text;
}

}  // namespace
