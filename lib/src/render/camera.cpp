// The camera: a pinhole or parallel projection of the image plane onto rays.
#include <cmath>
#include <numbers>

#include "pbvo/core/error.hpp"
#include "pbvo/render/render.hpp"

namespace pbvo {

namespace {

Vec3d normalized(const Vec3d& v) {
  return v * (1.0 / length(v));
}

}  // namespace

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
