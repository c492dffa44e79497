// Kernel line integrals: adaptive Gauss–Kronrod quadrature (QUADPACK's 7/15-point rule) and the
// tables interpolated from it (line_integral.hpp).
#include "pbvo/field/line_integral.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <mutex>
#include <string>

namespace pbvo {

namespace {

// QUADPACK qk15: the Kronrod nodes x_k (k = 0..7, x_7 = 0) and weights; the Gauss nodes are
// x_1, x_3, x_5, x_7.
constexpr std::array<double, 8> kNodes{
    0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
    0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
    0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
    0.207784955007898467600689403773245, 0.0};
constexpr std::array<double, 8> kKronrod{
    0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
    0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
    0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
    0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
constexpr std::array<double, 4> kGauss{
    0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
    0.381830050505118944950369775488975, 0.417959183673469387755102040816327};

constexpr double kRelativeTolerance = 1e-13;
constexpr int kMaxDepth = 48;

// ∫_lo^hi f, bisecting where the Kronrod and Gauss estimates differ by more than the tolerance
// (relative to the interval's share of a unit integral: the kernels are O(1) on the unit ball).
template <class F>
double adaptive(const F& f, double lo, double hi, int depth = 0) {
  const double c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
  double kronrod = kKronrod[7] * f(c), gauss = kGauss[3] * f(c);
  for (int k = 0; k < 7; ++k) {
    const double pair = f(c - h * kNodes[k]) + f(c + h * kNodes[k]);
    kronrod += kKronrod[k] * pair;
    if (k % 2 == 1) gauss += kGauss[k / 2] * pair;
  }
  kronrod *= h;
  gauss *= h;
  if (depth >= kMaxDepth || std::fabs(kronrod - gauss) <= kRelativeTolerance * (hi - lo))
    return kronrod;
  return adaptive(f, lo, c, depth + 1) + adaptive(f, c, hi, depth + 1);
}

// ∫_{s0}^{s1} ω'(√(b² + s²)) b / √(b² + s²) ds (the part of ∂C/∂b under the integral), s0 <= s1
// within the chord.
double chordSlopeInB(const Kernel& kernel, double b, double s0, double s1) {
  if (!(s1 > s0) || !(b > 0)) return 0.0;
  const double b2 = b * b;
  return adaptive(
      [&](double s) {
        const double r = std::sqrt(b2 + s * s);
        return kernel.sample(r).derivative * b / r;
      },
      s0, s1);
}

// ∫ over [s0, s1] ∩ [0, chord end] with s0 <= s1 both >= 0.
double chordFromZero(const Kernel& kernel, double b, double s0, double s1) {
  const double end = std::sqrt(std::max(0.0, 1.0 - b * b));
  s0 = std::min(s0, end);
  s1 = std::min(s1, end);
  if (!(s1 > s0)) return 0.0;
  const double b2 = b * b;
  return adaptive([&](double s) { return kernel.value(std::sqrt(b2 + s * s)); }, s0, s1);
}

}  // namespace

double kernelChordIntegral(const Kernel& kernel, double b, double s0, double s1) {
  if (!(b < 1.0) || !(s1 > s0)) return 0.0;
  b = std::fabs(b);
  // Split at s = 0, where ω(√(b² + s²)) has a kink for b = 0 (and curvature on the scale b).
  if (s0 >= 0) return chordFromZero(kernel, b, s0, s1);
  if (s1 <= 0) return chordFromZero(kernel, b, -s1, -s0);
  return chordFromZero(kernel, b, 0, -s0) + chordFromZero(kernel, b, 0, s1);
}

KernelLineTable::KernelLineTable(const Kernel& kernel)
    : full_(kFullIntervals + 1, 0.0),
      steps_(kFullIntervals + 1, 0.0),
      partial_((kPartialCells + 1) * (kPartialCells + 1), 0.0),
      slopes_(partial_.size(), 0.0),
      slopesB_(partial_.size(), 0.0) {
  // Each entry is its own quadrature (a render waits for the ~330,000 of them): in parallel.
  tbb::parallel_for(std::size_t{0}, kFullIntervals + 1, [&](std::size_t k) {
    const double b = std::sqrt(static_cast<double>(k) / kFullIntervals);
    full_[k] = 2.0 * chordFromZero(kernel, b, 0.0, 1.0);
  });
  for (std::size_t k = 0; k < kFullIntervals; ++k) steps_[k] = full_[k + 1] - full_[k];
  // C over (b, x) with s = x √(1 − b²): the chord's end is x = 1 on every row, so no cell holds
  // the kink where C turns constant.
  const double cell = 1.0 / kPartialCells;
  tbb::parallel_for(std::size_t{0}, kPartialCells + 1, [&](std::size_t k) {
    double* row = partial_.data() + k * (kPartialCells + 1);
    const double b = static_cast<double>(k) * cell, end = std::sqrt(std::max(0.0, 1.0 - b * b));
    double* slope = slopes_.data() + k * (kPartialCells + 1);
    double* slopeB = slopesB_.data() + k * (kPartialCells + 1);
    double inner = 0;  // ∫_0^{x end} ω'(r) b / r ds
    for (std::size_t j = 0; j <= kPartialCells; ++j) {
      const double x = static_cast<double>(j) * cell;
      const double w = kernel.value(std::sqrt(b * b + x * x * end * end));
      slope[j] = end * w;  // ∂C/∂x
      // ∂C/∂b at fixed x: the moving end x end' ω (end' = −b / end) and the integrand's change.
      slopeB[j] = (end > 0 ? -x * b / end * w : 0.0) + inner;
      if (j < kPartialCells) {
        row[j + 1] = row[j] + chordFromZero(kernel, b, x * end, (x + cell) * end);
        inner += chordSlopeInB(kernel, b, x * end, (x + cell) * end);
      }
    }
  });
}

double KernelLineTable::cumulative(double b, double s) const {
  if (s < 0) return -cumulative(b, -s);
  if (!(b < 1.0)) return 0.0;
  constexpr double n = static_cast<double>(kPartialCells);
  const double end = std::sqrt(std::max(0.0, 1.0 - b * b));
  const double tb = b * n, ts = (end > 0 ? std::min(s / end, 1.0) : 1.0) * n;
  const std::size_t kb = std::min(static_cast<std::size_t>(tb), kPartialCells - 1),
                    ks = std::min(static_cast<std::size_t>(ts), kPartialCells - 1);
  const double fb = tb - static_cast<double>(kb), f = ts - static_cast<double>(ks);
  // Cubic Hermite along x from the values and their slopes in x, then along b from those and
  // the slopes in b (linear along x).
  const auto hermite = [](double t, double v0, double v1, double d0, double d1) {
    return (1 + 2 * t) * (1 - t) * (1 - t) * v0 + t * t * (3 - 2 * t) * v1 +
           (t * (1 - t) * (1 - t) * d0 + t * t * (t - 1) * d1) / n;
  };
  const auto along = [&](std::size_t row) {
    const std::size_t i = row * (kPartialCells + 1) + ks;
    return std::pair{hermite(f, partial_[i], partial_[i + 1], slopes_[i], slopes_[i + 1]),
                     slopesB_[i] + f * (slopesB_[i + 1] - slopesB_[i])};
  };
  const auto [c0, g0] = along(kb);
  const auto [c1, g1] = along(kb + 1);
  return hermite(fb, c0, c1, g0, g1);
}

std::shared_ptr<const KernelLineTable> KernelLineTable::of(const Kernel& kernel) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const KernelLineTable>> tables;
  const std::string spec = kernel.spec();
  std::lock_guard<std::mutex> lock(mutex);
  auto& table = tables[spec];
  if (!table) table = std::make_shared<const KernelLineTable>(kernel);
  return table;
}

}  // namespace pbvo
