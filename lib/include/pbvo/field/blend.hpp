/// @file blend.hpp
/// @brief Combining kernel weights into a field value: Chen 2005 Eq.(1) and Eq.(2), and the SPH
/// interpolants.
///
/// The SPH blends weigh each particle by its SPH kernel, W_j = σ ω(u_j) / H_j³ (kernel.hpp), times
/// its volume m_j / ρ_j: the weight c_j ω(u_j) with c_j = σ m_j / (ρ_j H_j³), the point's
/// particle weight (PointSet::weight) times the kernel's σ. Over those weights:
/// - `sph`: A(q) = Σ_j (m_j / ρ_j) A_j W_j = S, the SPH sum (Eq. 1's rule);
/// - `sph-normalised`: S / w_sum (0 where w_sum = 0), the Shepard-corrected sum, exact for a
///   constant field wherever a particle reaches (Eq. 2's rule with η = 0).
///
/// With S = Σ ω_i v_i and w_sum = Σ ω_i over the points influencing q:
/// - Eq.(1): V = S.
/// - Eq.(2): V = S / w_sum if w_sum > 1; S if w_sum = 1; S / w_sum^(1-η) if 0 < w_sum < 1;
///   0 if w_sum = 0, with η in [0, 1] (η = 1 gives Eq.(1) below w_sum = 1).
///
/// The 0 < w_sum < 1 branch is evaluated as (S / w_sum) · w_sum^η, never as S divided by a tiny
/// power: S / w_sum is a weighted average of the contributing v_i (so it lies in
/// [min v_i, max v_i], and is clamped there against rounding) and w_sum^η lies in (0, 1].
/// Hence Eq.(2) always lies in [min(0, min v_i), max(0, max v_i)] over the contributing points.
/// The paper states the range as [min(0, v_1..v_n), max(v_1..v_n)]; that upper bound holds when
/// some v_i >= 0 (opacities, colours). When all contributing v_i < 0 and w_sum < 1, V lies between
/// max v_i and 0 (for η = 1, V = S is a convex combination of the v_i and 0).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pbvo/core/math.hpp"
#include "pbvo/core/registry.hpp"

namespace pbvo {

/// @brief Running sums Σω, Σωv (and their gradients) over the points influencing one position.
struct BlendSums {
  double w = 0;                                            ///< w_sum = Σ ω_i
  double wv = 0;                                           ///< S = Σ ω_i v_i
  double vmin = std::numeric_limits<double>::infinity();   ///< min v_i over ω_i > 0
  double vmax = -std::numeric_limits<double>::infinity();  ///< max v_i over ω_i > 0

  void add(double weight, double value) {
    if (!(weight > 0.0)) return;
    w += weight;
    wv += weight * value;
    vmin = std::min(vmin, value);
    vmax = std::max(vmax, value);
  }
};

/// @brief Gradients ∇w_sum and ∇S accompanying BlendSums.
struct BlendGradients {
  Vec3d w, wv;
};

/// @brief Eq.(2) evaluated stably (see the file comment). eta must be in [0, 1].
inline double blendEq2(const BlendSums& s, double eta) {
  if (!(s.w > 0.0)) return 0.0;
  const double average = std::clamp(s.wv / s.w, s.vmin, s.vmax);
  if (s.w >= 1.0) return average;  // at w_sum = 1, S / 1 is S exactly
  if (eta == 1.0) return std::clamp(s.wv, std::min(0.0, s.vmin), std::max(0.0, s.vmax));
  if (eta == 0.0) return average;
  return average * std::pow(s.w, eta);
}

/// @brief Eq.(2) and its analytic gradient.
///
/// w_sum > 1:      ∇V = (∇S - V ∇w) / w
/// 0 < w_sum < 1:  ∇V = w^(η-1) (∇S - (1 - η) (S/w) ∇w)
/// At w_sum = 1 exactly the one-sided derivative of the w_sum >= 1 branch is returned. For η < 1
/// the gradient genuinely diverges as w_sum -> 0; it may then be ±inf, never NaN.
inline ValueGradient blendEq2Gradient(const BlendSums& s, const BlendGradients& g, double eta) {
  if (!(s.w > 0.0)) return {};
  const double average = std::clamp(s.wv / s.w, s.vmin, s.vmax);
  const double c = s.w >= 1.0 ? 1.0 : 1.0 - eta;
  Vec3d grad = (g.wv - g.w * (c * average)) * (1.0 / s.w);
  if (s.w >= 1.0) return {average, grad};
  if (eta == 1.0) return {blendEq2(s, eta), g.wv};
  const double f = std::pow(s.w, eta);  // w^η; w^(η-1) = f / w is folded into grad above
  return {average * f, grad * f};
}

/// @brief How weights combine into a field value: Eq.(1) (plain sum) or Eq.(2) with η.
class Blend {
 public:
  enum class Rule { Sum, Normalized, Sph, SphNormalised };

  /// Eq.(2) with η = 1, the setting of all images in the paper.
  Blend() = default;
  /// Eq.(1).
  static Blend sum() { return Blend(Rule::Sum, 1.0); }
  /// Eq.(2). @throws Error unless eta is in [0, 1].
  static Blend normalized(double eta = 1.0);
  /// The blend a scene, pbvo-probe or Python names: a row of blends(), with η for eq2 (default 1).
  /// @param option how the caller spells the choice in messages ("--blend", "points 'a': blend").
  /// @throws Error "OPTION must be eq2 (Eq. 2) or sum (Eq. 1), got 'NAME'" (with "did you mean"),
  ///         or when eta is given to a blend that takes none, or is outside [0, 1].
  static Blend parse(std::string_view name, std::optional<double> eta = {},
                     std::string_view option = "blend");
  /// The name parse() takes for this blend: "eq2", "sum", "sph" or "sph-normalised".
  std::string_view name() const;

  /// `sph` or `sph-normalised`.
  static Blend sph(bool normalised) {
    return Blend(normalised ? Rule::SphNormalised : Rule::Sph, normalised ? 0.0 : 1.0);
  }

  Rule rule() const { return rule_; }
  double eta() const { return eta_; }
  /// The SPH blends weigh each point by its particle weight and the kernel's σ.
  bool isSph() const { return rule_ == Rule::Sph || rule_ == Rule::SphNormalised; }

  double value(const BlendSums& s) const {
    return sums() ? s.wv : blendEq2(s, eta_);
  }
  ValueGradient valueGradient(const BlendSums& s, const BlendGradients& g) const {
    return sums() ? ValueGradient{s.wv, g.wv} : blendEq2Gradient(s, g, eta_);
  }

 private:
  Blend(Rule rule, double eta) : rule_(rule), eta_(eta) {}
  bool sums() const { return rule_ == Rule::Sum || rule_ == Rule::Sph; }
  Rule rule_ = Rule::Normalized;
  double eta_ = 1.0;
};

/// @brief One row of the blend registry: the name, the paper's equation, η if it takes one.
struct BlendRow {
  std::string name;
  std::string synopsis;
  std::vector<Parameter> parameters;
  Blend::Rule rule;
  std::string equation;  ///< "Eq. 2", as messages cite it
};

/// @brief The blends: eq2 (Eq. 2 with η, the default), sum (Eq. 1), sph and sph-normalised.
const Registry<BlendRow>& blends();

}  // namespace pbvo
