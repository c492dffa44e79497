// Influence index on nanoflann k-d trees: the points are split into classes of radii within a
// factor `ratio`; each class's tree is searched within that class's largest radius and every
// candidate passes the exact filter. Classes keep a few huge balls from inflating every search.
#include <nanoflann.hpp>

#include "core/build_timer.hpp"
#include "index/index_spec.hpp"
#include "index/radius_classes.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo::detail {

namespace {

struct ClassPoints {
  RadiusClass members;
  const PointSet* set;
  std::size_t kdtree_get_point_count() const { return members.size(*set); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return set->position(members.id(i))[static_cast<int>(dim)];
  }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};

/// nanoflann's L2_Simple_Adaptor with the point decoded once, not once per coordinate: its
/// evalMetric is distance2(q, position(i)) exactly (the same differences, summed in the same
/// order), so the exact filter reuses the value.
struct ExactL2 {
  using ElementType = double;
  using DistanceType = double;
  const ClassPoints& data;
  explicit ExactL2(const ClassPoints& points) : data(points) {}
  double evalMetric(const double* a, std::uint32_t i, std::size_t) const {
    return distance2(Vec3d{a[0], a[1], a[2]}, data.set->position(data.members.id(i)));
  }
  template <class U, class V>
  double accum_dist(const U a, const V b, std::size_t) const {
    return (a - b) * (a - b);
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<ExactL2, ClassPoints, 3, std::uint32_t>;

class KdTreeIndex final : public InfluenceIndex {
 public:
  KdTreeIndex(std::shared_ptr<const PointSet> points, double ratio)
      : InfluenceIndex(std::move(points), Gathered::outOfOrder) {
    const BuildTimer timer;
    for (RadiusClass& members : radiusClasses(*points_, ratio)) {
      auto c = std::make_unique<Class>();
      c->maxRadius = members.maxRadius;
      c->points.members = std::move(members);
      c->points.set = set_;
      c->tree = std::make_unique<Tree>(3, c->points, nanoflann::KDTreeSingleIndexAdaptorParams(16));
      c->tree->buildIndex();
      stats_.bytes += c->tree->usedMemory(*c->tree) +
                      c->points.members.ids.capacity() * sizeof(std::uint32_t);
      classes_.push_back(std::move(c));
    }
    stats_.name = "kdtree";
    stats_.parameters = "kdtree:ratio=" + formatDouble(ratio);
    stats_.nodes = classes_.size();
    stats_.buildSeconds = timer.seconds();
  }
  IndexStats stats() const override { return stats_; }

 private:
  void gather(const Vec3d& q, QueryContext& ctx) const override {
    const double qp[3] = {q.x, q.y, q.z};
    for (const auto& c : classes_) {
      // Inflated so that nanoflann's own distance arithmetic never drops a ball the predicate
      // keeps.
      Collect collect{this, &ctx, &c->points, c->maxRadius * c->maxRadius * (1 + 1e-9)};
      c->tree->findNeighbors(collect, qp, nanoflann::SearchParams(32, 0, false));
    }
  }

  struct Class {
    ClassPoints points;
    double maxRadius = 0;
    std::unique_ptr<Tree> tree;
  };
  // A nanoflann result set that applies the exact filter as candidates arrive.
  struct Collect {
    const KdTreeIndex* self;
    QueryContext* ctx;
    const ClassPoints* points;
    double radius2;
    std::size_t size() const { return ctx->result.size(); }
    bool full() const { return true; }
    bool addPoint(double d2, std::uint32_t i) {
      ++ctx->candidates;
      self->testDistance2(points->members.id(i), d2, *ctx);
      return true;
    }
    double worstDist() const { return radius2; }
  };

  std::vector<std::unique_ptr<Class>> classes_;
  IndexStats stats_;
};

}  // namespace

IndexType kdTreeIndexType() {
  return {
      "kdtree",
      "nanoflann k-d trees, one per class of radii within a factor `ratio`, each searched "
      "within its class's largest radius, then the exact filter",
      {{"ratio", "2", "largest radius ratio within one class", "> 1"}},
      [](std::shared_ptr<const PointSet> points, RowSpec& spec) -> std::unique_ptr<InfluenceIndex> {
        const double ratio = spec.number("ratio", 2.0);
        if (!(ratio > 1))
          throw Error("index kdtree: ratio must be > 1, got " + formatDouble(ratio));
        spec.finish();
        return std::make_unique<KdTreeIndex>(std::move(points), ratio);
      }};
}

}  // namespace pbvo::detail
