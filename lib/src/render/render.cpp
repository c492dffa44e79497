// The ray caster: cameras, Embree box traversal, DVR and iso-surface marching, TBB tiles.
#include "pbvo/render.hpp"

#include <embree3/rtcore.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <numbers>
#include <optional>

#include "pbvo/error.hpp"
#include "pbvo/format.hpp"

namespace pbvo {

namespace {

Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
Vec3d normalized(const Vec3d& v) {
  return v * (1.0 / length(v));
}

}  // namespace

Camera::Camera(const CameraSpec& spec) : spec_(spec) {
  const Vec3d view = spec.at - spec.eye;
  if (!(length(view) > 0)) throw Error("camera: eye and at must differ");
  forward_ = normalized(view);
  const Vec3d r = cross(forward_, spec.up);
  if (!(length(r) > 1e-12 * length(spec.up)))
    throw Error("camera: up must not be parallel to the view direction");
  right_ = normalized(r);
  up_ = cross(right_, forward_);
  const double aspect = static_cast<double>(spec.width) / spec.height;
  halfHeight_ = spec.type == CameraSpec::Type::Perspective
                    ? std::tan(0.5 * spec.fov * std::numbers::pi / 180.0)
                    : 0.5 * spec.viewHeight;
  halfWidth_ = halfHeight_ * aspect;
}

Ray Camera::ray(double px, double py) const {
  const double sx = (2.0 * px / spec_.width - 1.0) * halfWidth_;
  const double sy = (1.0 - 2.0 * py / spec_.height) * halfHeight_;
  if (spec_.type == CameraSpec::Type::Perspective)
    return {spec_.eye, normalized(forward_ + right_ * sx + up_ * sy)};
  return {spec_.eye + right_ * sx + up_ * sy, forward_};
}

RenderSettings RenderSettings::from(const Scene& scene) {
  RenderSettings s;
  s.camera = scene.camera();
  s.render = scene.render();
  return s;
}

namespace {

struct Interval {
  double t0, t1;
};

// ------------------------------------------------------------------ Embree boxes
struct BoxInstance {
  Box3d localBox;
  Affine3 fromWorld;
  Box3d worldBounds;
  const TerminalInstance* terminal;
};

// The intersect context carries the double-precision ray and collects every box interval; no
// hit is ever reported, so Embree visits every box the ray meets.
struct CollectContext {
  RTCIntersectContext base;
  Vec3d origin, direction;
  double tmin, tmax;
  const std::vector<BoxInstance>* boxes;
  std::vector<Interval>* out;
  double pad;
};

void boxBounds(const RTCBoundsFunctionArguments* args) {
  const auto& boxes = *static_cast<const std::vector<BoxInstance>*>(args->geometryUserPtr);
  const Box3d& b = boxes[args->primID].worldBounds;
  // Float bounds rounded outwards (and padded) so that Embree's float traversal never misses a box.
  auto down = [](double v) {
    return std::nextafter(static_cast<float>(v - 1e-6 * (1 + std::fabs(v))), -INFINITY);
  };
  auto up = [](double v) {
    return std::nextafter(static_cast<float>(v + 1e-6 * (1 + std::fabs(v))), INFINITY);
  };
  RTCBounds* o = args->bounds_o;
  o->lower_x = down(b.lo.x);
  o->lower_y = down(b.lo.y);
  o->lower_z = down(b.lo.z);
  o->upper_x = up(b.hi.x);
  o->upper_y = up(b.hi.y);
  o->upper_z = up(b.hi.z);
}

void boxIntersect(const RTCIntersectFunctionNArguments* args) {
  if (!args->valid[0]) return;
  const auto* ctx = reinterpret_cast<const CollectContext*>(args->context);
  const BoxInstance& b = (*ctx->boxes)[args->primID];
  const Vec3d o = b.fromWorld.apply(ctx->origin), d = b.fromWorld.applyLinear(ctx->direction);
  double t0 = ctx->tmin, t1 = ctx->tmax;  // affine maps keep the ray parameter
  if (!clipRayToBox(b.localBox, o, d, t0, t1)) return;
  if (b.terminal->occupied) {
    b.terminal->occupied(o, d, t0, t1, [&](double a, double c) {
      ctx->out->push_back({a - ctx->pad, c + ctx->pad});
    });
  } else {
    ctx->out->push_back({t0 - ctx->pad, t1 + ctx->pad});
  }
}

class EmbreeBoxes {
 public:
  explicit EmbreeBoxes(const std::vector<TerminalInstance>& instances) {
    for (const TerminalInstance& t : instances)
      boxes_.push_back({t.localBox, t.toWorld.inverse(), t.toWorld.applyToBox(t.localBox), &t});
    device_ = rtcNewDevice(nullptr);
    if (!device_) throw Error("Embree: cannot create a device");
    scene_ = rtcNewScene(device_);
    RTCGeometry g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(g, static_cast<unsigned>(boxes_.size()));
    rtcSetGeometryUserData(g, &boxes_);
    rtcSetGeometryBoundsFunction(g, boxBounds, nullptr);
    rtcSetGeometryIntersectFunction(g, boxIntersect);
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene_, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(scene_);
    if (rtcGetDeviceError(device_) != RTC_ERROR_NONE)
      throw Error("Embree: building the box scene failed");
  }
  ~EmbreeBoxes() {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
  }
  EmbreeBoxes(const EmbreeBoxes&) = delete;
  EmbreeBoxes& operator=(const EmbreeBoxes&) = delete;

