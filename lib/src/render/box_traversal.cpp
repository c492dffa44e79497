// Embree traversal of the terminal boxes and the merging of their intervals along a ray.
#include "render/box_traversal.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>

#include "pbvo/core/error.hpp"

namespace pbvo {

namespace {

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

// Sorts the intervals by their start and merges the overlapping ones, in place.
void mergeInRayOrder(std::vector<Interval>& iv) {
  std::sort(iv.begin(), iv.end(), [](const Interval& a, const Interval& b) { return a.t0 < b.t0; });
  std::size_t m = 0;
  for (std::size_t i = 0; i < iv.size(); ++i) {
    if (m > 0 && iv[i].t0 <= iv[m - 1].t1)
      iv[m - 1].t1 = std::max(iv[m - 1].t1, iv[i].t1);
    else
      iv[m++] = iv[i];
  }
  iv.resize(m);
}

}  // namespace

struct BoxTraversal::Impl {
  std::vector<BoxInstance> boxes;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

BoxTraversal::BoxTraversal(const std::vector<TerminalInstance>& instances)
    : impl_(std::make_unique<Impl>()) {
  for (const TerminalInstance& t : instances)
    impl_->boxes.push_back({t.localBox, t.toWorld.inverse(), t.toWorld.applyToBox(t.localBox), &t});
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) throw Error("Embree: cannot create a device");
  impl_->scene = rtcNewScene(impl_->device);
  RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(g, static_cast<unsigned>(impl_->boxes.size()));
  rtcSetGeometryUserData(g, &impl_->boxes);
  rtcSetGeometryBoundsFunction(g, boxBounds, nullptr);
  rtcSetGeometryIntersectFunction(g, boxIntersect);
  rtcCommitGeometry(g);
  rtcAttachGeometry(impl_->scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(impl_->scene);
  if (rtcGetDeviceError(impl_->device) != RTC_ERROR_NONE)
    throw Error("Embree: building the box scene failed");
}

BoxTraversal::~BoxTraversal() = default;

void BoxTraversal::activeIntervals(const Ray& ray, double tmin, double tmax, double pad,
                                   std::vector<Interval>& out) const {
  out.clear();
  CollectContext ctx;
  rtcInitIntersectContext(&ctx.base);
  ctx.origin = ray.origin;
  ctx.direction = ray.direction;
  ctx.tmin = tmin;
  ctx.tmax = tmax;
  ctx.boxes = &impl_->boxes;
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
  rtcIntersect1(impl_->scene, &ctx.base, &rh);
  mergeInRayOrder(out);
}

}  // namespace pbvo
