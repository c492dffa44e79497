#include "pbvo/core/generators.hpp"

#include <cmath>
#include <numbers>

namespace pbvo {

Vec3d randomDirection(UniformRandom& rnd) {
  const double z = 2.0 * rnd.next() - 1.0;
  const double phi = 2.0 * std::numbers::pi * rnd.next();
  const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
  return {s * std::cos(phi), s * std::sin(phi), z};
}

std::vector<Vec3d> randomPointsOnSphere(std::size_t n, std::uint64_t seed, double radius,
                                        const Vec3d& center) {
  UniformRandom rnd(seed);
  std::vector<Vec3d> points(n);
  for (Vec3d& p : points)
    p = center + randomDirection(rnd) * radius;
  return points;
}

std::vector<Vec3d> randomPointsInBall(std::size_t n, std::uint64_t seed, double radius,
                                      const Vec3d& center) {
  UniformRandom rnd(seed);
  std::vector<Vec3d> points(n);
  for (Vec3d& p : points) {
    const Vec3d dir = randomDirection(rnd);
    p = center + dir * (radius * std::cbrt(rnd.next()));
  }
  return points;
}

}  // namespace pbvo