  /// Appends the (padded) active intervals of the ray within [tmin, tmax].
  void collect(const Ray& ray, double tmin, double tmax, double pad,
               std::vector<Interval>& out) const {
    CollectContext ctx;
    rtcInitIntersectContext(&ctx.base);
    ctx.origin = ray.origin;
    ctx.direction = ray.direction;
    ctx.tmin = tmin;
    ctx.tmax = tmax;
    ctx.boxes = &boxes_;
    ctx.out = &out;
    ctx.pad = pad;
    RTCRayHit rh{};
    rh.ray.org_x = static_cast<float>(ray.origin.x);
    rh.ray.org_y = static_cast<float>(ray.origin.y);
    rh.ray.org_z = static_cast<float>(ray.origin.z);
    rh.ray.dir_x = static_cast<float>(ray.direction.x);
    rh.ray.dir_y = static_cast<float>(ray.direction.y);
    rh.ray.dir_z = static_cast<float>(ray.direction.z);
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = INFINITY;
    rh.ray.mask = ~0u;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene_, &ctx.base, &rh);
  }

 private:
  std::vector<BoxInstance> boxes_;
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
};

// ------------------------------------------------------------------ marching
struct PixelResult {
  double r = 0, g = 0, b = 0, a = 0;
  double depth = INFINITY;
};

struct ThreadState {
  std::unique_ptr<SceneContext> ctx;
  std::vector<Interval> intervals;
  std::uint64_t rays = 0, samples = 0, skipped = 0, refinements = 0, merged = 0;
  std::uint64_t refinedSegments = 0, refinementSamples = 0;
};

// DVR with refinement: a lattice sample whose segment waits for its successor's opacity.
struct PendingSample {
  std::uint64_t k = 0;
  VolumeSample v;
  std::optional<double> previous;  ///< O of sample k - 1 (none for k = 0)
};

class Marcher {
 public:
  Marcher(const Scene& scene, const RenderSettings& s, const EmbreeBoxes* boxes, double step,
          double refStep)
      : scene_(scene),
        s_(s),
        boxes_(boxes),
        step_(step),
        refStep_(refStep),
        refine_(s.render.mode == RenderSpec::Mode::Dvr && s.render.refineThreshold.has_value()),
        bounds_(scene.bounds()),
        dvrFlags_(kEvalColor | (s.render.shading ? kEvalGradient : 0u)) {}

