// Classes of radii within a factor: a structure searching each class within that class's largest
// radius keeps a few huge balls from inflating every search (kdtree, cell-grid). Private.
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <vector>

#include "pbvo/points/point_set.hpp"

namespace pbvo::detail {

/// @brief One class: its points' ids (empty: the class is the whole set) and its largest radius.
struct RadiusClass {
  std::vector<std::uint32_t> ids;
  double maxRadius = 0;
  std::size_t size(const PointSet& ps) const { return ids.empty() ? ps.size() : ids.size(); }
  std::uint32_t id(std::size_t k) const {
    return ids.empty() ? static_cast<std::uint32_t>(k) : ids[k];
  }
};

/// @brief Class k holds the radii in (r_max / ratio^(k+1), r_max / ratio^k], counted down from
/// the largest radius; classes in ascending k, none empty. When every radius is within the factor
/// of r_max the one class is the whole set, without an id list (4 bytes per point saved).
inline std::vector<RadiusClass> radiusClasses(const PointSet& ps, double ratio) {
  const double rmax = ps.maxRadius();
  if (ps.size() == 0 || ps.minRadius() * ratio > rmax) return {RadiusClass{{}, rmax}};
  std::map<int, RadiusClass> byClass;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const double r = ps.radius(i);
    RadiusClass& c = byClass[static_cast<int>(std::floor(std::log(rmax / r) / std::log(ratio)))];
    c.ids.push_back(static_cast<std::uint32_t>(i));
    c.maxRadius = std::max(c.maxRadius, r);
  }
  std::vector<RadiusClass> classes;
  for (auto& [k, c] : byClass)
    classes.push_back(std::move(c));
  return classes;
}

}  // namespace pbvo::detail
