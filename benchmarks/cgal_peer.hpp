// The peer of the Delaunay build: CGAL's own sequential Delaunay_triangulation_3 of bare points
// (no vertex data, no support rule), in its own translation unit to keep CGAL out of pbvo-bench's
// sections.
#pragma once

#include <vector>

#include "pbvo/core/math.hpp"

namespace pbvo::bench {

/// Seconds to triangulate `points` with a sequential CGAL::Delaunay_triangulation_3 (Epick,
/// CGAL's spatially sorted range insertion); `cells` receives the finite cell count.
double cgalSequentialDelaunaySeconds(const std::vector<Vec3d>& points, std::size_t& cells);

}  // namespace pbvo::bench
