/// @file color.hpp
/// @brief Colour types: compact storage (float) and arithmetic (double), components in [0, 1].
#pragma once

namespace pbvo {

/// @brief An RGB colour stored per point (float components in [0, 1]).
struct Rgb {
  float r = 0, g = 0, b = 0;
  bool operator==(const Rgb&) const = default;
};

/// @brief An RGB colour for field arithmetic (double components; in [0, 1] for volume objects).
struct Rgbd {
  double r = 0, g = 0, b = 0;

  constexpr Rgbd operator+(const Rgbd& o) const { return {r + o.r, g + o.g, b + o.b}; }
  constexpr Rgbd operator*(double s) const { return {r * s, g * s, b * s}; }
  constexpr Rgbd& operator+=(const Rgbd& o) {
    r += o.r;
    g += o.g;
    b += o.b;
    return *this;
  }
  constexpr bool operator==(const Rgbd&) const = default;
  static constexpr Rgbd from(const Rgb& c) { return {c.r, c.g, c.b}; }
};

}  // namespace pbvo
