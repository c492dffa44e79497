// Camera paths (animation.hpp) against closed forms: keyframes are passed through exactly, two
// keys (and keys evenly spaced on a line at an even pace) move the camera linearly, up turns
// along the shortest arc, an orbit turns the eye by the frame's angle and a whole turn comes back
// to the first frame bit for bit; and the section's errors name their line and column.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "pbvo/pbvo.hpp"
#include "test_data.hpp"

namespace {

using pbvo::AnimationSpec;
using pbvo::CameraKey;
using pbvo::CameraSpec;
using pbvo::Vec3d;

void expectNear(const Vec3d& a, const Vec3d& b, double tolerance) {
  EXPECT_NEAR(a.x, b.x, tolerance);
  EXPECT_NEAR(a.y, b.y, tolerance);
  EXPECT_NEAR(a.z, b.z, tolerance);
}

bool sameBits(const CameraSpec& a, const CameraSpec& b) {
  return a.eye.x == b.eye.x && a.eye.y == b.eye.y && a.eye.z == b.eye.z && a.at.x == b.at.x &&
         a.at.y == b.at.y && a.at.z == b.at.z && a.up.x == b.up.x && a.up.y == b.up.y &&
         a.up.z == b.up.z && a.fov == b.fov && a.viewHeight == b.viewHeight;
}

AnimationSpec keyed(std::vector<CameraKey> keys, int frames, double rate) {
  AnimationSpec a;
  a.frames = frames;
  a.rate = rate;
  a.keys = std::move(keys);
  return a;
}

TEST(Animation, KeyframesArePassedThroughAndTwoKeysMoveLinearly) {
  CameraSpec base;
  base.fov = 40;
  const CameraKey k0{0.0, {0, 0, 5}, {0, 0, 0}, Vec3d{0, 1, 0}, 30.0, std::nullopt};
  const CameraKey k1{2.0, {4, 2, 1}, {1, 0, 0}, Vec3d{1, 0, 0}, 50.0, std::nullopt};
  const AnimationSpec a = keyed({k0, k1}, 50, 10);  // frame k at k / 10 s: the keys are frames 0, 20
  for (const auto& [frame, key] : {std::pair{0, k0}, {20, k1}}) {
    const CameraSpec c = pbvo::cameraOfFrame(a, base, frame);
    EXPECT_TRUE(c.eye.x == key.eye.x && c.eye.y == key.eye.y && c.eye.z == key.eye.z) << frame;
    EXPECT_TRUE(c.at.x == key.at.x && c.at.y == key.at.y && c.at.z == key.at.z) << frame;
    EXPECT_EQ(c.fov, *key.fov);
  }
  // With two keys both tangents are the chord's: the Hermite cubic is the straight line.
  for (const int frame : {3, 10, 17}) {
    const double s = frame / 20.0;
    const CameraSpec c = pbvo::cameraOfFrame(a, base, frame);
    expectNear(c.eye, k0.eye + (k1.eye - k0.eye) * s, 1e-14);
    expectNear(c.at, k0.at + (k1.at - k0.at) * s, 1e-14);
    EXPECT_NEAR(c.fov, 30 + 20 * s, 1e-12);
    // up from +y to +x along the quarter circle: angle s·90°.
    expectNear(c.up, {std::sin(s * std::numbers::pi / 2), std::cos(s * std::numbers::pi / 2), 0},
               1e-14);
  }
  // Past the last key the camera stays there; view_height unset keeps the base camera's.
  EXPECT_TRUE(sameBits(pbvo::cameraOfFrame(a, base, 49), pbvo::cameraOfFrame(a, base, 20)));
  EXPECT_EQ(pbvo::cameraOfFrame(a, base, 7).viewHeight, base.viewHeight);
}

TEST(Animation, EvenlySpacedKeysOnALineAreTravelledAtAnEvenPace) {
  // Catmull–Rom's tangents (p_{i+1} − p_{i−1}) / (t_{i+1} − t_{i−1}) are the line's velocity at
  // every key, so the spline is the line itself, key to key.
  std::vector<CameraKey> keys;
  for (int i = 0; i < 4; ++i)
    keys.push_back({0.5 * i, {2.0 * i, 1.0 - i, 3.0}, {0, 0, -1.0 * i}, std::nullopt, std::nullopt,
                    std::nullopt});
  const AnimationSpec a = keyed(keys, 40, 20);  // keys at frames 0, 10, 20, 30
  for (const int frame : {4, 15, 27}) {
    const double t = frame / 20.0;
    const CameraSpec c = pbvo::cameraOfFrame(a, CameraSpec{}, frame);
    expectNear(c.eye, {4 * t, 1 - 2 * t, 3}, 1e-13);
    expectNear(c.at, {0, 0, -2 * t}, 1e-13);
  }
}

TEST(Animation, AnOrbitTurnsTheEyeAndAWholeTurnComesBackToTheFirstFrame) {
  CameraSpec base;
  base.eye = {1, 2, 5};
  base.at = {1, 0, 0};
  base.up = {0, 1, 0};
  AnimationSpec a;
  a.frames = 8;
  a.orbit = pbvo::OrbitSpec{{0, 2, 0}, 360, std::nullopt};  // about the vertical through at
  const CameraSpec quarter = pbvo::cameraOfFrame(a, base, 2);  // 90°
  expectNear(quarter.eye, {6, 2, 0}, 1e-14);
  expectNear(quarter.at, base.at, 1e-15);
  expectNear(quarter.up, base.up, 1e-15);
  EXPECT_TRUE(sameBits(pbvo::cameraOfFrame(a, base, 8), pbvo::cameraOfFrame(a, base, 0)));
  EXPECT_TRUE(sameBits(pbvo::cameraOfFrame(a, base, 10), quarter));
  // Half a turn over the frames about a centre given apart from `at`.
  a.orbit = pbvo::OrbitSpec{{0, 0, 1}, 180, Vec3d{0, 0, 0}};
  const CameraSpec half = pbvo::cameraOfFrame(a, base, 8);
  expectNear(half.eye, {-1, -2, 5}, 1e-14);
  expectNear(half.at, {-1, 0, 0}, 1e-14);
  expectNear(half.up, {0, -1, 0}, 1e-15);
}

// The section's errors: each at its line and column, with "did you mean" for a near miss.
TEST(Animation, TheSectionsErrorsNameTheirLine) {
  const auto dir = pbvo::test::scratchDir("animation-errors");
  const std::string head =
      "objects:\n  s: {type: procedural, field: sphere}\nscene: s\n"
      "camera: {eye: [0, 0, 3], at: [0, 0, 0]}\n";
  const auto errorOf = [&](const std::string& section) {
    const auto path = dir / "a.yaml";
    std::ofstream(path) << head << section;
    try {
      pbvo::Scene::load(path.string());
    } catch (const pbvo::Error& e) {
      return std::string(e.what());
    }
    return std::string("loaded");
  };
  const std::string file = (dir / "a.yaml").string();
  EXPECT_NE(errorOf("animation: {frames: 10, keys: [{time: 1, eye: [0, 0, 3], at: [0, 0, 0]},\n"
                    "                              {time: 1, eye: [1, 0, 3], at: [0, 0, 0]}]}\n")
                .find(file + ":5:12: animation: keys[1]: time must be after the previous key's "
                             "(1), got 1"),
            std::string::npos);
  EXPECT_NE(errorOf("animation: {frames: 10, orbit: {}, keys: [{time: 0, eye: [0, 0, 3], "
                    "at: [0, 0, 0]}]}\n")
                .find(file + ":5:12: animation: give either keys or orbit (the camera of each "
                             "frame), not both"),
            std::string::npos);
  // Neither: every frame has the scene's camera (a time series' frames).
  EXPECT_EQ(errorOf("animation: {frames: 10}\n"), "loaded");
  EXPECT_NE(errorOf("animation: {frames: 0, orbit: {}}\n")
                .find(file + ":5:21: animation: frames must be an integer in [1, 1048576], got 0"),
            std::string::npos);
  EXPECT_NE(errorOf("animation: {frames: 4, orbitt: {}}\n").find("did you mean 'orbit'"),
            std::string::npos);
  EXPECT_NE(errorOf("animation: {frames: 4, keys: [{time: 0, eye: [0, 0, 3]}]}\n")
                .find(file + ":5:31: animation: keys[0]: missing required key 'at'"),
            std::string::npos);
  EXPECT_EQ(errorOf("animation: {frames: 4, rate: 30, orbit: {axis: [0, 1, 0], degrees: 90}}\n"),
            "loaded");
}

}  // namespace
