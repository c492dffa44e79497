// One position's running sums over its influences and the field sample they give: the one rule
// that PointField::sampleInfluences (a query's influences) and scatterBalls (the renderer's runs
// of samples along a ray) share. Both add the influences of a position in ascending index order
// with the same kernel calls, so equal influences give equal bits. Private.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>

#include "index/ray_grid.hpp"
#include "pbvo/field/point_field.hpp"

namespace pbvo {

/// @brief Σω, Σωv, their gradients and Σωc over the influences of one position so far.
struct PointSums {
  BlendSums sums;
  BlendGradients grads;
  Rgbd color;
  std::uint32_t influences = 0;  ///< points added

  /// Adds a point of value v and radius r (inverse = 1.0 / r), stored at p, at u = |q - p| / r
  /// with kernel sample s; `rgb`: its colour when colours are blended, else null.
  void add(double v, double r, double inverse, const Rgb* rgb, double u, const KernelSample& s,
           const Vec3d& q, const Vec3d& p, bool gradient) {
    ++influences;
    sums.add(s.value, v);
    if (rgb) this->color += Rgbd::from(*rgb) * s.value;
    if (gradient && u > 0.0 && s.derivative != 0.0) {
      // ∇u = (q - p) / (r |q - p|) = e / (u r) with e = (q - p) / r, |e| = u
      const Vec3d e = (q - p) * inverse;
      const Vec3d gw = e * (s.derivative / (u * r));
      grads.w += gw;
      grads.wv += gw * v;
    }
  }
  /// The same for point i of `ps`. `color`: the set has colours and they are asked for.
  void add(const PointSet& ps, std::uint32_t i, double u, const KernelSample& s, const Vec3d& q,
           const Vec3d& p, bool gradient, bool color) {
    const double r = ps.radius(i);
    add(ps.value(i), r, 1.0 / r, color ? &ps.color(i) : nullptr, u, s, q, p, gradient);
  }

  /// The blend of the sums (and its gradient), and the blended colour where w_sum > 0.
  PointField::Sample finish(const Blend& blend, bool gradient, bool color) const {
    PointField::Sample out;
    if (gradient) {
      const ValueGradient vg = blend.valueGradient(sums, grads);
      out.value = vg.value;
      out.gradient = vg.gradient;
    } else {
      out.value = blend.value(sums);
    }
    if (color && sums.w > 0) {
      const Rgbd m = this->color * (1.0 / sums.w);  // a convex combination, up to rounding
      out.color = {clamp01(m.r), clamp01(m.g), clamp01(m.b)};
    }
    return out;
  }
};

/// @brief Calls f(j, KernelSample) for u[0..n) in order: ωC through its batch of eight lanes,
/// the others one at a time (their value alone unless the gradient is asked for). The kernel
/// samples are the ones PointField::sampleInfluences uses.
template <class F>
void forEachKernelSample(const Kernel& kernel, const double* u, std::size_t n, bool gradient,
                         F&& f) {
  kernel.visit([&](const auto& k) {
    if constexpr (std::is_same_v<std::decay_t<decltype(k)>, ChenKernel>) {
      constexpr std::size_t kChunk = 64;
      KernelSample samples[kChunk];
      for (std::size_t start = 0; start < n; start += kChunk) {
        const std::size_t m = std::min(kChunk, n - start);
        k.sample(u + start, m, samples);
        for (std::size_t j = 0; j < m; ++j)
          f(start + j, samples[j]);
      }
    } else {
      for (std::size_t j = 0; j < n; ++j)
        f(j, gradient ? k.sample(u[j]) : KernelSample{k.value(u[j]), 0.0});
    }
  });
}

/// @brief The most samples one run may hold (the renderer's runs are shorter).
inline constexpr std::size_t kMaxRunSamples = 256;

/// @brief The samples of one run along a ray, in one point terminal instance's data frame: ray
/// parameters t (ascending), positions q (as the scene's evaluation computes them) and whether
/// each lies on the sweep's ray closely enough for its chords (RaySweep::passes).
struct RunPositions {
  std::span<const double> t;
  std::span<const Vec3d> q;
  std::span<const unsigned char> onRay;
};

/// @brief Reused buffers of scatterBalls: the run's influences, ball by ball.
struct ScatterScratch {
  std::vector<double> d2, r, u;
  std::vector<std::uint32_t> sample, ball;
  std::vector<KernelSample> kernel;
};

/// @brief Adds each ball's kernel weights to sums[j] for the run's samples inside its chord (t_j in
/// [te, tx] and on the ray) that it holds by the shared predicate d² < r² (InfluenceIndex::
/// testDistance2), and counts in tested[j] the balls tested at sample j; returns the kernel weights
/// added. `balls` in ascending index order, so each sample's sums grow in that order; the kernel
/// runs once over all the chunk's influences (whole vectors, not a ball's few samples).
/// `run`, `sums` and `tested` hold samples [a, a + n) of a run whose samples [first, end) lie
/// inside ball i's chord, chords[i] (chordSamples).
std::uint64_t scatterBalls(const PointField& field, std::span<const detail::RaySweep::Ball> balls,
                           std::span<const std::pair<std::uint32_t, std::uint32_t>> chords,
                           std::size_t a, const RunPositions& run, bool gradient, bool color,
                           std::span<PointSums> sums, std::span<std::uint32_t> tested,
                           ScatterScratch& scratch);

/// @brief Per ball, the samples [first, end) of the ascending t whose t_j lie in its chord
/// [te, tx] (found once per run, so a run scattered in chunks does not search again).
void chordSamples(std::span<const detail::RaySweep::Ball> balls, std::span<const double> t,
                  std::vector<std::pair<std::uint32_t, std::uint32_t>>& chords);

}  // namespace pbvo
