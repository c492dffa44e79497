// The camera: a pinhole or parallel projection of the image plane onto rays.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "pbvo/core/error.hpp"
#include "pbvo/render/render.hpp"

namespace pbvo {

namespace {

Vec3d normalized(const Vec3d& v) {
  return v * (1.0 / length(v));
}

// The eye's direction from the centre of a framed box: 45° about up from the front, 30° above.
constexpr double kFramingAzimuth = std::numbers::pi / 4, kFramingElevation = std::numbers::pi / 6;
// The box's projection fills 1 / kFramingMargin of the image's narrower extent.
constexpr double kFramingMargin = 1.1;

}  // namespace

CameraSpec framedCamera(const Box3d& box, const CameraSpec& camera) {
  if (box.empty() || !isFinite(box.lo) || !isFinite(box.hi) || !(length(camera.up) > 0))
    return camera;
  CameraSpec c = camera;
  const Vec3d up = normalized(camera.up);
  // The front: +z made orthogonal to up (+x when up is along z), as the default camera's eye.
  Vec3d front = Vec3d{0, 0, 1} - up * up.z;
  if (!(length(front) > 1e-6)) front = Vec3d{1, 0, 0} - up * up.x;
  front = normalized(front);
  const Vec3d right = cross(up, front);
  const Vec3d towardsEye =
      (front * std::cos(kFramingAzimuth) + right * std::sin(kFramingAzimuth)) *
          std::cos(kFramingElevation) +
      up * std::sin(kFramingElevation);
  c.at = (box.lo + box.hi) * 0.5;
  // The nearest eye on the view line from which every corner of the box projects inside the
  // image, with kFramingMargin around it: a corner at lateral (x, y) and depth z beyond the
  // centre needs |x| <= tan(half width) (d + z) and |y| <= tan(half height) (d + z).
  const Vec3d forward = towardsEye * -1.0, side = normalized(cross(forward, up)),
              screenUp = cross(side, forward);
  const double aspect = static_cast<double>(c.width) / c.height;
  const double tanV = std::tan(0.5 * c.fov * std::numbers::pi / 180.0), tanH = tanV * aspect;
  const double radius = std::max(0.5 * length(box.extent()), 1e-9 * (1 + length(c.at)));
  double distance = 0, halfHeight = 0;
  for (int k = 0; k < 8; ++k) {
    const Vec3d corner{(k & 1) ? box.hi.x : box.lo.x, (k & 2) ? box.hi.y : box.lo.y,
                       (k & 4) ? box.hi.z : box.lo.z};
    const Vec3d p = corner - c.at;
    const double x = kFramingMargin * std::fabs(dot(p, side)),
                 y = kFramingMargin * std::fabs(dot(p, screenUp)), z = dot(p, forward);
    distance = std::max({distance, x / tanH - z, y / tanV - z, 0.05 * radius - z});
    halfHeight = std::max({halfHeight, y, x / aspect});
  }
  if (c.type == CameraSpec::Type::Orthographic) {
    c.viewHeight = 2 * halfHeight;
    distance = 2 * radius;  // outside the box: orthographic rays start at the eye's plane
  }
  c.eye = c.at + towardsEye * distance;
  return c;
}

Camera::Camera(const CameraSpec& spec) : spec_(spec) {
  const Vec3d view = spec.at - spec.eye;
  if (!(length(view) > 0)) throw Error("camera: eye and at must differ");
  forward_ = normalized(view);
  const Vec3d r = cross(forward_, spec.up);
  if (!(length(r) > 1e-12 * length(spec.up)))
    throw Error("camera: up must not be parallel to the view direction");
  right_ = normalized(r);
  up_ = cross(right_, forward_);
  const double aspect = static_cast<double>(spec.width) / spec.height;
  halfHeight_ = spec.type == CameraSpec::Type::Perspective
                    ? std::tan(0.5 * spec.fov * std::numbers::pi / 180.0)
                    : 0.5 * spec.viewHeight;
  halfWidth_ = halfHeight_ * aspect;
}

Ray Camera::ray(double px, double py) const {
  const double sx = (2.0 * px / spec_.width - 1.0) * halfWidth_;
  const double sy = (1.0 - 2.0 * py / spec_.height) * halfHeight_;
  if (spec_.type == CameraSpec::Type::Perspective)
    return {spec_.eye, normalized(forward_ + right_ * sx + up_ * sy)};
  return {spec_.eye + right_ * sx + up_ * sy, forward_};
}

}  // namespace pbvo
