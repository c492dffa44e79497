#include "pbvo/point_set.hpp"

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <utility>

#include "core/huge_pages.hpp"
#include "pbvo/error.hpp"
#include "pbvo/format.hpp"

namespace pbvo {

namespace {

constexpr std::size_t kGrain = std::size_t{1} << 14;

[[noreturn]] void fail(const std::string& source, std::size_t i, const std::string& what) {
  throw Error(FileLoc{source}, "point " + std::to_string(i) + ": " + what);
}

/// The smallest i in [0, n) with bad(i), or n: validation runs in parallel, the message names the
/// same point a sequential scan would.
template <class Bad>
std::size_t firstBad(std::size_t n, const Bad& bad) {
  std::atomic<std::size_t> first{n};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      if (r.begin() >= first.load()) return;
                      for (std::size_t i = r.begin(); i != r.end(); ++i)
                        if (bad(i)) {
                          std::size_t seen = first.load();
                          while (i < seen && !first.compare_exchange_weak(seen, i)) {
                          }
                          return;
                        }
                    });
  return first.load();
}

std::string describe(const Vec3d& p) {
  return "(" + formatDouble(p.x) + ", " + formatDouble(p.y) + ", " + formatDouble(p.z) + ")";
}

void validate(const PointArrays& a, const std::string& source) {
  const FileLoc where{source};
  const std::size_t n = a.positions.size();
  if (n == 0) throw Error(where, "the point set is empty");
  if (n >= std::numeric_limits<std::uint32_t>::max())
    throw Error(where, std::to_string(n) + " points exceed the limit of 2^32 - 2");
  if (a.radii.size() != n || a.values.size() != n || (!a.colors.empty() && a.colors.size() != n))
    throw Error(where, "attribute arrays differ in length");
  const auto goodColor = [](const Rgb& c) {
    return c.r >= 0.0f && c.r <= 1.0f && c.g >= 0.0f && c.g <= 1.0f && c.b >= 0.0f && c.b <= 1.0f;
  };
  const std::size_t i = firstBad(n, [&](std::size_t k) {
    return !isFinite(a.positions[k]) || !(std::isfinite(a.radii[k]) && a.radii[k] > 0) ||
           !std::isfinite(a.values[k]) || (!a.colors.empty() && !goodColor(a.colors[k]));
  });
  if (i == n) return;
  if (!isFinite(a.positions[i])) fail(source, i, "non-finite coordinate " + describe(a.positions[i]));
  if (!(std::isfinite(a.radii[i]) && a.radii[i] > 0))
    fail(source, i, "radius of influence must be finite and > 0, got " + formatDouble(a.radii[i]));
  if (!std::isfinite(a.values[i])) fail(source, i, "non-finite value " + formatDouble(a.values[i]));
  for (const float ch : {a.colors[i].r, a.colors[i].g, a.colors[i].b})
    if (!(ch >= 0.0f && ch <= 1.0f))
      fail(source, i, "colour component " + formatDouble(ch) + " outside [0, 1]");
}

/// Spreads the low 21 bits of x to every third bit.
std::uint64_t spread21(std::uint64_t x) {
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

Box3d bounds(const std::vector<Vec3d>& p) {
  tbb::combinable<Box3d> local;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, p.size(), kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      Box3d& b = local.local();
                      for (std::size_t i = r.begin(); i != r.end(); ++i)
                        b.expand(p[i]);
                    });
  Box3d box;
  local.combine_each([&](const Box3d& b) {
    if (!b.empty()) {
      box.expand(b.lo);
      box.expand(b.hi);
    }
  });
  return box;
}

