/// @file cvg.hpp
/// @brief Samples of volume objects and the CVG operators of Chen 2005 section 4.2: their pointwise
/// functions and the table (kCvgOperators, and the registry cvgOperators() built from it) that
/// the term parser, the scene loader and scene evaluation read.
///
/// A volume object is o = (O, R, G, B) with every field in [0, 1]. With C = (R, G, B):
/// - union(o1, o2)        = (max(O1, O2), SELECT(O1, C1, O2, C2))
/// - intersection(o1, o2) = (min(O1, O2), SELECT(O1, C1, O2, C2))
/// - difference(o1, o2)   = (max(0, O1 - O2), C1)
/// - blend(o1, o2)        = (min(1, O1 + O2), (O1 C1 + O2 C2) / (O1 + O2), or C1 where O1 + O2 = 0)
/// - SELECT(O1, C1, O2, C2) = C1 if O1 >= O2, else C2 (ties go to the first operand).
/// The opacity gradient, when carried, follows the branch each operator takes (the gradient of the
/// selected operand for max/min, ∇O1 - ∇O2 or 0 for difference, ∇O1 + ∇O2 or 0 for blend).
///
/// Adding an operator: its function below, its enumerator in CvgOperator, its row in
/// kCvgOperators (lookup, the list of names and the "unknown operator" message follow from it),
/// and its line in docs/scene-format.md (a test checks that the docs name it); the list of names
/// in the message that tests/scenes/bad/09-unknown-operator.yaml expects grows too.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pbvo/core/color.hpp"
#include "pbvo/core/math.hpp"
#include "pbvo/core/registry.hpp"

