// The tile loop: image tiles in parallel (TBB) → each pixel's strata → one ray each, traced by
// the render mode's integrator (the structure of pbrt-v4's ImageTileIntegrator).
#include "pbvo/render/render.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "render/box_traversal.hpp"
#include "render/integrator.hpp"
#include "render/project.hpp"
#include "render/sample_lattice.hpp"

namespace pbvo {

RenderSettings RenderSettings::from(const Scene& scene) {
  RenderSettings s;
  s.camera = scene.camera();
  s.render = scene.render();
  s.frameCamera = !s.camera.given;
  return s;
}

CameraSpec RenderSettings::cameraFor(const Scene& scene) const {
  return frameCamera ? framedCamera(scene.bounds(), camera) : camera;
}

void RenderSettings::overrideCamera(const CameraOverrides& o, const Scene& scene) {
  if (o.fov) camera.fov = *o.fov;
  if (o.up) camera.up = *o.up;
  if (o.frame) frameCamera = true;
  camera = cameraFor(scene);
  if (o.eye || o.at) frameCamera = false;
  if (o.eye) camera.eye = *o.eye;
  if (o.at) camera.at = *o.at;
}

std::string emptyImageReason(const RenderStats& stats, const RenderSpec& render) {
  if (stats.coveredRays > 0 || stats.rays == 0) return "";
  if (stats.bounds.empty()) return "the scene has nothing that can be visible (its bounds are empty)";
  const CameraSpec& c = stats.camera;
  if (stats.raysInBounds == 0)
    return "no ray met the scene's bounds [" + formatPoint(stats.bounds.lo) + ", " +
           formatPoint(stats.bounds.hi) + "]: the camera (eye " + formatPoint(c.eye) + ", at " +
           formatPoint(c.at) + ") looks past the scene; without a camera section (or with cvg-render "
           "--camera auto) the camera frames it";
  if (stats.samples == 0)
    return std::to_string(stats.raysInBounds) +
           " rays entered the scene's bounds but none met an object's box or a cell its data "
           "reaches (nothing to sample)";
  if (stats.opaqueSamples == 0)
    return "every one of the " + std::to_string(stats.samples) +
           " samples evaluated had O = 0 through the objects' transfer functions";
  if (render.mode == RenderSpec::Mode::Iso && stats.maxOpacity < render.iso)
    return "the iso threshold " + formatDouble(render.iso) +
           " is above the largest O met along the rays, " + formatDouble(stats.maxOpacity) +
           ": set render.iso (cvg-render --iso) below it";
  return "";
}

namespace {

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
  stats.raysInBounds += c.raysInBounds;
  stats.coveredRays += c.coveredRays;
  stats.opaqueSamples += c.opaqueSamples;
  stats.maxOpacity = std::max(stats.maxOpacity, c.maxOpacity);
}

}  // namespace

const Registry<SkippingRow>& skippingLevels() {
  static const Registry<SkippingRow> registry(
      "skipping level",
      {{"none", "nothing, every lattice sample is evaluated", Skipping::None},
       {"boxes", "outside every object's box", Skipping::Boxes},
       {"occupancy", "and a point object's cells no ball reaches", Skipping::Occupancy},
       {"value-ranges", "and a volume's cells of opacity 0", Skipping::ValueRanges}});
  return registry;
}

std::string_view skippingName(Skipping s) {
  for (const SkippingRow& row : skippingLevels())
    if (row.level == s) return row.name;
  throw Error("render: skipping level " + std::to_string(static_cast<int>(s)) +
              " has no registry row");
}

const std::vector<std::string>& skippingNames() {
  return skippingLevels().names();
}

std::optional<Skipping> parseSkipping(std::string_view name) {
  if (const SkippingRow* row = skippingLevels().find(name)) return row->level;
  return std::nullopt;
}

