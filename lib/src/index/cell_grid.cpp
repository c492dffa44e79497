// The cell grid: points bucketed by OpenVDB's tools::PointIndexGrid into cells one class radius
// wide, one grid per class of radii within a factor `ratio`; a query tests the 3x3x3 cells around
// its own and keeps those cells' index ranges for the next query in the same cell (consecutive
// samples along a ray). O(n) build in parallel (OpenVDB's bucketing), about 4 bytes per point.
#include <openvdb/tools/PointIndexGrid.h>

#include <algorithm>
#include <cmath>

#include "core/build_timer.hpp"
#include "index/index_spec.hpp"
#include "index/radius_classes.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "core/openvdb.hpp"

namespace pbvo::detail {

namespace {

using openvdb::Coord;
using openvdb::tools::PointIndexGrid;
using openvdb::tools::PointIndexTree;
using PointIndexValue = PointIndexTree::LeafNodeType::ValueType;  // PointIndex32

/// Cells are this much wider than the class's largest radius, so that a ball around q never
/// reaches past the neighbouring cells even after the rounding of the index-space transform
/// (relative 2^-52 at up to 2^30 cells per axis, far below 2^-16).
constexpr double kCellMargin = 1 + 0x1p-16;
/// At most this many cells per axis keeps index coordinates exact in int32 and in the transform.
constexpr double kMaxCellsPerAxis = 0x1p30;

/// One class of radii: its points (ids into the set; empty when the class is the whole set), its
/// cell edge and the PointIndexGrid bucketing them. Positions enter OpenVDB relative to the
/// domain's corner and scaled by a power of two near 1 / cell (OpenVDB refuses voxels below
/// ~1e-5 and its coordinates are int32).
struct Class {
  std::vector<std::uint32_t> ids;
  double cell = 0;
  double scale = 1;
  openvdb::math::Transform::Ptr xform;
  PointIndexGrid::Ptr grid;
};

/// The particle array OpenVDB's bucketing reads: a class's points, shifted and scaled.
struct ClassParticles {
  using PosType = openvdb::Vec3R;
  const PointSet& ps;
  const Class& c;
  Vec3d lo;
  std::size_t count;
  std::size_t size() const { return count; }
  void getPos(std::size_t n, openvdb::Vec3R& xyz) const {
    const Vec3d p = ps.position(c.ids.empty() ? n : c.ids[n]);
    xyz = openvdb::Vec3R((p.x - lo.x) * c.scale, (p.y - lo.y) * c.scale, (p.z - lo.z) * c.scale);
  }
};

class CellGridIndex final : public InfluenceIndex {
 public:
  CellGridIndex(std::shared_ptr<const PointSet> points, double ratio)
      : InfluenceIndex(std::move(points), Gathered::outOfOrder), lo_(points_->domain().lo) {
    initializeOpenVdb();
    const BuildTimer timer;
    const PointSet& ps = *points_;
    const std::size_t n = ps.size();
    const Vec3d extent = ps.domain().extent();
    const double widest = std::max({extent.x, extent.y, extent.z});
    for (RadiusClass& members : radiusClasses(ps, ratio)) {
      auto c = std::make_unique<Class>();
      c->cell = std::max(members.maxRadius * kCellMargin, widest / kMaxCellsPerAxis);
      c->ids = std::move(members.ids);
      c->scale = std::exp2(std::round(-std::log2(c->cell)));
      c->xform = openvdb::math::Transform::createLinearTransform(c->cell * c->scale);
      const ClassParticles particles{ps, *c, lo_, c->ids.empty() ? n : c->ids.size()};
      c->grid = openvdb::tools::createPointIndexGrid<PointIndexGrid>(particles, *c->xform);
      stats_.bytes += c->grid->memUsage() + c->ids.capacity() * sizeof(std::uint32_t);
      classes_.push_back(std::move(c));
    }
    stats_.name = "cell-grid";
    stats_.parameters = "cell-grid:ratio=" + formatDouble(ratio);
    stats_.nodes = classes_.size();
    stats_.buildSeconds = timer.seconds();
  }
  IndexStats stats() const override { return stats_; }

 private:
  /// Per thread and class: an accessor and the index ranges of the 27 cells around `base`.
  struct Cache {
    explicit Cache(const PointIndexTree& tree) : acc(tree) {}
    openvdb::tree::ValueAccessor<const PointIndexTree> acc;
    Coord base;
    bool valid = false;
    std::vector<std::pair<const PointIndexValue*, const PointIndexValue*>> ranges;
  };
  struct Scratch final : QueryContext::Scratch {
    std::vector<Cache> caches;
  };

  void gather(const Vec3d& q, QueryContext& ctx) const override {
    // Only inside the domain (the bounding box of all balls) can a ball hold q; this also keeps
    // index coordinates in range.
    if (!points_->domain().contains(q)) return;
    auto& s = scratch<Scratch>(ctx, [&] {
      auto made = std::make_unique<Scratch>();
      for (const auto& c : classes_)
        made->caches.emplace_back(c->grid->tree());
      return made;
    });
    for (std::size_t k = 0; k < classes_.size(); ++k) {
      const Class& c = *classes_[k];
      Cache& cache = s.caches[k];
      const Coord base = c.xform->worldToIndexCellCentered(openvdb::Vec3d(
          (q.x - lo_.x) * c.scale, (q.y - lo_.y) * c.scale, (q.z - lo_.z) * c.scale));
      if (!cache.valid || base != cache.base) {
        cache.ranges.clear();
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const Coord ijk = base.offsetBy(dx, dy, dz);
              const auto* leaf = cache.acc.probeConstLeaf(ijk);
              const PointIndexValue *begin = nullptr, *end = nullptr;
              if (leaf && leaf->getIndices(ijk, begin, end) && begin != end)
                cache.ranges.emplace_back(begin, end);
            }
        cache.base = base;
        cache.valid = true;
      } else {
        ++ctx.cacheHits;
      }
      for (const auto& [begin, end] : cache.ranges) {
        ctx.candidates += static_cast<std::uint64_t>(end - begin);
        if (c.ids.empty()) {
          for (const PointIndexValue* p = begin; p != end; ++p)
            test(q, *p, ctx);
        } else {
          for (const PointIndexValue* p = begin; p != end; ++p)
            test(q, c.ids[*p], ctx);
        }
      }
    }
  }

  Vec3d lo_;
  std::vector<std::unique_ptr<Class>> classes_;
  IndexStats stats_;
};

}  // namespace

IndexType cellGridIndexType() {
  return {
      "cell-grid",
      "points bucketed (OpenVDB PointIndexGrid) in cells as wide as the largest radius of "
      "their class of radii within a factor `ratio`; a query tests the 27 cells around it "
      "and reuses them for the next query in the same cell",
      {{"ratio", "2", "largest radius ratio within one class", "> 1"}},
      [](std::shared_ptr<const PointSet> points, RowSpec& spec) -> std::unique_ptr<InfluenceIndex> {
        const double ratio = spec.number("ratio", 2.0);
        if (!(ratio > 1))
          throw Error("index cell-grid: ratio must be > 1, got " + formatDouble(ratio));
        spec.finish();
        return std::make_unique<CellGridIndex>(std::move(points), ratio);
      }};
}

}  // namespace pbvo::detail