/// The permutation that sorts the points along a Morton curve of 2^21 cells per axis over their
/// bounding cube; ties keep the input order, so the result depends on the input alone. A stable
/// counting sort on the top 3k bits (2^3k up to n / 8 buckets, at most 2^21: a surface fills few
/// of them, so they must be many) followed by a sort inside each bucket: O(n) passes plus small,
/// cache-resident sorts.
std::vector<std::uint32_t> mortonOrder(const std::vector<Vec3d>& p) {
  const std::size_t n = p.size();
  const Box3d box = bounds(p);
  const Vec3d e = box.extent();
  const double extent = std::max({e.x, e.y, e.z});
  constexpr double kCells = 0x1p21;
  // A coincident cloud (extent 0) or one whose extent overflows gets key 0 everywhere: the order
  // stays the input order, which positionError() then judges like any other.
  const double scale = extent > 0 && std::isfinite(kCells / extent) ? kCells / extent : 0.0;
  std::vector<std::uint64_t> keys;
  detail::resizeHuge(keys, n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        std::uint64_t key = 0;
                        for (int a = 0; a < 3; ++a) {
                          const double t = (p[i][a] - box.lo[a]) * scale;
                          const auto c = static_cast<std::uint64_t>(
                              t >= 0 ? std::min(t, kCells - 1) : 0.0);
                          key |= spread21(c) << a;
                        }
                        keys[i] = key;
                      }
                    });
  int k = 0;
  while (k < 7 && (std::size_t{1} << (3 * (k + 1))) * 8 <= n)
    ++k;
  const unsigned drop = 63 - 3 * static_cast<unsigned>(k);
  std::vector<std::uint32_t> start((std::size_t{1} << (3 * k)) + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    ++start[(keys[i] >> drop) + 1];
  for (std::size_t b = 1; b < start.size(); ++b)
    start[b] += start[b - 1];
  std::vector<std::uint32_t> order;
  detail::resizeHuge(order, n);
  {
    std::vector<std::uint32_t> cursor(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      order[cursor[keys[i] >> drop]++] = static_cast<std::uint32_t>(i);
  }
  using Entry = std::pair<std::uint64_t, std::uint32_t>;
  tbb::enumerable_thread_specific<std::vector<Entry>> scratch;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, start.size() - 1, 64),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      std::vector<Entry>& entries = scratch.local();
                      for (std::size_t b = r.begin(); b != r.end(); ++b) {
                        if (start[b + 1] - start[b] < 2) continue;
                        entries.clear();
                        for (std::uint32_t j = start[b]; j < start[b + 1]; ++j)
                          entries.emplace_back(keys[order[j]], order[j]);
                        std::sort(entries.begin(), entries.end());
                        for (std::uint32_t j = start[b]; j < start[b + 1]; ++j)
                          order[j] = entries[j - start[b]].second;
                      }
                    });
  return order;
}

/// The frame of a block with bounding box `box`: the quantum 2^(E-30), 2^E the smallest power of
/// two above the box's largest extent, and the box's centre rounded to a multiple of 2^E, so that
/// every offset is within 2^E, at most 2^30 quanta. A dyadic origin and quantum make p - o an
/// exact multiple of the quantum for float input coordinates (see the header). A single point
/// (extent 0) is its own origin: offset 0, exact.
std::pair<Vec3d, double> blockFrame(const Box3d& box) {
  const Vec3d e = box.extent();
  const double extent = std::max({e.x, e.y, e.z});
  if (!(extent > 0)) return {box.lo, 1.0};
  int exponent = 0;
  std::frexp(extent, &exponent);  // extent < 2^exponent
  const double unit = std::ldexp(1.0, exponent);
  const Vec3d centre = box.lo + e * 0.5;
  return {{std::nearbyint(centre.x / unit) * unit, std::nearbyint(centre.y / unit) * unit,
           std::nearbyint(centre.z / unit) * unit},
          std::ldexp(1.0, exponent - 30)};
}