  PixelResult trace(const Ray& ray, ThreadState& ts) const {
    ++ts.rays;
    PixelResult px;
    double tin = 0, tout = INFINITY;
    if (bounds_.empty() || !clipRayToBox(bounds_, ray.origin, ray.direction, tin, tout)) return px;
    const double lattice = (tout - tin) / step_;
    const std::uint64_t total =
        lattice <= 0 ? 0 : static_cast<std::uint64_t>(std::ceil(lattice - 0.5));
    if (total == 0) return px;
    // Active intervals, merged and in ray order.
    std::vector<Interval>& iv = ts.intervals;
    iv.clear();
    if (boxes_) {
      boxes_->collect(ray, tin, tout, step_, iv);
      std::sort(iv.begin(), iv.end(),
                [](const Interval& a, const Interval& b) { return a.t0 < b.t0; });
      std::size_t m = 0;
      for (std::size_t i = 0; i < iv.size(); ++i) {
        if (m > 0 && iv[i].t0 <= iv[m - 1].t1)
          iv[m - 1].t1 = std::max(iv[m - 1].t1, iv[i].t1);
        else
          iv[m++] = iv[i];
      }
      iv.resize(m);
    } else {
      iv.push_back({tin, tout});
    }
    ts.merged += iv.size();
    const bool iso = s_.render.mode == RenderSpec::Mode::Iso;
    std::uint64_t evaluated = 0, lastEvaluated = 0;
    bool done = false;
    std::optional<PendingSample> pending;
    for (const Interval& in : iv) {
      if (done) break;
      // Lattice samples t_k = tin + (k + ½)Δ inside [in.t0, in.t1].
      const double k0 = std::ceil((in.t0 - tin) / step_ - 0.5),
                   k1 = std::floor((in.t1 - tin) / step_ - 0.5);
      const std::uint64_t ka = static_cast<std::uint64_t>(std::max(0.0, k0));
      const std::uint64_t kb =
          std::min<std::uint64_t>(total - 1, k1 < 0 ? 0 : static_cast<std::uint64_t>(k1));
      if (k1 < 0 || ka > kb) continue;
      for (std::uint64_t k = ka; k <= kb; ++k) {
        const double t = tin + (static_cast<double>(k) + 0.5) * step_;
        ++evaluated;
        lastEvaluated = k;
        if (iso) {
          const double o =
              scene_.evaluate(ray.origin + ray.direction * t, kEvalOpacity, *ts.ctx).opacity;
          if (o >= s_.render.iso) {
            shadeIso(ray, k == 0 ? tin : t - step_, t, k == 0, px, ts);
            done = true;
            break;
          }
        } else if (!refine_) {
          const VolumeSample v =
              scene_.evaluate(ray.origin + ray.direction * t, dvrFlags_, *ts.ctx);
          if (compositeSample(v, segmentLength(tin, tout, k), ray.direction, px)) {
            done = true;
            break;
          }
        } else {
          PendingSample next{k, scene_.evaluate(ray.origin + ray.direction * t, dvrFlags_, *ts.ctx),
                             std::nullopt};
          // A lattice sample that was skipped lies outside every active interval: O = 0 there.
          if (k > 0) next.previous = pending && pending->k + 1 == k ? pending->v.opacity : 0.0;
          if (pending && finishSegment(ray, tin, tout, *pending,
                                       pending->k + 1 == k ? next.v.opacity : 0.0, px, ts)) {
            done = true;
            break;
          }
          pending = next;
        }
      }
    }
    if (pending && !done)
      done =
          finishSegment(ray, tin, tout, *pending,
                        pending->k + 1 < total ? std::optional<double>(0.0) : std::nullopt, px, ts);
    ts.samples += evaluated;
    ts.skipped += (done ? lastEvaluated + 1 : total) - evaluated;
    return px;
  }

 private:
  // Segment k is [tin + kΔ, tin + (k + 1)Δ], the last one clipped at tout.
  double segmentLength(double tin, double tout, std::uint64_t k) const {
    return std::min(step_, tout - (tin + static_cast<double>(k) * step_));
  }

  // Shades (if asked) and composites a DVR sample standing for `segment`; true once the ray
  // is opaque enough to stop.
  bool compositeSample(VolumeSample v, double segment, const Vec3d& direction,
                       PixelResult& px) const {
    if (!(v.opacity > 0.0)) return false;
    if (s_.render.shading && length(v.gradient) > 0)
      v.color = shade(v.color, v.gradient * (-1.0 / length(v.gradient)), direction);
    composite(v, segment, px);
    return px.a >= s_.render.earlyTermination;
  }

  // Adaptive refinement: a segment whose sample differs in O from a neighbouring sample by more
  // than the threshold holds a steep change somewhere within half a step of its ends, so it is
  // integrated as refineFactor sub-segments, each sampled at its own midpoint. Otherwise its
  // sample is composited exactly as without refinement.
  bool finishSegment(const Ray& ray, double tin, double tout, const PendingSample& p,
                     std::optional<double> nextOpacity, PixelResult& px, ThreadState& ts) const {
    const double eps = *s_.render.refineThreshold, o = p.v.opacity;
    const bool steep = (p.previous && std::fabs(o - *p.previous) > eps) ||
                       (nextOpacity && std::fabs(*nextOpacity - o) > eps);
    const double seg = segmentLength(tin, tout, p.k);
    if (!steep) return compositeSample(p.v, seg, ray.direction, px);
    ++ts.refinedSegments;
    const int n = s_.render.refineFactor;
    const double a = tin + static_cast<double>(p.k) * step_, h = seg / n;
    for (int j = 0; j < n; ++j) {
      ++ts.refinementSamples;
      const double t = a + (j + 0.5) * h;
      if (compositeSample(scene_.evaluate(ray.origin + ray.direction * t, dvrFlags_, *ts.ctx), h,
                          ray.direction, px))
        return true;
    }
    return false;
  }

