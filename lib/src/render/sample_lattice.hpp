// The sample lattice along a ray, t_k = t_in + (k + ½)Δ, its segments, and skipping: only the
// lattice samples inside the ray's active intervals are taken.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "render/box_traversal.hpp"

namespace pbvo {

/// @brief One ray's lattice: samples t_k = t_in + (k + ½)Δ for k < total, with t_in and t_out
/// the ray's entry into and exit from the scene's bounds. Sample k stands for segment k,
/// [t_in + kΔ, t_in + (k + 1)Δ], the last one clipped at t_out.
struct RayLattice {
  double tin = 0, tout = INFINITY, step = 0;
  std::uint64_t total = 0;

  /// @brief t_k.
  double sample(std::uint64_t k) const { return tin + (static_cast<double>(k) + 0.5) * step; }
  /// @brief Where segment k starts.
  double segmentStart(std::uint64_t k) const { return tin + static_cast<double>(k) * step; }
  /// @brief The length of segment k: Δ, or less for the last one.
  double segmentLength(std::uint64_t k) const { return std::min(step, tout - segmentStart(k)); }
};

/// @brief The lattice samples k in [first, end) of a ray.
struct SampleRange {
  std::uint64_t first = 0, end = 0;
  bool contains(std::uint64_t k) const { return k >= first && k < end; }
};

/// @brief What one walk along a ray's lattice did.
struct LatticeWalk {
  std::uint64_t evaluated = 0;      ///< samples taken
  std::uint64_t lastEvaluated = 0;  ///< the index k of the last of them
  bool stopped = false;             ///< the integrator ended the ray (early exit)

  /// @brief The lattice samples of `walked` that skipping spared, up to where the ray ended.
  std::uint64_t skipped(SampleRange walked) const {
    return (stopped ? lastEvaluated + 1 : walked.end) - walked.first - evaluated;
  }
};

/// @brief The lattice of one render: its step Δ over the scene's bounds and, with skipping, the
/// box traversal that gives each ray its active intervals.
class SampleLattice {
 public:
  /// `boxes` null: no skipping, the whole of [t_in, t_out] is active.
  SampleLattice(const Box3d& bounds, double step, const BoxTraversal* boxes);

  /// @brief The ray's lattice, with its active intervals (padded by Δ, disjoint, in ray order)
  /// in `intervals`; std::nullopt (and `intervals` untouched) if the ray takes no sample.
  std::optional<RayLattice> start(const Ray& ray, std::vector<Interval>& intervals) const;

 private:
  Box3d bounds_;
  double step_;
  const BoxTraversal* boxes_;
};

/// @brief The samples of the ray's lattice whose positions o + t_k d lie in brick `part.brick`
/// (KdBricks::brickOf): consecutive, because a brick is convex and o + t d rounds monotonically
/// in t.
SampleRange ownedSamples(const BrickPart& part, const Ray& ray, const RayLattice& lattice);

/// @brief Calls run(ka, kb) for each stretch [ka, kb] of consecutive lattice samples with k in
/// `range` inside one of `intervals` (disjoint, in ray order), in ray order, until run returns
/// true (the integrator's early exit). The samples outside every interval are skipped: there
/// the scene has O = 0, so they would change nothing.
template <class Run>
void forEachActiveStretch(const RayLattice& lattice, const std::vector<Interval>& intervals,
                          SampleRange range, Run&& run) {
  if (range.first >= range.end) return;
  for (const Interval& in : intervals) {
    const double k0 = std::ceil((in.t0 - lattice.tin) / lattice.step - 0.5),
                 k1 = std::floor((in.t1 - lattice.tin) / lattice.step - 0.5);
    if (k1 < static_cast<double>(range.first)) continue;
    const std::uint64_t ka = std::max(range.first, static_cast<std::uint64_t>(std::max(0.0, k0)));
    const std::uint64_t kb = std::min<std::uint64_t>(range.end - 1, static_cast<std::uint64_t>(k1));
    if (ka <= kb && run(ka, kb)) return;
  }
}

/// @brief Calls take(k, t_k) for each active lattice sample (forEachActiveStretch) in ray order
/// until take returns true.
template <class Take>
LatticeWalk walkActiveSamples(const RayLattice& lattice, const std::vector<Interval>& intervals,
                              SampleRange range, Take&& take) {
  LatticeWalk walk;
  forEachActiveStretch(lattice, intervals, range, [&](std::uint64_t ka, std::uint64_t kb) {
    for (std::uint64_t k = ka; k <= kb; ++k) {
      ++walk.evaluated;
      walk.lastEvaluated = k;
      if (take(k, lattice.sample(k))) return walk.stopped = true;
    }
    return false;
  });
  return walk;
}

/// @brief The same walk in runs: each stretch is cut into runs, the first of kFirstRunSamples
/// samples and each next twice as long up to `runSamples` (a ray that ends soon after a stretch
/// begins, as at an opaque surface or an iso-surface, evaluates few samples past its end), start(t)
/// is told a run's ray parameters, then take(k, t_k, j) takes its samples in order (j: the index in
/// the run) until it returns true. `t` is the caller's scratch.
inline constexpr std::uint32_t kFirstRunSamples = 4;
template <class Start, class Take>
LatticeWalk walkActiveRuns(const RayLattice& lattice, const std::vector<Interval>& intervals,
                           SampleRange range, std::uint32_t runSamples, Start&& start, Take&& take,
                           std::vector<double>& t) {
  LatticeWalk walk;
  t.resize(runSamples);
  forEachActiveStretch(lattice, intervals, range, [&](std::uint64_t ka, std::uint64_t kb) {
    std::uint64_t length = std::min(kFirstRunSamples, runSamples);
    for (std::uint64_t a = ka; a <= kb; a += length, length = std::min<std::uint64_t>(2 * length, runSamples)) {
      const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(length, kb - a + 1));
      for (std::size_t j = 0; j < n; ++j)
        t[j] = lattice.sample(a + j);
      start(std::span<const double>(t.data(), n));
      for (std::size_t j = 0; j < n; ++j) {
        ++walk.evaluated;
        walk.lastEvaluated = a + j;
        if (take(a + j, t[j], j)) return walk.stopped = true;
      }
    }
    return false;
  });
  return walk;
}

/// @brief Δ of renderStep (render.hpp), checked. @throws Error if it is not finite and > 0.
double latticeStep(const Scene& scene, const RenderSpec& render);

/// @brief The most evaluations one lattice segment may cost, and the setting that makes it more
/// than one (named in the sample limit's message; empty for one).
struct SegmentCost {
  double evaluations = 1;
  std::string setting;
};

/// @brief The per-ray sample limit. @throws Error if a ray across `bounds` could take more than
/// `limit` evaluations with step Δ = `step` at `cost` per segment.
void checkSampleLimit(const Box3d& bounds, double step, const SegmentCost& cost,
                      std::uint64_t limit);

}  // namespace pbvo
