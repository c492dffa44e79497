// Shading shared by the integrators: a headlight.
#pragma once

#include <cmath>

#include "pbvo/scene/scene.hpp"

namespace pbvo {

/// @brief Colour `c` at a surface of normal `n` seen along `direction`, lit by a headlight
/// (L = H = -direction), two-sided (|N·L|): c (ambient + diffuse |N·L|) + specular
/// |N·H|^shininess, clamped to [0, 1].
inline Rgbd headlight(const Rgbd& c, const Vec3d& n, const Vec3d& direction, const RenderSpec& r) {
  const double ndl = std::fabs(dot(n, direction));
  const double d = r.ambient + r.diffuse * ndl, spec = r.specular * std::pow(ndl, r.shininess);
  return {clamp01(c.r * d + spec), clamp01(c.g * d + spec), clamp01(c.b * d + spec)};
}

}  // namespace pbvo
