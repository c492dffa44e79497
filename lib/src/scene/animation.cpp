// The camera of a frame (animation.hpp).
#include "pbvo/scene/animation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace pbvo {

namespace {

// The Catmull–Rom tangent of key i's `field` (eye or at) in time.
Vec3d tangent(const std::vector<CameraKey>& keys, std::size_t i, Vec3d CameraKey::*field) {
  const std::size_t lo = i == 0 ? 0 : i - 1, hi = std::min(i + 1, keys.size() - 1);
  return (keys[hi].*field - keys[lo].*field) * (1.0 / (keys[hi].time - keys[lo].time));
}

// The cubic Hermite segment between keys i and i + 1 at s in [0, 1] (h: their time apart).
Vec3d hermite(const std::vector<CameraKey>& keys, std::size_t i, double s, double h,
              Vec3d CameraKey::*field) {
  const double s2 = s * s, s3 = s2 * s;
  return keys[i].*field * (2 * s3 - 3 * s2 + 1) + tangent(keys, i, field) * (h * (s3 - 2 * s2 + s)) +
         keys[i + 1].*field * (-2 * s3 + 3 * s2) + tangent(keys, i + 1, field) * (h * (s3 - s2));
}

// The direction a + s (b − a) along the shortest arc from a to b (both made unit first).
Vec3d slerp(Vec3d a, Vec3d b, double s) {
  a = a * (1.0 / length(a));
  b = b * (1.0 / length(b));
  const double angle = std::acos(std::clamp(dot(a, b), -1.0, 1.0));
  if (!(angle > 1e-12)) return a;
  return (a * std::sin((1 - s) * angle) + b * std::sin(s * angle)) * (1.0 / std::sin(angle));
}

CameraSpec keyed(const AnimationSpec& a, const CameraSpec& base, int frame) {
  const std::vector<CameraKey>& keys = a.keys;
  const double t = frame / a.rate;
  // The segment [keys[i], keys[i + 1]] holding t, or the key t is clamped to.
  const auto next = std::upper_bound(keys.begin(), keys.end(), t,
                                     [](double time, const CameraKey& k) { return time < k.time; });
  CameraSpec c = base;
  const auto at = [&](const CameraKey& k) {
    c.eye = k.eye;
    c.at = k.at;
    if (k.up) c.up = *k.up;
    if (k.fov) c.fov = *k.fov;
    if (k.viewHeight) c.viewHeight = *k.viewHeight;
    return c;
  };
  if (next == keys.begin()) return at(keys.front());
  if (next == keys.end()) return at(keys.back());
  const std::size_t i = static_cast<std::size_t>(next - keys.begin()) - 1;
  const CameraKey &k0 = keys[i], &k1 = keys[i + 1];
  const double h = k1.time - k0.time, s = (t - k0.time) / h;
  if (s == 0) return at(k0);
  c.eye = hermite(keys, i, s, h, &CameraKey::eye);
  c.at = hermite(keys, i, s, h, &CameraKey::at);
  c.up = slerp(k0.up.value_or(base.up), k1.up.value_or(base.up), s);
  const auto linear = [s](double x0, double x1) { return x0 + s * (x1 - x0); };
  c.fov = linear(k0.fov.value_or(base.fov), k1.fov.value_or(base.fov));
  c.viewHeight = linear(k0.viewHeight.value_or(base.viewHeight),
                        k1.viewHeight.value_or(base.viewHeight));
  return c;
}

// v turned by `angle` about the unit axis k (Rodrigues' formula).
Vec3d turned(const Vec3d& v, const Vec3d& k, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return v * c + cross(k, v) * s + k * (dot(k, v) * (1 - c));
}

CameraSpec orbited(const AnimationSpec& a, const CameraSpec& base, int frame) {
  const OrbitSpec& o = *a.orbit;
  double turns = o.degrees / 360.0 * frame / a.frames;
  turns -= std::floor(turns);  // whole turns exactly: frame `frames` of 360° is frame 0
  const double angle = 2 * std::numbers::pi * turns;
  const Vec3d axis = o.axis * (1.0 / length(o.axis)), center = o.center.value_or(base.at);
  CameraSpec c = base;
  c.eye = center + turned(base.eye - center, axis, angle);
  c.at = center + turned(base.at - center, axis, angle);
  c.up = turned(base.up, axis, angle);
  return c;
}

}  // namespace

CameraSpec cameraOfFrame(const AnimationSpec& animation, const CameraSpec& base, int frame) {
  if (animation.orbit) return orbited(animation, base, frame);
  if (animation.keys.empty()) return base;
  return keyed(animation, base, frame);
}

}  // namespace pbvo
