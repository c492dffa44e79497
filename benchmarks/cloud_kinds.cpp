#include "cloud_kinds.hpp"

#include <cmath>
#include <numbers>

namespace pbvo::cloud {

namespace {

// The value of a point at `u` (each coordinate in [-1, 1]): smooth, in [0.5, 1], and varying
// over the cloud, so that blending and shading differ from a constant field. The Chebyshev
// polynomial T2(t) = 2t^2 - 1 = cos(2 acos t) is a wave on [-1, 1] at the price of a product,
// where cosines took an eighth of the sampling time.
double smoothValue(const Vec3d& u) {
  auto t2 = [](double t) { return 2 * t * t - 1; };
  return 0.75 + 0.25 * t2(u.x) * t2(u.y) * t2(u.z);
}

// A vector of [-1, 1]^3 (a unit normal, a point of the unit ball) as a colour of [0, 255]^3.
std::array<std::uint8_t, 3> colourOf(const Vec3d& d) {
  std::array<std::uint8_t, 3> c{};
  for (int k = 0; k < 3; ++k)
    c[static_cast<std::size_t>(k)] =
        static_cast<std::uint8_t>(std::lround(clamp01(0.5 * (d[k] + 1.0)) * 255.0));
  return c;
}

}  // namespace

double surfaceDensityRadius(double neighbours, double area, std::uint64_t n) {
  return std::sqrt(neighbours * area / (std::numbers::pi * static_cast<double>(n)));
}

double ballDensityRadius(double neighbours, std::uint64_t n) {
  return std::cbrt(neighbours / static_cast<double>(n));
}

ChunkSampler ballSampler(std::uint64_t seed, double radius) {
  return [=](std::uint64_t chunk, std::span<CloudPoint> points) {
    UniformRandom rnd = chunkRandom(seed, chunk);
    for (CloudPoint& p : points) {
      const Vec3d dir = randomDirection(rnd);
      // The distance to the centre has density 3 s^2 on [0, 1]: its cube is uniform.
      p.position = dir * std::cbrt(rnd.next());
      p.radius = radius;
      p.value = smoothValue(p.position);
      p.colour = colourOf(p.position);
    }
  };
}

ChunkSampler spreadSampler(std::uint64_t seed, double radius, double spread) {
  const double logSpread = std::log(spread);
  return [=](std::uint64_t chunk, std::span<CloudPoint> points) {
    UniformRandom rnd = chunkRandom(seed, chunk);
    for (CloudPoint& p : points) {
      p.position = randomDirection(rnd);
      p.radius = radius * std::exp((rnd.next() - 0.5) * logSpread);
      p.value = smoothValue(p.position);
      p.colour = colourOf(p.position);
    }
  };
}

}  // namespace pbvo::cloud
