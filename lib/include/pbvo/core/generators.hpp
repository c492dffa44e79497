/// @file generators.hpp
/// @brief Seeded synthetic point clouds: the workloads of the paper's Tables 1 and 2.
///
/// The generators are reproducible across platforms: they draw from std::mt19937_64 and convert
/// to doubles themselves (std::uniform_real_distribution differs between standard libraries).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "pbvo/core/math.hpp"

namespace pbvo {

/// @brief A reproducible uniform random source on [0, 1).
class UniformRandom {
 public:
  explicit UniformRandom(std::uint64_t seed) : rng_(seed) {}
  /// A double in [0, 1) with 53 random bits.
  double next() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }

 private:
  std::mt19937_64 rng_;
};

/// @brief A unit vector uniformly distributed over directions: z uniform in [-1, 1] and a uniform
/// azimuth (Archimedes' hat-box theorem); draws two numbers from `rnd`.
Vec3d randomDirection(UniformRandom& rnd);

/// @brief n points uniformly distributed on the sphere |p - center| = radius (Table 1, group 1).
std::vector<Vec3d> randomPointsOnSphere(std::size_t n, std::uint64_t seed, double radius = 1.0,
                                        const Vec3d& center = {});
/// @brief n points uniformly distributed in the ball |p - center| <= radius (Table 1, group 2).
std::vector<Vec3d> randomPointsInBall(std::size_t n, std::uint64_t seed, double radius = 1.0,
                                      const Vec3d& center = {});

}  // namespace pbvo
