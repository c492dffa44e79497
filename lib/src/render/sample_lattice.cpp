// The render's lattice: its step, the per-ray sample limit and each ray's lattice and intervals.
#include "render/sample_lattice.hpp"

#include "pbvo/error.hpp"
#include "pbvo/format.hpp"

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

double latticeStep(const Scene& scene, const RenderSpec& render) {
  const double step = render.step ? *render.step : 0.5 * scene.smallestFeature();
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
