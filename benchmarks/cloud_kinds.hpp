/// @file cloud_kinds.hpp
/// @brief The large-cloud kinds of pbvo-make-cloud (volume, spread): seeded samplers of one
/// chunk at a time whose radii follow from the sampling density, so that a ball of that radius
/// around a point holds about K points whatever the number of points.
#pragma once

#include <cstdint>

#include "cloud_ply.hpp"

namespace pbvo::cloud {

/// @brief The radius r for which a disc of area pi r^2 holds `neighbours` of `n` points spread
/// uniformly over a surface of area `area`: r = sqrt(neighbours * area / (pi * n)).
double surfaceDensityRadius(double neighbours, double area, std::uint64_t n);

/// @brief The radius r for which a ball of radius r holds `neighbours` of `n` points uniform in
/// the unit ball: (4/3 pi r^3) n / (4/3 pi) = neighbours, so r = cbrt(neighbours / n).
double ballDensityRadius(double neighbours, std::uint64_t n);

/// @brief Points uniform in the unit ball, all of radius `radius`; colour from the position.
ChunkSampler ballSampler(std::uint64_t seed, double radius);

/// @brief Points uniform on the unit sphere with radii log-uniform in
/// [radius / sqrt(spread), radius * sqrt(spread)] (geometric mean `radius`); colour from the
/// normal.
ChunkSampler spreadSampler(std::uint64_t seed, double radius, double spread);

}  // namespace pbvo::cloud