/// Sets `block`'s frame (from the block's bounding box) and the offsets of its points; returns
/// their largest error relative to the radius (infinite when a value does not fit).
double frameBlock(std::span<const Vec3d> positions, std::span<const float> radii,
                  const Box3d& box, detail::PointBlock& block, detail::PointOffset* offsets) {
  const std::pair<Vec3d, double> frame = blockFrame(box);
  const Vec3d& o = frame.first;
  const double quantum = frame.second;
  block = detail::PointBlock{o, quantum, 0};
  double worst = 0;
  for (std::size_t j = 0; j < positions.size(); ++j) {
    const Vec3d& p = positions[j];
    bool ok = true;
    // Beyond 2^30 quanta only when the frame overflowed: then the block is kept exactly.
    const auto quantise = [&](double x, double origin) {
      const double k = std::nearbyint((x - origin) / quantum);
      ok = ok && std::abs(k) <= 0x1p30;
      return ok ? static_cast<std::int32_t>(k) : 0;
    };
    const detail::PointOffset k{quantise(p.x, o.x), quantise(p.y, o.y), quantise(p.z, o.z)};
    offsets[j] = k;
    const Vec3d stored{o.x + k.x * quantum, o.y + k.y * quantum, o.z + k.z * quantum};
    const double e = std::sqrt(distance2(stored, p)) / radii[j];
    if (!ok || !(e <= worst || e > worst)) return std::numeric_limits<double>::infinity();
    worst = std::max(worst, e);
  }
  return worst;
}

template <class T>
std::vector<T> gather(std::vector<T>& from, const std::vector<std::uint32_t>& order) {
  std::vector<T> to;
  detail::resizeHuge(to, order.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, order.size(), kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t j = r.begin(); j != r.end(); ++j)
                        to[j] = from[order[j]];
                    });
  std::vector<T>().swap(from);
  return to;
}

}  // namespace

PointSet::PointSet(PointArrays arrays, std::string source) : source_(std::move(source)) {
  validate(arrays, source_);
  store(arrays);
}

PointSet::PointSet(std::vector<Vec3d> positions, std::vector<double> radii,
                   std::vector<double> values, std::vector<Rgb> colors, std::string source)
    : source_(std::move(source)) {
  const std::size_t n = std::min(radii.size(), values.size());
  // Radii and values must survive the float storage: a radius below float's normal range would
  // lose its relative precision (or become 0), a value beyond it would become infinite.
  constexpr double kMin = std::numeric_limits<float>::min(), kMax = std::numeric_limits<float>::max();
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isfinite(radii[i]) && radii[i] > 0 && !(radii[i] >= kMin && radii[i] <= kMax))
      fail(source_, i,
           "radius of influence " + formatDouble(radii[i]) + " outside the stored float range [" +
               formatDouble(kMin) + ", " + formatDouble(kMax) + "]");
    if (std::isfinite(values[i]) && !(std::abs(values[i]) <= kMax))
      fail(source_, i,
           "value " + formatDouble(values[i]) + " outside the stored float range +-" +
               formatDouble(kMax));
  }
  PointArrays a;
  a.positions = std::move(positions);
  a.radii.assign(radii.begin(), radii.end());
  std::vector<double>().swap(radii);
  a.values.assign(values.begin(), values.end());
  std::vector<double>().swap(values);
  a.colors = std::move(colors);
  validate(a, source_);
  store(a);
}

