// Influence index on an Embree BVH over the balls' bounding boxes, queried with rtcPointQuery.
// Embree's point queries do not support point geometry, so the balls are user geometry.
#include <embree3/rtcore.h>

#include <atomic>
#include <cmath>

#include "core/build_timer.hpp"
#include "index/index_spec.hpp"
#include "pbvo/core/error.hpp"

namespace pbvo::detail {

namespace {

class EmbreeIndex final : public InfluenceIndex {
 public:
  explicit EmbreeIndex(std::shared_ptr<const PointSet> points)
      : InfluenceIndex(std::move(points), Gathered::outOfOrder) {
    const BuildTimer timer;
    device_ = rtcNewDevice(nullptr);
    if (!device_) throw Error("embree-bvh: cannot create an Embree device");
    // Embree has no memory query; its allocations are counted as they happen.
    rtcSetDeviceMemoryMonitorFunction(
        device_,
        [](void* user, ssize_t bytes, bool) {
          *static_cast<std::atomic<long long>*>(user) += bytes;
          return true;
        },
        &bytes_);
    scene_ = rtcNewScene(device_);
    RTCGeometry g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(g, static_cast<unsigned>(points_->size()));
    rtcSetGeometryUserData(g, this);
    rtcSetGeometryBoundsFunction(g, bounds, nullptr);
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene_, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(scene_);
    if (rtcGetDeviceError(device_) != RTC_ERROR_NONE)
      throw Error("embree-bvh: building the BVH failed");
    stats_.name = "embree-bvh";
    stats_.parameters = "embree-bvh";
    stats_.bytes = static_cast<std::size_t>(std::max(0LL, bytes_.load()));
    stats_.buildSeconds = timer.seconds();
  }
  ~EmbreeIndex() override {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
  }

  IndexStats stats() const override { return stats_; }

 private:
  void gather(const Vec3d& q, QueryContext& ctx) const override {
    RTCPointQuery pq;
    pq.x = static_cast<float>(q.x);
    pq.y = static_cast<float>(q.y);
    pq.z = static_cast<float>(q.z);
    pq.time = 0;
    pq.radius = 0;  // the boxes containing the point (they are padded against the float rounding)
    RTCPointQueryContext pc;
    rtcInitPointQueryContext(&pc);
    Visit visit{this, &q, &ctx};
    rtcPointQuery(scene_, &pq, &pc, visitBall, &visit);
  }
  struct Visit {
    const EmbreeIndex* self;
    const Vec3d* q;
    QueryContext* ctx;
  };
  static bool visitBall(RTCPointQueryFunctionArguments* args) {
    auto* v = static_cast<Visit*>(args->userPtr);
    ++v->ctx->candidates;
    v->self->test(*v->q, args->primID, *v->ctx);
    return false;  // the query region is not shrunk
  }
  static void bounds(const RTCBoundsFunctionArguments* args) {
    const auto* self = static_cast<const EmbreeIndex*>(args->geometryUserPtr);
    const Vec3d p = self->set_->position(args->primID);
    const double r = self->set_->radius(args->primID);
    auto down = [](double v) {
      return std::nextafter(static_cast<float>(v - 1e-6 * (1 + std::fabs(v))), -INFINITY);
    };
    auto up = [](double v) {
      return std::nextafter(static_cast<float>(v + 1e-6 * (1 + std::fabs(v))), INFINITY);
    };
    RTCBounds* o = args->bounds_o;
    o->lower_x = down(p.x - r);
    o->lower_y = down(p.y - r);
    o->lower_z = down(p.z - r);
    o->upper_x = up(p.x + r);
    o->upper_y = up(p.y + r);
    o->upper_z = up(p.z + r);
  }

  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::atomic<long long> bytes_{0};
  IndexStats stats_;
};

}  // namespace

IndexType embreeBvhIndexType() {
  return {
      "embree-bvh",
      "an Embree BVH over the balls' bounding boxes, queried with rtcPointQuery, then the "
      "exact filter",
      {},
      [](std::shared_ptr<const PointSet> points, RowSpec& spec) -> std::unique_ptr<InfluenceIndex> {
        spec.finish();
        return std::make_unique<EmbreeIndex>(std::move(points));
      }};
}

}  // namespace pbvo::detail
