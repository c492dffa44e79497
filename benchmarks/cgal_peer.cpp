// cgal_peer.hpp: the bare sequential CGAL triangulation the Delaunay section compares with.
#include "cgal_peer.hpp"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <chrono>

namespace pbvo::bench {

double cgalSequentialDelaunaySeconds(const std::vector<Vec3d>& points, std::size_t& cells) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  std::vector<K::Point_3> p;
  p.reserve(points.size());
  for (const Vec3d& x : points)
    p.emplace_back(x.x, x.y, x.z);
  const auto t0 = std::chrono::steady_clock::now();
  const CGAL::Delaunay_triangulation_3<K> t(p.begin(), p.end());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  cells = t.number_of_finite_cells();
  return seconds;
}

}  // namespace pbvo::bench
