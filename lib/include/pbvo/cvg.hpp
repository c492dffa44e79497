/// @file cvg.hpp
/// @brief Samples of volume objects and the CVG operators of Chen 2005 section 4.2, pointwise.
///
/// A volume object is o = (O, R, G, B) with every field in [0, 1]. With C = (R, G, B):
/// - union(o1, o2)        = (max(O1, O2), SELECT(O1, C1, O2, C2))
/// - intersection(o1, o2) = (min(O1, O2), SELECT(O1, C1, O2, C2))
/// - difference(o1, o2)   = (max(0, O1 - O2), C1)
/// - blend(o1, o2)        = (min(1, O1 + O2), (O1 C1 + O2 C2) / (O1 + O2), or C1 where O1 + O2 = 0)
/// - SELECT(O1, C1, O2, C2) = C1 if O1 >= O2, else C2 (ties go to the first operand).
/// The opacity gradient, when carried, follows the branch each operator takes (the gradient of the
/// selected operand for max/min, ∇O1 - ∇O2 or 0 for difference, ∇O1 + ∇O2 or 0 for blend).
#pragma once

#include "pbvo/color.hpp"
#include "pbvo/math.hpp"

namespace pbvo {

/// @brief (O, R, G, B) at one position, with the opacity gradient when it was asked for.
struct VolumeSample {
  double opacity = 0;
  Rgbd color;
  Vec3d gradient;  ///< ∇O in the coordinates of whoever evaluated the sample
  bool operator==(const VolumeSample&) const = default;
};

inline VolumeSample cvgUnion(const VolumeSample& a, const VolumeSample& b) {
  return a.opacity >= b.opacity ? a : b;
}

inline VolumeSample cvgIntersection(const VolumeSample& a, const VolumeSample& b) {
  VolumeSample s = a.opacity >= b.opacity ? b : a;       // min, its gradient
  s.color = a.opacity >= b.opacity ? a.color : b.color;  // SELECT: colour of the larger
  return s;
}

inline VolumeSample cvgDifference(const VolumeSample& a, const VolumeSample& b) {
  VolumeSample s = a;
  if (a.opacity > b.opacity) {
    s.opacity = a.opacity - b.opacity;
    s.gradient = a.gradient - b.gradient;
  } else {
    s.opacity = 0;
    s.gradient = {};
  }
  return s;
}

inline VolumeSample cvgBlend(const VolumeSample& a, const VolumeSample& b) {
  const double sum = a.opacity + b.opacity;
  VolumeSample s;
  s.opacity = sum < 1.0 ? sum : 1.0;
  s.gradient = sum < 1.0 ? a.gradient + b.gradient : Vec3d{};
  if (sum > 0.0) {
    const Rgbd c = (a.color * a.opacity + b.color * b.opacity) * (1.0 / sum);
    s.color = {clamp01(c.r), clamp01(c.g), clamp01(c.b)};  // a convex combination, up to rounding
  } else {
    s.color = a.color;
  }
  return s;
}

}  // namespace pbvo