  void composite(const VolumeSample& v, double segment, PixelResult& px) const {
    double alpha;
    if (v.opacity >= 1.0)
      alpha = 1.0;
    else if (segment == refStep_)
      alpha = v.opacity;
    else
      alpha = -std::expm1((segment / refStep_) * std::log1p(-v.opacity));  // 1 - (1 - O)^(ℓ/Δref)
    const double w = (1.0 - px.a) * alpha;
    px.r += w * v.color.r;
    px.g += w * v.color.g;
    px.b += w * v.color.b;
    px.a += w;
  }

  double opacityAt(const Ray& ray, double t, ThreadState& ts) const {
    ++ts.refinements;
    return scene_.evaluate(ray.origin + ray.direction * t, kEvalOpacity, *ts.ctx).opacity;
  }

  // lo: O < τ (unless firstSample, where lo is the box entry and is tested), hi: O >= τ.
  void shadeIso(const Ray& ray, double lo, double hi, bool firstSample, PixelResult& px,
                ThreadState& ts) const {
    const double tau = s_.render.iso;
    if (firstSample && opacityAt(ray, lo, ts) >= tau) hi = lo;
    const double tol = step_ * 0x1p-16;
    while (hi - lo > tol) {
      const double mid = 0.5 * (lo + hi);
      if (opacityAt(ray, mid, ts) >= tau)
        hi = mid;
      else
        lo = mid;
    }
    const Vec3d p = ray.origin + ray.direction * hi;
    ++ts.refinements;
    const VolumeSample s = scene_.evaluate(p, kEvalColor | kEvalGradient, *ts.ctx);
    Vec3d n = s.gradient * -1.0;
    if (!(length(n) > 0)) {  // a kink or plateau: central differences
      const double h = 0.5 * step_;
      for (int a = 0; a < 3; ++a) {
        Vec3d pp = p, pm = p;
        pp[a] += h;
        pm[a] -= h;
        ts.refinements += 2;
        n[a] = -(scene_.evaluate(pp, kEvalOpacity, *ts.ctx).opacity -
                 scene_.evaluate(pm, kEvalOpacity, *ts.ctx).opacity);
      }
    }
    n = length(n) > 0 ? n * (1.0 / length(n)) : ray.direction * -1.0;
    const Rgbd c = shade(s.color, n, ray.direction);
    px.r = c.r;
    px.g = c.g;
    px.b = c.b;
    px.a = 1.0;
    px.depth = hi;
  }

  // Headlight: L = H = -direction; two-sided (|N·L|).
  Rgbd shade(const Rgbd& c, const Vec3d& n, const Vec3d& direction) const {
    const double ndl = std::fabs(dot(n, direction));
    const RenderSpec& r = s_.render;
    const double d = r.ambient + r.diffuse * ndl, spec = r.specular * std::pow(ndl, r.shininess);
    return {clamp01(c.r * d + spec), clamp01(c.g * d + spec), clamp01(c.b * d + spec)};
  }

  const Scene& scene_;
  const RenderSettings& s_;
  const EmbreeBoxes* boxes_;
  double step_, refStep_;
  bool refine_;
  Box3d bounds_;
  unsigned dvrFlags_;
};

}  // namespace

