// OpenVDB's tools::PointIndexGrid as an influence index: searched within the largest radius,
// then the exact filter.
#include <openvdb/tools/PointIndexGrid.h>

#include "core/build_timer.hpp"
#include "index/index_spec.hpp"
#include "index/vdb_particles.hpp"
#include "pbvo/core/format.hpp"
#include "core/openvdb.hpp"

namespace pbvo::detail {

namespace {

class PointIndexGridIndex final : public InfluenceIndex {
 public:
  PointIndexGridIndex(std::shared_ptr<const PointSet> points, double voxel)
      : InfluenceIndex(std::move(points), Gathered::outOfOrder), particles_(*points_) {
    initializeOpenVdb();
    const BuildTimer timer;
    xform_ = openvdb::math::Transform::createLinearTransform(voxel * particles_.scale());
    grid_ =
        openvdb::tools::createPointIndexGrid<openvdb::tools::PointIndexGrid>(particles_, *xform_);
    stats_.name = "point-index-grid";
    stats_.parameters = "point-index-grid:voxel=" + formatDouble(voxel);
    stats_.bytes = grid_->memUsage();
    stats_.buildSeconds = timer.seconds();
  }
  IndexStats stats() const override { return stats_; }

 private:
  void gather(const Vec3d& q, QueryContext& ctx) const override {
    using Iterator = openvdb::tools::PointIndexIterator<openvdb::tools::PointIndexTree>;
    struct It final : QueryContext::Scratch {
      explicit It(const openvdb::tools::PointIndexGrid& g) : acc(g.tree()) {}
      Iterator::ConstAccessor acc;
      Iterator it;
    };
    auto& s = scratch<It>(ctx, [&] { return std::make_unique<It>(*grid_); });
    s.it.worldSpaceSearchAndUpdate(
        particles_.scaled(q), points_->maxRadius() * particles_.scale() * (1 + kVdbSearchMargin),
        s.acc, particles_, *xform_);
    testEach(q, s.it, ctx);
  }

  VdbParticles particles_;
  openvdb::math::Transform::Ptr xform_;
  openvdb::tools::PointIndexGrid::Ptr grid_;
  IndexStats stats_;
};

}  // namespace

IndexType pointIndexGridIndexType() {
  return {
      "point-index-grid",
      "OpenVDB's tools::PointIndexGrid searched within the largest radius, then the exact "
      "filter",
      {{"voxel", "r_max", "voxel edge in data units; default r_max, the largest radius", "> 0"}},
      [](std::shared_ptr<const PointSet> points, RowSpec& spec) -> std::unique_ptr<InfluenceIndex> {
        const double voxel = spec.positiveNumber("voxel", points->maxRadius());
        spec.finish();
        return std::make_unique<PointIndexGridIndex>(std::move(points), voxel);
      }};
}

}  // namespace pbvo::detail
