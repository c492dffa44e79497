// Box traversal for skipping: where along a ray some terminal instance may have O > 0.
#pragma once

#include <memory>
#include <vector>

#include "pbvo/render/render.hpp"

namespace pbvo {

/// @brief A stretch [t0, t1] of a ray's parameter.
struct Interval {
  double t0, t1;
};

/// @brief The scene's terminal instances as boxes in an Embree scene (Embree stays inside
/// box_traversal.cpp). Outside the intervals it reports every terminal is absent or has O = 0.
class BoxTraversal {
 public:
  /// @throws Error if Embree cannot build the scene.
  explicit BoxTraversal(const std::vector<TerminalInstance>& instances);
  ~BoxTraversal();
  BoxTraversal(const BoxTraversal&) = delete;
  BoxTraversal& operator=(const BoxTraversal&) = delete;

  /// @brief Replaces `out` with the ray's active intervals within [tmin, tmax]: every box
  /// interval (for a point object, only the stretches through occupied cells), each padded by
  /// `pad`, merged into disjoint intervals in ray order.
  void activeIntervals(const Ray& ray, double tmin, double tmax, double pad,
                       std::vector<Interval>& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbvo
