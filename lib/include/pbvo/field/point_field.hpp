/// @file point_field.hpp
/// @brief The scalar field V(q) of a point-based volume object: kernels blended by Eq.(1)/(2),
/// or SPH particles' kernels by the SPH interpolant.
///
/// V(q) is evaluated in the point set's data coordinates: the index reports the influencing points
/// (ascending index order), the kernel weighs each by ω(u_i), and the blend rule combines the
/// weights with the values v_i. Because the summation order is the index order, V(q) is
/// bit-identical whichever acceleration structure found the points.
///
/// The gradient is analytic: ∇ω_i = ω'(u_i) (q - p_i) / (r_i |q - p_i|), combined by the blend
/// rule's derivative (blend.hpp). At q = p_i the term is taken as 0 (the kernels are flat there,
/// except ωC with α1 = 0.5, whose cone tip has no gradient).
///
/// Thread safety: immutable; value()/valueGradient() are safe from many threads, each passing its
/// own QueryContext. The batch functions parallelise with TBB and are deterministic.
#pragma once

#include <memory>
#include <span>

#include "pbvo/field/blend.hpp"
#include "pbvo/core/color.hpp"
#include "pbvo/index/influence.hpp"
#include "pbvo/field/kernel.hpp"
#include "pbvo/volume/volume.hpp"

namespace pbvo {

/// @brief V(q) of a point set under a kernel and a blend rule (see the file comment).
class PointField {
 public:
  /// @throws Error for an sph blend without an SPH kernel (KernelRow::sph) or without the
  ///         points' particle weights (PointSet::hasWeights).
  PointField(std::shared_ptr<const InfluenceIndex> index, Kernel kernel, Blend blend = {});

  /// V(q), optionally ∇V(q) and the per-point colours blended with the same weights,
  /// Σ ω_i c_i / w_sum (black where w_sum = 0; requires a point set with colours).
  struct Sample {
    double value = 0;
    Vec3d gradient;
    Rgbd color;
  };
  Sample sample(const Vec3d& q, QueryContext& ctx, bool gradient, bool color) const;
  /// The same from q's influences found otherwise (in ascending index order, as a query reports
  /// them): sample() is index().query() followed by this, so equal influences give equal samples.
  /// `positions`, when given, holds the influences' stored positions (PointSet::position), which
  /// the gradient then need not decode again.
  Sample sampleInfluences(const Vec3d& q, std::span<const Influence> influences, bool gradient,
                          bool color, std::span<const Vec3d> positions = {}) const;

  double value(const Vec3d& q, QueryContext& ctx) const {
    return sample(q, ctx, false, false).value;
  }
  ValueGradient valueGradient(const Vec3d& q, QueryContext& ctx) const {
    const Sample s = sample(q, ctx, true, false);
    return {s.value, s.gradient};
  }

  /// out[i] = value(q[i]), in parallel. @pre out.size() == q.size().
  void values(std::span<const Vec3d> q, std::span<double> out) const;
  /// out[i] = valueGradient(q[i]), in parallel. @pre out.size() == q.size().
  void valueGradients(std::span<const Vec3d> q, std::span<ValueGradient> out) const;
  /// out[i] = sample(q[i], ..., gradient, color), in parallel: value, gradient and colour from one
  /// query each. @pre out.size() == q.size().
  void samples(std::span<const Vec3d> q, std::span<Sample> out, bool gradient, bool color) const;

  const InfluenceIndex& index() const { return *index_; }
  const Kernel& kernel() const { return kernel_; }
  const Blend& blend() const { return blend_; }
  /// The kernel sample s of point i as the blend weighs it: s itself, or for the sph blends
  /// s σ m_i / (ρ_i H_i³) (blend.hpp).
  KernelSample weighted(const KernelSample& s, std::uint32_t i) const {
    if (sigma_ == 0) return s;
    const double c = sigma_ * index_->points().weight(i);
    return {s.value * c, s.derivative * c};
  }

  /// Totals over the batch calls so far (queries, candidates tested, influences = kernel
  /// evaluations); single-position calls count into the caller's QueryContext instead.
  struct Counters {
    std::uint64_t queries = 0, candidates = 0, influences = 0;
  };
  Counters batchCounters() const;

 private:
  std::shared_ptr<const InfluenceIndex> index_;
  Kernel kernel_;
  Blend blend_;
  double sigma_ = 0;  ///< the kernel's σ under an sph blend, else 0
  struct Totals;
  std::shared_ptr<Totals> totals_;
};

/// @brief V sampled at the vertices of a grid of edge `voxel` over the point set's domain, as a
/// VolumeData for trilinear sampling: an approximation of the field (the benchmarks measure its
/// error against its speed). Vertex (i, j, k) is at domain.lo + (i, j, k)·voxel, enough vertices
/// to cover the domain. Parallel (TBB).
/// @throws Error for a voxel <= 0 or more than `maxVoxels` vertices.
std::shared_ptr<const VolumeData> rasterize(const PointField& field, double voxel,
                                            std::uint64_t maxVoxels = std::uint64_t{1} << 31);

}  // namespace pbvo