namespace pbvo {

/// @brief (O, R, G, B) at one position, with the opacity gradient when it was asked for.
struct VolumeSample {
  double opacity = 0;
  Rgbd color;
  Vec3d gradient;  ///< ∇O in the coordinates of whoever evaluated the sample
  bool operator==(const VolumeSample&) const = default;
};

/// @brief union: max(O1, O2) with SELECT colour (the whole sample of the more opaque operand).
inline VolumeSample cvgUnion(const VolumeSample& a, const VolumeSample& b) {
  return a.opacity >= b.opacity ? a : b;
}

/// @brief intersection: min(O1, O2) with its gradient, SELECT colour.
inline VolumeSample cvgIntersection(const VolumeSample& a, const VolumeSample& b) {
  VolumeSample s = a.opacity >= b.opacity ? b : a;       // min, its gradient
  s.color = a.opacity >= b.opacity ? a.color : b.color;  // SELECT: colour of the larger
  return s;
}

/// @brief difference: max(0, O1 - O2), the minuend's colour.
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

/// @brief blend: min(1, O1 + O2), the opacity-weighted mean colour.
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

/// @brief Box rule of union and blend: the box enclosing every non-empty operand box.
inline Box3d cvgHullBox(std::span<const Box3d> operands) {
  Box3d box;
  for (const Box3d& b : operands) {
    if (b.empty()) continue;
    box.expand(b.lo);
    box.expand(b.hi);
  }
  return box;
}

/// @brief Box rule of intersection: the part common to every operand box (empty if there is none).
inline Box3d cvgOverlapBox(std::span<const Box3d> operands) {
  Box3d box = operands[0];
  for (const Box3d& b : operands)
    for (int a = 0; a < 3; ++a) {
      box.lo[a] = std::max(box.lo[a], b.lo[a]);
      box.hi[a] = std::min(box.hi[a], b.hi[a]);
    }
  return box;
}

/// @brief Box rule of difference: the first operand's box.
inline Box3d cvgFirstBox(std::span<const Box3d> operands) {
  return operands[0];
}

/// @brief The CVG operators of scene terms, in the order of their rows in kCvgOperators.
enum class CvgOperator { Union, Intersection, Difference, Blend };

/// @brief What an operator node does with an operand that is absent at a position: one whose box
/// does not contain it (evaluation does not descend into it).
enum class CvgAbsentRule {
  LeftOut,      ///< left out of the fold; the node is absent when every operand is
  Empties,      ///< the node is absent (O = 0)
  FirstDecides  ///< the node is absent when its first operand is; a later one is left out
};

/// @brief maxOperands of an operator that takes any number of operands.
inline constexpr std::size_t kAnyNumberOfOperands = std::numeric_limits<std::size_t>::max();

/// @brief One CVG operator: all that the term parser, the scene loader and evaluation know of it.
///
/// A node OP(t1, ..., tn) folds its present operands from the left, combine(combine(o1, o2), o3)
/// and so on, as its absent rule says.
///
/// The rule "O = 0 outside every terminal" (preservesZeroOutside): where every operand is absent
/// or has O = 0, the node is absent or has O = 0. By induction over the DAG the whole scene then
/// has O = 0 wherever no terminal is present with O > 0. The renderer's skipping relies on it
/// (render.hpp): it evaluates only the samples inside some terminal instance's box (inside a point
/// object, only those in its occupied cells) and takes every other sample as O = 0, which is exact
/// only because every operator has this property. scene.cpp checks that every row has it
/// (static_assert): before an operator without it can be added, the renderer must stop skipping
/// for the scenes that use it.
struct CvgOperatorRule {
  CvgOperator op;
  std::string_view name;  ///< as written in terms: name(t1, t2, ...)
  std::string_view synopsis;
  std::size_t minOperands, maxOperands;
  /// The node's box (in its own frame) from its operands' boxes (in the same frame). Evaluation
  /// takes the node as absent outside it, so it must contain every position where the node can
  /// have O > 0.
  Box3d (*box)(std::span<const Box3d> operands);
  CvgAbsentRule absent;
  VolumeSample (*combine)(const VolumeSample& a, const VolumeSample& b);
  /// False when the result's colour is always the first operand's: the later operands are then
  /// evaluated without colour.
  bool laterColoursUsed;
  /// Once the fold so far has O = 0, the later operands are not evaluated and the fold so far is
  /// the result (difference: nothing is left to subtract from).
  bool stopsAtZero;
  /// "O = 0 outside every terminal", see above.
  bool preservesZeroOutside;
};

/// @brief Every CVG operator, one row each, in CvgOperator's order.
inline constexpr auto kCvgOperators = std::to_array<CvgOperatorRule>({
    {.op = CvgOperator::Union,
     .name = "union",
     .synopsis = "max(O1, O2) with the colour of the more opaque operand (SELECT)",
     .minOperands = 2,
     .maxOperands = kAnyNumberOfOperands,
     .box = cvgHullBox,
     .absent = CvgAbsentRule::LeftOut,
     .combine = cvgUnion,
     .laterColoursUsed = true,
     .stopsAtZero = false,
     .preservesZeroOutside = true},
    {.op = CvgOperator::Intersection,
     .name = "intersection",
     .synopsis = "min(O1, O2) with the colour of the more opaque operand (SELECT)",
     .minOperands = 2,
     .maxOperands = kAnyNumberOfOperands,
     .box = cvgOverlapBox,
     .absent = CvgAbsentRule::Empties,
     .combine = cvgIntersection,
     .laterColoursUsed = true,
     .stopsAtZero = false,
     .preservesZeroOutside = true},
    {.op = CvgOperator::Difference,
     .name = "difference",
     .synopsis = "max(0, O1 - O2) with the first operand's colour",
     .minOperands = 2,
     .maxOperands = 2,
     .box = cvgFirstBox,
     .absent = CvgAbsentRule::FirstDecides,
     .combine = cvgDifference,
     .laterColoursUsed = false,
     .stopsAtZero = true,
     .preservesZeroOutside = true},
    {.op = CvgOperator::Blend,
     .name = "blend",
     .synopsis = "min(1, O1 + O2) with the opacity-weighted mean colour",
     .minOperands = 2,
     .maxOperands = kAnyNumberOfOperands,
     .box = cvgHullBox,
     .absent = CvgAbsentRule::LeftOut,
     .combine = cvgBlend,
     .laterColoursUsed = true,
     .stopsAtZero = false,
     .preservesZeroOutside = true},
});

static_assert(
    [] {
      for (std::size_t i = 0; i < kCvgOperators.size(); ++i)
        if (static_cast<std::size_t>(kCvgOperators[i].op) != i) return false;
      return true;
    }(),
    "kCvgOperators must list the operators in CvgOperator's order");

/// @brief The row of `op`.
inline const CvgOperatorRule& cvgOperatorRule(CvgOperator op) {
  return kCvgOperators[static_cast<std::size_t>(op)];
}

/// @brief The operators as a registry: kCvgOperators' rows, with their names, lookup and the
/// "unknown operator 'x' (expected ...)" message.
const Registry<CvgOperatorRule>& cvgOperators();

/// @brief The row of kCvgOperators of the operator called `name`, or null.
inline const CvgOperatorRule* findCvgOperator(std::string_view name) {
  // The registry holds copies of the rows: answer with the table's own, so that a rule has one
  // address (cvgOperatorRule(op) gives the same).
  const CvgOperatorRule* copy = cvgOperators().find(name);
  return copy ? &cvgOperatorRule(copy->op) : nullptr;
}

/// @brief Every operator's name in table order ("union", ..., "blend"), for messages.
inline const std::vector<std::string>& cvgOperatorNames() {
  return cvgOperators().names();
}

}  // namespace pbvo
