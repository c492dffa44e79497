// Direct volume rendering: front-to-back compositing of the lattice samples, with adaptive
// refinement of the segments around steep changes of O (render.refine_threshold).
#include <cmath>
#include <optional>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "render/integrator.hpp"
#include "render/shading.hpp"

namespace pbvo {

namespace {

class DvrIntegrator final : public LatticeIntegrator<DvrIntegrator> {
 public:
  explicit DvrIntegrator(const IntegratorSetup& setup)
      : LatticeIntegrator(setup),
        render_(setup.render),
        refStep_(setup.referenceStep),
        refine_(setup.render.refineThreshold.has_value()),
        flags_(kEvalColor | (setup.render.shading ? kEvalGradient : 0u)) {
    if (refine_ && !(*render_.refineThreshold > 0 && *render_.refineThreshold <= 1))
      throw Error("render: refine_threshold must be in (0, 1], got " +
                  formatDouble(*render_.refineThreshold));
    if (refine_ && !(render_.refineFactor >= 2 && render_.refineFactor <= kMaxRefineFactor))
      throw Error("render: refine_factor must be in [2, " + std::to_string(kMaxRefineFactor) +
                  "], got " + std::to_string(render_.refineFactor));
  }

  bool producesDepth() const override { return false; }
  unsigned latticeFlags() const { return flags_; }
  // Refinement decides about a segment from the samples on either side of it.
  std::uint64_t neighbourSamples() const { return refine_ ? 1 : 0; }

  // Refinement can at worst sample every segment refine_factor times.
  SegmentCost segmentCost() const override {
    if (!refine_) return {};
    return {render_.refineFactor + 1.0, "refine_factor " + std::to_string(render_.refineFactor)};
  }

  class RayIntegral : public RayIntegralBase<DvrIntegrator> {
   public:
    using RayIntegralBase::RayIntegralBase;

    bool take(std::uint64_t k, double, const VolumeSample& v) {
      if (!integrator_.refine_) return compositeSample(v, lattice_.segmentLength(k));
      // With refinement a sample's segment waits for its successor's O.
      PendingSample next{k, v, std::nullopt};
      // A lattice sample that was skipped lies outside every active interval: O = 0 there.
      if (k > 0) next.previous = pending_ && pending_->k + 1 == k ? pending_->v.opacity : 0.0;
      // A neighbour outside the brick of a partial render (RenderSettings::part) is only
      // looked at.
      if (pending_ && owned_.contains(pending_->k) &&
          finishSegment(*pending_, pending_->k + 1 == k ? next.v.opacity : 0.0))
        return true;
      pending_ = next;
      return false;
    }

    bool finish() {
      return pending_ && owned_.contains(pending_->k) &&
             finishSegment(*pending_, pending_->k + 1 < lattice_.total ? std::optional<double>(0.0)
                                                                       : std::nullopt);
    }

   private:
    // A lattice sample whose segment waits for its successor's opacity.
    struct PendingSample {
      std::uint64_t k = 0;
      VolumeSample v;
      std::optional<double> previous;  ///< O of sample k - 1 (none for k = 0)
    };

    // Shades (if asked) and composites a sample standing for `segment`; true once the ray is
    // opaque enough to stop.
    bool compositeSample(VolumeSample v, double segment) {
      if (!(v.opacity > 0.0)) return false;
      if (integrator_.render_.shading && length(v.gradient) > 0)
        v.color = headlight(v.color, v.gradient * (-1.0 / length(v.gradient)), ray_.direction,
                            integrator_.render_);
      composite(v, segment);
      return px_.a >= integrator_.render_.earlyTermination;
    }

    // Adaptive refinement: a segment whose sample differs in O from a neighbouring sample by
    // more than the threshold holds a steep change somewhere within half a step of its ends, so
    // it is integrated as refineFactor sub-segments, each sampled at its own midpoint. Otherwise
    // its sample is composited exactly as without refinement.
    bool finishSegment(const PendingSample& p, std::optional<double> nextOpacity) {
      const double eps = *integrator_.render_.refineThreshold, o = p.v.opacity;
      const bool steep = (p.previous && std::fabs(o - *p.previous) > eps) ||
                         (nextOpacity && std::fabs(*nextOpacity - o) > eps);
      const double seg = lattice_.segmentLength(p.k);
      if (!steep) return compositeSample(p.v, seg);
      ++thread_.counters.refinedSegments;
      const int n = integrator_.render_.refineFactor;
      const double a = lattice_.segmentStart(p.k), h = seg / n;
      for (int j = 0; j < n; ++j) {
        ++thread_.counters.refinementSamples;
        if (compositeSample(integrator_.sampleOnRay(ray_, a + (j + 0.5) * h, integrator_.flags_, thread_), h))
          return true;
      }
      return false;
    }

    // α = 1 - (1 - O)^(ℓ/Δref), composited front to back with premultiplied colour.
    void composite(const VolumeSample& v, double segment) {
      const double refStep = integrator_.refStep_;
      double alpha;
      if (v.opacity >= 1.0)
        alpha = 1.0;
      else if (segment == refStep)
        alpha = v.opacity;
      else
        alpha = -std::expm1((segment / refStep) * std::log1p(-v.opacity));
      const double w = (1.0 - px_.a) * alpha;
      px_.r += w * v.color.r;
      px_.g += w * v.color.g;
      px_.b += w * v.color.b;
      px_.a += w;
    }

    std::optional<PendingSample> pending_;
  };

 private:
  const RenderSpec& render_;
  double refStep_;
  bool refine_;
  unsigned flags_;
};

}  // namespace

std::unique_ptr<Integrator> makeDvrIntegrator(const IntegratorSetup& setup) {
  return std::make_unique<DvrIntegrator>(setup);
}

}  // namespace pbvo
