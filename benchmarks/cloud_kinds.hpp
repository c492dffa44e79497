/// @file cloud_kinds.hpp
/// @brief The large-cloud kinds of pbvo-make-cloud (mesh, volume, spread): seeded samplers of
/// one chunk at a time whose radii follow from the sampling density, so that a ball of that
/// radius around a point holds about K points whatever the number of points.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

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

/// @brief A triangle mesh prepared for sampling its surface uniformly: its triangles of positive
/// area and the running sum of their areas.
class SurfaceSampler {
 public:
  /// @brief Reads a polygon mesh with CGAL (.off, .obj, .stl, .ply, ...), repairing it as a
  /// polygon soup and triangulating faces that are not triangles.
  /// @throws Error naming `path` when it cannot be read, has no faces or has no area.
  explicit SurfaceSampler(const std::string& path);

  /// @brief The total area of the surface (CGAL's face areas).
  double area() const { return cumulativeArea_.back(); }
  /// @brief The number of triangles of positive area.
  std::size_t triangleCount() const { return triangles_.size(); }

  /// @brief Points uniform over the surface, all of radius `radius`; colour from the normal of
  /// the triangle sampled. The sampler refers to this object, which must outlive it.
  ChunkSampler sampler(std::uint64_t seed, double radius) const;

 private:
  struct Triangle {
    Vec3d a, ab, ac;
    std::array<std::uint8_t, 3> colour;
  };
  std::vector<Triangle> triangles_;
  std::vector<double> cumulativeArea_;
  // guide_[j]: the first triangle whose running sum exceeds j / guide_.size() of the total.
  std::vector<std::uint32_t> guide_;
  Vec3d centre_;
  double halfSize_ = 1;
};

}  // namespace pbvo::cloud
