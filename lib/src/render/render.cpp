// The tile loop: image tiles in parallel (TBB) → each pixel's strata → one ray each, traced by
// the render mode's integrator (the structure of pbrt-v4's ImageTileIntegrator).
#include "pbvo/render.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>

#include "pbvo/error.hpp"
#include "render/box_traversal.hpp"
#include "render/integrator.hpp"
#include "render/sample_lattice.hpp"

namespace pbvo {

RenderSettings RenderSettings::from(const Scene& scene) {
  RenderSettings s;
  s.camera = scene.camera();
  s.render = scene.render();
  return s;
}

namespace {

constexpr std::array<std::string_view, 4> kSkippingNames = {"none", "boxes", "occupancy",
                                                             "value-ranges"};

// The settings every mode shares; returns the strata per axis (spp = strata²).
int checkImageSettings(const RenderSettings& s) {
  const CameraSpec& cam = s.camera;
  if (cam.width < 1 || cam.height < 1) throw Error("render: width and height must be >= 1");
  const int strata = static_cast<int>(std::lround(std::sqrt(static_cast<double>(cam.spp))));
  if (cam.spp < 1 || strata * strata != cam.spp)
    throw Error("render: spp must be a square number (1, 4, 9, 16, ...), got " +
                std::to_string(cam.spp));
  if (s.render.tileSize < 1) throw Error("render: tile size must be >= 1");
  if (!(s.render.iso > 0 && s.render.iso <= 1)) throw Error("render: iso must be in (0, 1]");
  if (!(s.render.earlyTermination > 0 && s.render.earlyTermination <= 1))
    throw Error("render: early_termination must be in (0, 1]");
  return strata;
}

void addCounters(const TraceCounters& c, RenderStats& stats) {
  stats.rays += c.rays;
  stats.samples += c.samples;
  stats.samplesSkipped += c.skipped;
  stats.refinements += c.refinements;
  stats.refinedSegments += c.refinedSegments;
  stats.refinementSamples += c.refinementSamples;
  stats.intervals += c.intervals;
}

}  // namespace

std::string_view skippingName(Skipping s) {
  return kSkippingNames.at(static_cast<std::size_t>(s));
}

std::vector<std::string> skippingNames() {
  return {kSkippingNames.begin(), kSkippingNames.end()};
}

std::optional<Skipping> parseSkipping(std::string_view name) {
  for (std::size_t i = 0; i < kSkippingNames.size(); ++i)
    if (kSkippingNames[i] == name) return static_cast<Skipping>(i);
  return std::nullopt;
}

Image render(const Scene& scene, const RenderSettings& s, RenderStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  const CameraSpec& cam = s.camera;
  const int strata = checkImageSettings(s);
  const Camera camera(cam);

  const double step = latticeStep(scene, s.render);
  const double refStep = s.render.referenceStep.value_or(step);
  if (!(std::isfinite(refStep) && refStep > 0))
    throw Error("render: reference_step must be finite and > 0");
  const std::unique_ptr<Integrator> integrator =
      makeIntegrator({scene, s.render, refStep, s.sweep});
  checkSampleLimit(scene.bounds(), step, integrator->segmentCost(), s.maxSamplesPerRay);

  const std::vector<TerminalInstance> instances = scene.terminalInstances(
      s.skipping >= Skipping::Occupancy, s.skipping >= Skipping::ValueRanges);
  std::unique_ptr<BoxTraversal> boxes;
  if (s.skipping != Skipping::None && !instances.empty()) boxes = std::make_unique<BoxTraversal>(instances);
  const SampleLattice lattice(scene.bounds(), step, boxes.get());
  const double raySetupSeconds = s.sweep ? scene.prepareRays() : 0.0;

  const bool withDepth = integrator->producesDepth();
  Image image(cam.width, cam.height, withDepth);
  tbb::enumerable_thread_specific<ThreadState> states([&] {
    ThreadState t;
    t.ctx = scene.makeContext();
    return t;
  });
  // A pixel is the mean of its strata's rays (one at each stratum's centre); its depth the
  // nearest hit.
  const double inv = 1.0 / (strata * strata);
  const auto renderPixel = [&](int x, int y, ThreadState& ts) {
    double acc[4] = {0, 0, 0, 0}, depth = INFINITY;
    for (int j = 0; j < strata; ++j)
      for (int i = 0; i < strata; ++i) {
        const Ray ray = camera.ray(x + (i + 0.5) / strata, y + (j + 0.5) / strata);
        const RayResult p = integrator->trace(ray, lattice, ts);
        acc[0] += p.r;
        acc[1] += p.g;
        acc[2] += p.b;
        acc[3] += p.a;
        depth = std::min(depth, p.depth);
      }
    float* out = image.pixel(x, y);
    for (int c = 0; c < 4; ++c)
      out[c] = static_cast<float>(acc[c] * inv);
    if (withDepth)
      image.depth[static_cast<std::size_t>(y) * cam.width + x] = static_cast<float>(depth);
  };

  const int tile = s.render.tileSize;
  const int tilesX = (cam.width + tile - 1) / tile, tilesY = (cam.height + tile - 1) / tile;
  const int tiles = tilesX * tilesY;
  std::atomic<int> tilesDone{0};
  std::mutex progressMutex;
  tbb::parallel_for(
      tbb::blocked_range<int>(0, tiles, 1),
      [&](const tbb::blocked_range<int>& r) {
        ThreadState& ts = states.local();
        for (int t = r.begin(); t != r.end(); ++t) {
          const int x0 = (t % tilesX) * tile, y0 = (t / tilesX) * tile;
          for (int y = y0; y < std::min(y0 + tile, cam.height); ++y)
            for (int x = x0; x < std::min(x0 + tile, cam.width); ++x)
              renderPixel(x, y, ts);
          const int done = ++tilesDone;
          if (s.progress) {
            std::lock_guard<std::mutex> lock(progressMutex);
            s.progress(static_cast<double>(done) / tiles);
          }
        }
      },
      tbb::simple_partitioner());

  if (stats) {
    *stats = RenderStats{};
    stats->step = step;
    stats->referenceStep = refStep;
    stats->stepFromScene = s.render.step.has_value();
    stats->tiles = tiles;
    stats->threads = tbb::this_task_arena::max_concurrency();
    stats->raySetupSeconds = raySetupSeconds;
    for (const ThreadState& ts : states) {
      addCounters(ts.counters, *stats);
      stats->counters += ts.ctx->counters();
    }
    stats->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return image;
}

}  // namespace pbvo