void PointSet::store(PointArrays& a) {
  const std::size_t n = a.positions.size();
  inputIndex_ = mortonOrder(a.positions);
  const std::vector<std::uint32_t>& order = inputIndex_;
  detail::resizeHuge(offsets_, n);
  const std::size_t blocks = (n + kBlockPoints - 1) / kBlockPoints;
  blocks_.assign(blocks, Block{});
  // Each block's frame and offsets; a block whose worst error exceeds the tolerance is marked
  // (quantum 0) and filled with exact positions below.
  tbb::combinable<double> worst([] { return 0.0; });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 256),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      double& w = worst.local();
                      for (std::size_t b = r.begin(); b != r.end(); ++b) {
                        const std::size_t lo = b * kBlockPoints;
                        const std::size_t hi = std::min(n, lo + kBlockPoints);
                        // One random read per point (the input is in file order), then all
                        // work on the block's copy.
                        std::array<Vec3d, kBlockPoints> p;
                        std::array<float, kBlockPoints> radius;
                        Box3d box;
                        for (std::size_t j = lo; j < hi; ++j) {
                          p[j - lo] = a.positions[order[j]];
                          radius[j - lo] = a.radii[order[j]];
                          box.expand(p[j - lo]);
                        }
                        const double e = frameBlock(std::span(p.data(), hi - lo),
                                                    std::span(radius.data(), hi - lo), box,
                                                    blocks_[b], offsets_.data() + lo);
                        if (e <= kPositionTolerance)
                          w = std::max(w, e);
                        else
                          blocks_[b].quantum = 0;
                      }
                    });
  positionError_ = worst.combine([](double x, double y) { return std::max(x, y); });
  for (std::size_t b = 0; b < blocks; ++b) {
    if (blocks_[b].quantum != 0) continue;
    blocks_[b].exact = static_cast<std::uint32_t>(exact_.size());
    for (std::size_t j = b * kBlockPoints; j < std::min(n, (b + 1) * kBlockPoints); ++j) {
      exact_.push_back(a.positions[order[j]]);
      offsets_[j] = Offset{};
    }
  }
  std::vector<Vec3d>().swap(a.positions);
  radii_ = gather(a.radii, order);
  values_ = gather(a.values, order);
  if (!a.colors.empty()) colors_ = gather(a.colors, order);

  struct Range {
    Box3d domain;
    double minR = std::numeric_limits<double>::infinity(), maxR = 0;
  };
  tbb::combinable<Range> local;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      Range& g = local.local();
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        const Vec3d p = position(i);
                        const double rad = radii_[i];
                        g.minR = std::min(g.minR, rad);
                        g.maxR = std::max(g.maxR, rad);
                        g.domain.expand(p - Vec3d{rad, rad, rad});
                        g.domain.expand(p + Vec3d{rad, rad, rad});
                      }
                    });
  minRadius_ = std::numeric_limits<double>::infinity();
  local.combine_each([&](const Range& g) {
    minRadius_ = std::min(minRadius_, g.minR);
    maxRadius_ = std::max(maxRadius_, g.maxR);
    if (!g.domain.empty()) {
      domain_.expand(g.domain.lo);
      domain_.expand(g.domain.hi);
    }
  });
  if (!isFinite(domain_.lo) || !isFinite(domain_.hi))
    throw Error(FileLoc{source_}, "the data domain [min(p - r), max(p + r)] overflows");
}

std::vector<Vec3d> PointSet::copyPositions() const {
  std::vector<Vec3d> out;
  detail::resizeHuge(out, size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, size(), kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i)
                        out[i] = position(i);
                    });
  return out;
}

std::size_t PointSet::blockPositions(std::size_t b, Vec3d* out) const {
  const std::size_t lo = b * kBlockPoints, count = std::min(kBlockPoints, size() - lo);
  const Block& k = blocks_[b];
  if (k.quantum == 0) {
    std::copy_n(exact_.data() + k.exact, count, out);
    return count;
  }
  const Offset* o = offsets_.data() + lo;
  for (std::size_t j = 0; j < count; ++j)  // position()'s arithmetic, block by block
    out[j] = {k.origin.x + o[j].x * k.quantum, k.origin.y + o[j].y * k.quantum,
              k.origin.z + o[j].z * k.quantum};
  return count;
}

std::size_t PointSet::memoryBytes() const {
  return blocks_.capacity() * sizeof(Block) + offsets_.capacity() * sizeof(Offset) +
         exact_.capacity() * sizeof(Vec3d) +
         radii_.capacity() * sizeof(float) + values_.capacity() * sizeof(float) +
         colors_.capacity() * sizeof(Rgb) + inputIndex_.capacity() * sizeof(std::uint32_t);
}

}  // namespace pbvo
