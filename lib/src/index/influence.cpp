#include "pbvo/index/influence.hpp"

#include <algorithm>

#include "pbvo/core/error.hpp"

namespace pbvo {

InfluenceIndex::InfluenceIndex(std::shared_ptr<const PointSet> points, Gathered gathered)
    : points_(std::move(points)), gathered_(gathered) {
  if (!points_) throw Error("influence index: no point set given");
  set_ = points_.get();
}

void InfluenceIndex::putInIndexOrder(QueryContext& ctx) const {
  std::sort(ctx.result.begin(), ctx.result.end(),
            [](const Influence& a, const Influence& b) { return a.index < b.index; });
  // A repeated point was tested identically each time, so its copies are equal.
  if (gathered_ == Gathered::outOfOrderWithRepeats)
    ctx.result.erase(std::unique(ctx.result.begin(), ctx.result.end()), ctx.result.end());
}

}  // namespace pbvo
