/// @file line_integral.hpp
/// @brief A kernel's integral along a line through its ball, for column-density projections.
///
/// In units of the support radius (the ball is the unit ball, b the line's distance from its
/// centre, s the arc length along the line from the closest point):
///   C(b, s) = ∫_0^s ω(√(b² + s'²)) ds'   (odd in s; constant beyond the chord end √(1 − b²)),
///   F(b)    = 2 C(b, 1) = ∫ ω(√(b² + s²)) ds over the whole chord.
/// A ball of radius H at distance b·H from a ray contributes H·F(b) to ∫ ω(|q − p| / H) dl, or
/// H·(C(b, s1) − C(b, s0)) when the ray covers only the stretch [s0, s1]·H of the chord (the eye
/// inside the ball, a periodic box's face).
///
/// The reference is adaptive Gauss–Kronrod (7/15 points) quadrature in double precision to a
/// relative tolerance of 1e-13 (kernelChordIntegral). The tables interpolate it: F linearly on
/// 65536 intervals of b² (a projection's rays have b² from a quadratic form, so none takes a
/// square root); C on 512 × 512 cells of (b, x = s / √(1 − b²)) (so that the chord's end, where C
/// turns constant, is a cell edge on every row), cubic Hermite along x and along b from C and its
/// slopes (∂C/∂x = √(1 − b²) ω exactly; ∂C/∂b by the same quadrature). Linear interpolation errs
/// by at most h²/8 times the second derivative; F is smooth in b² but for a log b² term in its
/// second derivative at b = 0 (kernels with odd powers of u, such as M4), where the error is
/// still O(h² log h), and near b = 1 it behaves like (1 − b²)^(k + 1/2) for a kernel that falls
/// like (1 − u)^k there, whose second derivative is bounded for k ≥ 2 (every SPH kernel: M4 has
/// k = 3). The errors measured against the
/// quadrature (`Kernels.LineIntegralTablesMatchQuadrature`, docs/sph.md) are the stated bound.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "pbvo/field/kernel.hpp"

namespace pbvo {

/// @brief ∫_{s0}^{s1} ω(√(b² + s²)) ds over the part of [s0, s1] inside the chord
/// |s| ≤ √(1 − b²) (0 when b ≥ 1), by adaptive quadrature: the reference the tables are built from.
double kernelChordIntegral(const Kernel& kernel, double b, double s0, double s1);

/// @brief F(b) and C(b, s) of one kernel, tabulated (see the file comment). Immutable; building
/// takes a few milliseconds (of() caches one per kernel spec).
class KernelLineTable {
 public:
  explicit KernelLineTable(const Kernel& kernel);
  /// The table of `kernel`, built on first use and shared (thread-safe).
  static std::shared_ptr<const KernelLineTable> of(const Kernel& kernel);

  static constexpr std::size_t kFullIntervals = 65536, kPartialCells = 512;

  /// F(b) for b in [0, 1) (0 from b = 1).
  double full(double b) const {
    if (!(b < 1.0)) return 0.0;
    const double t = b * b * static_cast<double>(kFullIntervals);
    const std::size_t k = static_cast<std::size_t>(t);
    const double f = t - static_cast<double>(k);
    return full_[k] + f * steps_[k];
  }
  /// F at b² = k / kFullIntervals for k = 0 .. kFullIntervals (the last 0), and the steps
  /// F[k + 1] − F[k] (the last 0): what full() interpolates, for callers that interpolate it
  /// themselves in bulk.
  const double* fullValues() const { return full_.data(); }
  const double* fullSteps() const { return steps_.data(); }
  /// ∫_{s0}^{s1} ω(√(b² + s²)) ds (s0 <= s1; the chord's part of it).
  double partial(double b, double s0, double s1) const { return cumulative(b, s1) - cumulative(b, s0); }
  /// C(b, s).
  double cumulative(double b, double s) const;

 private:
  std::vector<double> full_;     // kFullIntervals + 1 values of F
  std::vector<double> steps_;    // and their differences
  std::vector<double> partial_;  // (kPartialCells + 1)² values of C, b-major
  std::vector<double> slopes_;   // and of ∂C/∂x (x = s / √(1 − b²)), from ω itself,
  std::vector<double> slopesB_;  // and of ∂C/∂b at fixed x, from ω and ω'
};

}  // namespace pbvo
