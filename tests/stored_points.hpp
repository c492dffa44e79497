// The stored index of an input point, for tests that compare point by point with their input.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>

#include "pbvo/points/point_set.hpp"

namespace pbvo::test {

/// The stored index of input point k (PointSet::inputIndex inverted by search).
inline std::size_t storedIndex(const PointSet& ps, std::size_t k) {
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (ps.inputIndex(i) == k) return i;
  throw std::out_of_range("no input point " + std::to_string(k));
}

}  // namespace pbvo::test
