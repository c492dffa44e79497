#include "pbvo/field/point_field.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>

#include "field/point_sums.hpp"
#include "pbvo/core/error.hpp"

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
  if (!blend_.isSph()) return;
  const SphConstants* sph = kernel_.sph();
  if (!sph) {
    std::string accepted;
    for (const KernelRow& row : kernels())
      if (row.sph) accepted += (accepted.empty() ? "" : ", ") + row.name;
    throw Error("blend " + std::string(blend_.name()) + " needs an SPH kernel with a 3D "
                "normalisation (" + accepted + "), not '" + kernel_.spec() + "'");
  }
  if (!index_->points().hasWeights())
    throw Error(FileLoc{index_->points().source()},
                "blend " + std::string(blend_.name()) +
                    " needs each particle's mass and density (the points were loaded without "
                    "them: Masses and Density datasets, or mass: and density: sources)");
  sigma_ = sph->sigma;
}

namespace {

// q moved into a periodic box by whole periods when it lies outside the closed box (inside, the
// stored images already make the sum periodic, and q is left as it is, bit for bit).
Vec3d intoPeriod(const Vec3d& q, const Box3d& box) {
  if (box.contains(q)) return q;
  Vec3d w = q;
  for (int k = 0; k < 3; ++k) {
    const double side = box.hi[k] - box.lo[k];
    if (w[k] < box.lo[k] || w[k] > box.hi[k]) {
      double r = std::fmod(w[k] - box.lo[k], side);
      if (r < 0) r += side;
      w[k] = std::min(box.lo[k] + r, box.hi[k]);
    }
  }
  return w;
}

}  // namespace

PointField::Sample PointField::sample(const Vec3d& q, QueryContext& ctx, bool gradient,
                                      bool color) const {
  const std::optional<Box3d>& period = index_->points().period();
  const Vec3d at = period ? intoPeriod(q, *period) : q;
  index_->query(at, ctx);
  return sampleInfluences(at, ctx.result, gradient, color);
}

PointField::Sample PointField::sampleInfluences(const Vec3d& q,
                                                std::span<const Influence> influences,
                                                bool gradient, bool color,
                                                std::span<const Vec3d> positions) const {
  const PointSet& ps = index_->points();
  const bool c = color && ps.hasColors();
  constexpr std::size_t kChunk = 64;
  double u[kChunk];
  PointSums sums;
  for (std::size_t start = 0; start < influences.size(); start += kChunk) {
    const std::size_t m = std::min(kChunk, influences.size() - start);
    for (std::size_t j = 0; j < m; ++j)
      u[j] = influences[start + j].u;
    forEachKernelSample(kernel_, u, m, gradient, [&](std::size_t j, const KernelSample& s) {
      const std::size_t n = start + j;
      const std::uint32_t i = influences[n].index;
      sums.add(ps, i, u[j], weighted(s, i), q, positions.empty() ? ps.position(i) : positions[n],
               gradient, c);
    });
  }
  return sums.finish(blend_, gradient, c);
}

namespace {

// The first of the ascending t[0..n) at or after te: from the lattice's even spacing, then
// checked against t itself (so the spacing is only a hint).
std::size_t firstAtOrAfter(std::span<const double> t, double te) {
  const std::size_t n = t.size();
  const double step = n > 1 ? (t[n - 1] - t[0]) / static_cast<double>(n - 1) : 1.0;
  const double guess = (te - t[0]) / step;
  std::size_t j = guess > 0 ? static_cast<std::size_t>(std::min<double>(std::ceil(guess), n)) : 0;
  while (j > 0 && t[j - 1] >= te)
    --j;
  while (j < n && t[j] < te)
    ++j;
  return j;
}

// u[k] = √d2[k] / r[k] for k < n, n a multiple of 4: four lanes at a time where AVX2 is
// (correctly rounded either way, so the bits of the scalar expression).
#if defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
void unitDistances(const double* __restrict d2, const double* __restrict r, double* __restrict u,
                   std::size_t n) {
  for (std::size_t k = 0; k < n; k += 4)
    for (std::size_t l = 0; l < 4; ++l)
      u[k + l] = std::sqrt(d2[k + l]) / r[k + l];
}

}  // namespace

