// Periodic images of a cloud (periodic.hpp).
#include "points/periodic.hpp"

#include <algorithm>
#include <cmath>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo::detail {

namespace {

// x wrapped into [lo, lo + L): the remainder is exact (std::fmod), and the one rounding of
// lo + r that could give lo + L exactly is moved back to lo.
double wrap(double x, double lo, double length) {
  double r = std::fmod(x - lo, length);
  if (r < 0) r += length;
  const double w = lo + r;
  return w < lo + length ? w : lo;
}

void checkBox(const Box3d& box, const std::string& path) {
  for (int k = 0; k < 3; ++k)
    if (!(std::isfinite(box.lo[k]) && std::isfinite(box.hi[k]) && box.lo[k] < box.hi[k]))
      throw Error(FileLoc{path}, "the periodic box [" + formatPoint(box.lo) + ", " +
                                     formatPoint(box.hi) + "] must be finite and not empty");
}

}  // namespace

PointSetFrame addPeriodicImages(PointArrays& a, const Box3d& box, const std::string& path) {
  checkBox(box, path);
  const Vec3d side = box.extent();
  const double shortest = std::min({side.x, side.y, side.z});
  const std::size_t n = a.positions.size();
  PointSetFrame frame;
  frame.domain = box;
  frame.period = box;
  frame.minRadius = n ? a.radii[0] : 0.0;
  double maxRadius = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = a.radii[i];
    if (!(r < shortest))
      throw Error(FileLoc{path}, "point " + std::to_string(i) + ": radius " + formatDouble(r) +
                                     " is not below the periodic box's side " +
                                     formatDouble(shortest));
    frame.minRadius = std::min<double>(frame.minRadius, r);
    maxRadius = std::max(maxRadius, r);
    Vec3d& p = a.positions[i];
    for (int k = 0; k < 3; ++k)
      p[k] = wrap(p[k], box.lo[k], side[k]);
  }
  const auto copy = [&](std::size_t i, const Vec3d& p) {
    a.positions.push_back(p);
    a.radii.push_back(a.radii[i]);
    a.values.push_back(a.values[i]);
    if (!a.colors.empty()) a.colors.push_back(a.colors[i]);
    if (!a.weights.empty()) a.weights.push_back(a.weights[i]);
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3d p = a.positions[i];
    const double r = a.radii[i];
    int shifts[3][3], count[3];  // per axis: 0, and +1 / -1 where the ball crosses that face
    for (int k = 0; k < 3; ++k) {
      count[k] = 0;
      shifts[k][count[k]++] = 0;
      if (p[k] - box.lo[k] < r) shifts[k][count[k]++] = 1;
      if (box.hi[k] - p[k] < r) shifts[k][count[k]++] = -1;
    }
    for (int x = 0; x < count[0]; ++x)
      for (int y = 0; y < count[1]; ++y)
        for (int z = 0; z < count[2]; ++z)
          if (x || y || z)
            copy(i, {p.x + shifts[0][x] * side.x, p.y + shifts[1][y] * side.y,
                     p.z + shifts[2][z] * side.z});
  }
  frame.positions = box;
  for (int k = 0; k < 3; ++k) {
    frame.positions.lo[k] -= maxRadius;
    frame.positions.hi[k] += maxRadius;
  }
  return frame;
}

}  // namespace pbvo::detail
