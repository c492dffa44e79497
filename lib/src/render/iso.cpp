// Direct iso-surface rendering: the first lattice sample with O >= τ brackets the crossing,
// which bisection locates; the hit is shaded with the headlight.
#include <cmath>

#include "render/integrator.hpp"
#include "render/shading.hpp"

namespace pbvo {

namespace {

class IsoIntegrator final : public LatticeIntegrator<IsoIntegrator> {
 public:
  explicit IsoIntegrator(const IntegratorSetup& setup)
      : LatticeIntegrator(setup), render_(setup.render) {}

  bool producesDepth() const override { return true; }
  unsigned latticeFlags() const { return kEvalOpacity; }
  // Bisection and shading cost a number of evaluations per ray, not per segment.
  SegmentCost segmentCost() const override { return {}; }
  // A crossing is bracketed by its own sample and the lattice position before it, which need
  // not be evaluated: it has O < τ or it would be the hit.
  std::uint64_t neighbourSamples() const { return 0; }

  class RayIntegral : public RayIntegralBase<IsoIntegrator> {
   public:
    using RayIntegralBase::RayIntegralBase;

    bool take(std::uint64_t k, double t, const VolumeSample& v) {
      if (!(v.opacity >= integrator_.render_.iso)) return false;
      shadeHit(k == 0 ? lattice_.tin : t - lattice_.step, t, k == 0);
      return true;
    }

    bool finish() { return false; }  // no crossing on this ray

   private:
    double opacityAt(const Vec3d& p) {
      return integrator_.scene_.evaluate(p, kEvalOpacity, *thread_.ctx).opacity;
    }
    // O at ray parameter t within the last lattice step, counted as a refinement evaluation.
    double opacityAlongRay(double t) {
      ++thread_.counters.refinements;
      return integrator_.sampleOnRay(ray_, t, kEvalOpacity, thread_).opacity;
    }

    // lo: O < τ (unless firstSample, where lo is the box entry and is tested), hi: O >= τ.
    void shadeHit(double lo, double hi, bool firstSample) {
      const double tau = integrator_.render_.iso, step = lattice_.step;
      if (firstSample && opacityAlongRay(lo) >= tau) hi = lo;
      const double tol = step * 0x1p-16;
      while (hi - lo > tol) {
        const double mid = 0.5 * (lo + hi);
        if (opacityAlongRay(mid) >= tau)
          hi = mid;
        else
          lo = mid;
      }
      const Vec3d p = ray_.origin + ray_.direction * hi;
      ++thread_.counters.refinements;
      const VolumeSample s = integrator_.sampleOnRay(ray_, hi, kEvalColor | kEvalGradient, thread_);
      Vec3d n = s.gradient * -1.0;
      if (!(length(n) > 0)) {  // a kink or plateau: central differences
        const double h = 0.5 * step;
        for (int a = 0; a < 3; ++a) {
          Vec3d pp = p, pm = p;
          pp[a] += h;
          pm[a] -= h;
          thread_.counters.refinements += 2;
          n[a] = -(opacityAt(pp) - opacityAt(pm));
        }
      }
      n = length(n) > 0 ? n * (1.0 / length(n)) : ray_.direction * -1.0;
      const Rgbd c = headlight(s.color, n, ray_.direction, integrator_.render_);
      px_.r = c.r;
      px_.g = c.g;
      px_.b = c.b;
      px_.a = 1.0;
      px_.depth = hi;
    }
  };

 private:
  const RenderSpec& render_;
};

}  // namespace

std::unique_ptr<Integrator> makeIsoIntegrator(const IntegratorSetup& setup) {
  return std::make_unique<IsoIntegrator>(setup);
}

}  // namespace pbvo
