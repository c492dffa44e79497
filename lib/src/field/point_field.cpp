#include "pbvo/field/point_field.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <numeric>
#include <cstring>

#include "field/lanes.hpp"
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
}

PointField::Sample PointField::sample(const Vec3d& q, QueryContext& ctx, bool gradient,
                                      bool color) const {
  index_->query(q, ctx);
  return sampleInfluences(q, ctx.result, gradient, color);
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
      sums.add(ps, i, u[j], s, q, positions.empty() ? ps.position(i) : positions[n], gradient, c);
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

}  // namespace

void RunSums::reset(std::size_t n) {
  const std::size_t m = n + kRunPadding;
  for (auto* v : {&w, &wv, &gwx, &gwy, &gwz, &gvx, &gvy, &gvz, &cr, &cg, &cb})
    v->assign(m, 0.0);
  const BlendSums empty;
  vmin.assign(m, empty.vmin);
  vmax.assign(m, empty.vmax);
  influences.assign(m, 0);
}

PointSums RunSums::at(std::size_t j) const {
  PointSums p;
  p.sums = {w[j], wv[j], vmin[j], vmax[j]};
  p.grads = {{gwx[j], gwy[j], gwz[j]}, {gvx[j], gvy[j], gvz[j]}};
  p.color = {cr[j], cg[j], cb[j]};
  p.influences = influences[j];
  return p;
}

