/// @file animation.hpp
/// @brief A scene's `animation` section: the camera of every frame of a movie, from keyframes or
/// a turntable orbit.
///
/// Keyframes: eye and at follow a Catmull–Rom spline through the keys in time (the cardinal
/// spline of tension 0 on non-uniform times: a cubic Hermite segment between neighbouring keys
/// with the tangents (p_{i+1} − p_{i−1}) / (t_{i+1} − t_{i−1}), one-sided at the first and last
/// key), so the camera passes through every key with a continuous velocity; up turns along the
/// shortest arc between neighbouring keys (spherical linear interpolation of the directions); fov
/// and view_height change linearly. Frame k is at time k / rate; before the first key and after
/// the last the camera stays at them. A frame at a key's time is that key's camera exactly.
///
/// Orbit (a turntable): frame k turns the scene's camera, eye and up, about the axis through
/// `center` (default: the camera's at) by degrees · k / frames, the angle reduced to whole turns
/// first, so that a whole number of turns brings frame `frames` back to frame 0 bit for bit.
#pragma once

#include <optional>
#include <vector>

#include "pbvo/core/math.hpp"
#include "pbvo/scene/render_spec.hpp"

namespace pbvo {

/// @brief One keyframe of `animation: keys`: the camera at `time` seconds. Unset up, fov and
/// view_height keep the scene camera's.
struct CameraKey {
  double time = 0;
  Vec3d eye, at;
  std::optional<Vec3d> up;
  std::optional<double> fov, viewHeight;
};

/// @brief `animation: orbit: {axis, degrees, center}`.
struct OrbitSpec {
  Vec3d axis{0, 1, 0};
  double degrees = 360;
  std::optional<Vec3d> center;  ///< unset: the camera's at
};

/// @brief The `animation` section: `frames` frames at `rate` per second, the camera from `keys`
/// (at least one, times strictly increasing) or from `orbit`, not both.
struct AnimationSpec {
  int frames = 0;  ///< 0: the scene has no animation
  double rate = 24;
  std::vector<CameraKey> keys;
  std::optional<OrbitSpec> orbit;
  bool given() const { return frames > 0; }
};

/// @brief The camera of frame `frame` (0 is the first; any integer, so that a test can ask for
/// the frame after the last): `base` (the scene's camera with the command line's changes; its
/// type, size and spp are kept) as the animation moves it.
CameraSpec cameraOfFrame(const AnimationSpec& animation, const CameraSpec& base, int frame);

}  // namespace pbvo
