// The render's lattice: its step, the per-ray sample limit and each ray's lattice and intervals.
#include "render/sample_lattice.hpp"

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo {

SampleLattice::SampleLattice(const Box3d& bounds, double step, const BoxTraversal* boxes)
    : bounds_(bounds), step_(step), boxes_(boxes) {}

std::optional<RayLattice> SampleLattice::start(const Ray& ray,
                                               std::vector<Interval>& intervals) const {
  RayLattice l;
  l.step = step_;
  if (bounds_.empty() || !clipRayToBox(bounds_, ray.origin, ray.direction, l.tin, l.tout))
    return std::nullopt;
  const double steps = (l.tout - l.tin) / step_;
  l.total = steps <= 0 ? 0 : static_cast<std::uint64_t>(std::ceil(steps - 0.5));
  if (l.total == 0) return std::nullopt;
  if (boxes_) {
    boxes_->activeIntervals(ray, l.tin, l.tout, step_, intervals);
  } else {
    intervals.clear();
    intervals.push_back({l.tin, l.tout});
  }
  return l;
}

SampleRange ownedSamples(const BrickPart& part, const Ray& ray, const RayLattice& l) {
  const KdBricks& bricks = *part.bricks;
  // The brick grown by a step (and rounding) holds every owned sample; the exact test, the
  // position evaluate() sees, then trims the range from both ends.
  Box3d grown = bricks.box(part.brick);
  const Vec3d pad = grown.extent() * 1e-9 + Vec3d{l.step, l.step, l.step};
  grown.lo = grown.lo - pad;
  grown.hi = grown.hi + pad;
  double t0 = l.tin, t1 = l.tout;
  if (!clipRayToBox(grown, ray.origin, ray.direction, t0, t1)) return {};
  const auto owns = [&](std::uint64_t k) {
    return bricks.brickOf(ray.origin + ray.direction * l.sample(k)) == part.brick;
  };
  const double k0 = std::ceil((t0 - l.tin) / l.step - 0.5),
               k1 = std::floor((t1 - l.tin) / l.step - 0.5);
  if (k1 < 0 || l.total == 0) return {};
  std::uint64_t first = static_cast<std::uint64_t>(std::max(0.0, k0));
  std::uint64_t last = std::min<std::uint64_t>(l.total - 1, static_cast<std::uint64_t>(k1));
  while (first <= last && !owns(first))
    ++first;
  while (last > first && !owns(last))
    --last;
  if (first > last) return {};
  return {first, last + 1};
}

double renderStep(const Scene& scene, const RenderSpec& render) {
  return render.step ? *render.step : 0.5 * scene.smallestFeature();
}

double latticeStep(const Scene& scene, const RenderSpec& render) {
  const double step = renderStep(scene, render);
  if (!(std::isfinite(step) && step > 0))
    throw Error(
        "render: the step must be finite and > 0 (the scene has no finite smallest feature; set "
        "render.step)");
  return step;
}

void checkSampleLimit(const Box3d& bounds, double step, const SegmentCost& cost,
                      std::uint64_t limit) {
  if (bounds.empty()) return;
  const double diagonal = length(bounds.extent());
  if (diagonal / step * cost.evaluations > static_cast<double>(limit))
    throw Error("render: step " + formatDouble(step) +
                (cost.setting.empty() ? "" : " with " + cost.setting) + " would take up to " +
                formatDouble(std::ceil(diagonal / step * cost.evaluations)) +
                " samples along a ray through the scene (" + formatDouble(diagonal) +
                " across), more than the limit of " + std::to_string(limit) +
                "; choose a larger render.step");
}

}  // namespace pbvo
