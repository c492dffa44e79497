// The integrator interface: what a render mode computes along each ray. The tile loop
// (render.cpp) calls Integrator::trace once per ray; an integrator that marches the sample
// lattice derives from LatticeIntegrator and supplies a RayIntegral, the per-ray part.
#pragma once

#include <cmath>
#include <concepts>
#include <cstdint>
#include <memory>
#include <vector>

#include "render/sample_lattice.hpp"

namespace pbvo {

/// @brief What one ray brings to its pixel: premultiplied colour and alpha, and the distance
/// along the ray to the surface it hit (∞: none).
struct RayResult {
  double r = 0, g = 0, b = 0, a = 0;
  double depth = INFINITY;
};

/// @brief One thread's work counters, summed into RenderStats.
struct TraceCounters {
  std::uint64_t rays = 0, samples = 0, skipped = 0, intervals = 0;
  std::uint64_t refinements = 0, refinedSegments = 0, refinementSamples = 0;
};

/// @brief One worker thread's scratch: its scene context, the current ray's active intervals
/// (reused from ray to ray) and its counters.
struct ThreadState {
  std::unique_ptr<SceneContext> ctx;
  std::vector<Interval> intervals;
  std::vector<RayResult> strata;  ///< the current pixel's rays
  TraceCounters counters;
};

/// @brief What an integrator is made from; it lives as long as the render.
struct IntegratorSetup {
  const Scene& scene;
  const RenderSpec& render;
  double referenceStep;  ///< Δ_ref of the opacity correction
  bool sweep;            ///< RenderSettings::sweep
  const BrickPart* part;  ///< RenderSettings::part, or null: every sample
};

/// @brief A render mode's integrator, shared by the worker threads.
class Integrator {
 public:
  virtual ~Integrator() = default;
  /// @brief The ray's contribution; the one virtual call per ray.
  virtual RayResult trace(const Ray& ray, const SampleLattice& lattice,
                          ThreadState& thread) const = 0;
  /// @brief Whether the image gets a depth channel (RayResult::depth).
  virtual bool producesDepth() const = 0;
  /// @brief The most evaluations one lattice segment may cost (for the per-ray sample limit).
  virtual SegmentCost segmentCost() const = 0;
};

/// @brief The integrator of setup.render.mode, from the render-mode table
/// (integrator_registry.cpp). @throws Error for invalid settings of that mode.
std::unique_ptr<Integrator> makeIntegrator(const IntegratorSetup& setup);

/// @brief The per-ray part of a lattice integrator: made at the start of a ray, then
/// take(k, t_k) for each active lattice sample in ray order, true to end the ray (early exit);
/// unless a take ended it, finish() once after the last sample (true if it ended the ray there);
/// then result().
template <class R>
concept RayIntegration = requires(R integral, std::uint64_t k, double t) {
  { integral.take(k, t) } -> std::same_as<bool>;
  { integral.finish() } -> std::same_as<bool>;
  { integral.result() } -> std::same_as<RayResult>;
};

/// @brief What a RayIntegral of integrator I works with: the integrator, the ray, its lattice
/// and the thread's state, and the ray's result so far.
template <class I>
class RayIntegralBase {
 public:
  RayIntegralBase(const I& integrator, const Ray& ray, const RayLattice& lattice,
                  ThreadState& thread, SampleRange owned)
      : integrator_(integrator), ray_(ray), lattice_(lattice), thread_(thread), owned_(owned) {}

  /// @brief The ray's contribution to its pixel.
  RayResult result() const { return px_; }

 protected:
  const I& integrator_;
  const Ray& ray_;
  const RayLattice& lattice_;
  ThreadState& thread_;
  /// The samples this render composites: all of them, or a brick's (RenderSettings::part). The
  /// walk also brings Derived::neighbourSamples() on either side, for decisions only.
  SampleRange owned_;
  RayResult px_;
};

/// @brief Base of the integrators that march the sample lattice: trace() walks a ray's active
/// samples through Derived::RayIntegral (a RayIntegralBase<Derived> and a RayIntegration),
/// whose calls inline into the walk (no virtual call per sample), and counts rays, samples,
/// skipped samples and intervals. With RenderSettings::part the walk covers the brick's samples
/// and Derived::neighbourSamples() more on either side (what the integral needs to decide about
/// its own samples exactly as the whole ray would).
template <class Derived>
class LatticeIntegrator : public Integrator {
 public:
  explicit LatticeIntegrator(const IntegratorSetup& setup)
      : scene_(setup.scene), sweep_(setup.sweep), part_(setup.part) {}

  RayResult trace(const Ray& ray, const SampleLattice& lattice, ThreadState& thread) const final {
    using Integral = typename Derived::RayIntegral;
    static_assert(RayIntegration<Integral>);
    ++thread.counters.rays;
    const std::optional<RayLattice> l = lattice.start(ray, thread.intervals);
    if (!l) return {};
    const SampleRange owned = part_ ? ownedSamples(*part_, ray, *l) : SampleRange{0, l->total};
    if (owned.first >= owned.end) return {};
    const std::uint64_t n = static_cast<const Derived&>(*this).neighbourSamples();
    const SampleRange walked{owned.first - std::min(owned.first, n),
                             std::min(owned.end + n, l->total)};
    thread.counters.intervals += thread.intervals.size();
    if (sweep_) scene_.beginRay(ray.origin, ray.direction, l->tin, l->tout, *thread.ctx);
    Integral integral(static_cast<const Derived&>(*this), ray, *l, thread, owned);
    LatticeWalk walk =
        walkActiveSamples(*l, thread.intervals, walked,
                          [&](std::uint64_t k, double t) { return integral.take(k, t); });
    if (!walk.stopped) walk.stopped = integral.finish();
    thread.counters.samples += walk.evaluated;
    thread.counters.skipped += walk.skipped(walked);
    return integral.result();
  }

  /// The scene at ray(t), a sample of the lattice walk or a point within its last step (see
  /// Scene::evaluateOnRay): through the ray's sweeps when the render sweeps, otherwise by
  /// evaluate(); the same value either way.
  VolumeSample sampleOnRay(const Ray& ray, double t, unsigned flags, ThreadState& thread) const {
    return sweep_ ? scene_.evaluateOnRay(t, flags, *thread.ctx)
                  : scene_.evaluate(ray.origin + ray.direction * t, flags, *thread.ctx);
  }

 protected:
  const Scene& scene_;
  bool sweep_;
  const BrickPart* part_;
};

}  // namespace pbvo