namespace {

using lanes::V4;
using lanes::V4i;

PBVO_LANES_INLINE V4 load4(const double* p) {
  V4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
PBVO_LANES_INLINE void store4(double* p, V4 v) {
  std::memcpy(p, &v, sizeof v);
}
// Lanes l < 4 with flags[l] set.
PBVO_LANES_INLINE V4i mask4(const unsigned char* flags) {
  return V4i{flags[0] ? -1 : 0, flags[1] ? -1 : 0, flags[2] ? -1 : 0, flags[3] ? -1 : 0};
}

// A ball's chord samples [first, end) of the run: u = √d² / r where it holds the sample (inside,
// by d² < r², on the ray), else 2 (no weight), four lanes at a time; counts the tests.
PBVO_LANES_INLINE void chordDistances(const detail::RaySweep::Ball& b, const RunPositions& run,
                                      std::uint32_t first, std::uint32_t end, double* u,
                                      unsigned char* inside, std::span<std::uint32_t> tested) {
  const double rr = b.r * b.r;
  for (std::uint32_t j = first; j < end; j += 4) {
    // The shared predicate (InfluenceIndex::testDistance2, distance2's operation order).
    const V4 dx = load4(&run.x[j]) - b.p.x, dy = load4(&run.y[j]) - b.p.y,
             dz = load4(&run.z[j]) - b.p.z;
    const V4 d2 = dx * dx + dy * dy + dz * dz;
    V4 root;
    for (int l = 0; l < 4; ++l)
      root[l] = std::sqrt(d2[l]);
    const V4 q = root / b.r;
    for (std::uint32_t l = 0; l < 4; ++l) {
      const bool tests = j + l < end && run.onRay[j + l];
      tested[j + l] += tests;
      inside[j - first + l] = tests && d2[l] < rr;
      u[j - first + l] = inside[j - first + l] ? q[l] : 2.0;
    }
  }
}

// Adds a ball's kernel samples k to the sums of its chord samples [first, end), four at a time,
// each lane by PointSums::add's operations (masked where the ball does not hold the sample).
PBVO_LANES_INLINE void addChord(const detail::RaySweep::Ball& b, const Rgb* rgb,
                                const RunPositions& run, std::uint32_t first, std::uint32_t end,
                                const double* u, const unsigned char* inside,
                                const KernelSample* k, bool gradient, RunSums& s) {
  const double inverse = 1.0 / b.r;
  const Rgbd c = rgb ? Rgbd::from(*rgb) : Rgbd{};
  for (std::uint32_t j = first; j < end; j += 4) {
    const std::uint32_t o = j - first;
    const V4i in = mask4(inside + o);
    const V4 value{k[o].value, k[o + 1].value, k[o + 2].value, k[o + 3].value};
    // BlendSums::add: weights > 0 only.
    const V4i positive = in & (value > 0.0);
    const V4 vmin = load4(&s.vmin[j]), vmax = load4(&s.vmax[j]);
    store4(&s.w[j], positive ? load4(&s.w[j]) + value : load4(&s.w[j]));
    store4(&s.wv[j], positive ? load4(&s.wv[j]) + value * b.v : load4(&s.wv[j]));
    store4(&s.vmin[j], (positive & (lanes::splat<V4>(b.v) < vmin)) ? lanes::splat<V4>(b.v) : vmin);
    store4(&s.vmax[j], (positive & (vmax < lanes::splat<V4>(b.v))) ? lanes::splat<V4>(b.v) : vmax);
    if (rgb) {
      store4(&s.cr[j], in ? load4(&s.cr[j]) + c.r * value : load4(&s.cr[j]));
      store4(&s.cg[j], in ? load4(&s.cg[j]) + c.g * value : load4(&s.cg[j]));
      store4(&s.cb[j], in ? load4(&s.cb[j]) + c.b * value : load4(&s.cb[j]));
    }
    if (gradient) {
      const V4 uu = load4(u + o);
      const V4 derivative{k[o].derivative, k[o + 1].derivative, k[o + 2].derivative,
                          k[o + 3].derivative};
      const V4i g = in & (uu > 0.0) & (derivative != 0.0);
      const V4 factor = derivative / (uu * b.r);
      const V4 ex = (load4(&run.x[j]) - b.p.x) * inverse, ey = (load4(&run.y[j]) - b.p.y) * inverse,
               ez = (load4(&run.z[j]) - b.p.z) * inverse;
      const V4 gx = ex * factor, gy = ey * factor, gz = ez * factor;
      store4(&s.gwx[j], g ? load4(&s.gwx[j]) + gx : load4(&s.gwx[j]));
      store4(&s.gwy[j], g ? load4(&s.gwy[j]) + gy : load4(&s.gwy[j]));
      store4(&s.gwz[j], g ? load4(&s.gwz[j]) + gz : load4(&s.gwz[j]));
      store4(&s.gvx[j], g ? load4(&s.gvx[j]) + gx * b.v : load4(&s.gvx[j]));
      store4(&s.gvy[j], g ? load4(&s.gvy[j]) + gy * b.v : load4(&s.gvy[j]));
      store4(&s.gvz[j], g ? load4(&s.gvz[j]) + gz * b.v : load4(&s.gvz[j]));
    }
  }
  for (std::uint32_t j = first; j < end; ++j)
    s.influences[j] += inside[j - first];
}

// The whole scatter, compiled for AVX2 beside the baseline (the same IEEE operations, so the
// same bits either way).
#if defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
ScatterCounts scatterRange(const Kernel& kernel, const PointSet& ps,
                           std::span<const detail::RaySweep::Ball> balls,
                           std::span<const std::pair<std::uint32_t, std::uint32_t>> chords,
                           const RunPositions& run,
                           std::size_t a, std::size_t b, bool gradient, bool color, RunSums& sums,
                           std::span<std::uint32_t> tested, ScatterScratch& scratch) {
  scratch.ranges.clear();
  std::uint32_t total = 0;
  for (std::size_t bi = 0; bi < balls.size(); ++bi) {
    const auto first = static_cast<std::uint32_t>(std::max<std::size_t>(chords[bi].first, a));
    const auto end = static_cast<std::uint32_t>(std::min<std::size_t>(chords[bi].second, b));
    if (first >= end) continue;
    scratch.ranges.push_back({static_cast<std::uint32_t>(bi), first, end, total});
    total += (end - first + 3) & ~3u;
  }
  if (scratch.u.size() < total) {
    scratch.u.resize(2 * total);
    scratch.inside.resize(2 * total);
    scratch.kernel.resize(2 * total);
  }
  ScatterCounts counts;
  const std::uint64_t testedBefore = std::accumulate(tested.begin() + a, tested.begin() + b, 0ull);
  for (const ScatterScratch::Range& r : scratch.ranges)
    chordDistances(balls[r.ball], run, r.first, r.end, &scratch.u[r.offset],
                   &scratch.inside[r.offset], tested);
  counts.tested = std::accumulate(tested.begin() + a, tested.begin() + b, 0ull) - testedBefore;
  forEachKernelSample(kernel, scratch.u.data(), total, gradient,
                      [&](std::size_t k, const KernelSample& s) { scratch.kernel[k] = s; });
  const bool c = color && ps.hasColors();
  for (const ScatterScratch::Range& r : scratch.ranges) {
    const detail::RaySweep::Ball& ball = balls[r.ball];
    addChord(ball, c ? &ps.color(ball.id) : nullptr, run, r.first, r.end, &scratch.u[r.offset],
             &scratch.inside[r.offset], &scratch.kernel[r.offset], gradient, sums);
    for (std::uint32_t j = r.offset; j < r.offset + (r.end - r.first); ++j)
      counts.influences += scratch.inside[j];
  }
  return counts;
}

}  // namespace

ScatterCounts scatterBalls(const PointField& field, std::span<const detail::RaySweep::Ball> balls,
                           std::span<const std::pair<std::uint32_t, std::uint32_t>> chords,
                           const RunPositions& run, std::size_t a, std::size_t b, bool gradient,
                           bool color, RunSums& sums, std::span<std::uint32_t> tested,
                           ScatterScratch& scratch) {
  const std::size_t n = run.t.size();
  if (n > kMaxRunSamples || a > b || b > n || tested.size() < n + kRunPadding ||
      run.x.size() < n + kRunPadding || run.y.size() < n + kRunPadding ||
      run.z.size() < n + kRunPadding || run.onRay.size() < n + kRunPadding ||
      sums.w.size() < n + kRunPadding || chords.size() != balls.size())
    throw Error("scatterBalls: samples [" + std::to_string(a) + ", " + std::to_string(b) +
                ") of a run of " + std::to_string(n) + " (arrays padded by " +
                std::to_string(kRunPadding) + ")");
  return scatterRange(field.kernel(), field.index().points(), balls, chords, run, a, b, gradient,
                      color, sums, tested, scratch);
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