Image render(const Scene& scene, const RenderSettings& s, RenderStats* stats) {
  const auto start = std::chrono::steady_clock::now();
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
  const Camera camera(cam);

  const bool stepFromScene = s.render.step.has_value();
  const double step = stepFromScene ? *s.render.step : 0.5 * scene.smallestFeature();
  const double refStep = s.render.referenceStep.value_or(step);
  if (!(std::isfinite(step) && step > 0))
    throw Error(
        "render: the step must be finite and > 0 (the scene has no finite smallest feature; set "
        "render.step)");
  if (!(std::isfinite(refStep) && refStep > 0))
    throw Error("render: reference_step must be finite and > 0");
  const bool refine = s.render.mode == RenderSpec::Mode::Dvr && s.render.refineThreshold;
  if (refine && !(*s.render.refineThreshold > 0 && *s.render.refineThreshold <= 1))
    throw Error("render: refine_threshold must be in (0, 1], got " +
                formatDouble(*s.render.refineThreshold));
  if (refine && !(s.render.refineFactor >= 2 && s.render.refineFactor <= kMaxRefineFactor))
    throw Error("render: refine_factor must be in [2, " + std::to_string(kMaxRefineFactor) +
                "], got " + std::to_string(s.render.refineFactor));
  const Box3d bounds = scene.bounds();
  if (!bounds.empty()) {
    // Refinement can at worst sample every segment refine_factor times.
    const double perSegment = refine ? s.render.refineFactor + 1.0 : 1.0;
    const double diagonal = length(bounds.extent());
    if (diagonal / step * perSegment > static_cast<double>(s.maxSamplesPerRay))
      throw Error("render: step " + formatDouble(step) +
                  (refine ? " with refine_factor " + std::to_string(s.render.refineFactor) : "") +
                  " would take up to " + formatDouble(std::ceil(diagonal / step * perSegment)) +
                  " samples along a ray through the scene (" + formatDouble(diagonal) +
                  " across), more than the limit of " + std::to_string(s.maxSamplesPerRay) +
                  "; choose a larger render.step");
  }

  const std::vector<TerminalInstance> instances = scene.terminalInstances();
  std::unique_ptr<EmbreeBoxes> boxes;
  if (s.skip && !instances.empty()) boxes = std::make_unique<EmbreeBoxes>(instances);
  const Marcher marcher(scene, s, boxes.get(), step, refStep);

  const bool iso = s.render.mode == RenderSpec::Mode::Iso;
  Image image(cam.width, cam.height, iso);
  const int tile = s.render.tileSize;
  const int tilesX = (cam.width + tile - 1) / tile, tilesY = (cam.height + tile - 1) / tile;
  const int tiles = tilesX * tilesY;
  tbb::enumerable_thread_specific<ThreadState> states([&] {
    ThreadState t;
    t.ctx = scene.makeContext();
    return t;
  });
  std::atomic<int> tilesDone{0};
  std::mutex progressMutex;
  const double inv = 1.0 / (strata * strata);
  tbb::parallel_for(
      tbb::blocked_range<int>(0, tiles, 1),
      [&](const tbb::blocked_range<int>& r) {
        ThreadState& ts = states.local();
        for (int t = r.begin(); t != r.end(); ++t) {
          const int x0 = (t % tilesX) * tile, y0 = (t / tilesX) * tile;
          for (int y = y0; y < std::min(y0 + tile, cam.height); ++y)
            for (int x = x0; x < std::min(x0 + tile, cam.width); ++x) {
              double acc[4] = {0, 0, 0, 0}, depth = INFINITY;
              for (int j = 0; j < strata; ++j)
                for (int i = 0; i < strata; ++i) {
                  const Ray ray = camera.ray(x + (i + 0.5) / strata, y + (j + 0.5) / strata);
                  const PixelResult p = marcher.trace(ray, ts);
                  acc[0] += p.r;
                  acc[1] += p.g;
                  acc[2] += p.b;
                  acc[3] += p.a;
                  depth = std::min(depth, p.depth);
                }
              float* out = image.pixel(x, y);
              for (int c = 0; c < 4; ++c)
                out[c] = static_cast<float>(acc[c] * inv);
              if (iso)
                image.depth[static_cast<std::size_t>(y) * cam.width + x] =
                    static_cast<float>(depth);
            }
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
    stats->stepFromScene = stepFromScene;
    stats->tiles = tiles;
    stats->threads = tbb::this_task_arena::max_concurrency();
    for (const ThreadState& ts : states) {
      stats->rays += ts.rays;
      stats->samples += ts.samples;
      stats->samplesSkipped += ts.skipped;
      stats->refinements += ts.refinements;
      stats->refinedSegments += ts.refinedSegments;
      stats->refinementSamples += ts.refinementSamples;
      stats->intervals += ts.merged;
      stats->counters += ts.ctx->counters();
    }
    stats->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return image;
}

}  // namespace pbvo
