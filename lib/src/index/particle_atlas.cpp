// OpenVDB's tools::ParticleAtlas as an influence index, with the exact filter.
//
// The atlas partitions the particles into levels of similar radii, each a PointIndexGrid. Its
// iterator reports the particles whose ball meets the query sphere; with query radius 0 (the
// default of `mode=iterator`) that is every ball containing q. Measured by `pbvo-bench
// --sections atlas` (OpenVDB 10.0, bunny and radii over three decades, 240000 queries, query
// radii 0 to 4 r_max): no influencer missed, but particles reported several times at small
// radii, hence the repeats query() removes. The default `mode=levels` queries every level's grid
// within that level's largest radius instead. Both filter exactly.
#include <openvdb/tools/ParticleAtlas.h>

#include <algorithm>

#include "core/build_timer.hpp"
#include "index/index_spec.hpp"
#include "index/vdb_particles.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "core/openvdb.hpp"

namespace pbvo::detail {

namespace {

class ParticleAtlasIndex final : public InfluenceIndex {
 public:
  ParticleAtlasIndex(std::shared_ptr<const PointSet> points, bool iteratorMode, double searchFactor)
      : InfluenceIndex(std::move(points),
                       iteratorMode ? Gathered::outOfOrderWithRepeats : Gathered::outOfOrder),
        particles_(*points_),
        iteratorMode_(iteratorMode) {
    initializeOpenVdb();
    const BuildTimer timer;
    search_ = searchFactor * points_->maxRadius() * particles_.scale();
    // Level 0's voxels are at least 1e-3 of the largest radius (OpenVDB's smallest voxel ~1e-5).
    atlas_ = openvdb::tools::ParticleIndexAtlas::create(
        particles_,
        std::max(points_->minRadius(), 1e-3 * points_->maxRadius()) * particles_.scale());
    stats_.name = "particle-atlas";
    stats_.parameters = iteratorMode
                            ? "particle-atlas:mode=iterator,search=" + formatDouble(searchFactor)
                            : "particle-atlas:mode=levels";
    for (std::size_t l = 0; l < atlas_->levels(); ++l)
      stats_.bytes += atlas_->pointIndexGrid(l).memUsage();
    stats_.nodes = atlas_->levels();
    stats_.buildSeconds = timer.seconds();
  }
  IndexStats stats() const override { return stats_; }

 private:
  void gather(const Vec3d& q, QueryContext& ctx) const override {
    const openvdb::Vec3d sq = particles_.scaled(q);
    if (iteratorMode_) {
      struct It final : QueryContext::Scratch {
        explicit It(const openvdb::tools::ParticleIndexAtlas& a) : it(a) {}
        openvdb::tools::ParticleIndexAtlas::Iterator it;
      };
      auto& it = scratch<It>(ctx, [&] { return std::make_unique<It>(*atlas_); }).it;
      it.worldSpaceSearchAndUpdate(sq, search_ * (1 + kVdbSearchMargin), particles_);
      testEach(q, it, ctx);
      return;
    }
    using Iterator = openvdb::tools::PointIndexIterator<openvdb::tools::PointIndexTree>;
    struct Levels final : QueryContext::Scratch {
      std::vector<std::unique_ptr<Iterator::ConstAccessor>> acc;
      Iterator it;
    };
    auto& s = scratch<Levels>(ctx, [&] {
      auto l = std::make_unique<Levels>();
      for (std::size_t n = 0; n < atlas_->levels(); ++n)
        l->acc.push_back(
            std::make_unique<Iterator::ConstAccessor>(atlas_->pointIndexGrid(n).tree()));
      return l;
    });
    for (std::size_t n = 0; n < atlas_->levels(); ++n) {
      const auto& grid = atlas_->pointIndexGrid(n);
      s.it.worldSpaceSearchAndUpdate(sq, atlas_->maxRadius(n) * (1 + kVdbSearchMargin), *s.acc[n],
                                     particles_, grid.transform());
      testEach(q, s.it, ctx);
    }
  }

  VdbParticles particles_;
  bool iteratorMode_;
  double search_;
  openvdb::tools::ParticleIndexAtlas::Ptr atlas_;
  IndexStats stats_;
};

}  // namespace

IndexType particleAtlasIndexType() {
  return {
      "particle-atlas",
      "OpenVDB's tools::ParticleAtlas (levels of similar radii, each a PointIndexGrid), then "
      "the exact filter",
      {{"mode", "levels",
        "levels: search each level's PointIndexGrid within the level's largest radius; "
        "iterator: the atlas iterator, which adds each particle's radius to the query radius",
        "levels|iterator"},
       {"search", "0", "iterator mode's query radius as a multiple of the largest radius", ">= 0"}},
      [](std::shared_ptr<const PointSet> points, RowSpec& spec) -> std::unique_ptr<InfluenceIndex> {
        const std::string mode = spec.word("mode", "levels");
        if (mode != "levels" && mode != "iterator")
          throw Error("index particle-atlas: mode must be levels or iterator, got '" + mode + "'");
        const double search = spec.number("search", 0.0);
        if (!(search >= 0))
          throw Error("index particle-atlas: search must be >= 0, got " + formatDouble(search));
        spec.finish();
        return std::make_unique<ParticleAtlasIndex>(std::move(points), mode == "iterator", search);
      }};
}

}  // namespace pbvo::detail