namespace {

// Runs pixel(x, y, thread state) for every pixel of the image, tile by tile, the tiles in
// parallel, and reports the fraction of tiles done to s.progress; returns the number of tiles.
template <class Pixel>
int forEachPixel(const RenderSettings& s, tbb::enumerable_thread_specific<ThreadState>& states,
                 const Pixel& pixel) {
  const CameraSpec& cam = s.camera;
  const int tile = s.render.tileSize;
  const int tilesX = (cam.width + tile - 1) / tile, tilesY = (cam.height + tile - 1) / tile;
  const int tiles = tilesX * tilesY;
  int tilesDone = 0;
  std::mutex progressMutex;
  tbb::task_group_context group;
  tbb::parallel_for(
      tbb::blocked_range<int>(0, tiles, 1),
      [&](const tbb::blocked_range<int>& r) {
        ThreadState& ts = states.local();
        for (int t = r.begin(); t != r.end(); ++t) {
          if (s.cancel && s.cancel->load(std::memory_order_relaxed)) {
            group.cancel_group_execution();
            return;
          }
          const int x0 = (t % tilesX) * tile, y0 = (t / tilesX) * tile;
          for (int y = y0; y < std::min(y0 + tile, cam.height); ++y)
            for (int x = x0; x < std::min(x0 + tile, cam.width); ++x)
              pixel(x, y, ts);
          if (s.progress) {  // counted under the lock, so the fractions reported only grow
            std::lock_guard<std::mutex> lock(progressMutex);
            s.progress(static_cast<double>(++tilesDone) / tiles);
          }
        }
      },
      tbb::simple_partitioner(), group);
  if (s.cancel && s.cancel->load()) throw RenderCancelled();
  return tiles;
}

// The tile loop of render and renderRays: calls begin(withDepth) once the mode is known, then
// traces every stratum's ray of every pixel, concurrently, handing each pixel's strata results
// (in stratum order) to pixel(x, y, results).
template <class Begin, class Pixel>
void renderTiles(const Scene& scene, const RenderSettings& s, RenderStats* stats,
                 const Begin& begin, const Pixel& pixel) {
  const auto start = std::chrono::steady_clock::now();
  const CameraSpec cam = s.cameraFor(scene);
  const int strata = checkImageSettings(s);
  const Camera camera(cam);
  if (s.part && !(s.part->bricks && s.part->brick >= 0 && s.part->brick < s.part->bricks->size()))
    throw Error("render: the part names no brick of its partition");

  const double step = latticeStep(scene, s.render);
  const double refStep = s.render.referenceStep.value_or(step);
  if (!(std::isfinite(refStep) && refStep > 0))
    throw Error("render: reference_step must be finite and > 0");
  if (!(s.runSamples >= 1 && s.runSamples <= 256))
    throw Error("render: run_samples must be in [1, 256], got " + std::to_string(s.runSamples));
  const std::unique_ptr<Integrator> integrator = makeIntegrator(
      {scene, s.render, refStep, s.sweep, s.runSamples, s.part ? &*s.part : nullptr});
  checkSampleLimit(scene.bounds(), step, integrator->segmentCost(), s.maxSamplesPerRay);

  const std::vector<TerminalInstance> instances = scene.terminalInstances(
      s.skipping >= Skipping::Occupancy, s.skipping >= Skipping::ValueRanges);
  std::unique_ptr<BoxTraversal> boxes;
  if (s.skipping != Skipping::None && !instances.empty())
    boxes = std::make_unique<BoxTraversal>(instances);
  const SampleLattice lattice(scene.bounds(), step, boxes.get());
  const double raySetupSeconds = s.sweep ? scene.prepareRays() : 0.0;

  begin(integrator->producesDepth());
  tbb::enumerable_thread_specific<ThreadState> states([&] {
    ThreadState t;
    t.ctx = scene.makeContext();
    return t;
  });
  const int n = strata * strata;
  const auto renderPixel = [&](int x, int y, ThreadState& ts) {
    ts.strata.resize(static_cast<std::size_t>(n));
    for (int j = 0; j < strata; ++j)
      for (int i = 0; i < strata; ++i) {
        const Ray ray = camera.ray(x + (i + 0.5) / strata, y + (j + 0.5) / strata);
        const RayResult result = integrator->trace(ray, lattice, ts);
        ts.counters.coveredRays += result.a > 0;
        ts.strata[static_cast<std::size_t>(j * strata + i)] = result;
      }
    pixel(x, y, std::span<const RayResult>(ts.strata));
  };

  const int tiles = forEachPixel(s, states, renderPixel);

  if (stats) {
    *stats = RenderStats{};
    stats->step = step;
    stats->referenceStep = refStep;
    stats->stepFromScene = s.render.step.has_value();
    stats->tiles = tiles;
    stats->threads = tbb::this_task_arena::max_concurrency();
    stats->raySetupSeconds = raySetupSeconds;
    stats->camera = cam;
    stats->cameraFramed = s.frameCamera;
    stats->bounds = scene.bounds();
    for (const ThreadState& ts : states) {
      addCounters(ts.counters, *stats);
      stats->counters += ts.ctx->counters();
    }
    stats->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
}

}  // namespace

Image render(const Scene& scene, const RenderSettings& s, RenderStats* stats) {
  if (s.render.mode == RenderSpec::Mode::Project)
    return renderProjection(scene, s, checkImageSettings(s), stats);
  Image image;
  // A pixel is the mean of its strata's rays (one at each stratum's centre); its depth the
  // nearest hit.
  renderTiles(
      scene, s, stats,
      [&](bool withDepth) { image = Image(s.camera.width, s.camera.height, withDepth); },
      [&](int x, int y, std::span<const RayResult> rays) {
        double acc[4] = {0, 0, 0, 0}, depth = INFINITY;
        for (const RayResult& p : rays) {
          acc[0] += p.r;
          acc[1] += p.g;
          acc[2] += p.b;
          acc[3] += p.a;
          depth = std::min(depth, p.depth);
        }
        const double inv = 1.0 / static_cast<double>(rays.size());
        float* out = image.pixel(x, y);
        for (int c = 0; c < 4; ++c)
          out[c] = static_cast<float>(acc[c] * inv);
        if (!image.depth.empty())
          image.depth[static_cast<std::size_t>(y) * image.width + x] = static_cast<float>(depth);
      });
  return image;
}

RayImage renderRays(const Scene& scene, const RenderSettings& s, RenderStats* stats) {
  if (s.render.mode == RenderSpec::Mode::Project)
    throw Error("render: mode project is drawn whole (its balls splatted onto the rays), not as "
                "partial images of bricks: distributed renders take dvr or iso");
  RayImage out;
  renderTiles(
      scene, s, stats,
      [&](bool withDepth) {
        out.width = s.camera.width;
        out.height = s.camera.height;
        out.spp = s.camera.spp;
        out.hasDepth = withDepth;
        out.rgba.assign(4 * out.rays(), 0.0f);
        if (withDepth) out.depth.assign(out.rays(), INFINITY);
      },
      [&](int x, int y, std::span<const RayResult> rays) {
        const std::size_t first = (static_cast<std::size_t>(y) * out.width + x) * out.spp;
        for (std::size_t k = 0; k < rays.size(); ++k) {
          float* c = out.rgba.data() + 4 * (first + k);
          c[0] = static_cast<float>(rays[k].r);
          c[1] = static_cast<float>(rays[k].g);
          c[2] = static_cast<float>(rays[k].b);
          c[3] = static_cast<float>(rays[k].a);
          if (out.hasDepth) out.depth[first + k] = static_cast<float>(rays[k].depth);
        }
      });
  return out;
}

RayImage RayImage::rows(int y, int n) const {
  if (y < y0 || n < 0 || y + n > y0 + height)
    throw Error("ray image: rows " + std::to_string(y) + " to " + std::to_string(y + n) +
                " are not within rows " + std::to_string(y0) + " to " +
                std::to_string(y0 + height));
  RayImage r;
  r.width = width;
  r.height = n;
  r.spp = spp;
  r.y0 = y;
  r.hasDepth = hasDepth;
  const std::size_t perRow = static_cast<std::size_t>(width) * spp,
                    from = static_cast<std::size_t>(y - y0) * perRow, count = r.rays();
  r.rgba.assign(rgba.begin() + 4 * from, rgba.begin() + 4 * (from + count));
  if (hasDepth) r.depth.assign(depth.begin() + from, depth.begin() + from + count);
  return r;
}

RayImage compositeRays(std::span<const RayImage> frontToBack) {
  if (frontToBack.empty()) throw Error("composite: no partial images");
  const RayImage& first = frontToBack.front();
  for (const RayImage& p : frontToBack)
    if (p.width != first.width || p.height != first.height || p.spp != first.spp ||
        p.y0 != first.y0 || p.hasDepth != first.hasDepth || p.rgba.size() != 4 * p.rays() ||
        p.depth.size() != (p.hasDepth ? p.rays() : 0))
      throw Error("composite: the partial images differ in shape");
  RayImage out = first;
  const std::size_t n = out.rays();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        float* o = out.rgba.data() + 4 * i;
                        if (out.hasDepth) {
                          // The bricks' stretches of a ray are in front-to-back order: the first
                          // hit is nearest.
                          for (const RayImage& p : frontToBack)
                            if (!std::isinf(p.depth[i])) {
                              std::copy_n(p.rgba.data() + 4 * i, 4, o);
                              out.depth[i] = p.depth[i];
                              break;
                            }
                          continue;
                        }
                        double c[4] = {0, 0, 0, 0};
                        for (const RayImage& p : frontToBack) {
                          const float* q = p.rgba.data() + 4 * i;
                          const double t = 1.0 - c[3];
                          for (int k = 0; k < 4; ++k)
                            c[k] += t * q[k];
                        }
                        for (int k = 0; k < 4; ++k)
                          o[k] = static_cast<float>(c[k]);
                      }
                    });
  return out;
}

Image resolvePixels(const RayImage& rays) {
  Image image(rays.width, rays.height, rays.hasDepth);
  const std::size_t pixels = static_cast<std::size_t>(rays.width) * rays.height;
  const double inv = 1.0 / rays.spp;
  for (std::size_t p = 0; p < pixels; ++p) {
    double acc[4] = {0, 0, 0, 0}, depth = INFINITY;
    for (int k = 0; k < rays.spp; ++k) {
      const std::size_t ray = p * rays.spp + k;
      for (int c = 0; c < 4; ++c)
        acc[c] += rays.rgba[4 * ray + c];
      if (rays.hasDepth) depth = std::min(depth, static_cast<double>(rays.depth[ray]));
    }
    for (int c = 0; c < 4; ++c)
      image.rgba[4 * p + c] = static_cast<float>(acc[c] * inv);
    if (rays.hasDepth) image.depth[p] = static_cast<float>(depth);
  }
  return image;
}

}  // namespace pbvo
