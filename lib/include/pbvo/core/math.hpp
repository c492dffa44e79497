/// @file math.hpp
/// @brief Small vector and box types and the safe-math helpers every other header relies on.
///
/// All geometry in pbvo is double precision: point clouds far from the origin (1e6 and beyond)
/// must keep radii of 1e-3 meaningful, which single precision cannot.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

namespace pbvo {

/// @brief A 3D vector of doubles (positions, directions, gradients).
struct Vec3d {
  double x = 0, y = 0, z = 0;

  constexpr double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr Vec3d operator+(const Vec3d& o) const { return {x + o.x, y + o.y, z + o.z}; }
  constexpr Vec3d operator-(const Vec3d& o) const { return {x - o.x, y - o.y, z - o.z}; }
  constexpr Vec3d operator*(double s) const { return {x * s, y * s, z * s}; }
  constexpr Vec3d& operator+=(const Vec3d& o) {
    x += o.x;
    y += o.y;
    z += o.z;
    return *this;
  }
  constexpr bool operator==(const Vec3d& o) const = default;
};

constexpr double dot(const Vec3d& a, const Vec3d& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
constexpr Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(const Vec3d& a) {
  return std::sqrt(dot(a, a));
}
inline bool isFinite(const Vec3d& a) {
  return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}

/// @brief A field value and its gradient.
struct ValueGradient {
  double value = 0;
  Vec3d gradient;
};

/// @brief An axis-aligned box [lo, hi], closed on both sides.
struct Box3d {
  Vec3d lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
           std::numeric_limits<double>::infinity()};
  Vec3d hi{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
           -std::numeric_limits<double>::infinity()};

  bool empty() const { return !(lo.x <= hi.x && lo.y <= hi.y && lo.z <= hi.z); }
  bool contains(const Vec3d& p) const {
    return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
  }
  Vec3d extent() const { return hi - lo; }
  void expand(const Vec3d& p) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  bool operator==(const Box3d& o) const = default;
};

/// @brief x² without the overhead or rounding path of std::pow.
constexpr double sqr(double x) {
  return x * x;
}

/// @brief Clamps to [0, 1]; NaN maps to 0 so that a NaN can never leak into an opacity.
constexpr double clamp01(double x) {
  return x > 0.0 ? (x < 1.0 ? x : 1.0) : 0.0;
}

/// @brief x^n for a non-negative integer n by binary exponentiation (exact for small n, no pow).
constexpr double ipow(double x, std::uint64_t n) {
  double result = 1.0;
  while (n != 0) {
    if (n & 1u) result *= x;
    n >>= 1u;
    if (n != 0) x *= x;
  }
  return result;
}

/// @brief Squared distance |a - b|² with the operation order every influence test shares.
///
/// Every acceleration structure and the brute force use exactly this expression, so that
/// "does p_i influence q" has one answer, bit for bit, whichever structure asks.
/// (The library is compiled with -ffp-contract=off so no FMA changes the rounding.)
inline double distance2(const Vec3d& a, const Vec3d& b) {
  const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
  return dx * dx + dy * dy + dz * dz;
}

/// @brief Squared distance from p to the closed box b (0 inside), in the same operation order as
/// distance2, so that distance2(q, p) >= boxDistance2(p, b) for every q in b, also after rounding
/// (rounding is monotone and the clamped coordinate lies between p and q on every axis).
inline double boxDistance2(const Vec3d& p, const Box3d& b) {
  const double cx = std::clamp(p.x, b.lo.x, b.hi.x);
  const double cy = std::clamp(p.y, b.lo.y, b.hi.y);
  const double cz = std::clamp(p.z, b.lo.z, b.hi.z);
  const double dx = cx - p.x, dy = cy - p.y, dz = cz - p.z;
  return dx * dx + dy * dy + dz * dz;
}

/// @brief Clips [t0, t1] to the parameters where the ray o + t d lies in the closed box b (slab
/// test; axes with d = 0 are handled without dividing). @returns false when the clipped range is
/// empty.
inline bool clipRayToBox(const Box3d& b, const Vec3d& o, const Vec3d& d, double& t0, double& t1) {
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < b.lo[a] || o[a] > b.hi[a]) return false;
      continue;
    }
    const double inv = 1.0 / d[a];
    double ta = (b.lo[a] - o[a]) * inv, tb = (b.hi[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (!(t0 <= t1)) return false;
  }
  return true;
}

}  // namespace pbvo
