#include "pbvo/point_field.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <atomic>

#include "pbvo/error.hpp"

namespace pbvo {

struct PointField::Totals {
  std::atomic<std::uint64_t> queries{0}, candidates{0}, influences{0};
};

PointField::PointField(std::shared_ptr<const InfluenceIndex> index, Kernel kernel, Blend blend)
    : index_(std::move(index)),
      kernel_(std::move(kernel)),
      blend_(blend),
      totals_(std::make_shared<Totals>()) {
  if (!index_) throw Error("point field: no index given");
}

double PointField::value(const Vec3d& q, QueryContext& ctx) const {
  index_->query(q, ctx);
  const double* v = index_->points().values().data();
  BlendSums sums;
  kernel_.visit([&](const auto& k) {
    for (const Influence& inf : ctx.result)
      sums.add(k.value(inf.u), v[inf.index]);
  });
  return blend_.value(sums);
}

ValueGradient PointField::valueGradient(const Vec3d& q, QueryContext& ctx) const {
  index_->query(q, ctx);
  const PointSet& ps = index_->points();
  const double* v = ps.values().data();
  const Vec3d* p = ps.positions().data();
  const double* r = ps.radii().data();
  BlendSums sums;
  BlendGradients grads;
  kernel_.visit([&](const auto& k) {
    for (const Influence& inf : ctx.result) {
      const KernelSample s = k.sample(inf.u);
      sums.add(s.value, v[inf.index]);
      if (inf.u > 0.0 && s.derivative != 0.0) {
        // ∇u = (q - p) / (r |q - p|) = e / (u r) with e = (q - p) / r, |e| = u
        const double ri = r[inf.index];
        const Vec3d e = (q - p[inf.index]) * (1.0 / ri);
        const Vec3d gw = e * (s.derivative / (inf.u * ri));
        grads.w += gw;
        grads.wv += gw * v[inf.index];
      }
    }
  });
  return blend_.valueGradient(sums, grads);
}

namespace {

template <class Out, class Eval>
void parallelEvaluate(std::span<const Vec3d> q, std::span<Out> out, const Eval& eval,
                      std::atomic<std::uint64_t>& queries, std::atomic<std::uint64_t>& candidates,
                      std::atomic<std::uint64_t>& influences) {
  if (out.size() != q.size()) throw Error("point field: output size differs from query count");
  tbb::enumerable_thread_specific<QueryContext> contexts;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, q.size(), 256),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      QueryContext& ctx = contexts.local();
                      std::uint64_t found = 0;
                      for (std::size_t i = range.begin(); i != range.end(); ++i) {
                        out[i] = eval(q[i], ctx);
                        found += ctx.result.size();
                      }
                      influences += found;
                    });
  for (const QueryContext& ctx : contexts) {
    queries += ctx.queries;
    candidates += ctx.candidates;
  }
}

}  // namespace

void PointField::values(std::span<const Vec3d> q, std::span<double> out) const {
  parallelEvaluate(
      q, out, [this](const Vec3d& x, QueryContext& ctx) { return value(x, ctx); }, totals_->queries,
      totals_->candidates, totals_->influences);
}

void PointField::valueGradients(std::span<const Vec3d> q, std::span<ValueGradient> out) const {
  parallelEvaluate(
      q, out, [this](const Vec3d& x, QueryContext& ctx) { return valueGradient(x, ctx); },
      totals_->queries, totals_->candidates, totals_->influences);
}

PointField::Counters PointField::batchCounters() const {
  return {totals_->queries.load(), totals_->candidates.load(), totals_->influences.load()};
}

}  // namespace pbvo
