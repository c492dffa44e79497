#include "cloud_kinds.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/IO/polygon_mesh_io.h>
#include <CGAL/Polygon_mesh_processing/compute_normal.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "pbvo/core/error.hpp"

namespace pbvo::cloud {

namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;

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

Vec3d toVec(const Kernel::Point_3& p) {
  return {p.x(), p.y(), p.z()};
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

SurfaceSampler::SurfaceSampler(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(FileLoc{path}, std::filesystem::exists(path, ec) ? "--mesh: not a regular file"
                                                                 : "--mesh: no such file");
  Mesh mesh;
  // The polygon-soup reader repairs what the stricter graph reader rejects (duplicated or
  // degenerate faces, inconsistent orientation), as scanned meshes often have.
  if (!PMP::IO::read_polygon_mesh(path, mesh))
    throw Error(FileLoc{path}, "--mesh: CGAL cannot read the file as a polygon mesh");
  if (mesh.number_of_faces() == 0) throw Error(FileLoc{path}, "--mesh: the mesh has no faces");
  if (!CGAL::is_triangle_mesh(mesh) && !PMP::triangulate_faces(mesh))
    throw Error(FileLoc{path}, "--mesh: CGAL cannot triangulate the faces of the mesh");

  Box3d box;
  double sum = 0;
  for (const auto f : mesh.faces()) {
    const double area = PMP::face_area(f, mesh);
    // A triangle without area can never be drawn; leaving it out keeps the running sum strictly
    // increasing, so the search in sampler() finds a triangle of positive area.
    if (!(area > 0)) continue;
    const auto h = mesh.halfedge(f);
    const Vec3d a = toVec(mesh.point(mesh.source(h)));
    const Vec3d b = toVec(mesh.point(mesh.target(h)));
    const Vec3d c = toVec(mesh.point(mesh.target(mesh.next(h))));
    const auto normal = PMP::compute_face_normal(f, mesh);
    triangles_.push_back({a, b - a, c - a, colourOf({normal.x(), normal.y(), normal.z()})});
    sum += area;
    cumulativeArea_.push_back(sum);
    for (const Vec3d& p : {a, b, c})
      box.expand(p);
  }
  if (triangles_.empty()) throw Error(FileLoc{path}, "--mesh: the mesh has no area");
  if (!std::isfinite(sum)) throw Error(FileLoc{path}, "--mesh: the mesh's area overflows");
  // A power of two at least the triangle count: j / size is then exact, see sampler().
  guide_.resize(std::bit_ceil(triangles_.size()));
  const double buckets = static_cast<double>(guide_.size());
  for (std::size_t j = 0; j < guide_.size(); ++j) {
    const auto first = std::upper_bound(cumulativeArea_.begin(), cumulativeArea_.end(),
                                        static_cast<double>(j) / buckets * sum) -
                       cumulativeArea_.begin();
    guide_[j] = static_cast<std::uint32_t>(
        std::min(static_cast<std::size_t>(first), triangles_.size() - 1));
  }
  centre_ = (box.lo + box.hi) * 0.5;
  const Vec3d e = box.extent();
  halfSize_ = 0.5 * std::max({e.x, e.y, e.z});
}

// CGAL's sample_triangle_mesh (random_uniform_sampling with a random_seed) is deterministic
// and streams through an output iterator, but it draws from one CGAL::Random in sequence, so it
// runs on one core, and it does not say which face a point lies on, which the colour needs.
// Drawing each chunk from its own stream (chunkRandom) parallelises and stays reproducible.
ChunkSampler SurfaceSampler::sampler(std::uint64_t seed, double radius) const {
  return [this, seed, radius](std::uint64_t chunk, std::span<CloudPoint> points) {
    UniformRandom rnd = chunkRandom(seed, chunk);
    const double total = area();
    const double buckets = static_cast<double>(guide_.size());
    const std::size_t last = triangles_.size() - 1;
    for (CloudPoint& p : points) {
      // A triangle with probability proportional to its area: the first whose running sum
      // exceeds a uniform fraction f of the total. A binary search over the sums took half the
      // sampling time (a mispredicted branch per level); the guide table (Chen and Asau) starts
      // a linear search at the first candidate of f's bucket, under two steps from the answer
      // on average as there are at least as many buckets as triangles. It finds what the
      // binary search would: f >= j / buckets exactly, so f * total >= the bucket's threshold.
      const double f = rnd.next();
      const double target = f * total;
      std::size_t i = guide_[static_cast<std::size_t>(f * buckets)];
      // Stops at the last triangle: the product may round up to the total itself.
      while (i < last && cumulativeArea_[i] <= target)
        ++i;
      const Triangle& t = triangles_[i];
      // Uniform in the parallelogram a + s ab + u ac; folding s + u > 1 onto the other half
      // keeps it uniform in the triangle.
      double s = rnd.next(), u = rnd.next();
      if (s + u > 1) {
        s = 1 - s;
        u = 1 - u;
      }
      p.position = t.a + t.ab * s + t.ac * u;
      p.radius = radius;
      p.value = smoothValue((p.position - centre_) * (1 / halfSize_));
      p.colour = t.colour;
    }
  };
}

}  // namespace pbvo::cloud
