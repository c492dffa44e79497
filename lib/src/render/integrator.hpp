// The integrator interface: what a render mode computes along each ray. The tile loop
// (render.cpp) calls Integrator::trace once per ray; an integrator that marches the sample
// lattice derives from LatticeIntegrator and supplies a RayIntegral, the per-ray part.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <memory>
#include <span>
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
  std::uint64_t raysInBounds = 0, coveredRays = 0, opaqueSamples = 0;
  double maxOpacity = 0;  ///< of the lattice samples

  /// A lattice sample's opacity, for the coverage counts.
  void noteOpacity(double o) {
    opaqueSamples += o > 0;
    maxOpacity = std::max(maxOpacity, o);
  }
};

/// @brief One worker thread's scratch: its scene context, the current ray's active intervals
/// and run of samples (reused from ray to ray) and its counters.
struct ThreadState {
  std::unique_ptr<SceneContext> ctx;
  std::vector<Interval> intervals;
  std::vector<double> runT;  ///< a run's ray parameters (the sweep path)
  std::vector<RayResult> strata;  ///< the current pixel's rays
  TraceCounters counters;
};

/// @brief What an integrator is made from; it lives as long as the render.
struct IntegratorSetup {
  const Scene& scene;
  const RenderSpec& render;
  double referenceStep;  ///< Δ_ref of the opacity correction
  bool sweep;            ///< RenderSettings::sweep
  std::uint32_t runSamples;  ///< RenderSettings::runSamples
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
/// take(k, t_k, sample) for each active lattice sample in ray order (the scene there, evaluated
/// with the integrator's latticeFlags()), true to end the ray (early exit); unless a take ended
/// it, finish() once after the last sample (true if it ended the ray there); then result().
template <class R>
concept RayIntegration = requires(R integral, std::uint64_t k, double t, const VolumeSample& v) {
  { integral.take(k, t, v) } -> std::same_as<bool>;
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
/// skipped samples and intervals. The samples come one evaluate() each or, when the render
/// sweeps, in runs of up to runSamples consecutive active samples (Scene::startRun, then
/// evaluateRunSample as the integral takes them; the same values). With RenderSettings::part the walk covers the brick's samples and
/// Derived::neighbourSamples() more on either side (what the integral needs to decide about its
/// own samples exactly as the whole ray would).
template <class Derived>
class LatticeIntegrator : public Integrator {
 public:
  explicit LatticeIntegrator(const IntegratorSetup& setup)
      : scene_(setup.scene), sweep_(setup.sweep), runSamples_(setup.runSamples), part_(setup.part) {}

  RayResult trace(const Ray& ray, const SampleLattice& lattice, ThreadState& thread) const final {
    using Integral = typename Derived::RayIntegral;
    static_assert(RayIntegration<Integral>);
    ++thread.counters.rays;
    const std::optional<RayLattice> l = lattice.start(ray, thread.intervals);
    if (!l) return {};
    ++thread.counters.raysInBounds;
    const SampleRange owned = part_ ? ownedSamples(*part_, ray, *l) : SampleRange{0, l->total};
    if (owned.first >= owned.end) return {};
    const Derived& self = static_cast<const Derived&>(*this);
    const std::uint64_t n = self.neighbourSamples();
    const SampleRange walked{owned.first - std::min(owned.first, n),
                             std::min(owned.end + n, l->total)};
    thread.counters.intervals += thread.intervals.size();
    Integral integral(self, ray, *l, thread, owned);
    const unsigned flags = self.latticeFlags();
    const auto take = [&](std::uint64_t k, double t, const VolumeSample& v) {
      thread.counters.noteOpacity(v.opacity);
      return integral.take(k, t, v);
    };
    LatticeWalk walk;
    if (sweep_) {
      scene_.beginRay(ray.origin, ray.direction, l->tin, l->tout, *thread.ctx);
      walk = walkActiveRuns(
          *l, thread.intervals, walked, runSamples_,
          [&](std::span<const double> t) { scene_.startRun(t, flags, *thread.ctx); },
          [&](std::uint64_t k, double t, std::size_t j) {
            return take(k, t, scene_.evaluateRunSample(j, flags, *thread.ctx));
          },
          thread.runT);
    } else {
      walk = walkActiveSamples(*l, thread.intervals, walked, [&](std::uint64_t k, double t) {
        return take(k, t, scene_.evaluate(ray.origin + ray.direction * t, flags, *thread.ctx));
      });
    }
    if (!walk.stopped) walk.stopped = integral.finish();
    thread.counters.samples += walk.evaluated;
    thread.counters.skipped += walk.skipped(walked);
    return integral.result();
  }

  /// The scene at ray(t), a point off the lattice walk (refinement, bisection, shading): through
  /// the ray's sweeps when the render sweeps (Scene::evaluateOnRay), otherwise by evaluate(); the
  /// same value either way.
  VolumeSample sampleOnRay(const Ray& ray, double t, unsigned flags, ThreadState& thread) const {
    return sweep_ ? scene_.evaluateOnRay(t, flags, *thread.ctx)
                  : scene_.evaluate(ray.origin + ray.direction * t, flags, *thread.ctx);
  }

 protected:
  const Scene& scene_;
  bool sweep_;
  std::uint32_t runSamples_;
  const BrickPart* part_;
};

}  // namespace pbvo