std::uint64_t scatterBalls(const PointField& field, std::span<const detail::RaySweep::Ball> balls,
                           std::span<const std::pair<std::uint32_t, std::uint32_t>> chords,
                           std::size_t a, const RunPositions& run, bool gradient, bool color,
                           std::span<PointSums> sums, std::span<std::uint32_t> tested,
                           ScatterScratch& scratch) {
  const std::size_t n = run.t.size();
  if (n > kMaxRunSamples || sums.size() < n || tested.size() < n || chords.size() != balls.size())
    throw Error("scatterBalls: a run of " + std::to_string(n) + " samples");
  const PointSet& ps = field.index().points();
  const bool c = color && ps.hasColors();
  // The ball-sample pairs inside the balls, ball by ball (so in index order for each sample).
  std::size_t m = 0;
  const auto grow = [&scratch](std::size_t size) {
    for (auto* v : {&scratch.d2, &scratch.r, &scratch.u})
      v->resize(size);
    scratch.sample.resize(size);
    scratch.ball.resize(size);
  };
  for (std::size_t bi = 0; bi < balls.size() && n > 0; ++bi) {
    const detail::RaySweep::Ball& b = balls[bi];
    const double rr = b.r * b.r;
    if (scratch.d2.size() < m + n + 4) grow(2 * (m + n + 4));
    const std::size_t first = std::max<std::size_t>(chords[bi].first, a),
                      end = std::min<std::size_t>(chords[bi].second, a + n);
    for (std::size_t j = first - a; first < end && j < end - a; ++j) {
      if (!run.onRay[j]) continue;
      ++tested[j];
      // The shared predicate (InfluenceIndex::testDistance2), bit for bit.
      const double d2 = distance2(run.q[j], b.p);
      if (!(d2 < rr)) continue;
      scratch.d2[m] = d2;
      scratch.r[m] = b.r;
      scratch.sample[m] = static_cast<std::uint32_t>(j);
      scratch.ball[m++] = static_cast<std::uint32_t>(bi);
    }
  }
  if (m == 0) return 0;
  const std::size_t padded = (m + 3) & ~std::size_t{3};
  for (std::size_t k = m; k < padded; ++k)
    scratch.d2[k] = 0.0, scratch.r[k] = 1.0;
  unitDistances(scratch.d2.data(), scratch.r.data(), scratch.u.data(), padded);
  if (scratch.kernel.size() < m) scratch.kernel.resize(2 * m);
  forEachKernelSample(field.kernel(), scratch.u.data(), m, gradient,
                      [&](std::size_t k, const KernelSample& s) { scratch.kernel[k] = s; });
  for (std::size_t k = 0; k < m;) {
    const detail::RaySweep::Ball& b = balls[scratch.ball[k]];
    const double inverse = 1.0 / b.r;
    const Rgb* rgb = c ? &ps.color(b.id) : nullptr;
    for (const std::uint32_t bi = scratch.ball[k]; k < m && scratch.ball[k] == bi; ++k) {
      const std::uint32_t j = scratch.sample[k];
      sums[j].add(b.v, b.r, inverse, rgb, scratch.u[k], field.weighted(scratch.kernel[k], b.id),
                  run.q[j], b.p, gradient);
    }
  }
  return m;
}

void chordSamples(std::span<const detail::RaySweep::Ball> balls, std::span<const double> t,
                  std::vector<std::pair<std::uint32_t, std::uint32_t>>& chords) {
  chords.resize(balls.size());
  for (std::size_t i = 0; i < balls.size(); ++i) {
    std::size_t end = firstAtOrAfter(t, balls[i].te);
    const auto first = static_cast<std::uint32_t>(end);
    while (end < t.size() && t[end] <= balls[i].tx)
      ++end;
    chords[i] = {first, static_cast<std::uint32_t>(end)};
  }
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

void PointField::samples(std::span<const Vec3d> q, std::span<Sample> out, bool gradient,
                         bool color) const {
  parallelEvaluate(
      q, out, [&](const Vec3d& x, QueryContext& ctx) { return sample(x, ctx, gradient, color); },
      totals_->queries, totals_->candidates, totals_->influences);
}

PointField::Counters PointField::batchCounters() const {
  return {totals_->queries.load(), totals_->candidates.load(), totals_->influences.load()};
}

std::shared_ptr<const VolumeData> rasterize(const PointField& field, double voxel,
                                            std::uint64_t maxVoxels) {
  if (!(std::isfinite(voxel) && voxel > 0))
    throw Error("raster: the voxel size must be finite and > 0");
  const Box3d& d = field.index().points().domain();
  std::array<std::int64_t, 3> n{};
  long double total = 1;
  for (int a = 0; a < 3; ++a) {
    n[a] = static_cast<std::int64_t>(std::ceil((d.hi[a] - d.lo[a]) / voxel)) + 1;
    total *= static_cast<long double>(n[a]);
  }
  if (total > static_cast<long double>(maxVoxels))
    throw Error("raster: voxel " + std::to_string(voxel) + " gives " +
                std::to_string(static_cast<double>(total)) + " vertices, more than the limit of " +
                std::to_string(maxVoxels));
  std::vector<float> values(static_cast<std::size_t>(total));
  tbb::enumerable_thread_specific<QueryContext> contexts;
  tbb::parallel_for(std::int64_t{0}, n[2], [&](std::int64_t k) {
    QueryContext& ctx = contexts.local();
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t i = 0; i < n[0]; ++i) {
        const Vec3d p{d.lo.x + static_cast<double>(i) * voxel,
                      d.lo.y + static_cast<double>(j) * voxel,
                      d.lo.z + static_cast<double>(k) * voxel};
        values[static_cast<std::size_t>(i + n[0] * (j + n[1] * k))] =
            static_cast<float>(field.value(p, ctx));
      }
  });
  return VolumeData::fromDense(n, values, {voxel, voxel, voxel},
                               field.index().points().source() + " (raster)");
}

}  // namespace pbvo
