#include "pbvo/points/point_set.hpp"

#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <span>
#include <type_traits>
#include <utility>

#include "core/huge_pages.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "points/point_source.hpp"

namespace pbvo {

namespace {

constexpr std::size_t kGrain = std::size_t{1} << 14;

[[noreturn]] void fail(const std::string& source, std::size_t i, const std::string& what) {
  throw Error(FileLoc{source}, "point " + std::to_string(i) + ": " + what);
}

std::string describe(const Vec3d& p) {
  return "(" + formatDouble(p.x) + ", " + formatDouble(p.y) + ", " + formatDouble(p.z) + ")";
}

void checkSizes(const PointArrays& a, const std::string& source) {
  const FileLoc where{source};
  const std::size_t n = a.positions.size();
  if (a.radii.size() != n || a.values.size() != n || (!a.colors.empty() && a.colors.size() != n))
    throw Error(where, "attribute arrays differ in length");
}

/// The arrays of a PointArrays in slices.
class ArraySource final : public detail::PointSource {
 public:
  explicit ArraySource(const PointArrays& a) : a_(a) {}
  std::size_t size() const override { return a_.positions.size(); }
  bool hasColors() const override { return !a_.colors.empty(); }
  void forEachChunk(const std::function<void(const detail::PointChunk&)>& consume) const override {
    const std::size_t n = size(), chunks = (n + detail::kChunkPoints - 1) / detail::kChunkPoints;
    detail::forEachChunkInOrder(chunks, [&](std::size_t c) {
      const std::size_t first = c * detail::kChunkPoints;
      consume(detail::PointChunk{first, std::min(detail::kChunkPoints, n - first),
                                 a_.positions.data() + first, a_.radii.data() + first,
                                 a_.values.data() + first,
                                 hasColors() ? a_.colors.data() + first : nullptr});
    });
  }

 private:
  const PointArrays& a_;
};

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

/// The Morton key of 2^21 cells per axis over the cloud's bounding cube. A coincident cloud
/// (extent 0) or one whose extent overflows gets key 0 everywhere: the order stays the input order,
/// which positionError() then judges like any other.
class MortonKey {
 public:
  explicit MortonKey(const Box3d& box) : lo_(box.lo) {
    const Vec3d e = box.extent();
    const double extent = std::max({e.x, e.y, e.z});
    scale_ = extent > 0 && std::isfinite(kCells / extent) ? kCells / extent : 0.0;
  }
  std::uint64_t operator()(const Vec3d& p) const {
    std::uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const double t = (p[a] - lo_[a]) * scale_;
      const auto c = static_cast<std::uint64_t>(t >= 0 ? std::min(t, kCells - 1) : 0.0);
      key |= spread21(c) << a;
    }
    return key;
  }

 private:
  static constexpr double kCells = 0x1p21;
  Vec3d lo_;
  double scale_ = 0;
};

/// The number k of coarse Morton levels, the top 3k bits of the key: 2^3k buckets, at most n / 8
/// and 2^15, so that the scatter writes to few enough places to stay in cache and TLB and a
/// bucket (n / 2^15 points on average, a few hundred KB at 10^8) sorts in cache.
unsigned coarseLevels(std::size_t n) {
  unsigned k = 0;
  while (k < 5 && (std::size_t{1} << (3 * (k + 1))) * 8 <= n)
    ++k;
  return k;
}

/// A point of a bucket being sorted: its Morton key, input index and place in the bucket.
struct SortEntry {
  std::uint64_t key;
  std::uint32_t index, at;
};

/// Sorts by (key, index), the keys differing in their low `keyBits` bits only: an LSD radix sort
/// of 8-bit digits (skipping digits all entries share), stable, then runs of equal keys by index.
/// In cache, several times faster than std::sort's comparisons on a bucket of 10^4 entries.
void sortByKeyThenIndex(std::vector<SortEntry>& e, std::vector<SortEntry>& spare,
                        unsigned keyBits) {
  const std::size_t n = e.size();
  const auto byKeyThenIndex = [](const SortEntry& a, const SortEntry& b) {
    return a.key != b.key ? a.key < b.key : a.index < b.index;
  };
  if (n <= 64) {
    std::sort(e.begin(), e.end(), byKeyThenIndex);
    return;
  }
  const unsigned digits = (keyBits + 7) / 8;
  std::array<std::array<std::uint32_t, 256>, 8> count{};
  for (const SortEntry& x : e)
    for (unsigned d = 0; d < digits; ++d)
      ++count[d][(x.key >> (8 * d)) & 0xff];
  spare.resize(n);
  for (unsigned d = 0; d < digits; ++d) {
    std::array<std::uint32_t, 256>& c = count[d];
    if (c[(e[0].key >> (8 * d)) & 0xff] == n) continue;  // one digit value: nothing moves
    std::uint32_t sum = 0;
    for (std::uint32_t& k : c)
      sum += std::exchange(k, sum);
    for (const SortEntry& x : e)
      spare[c[(x.key >> (8 * d)) & 0xff]++] = x;
    e.swap(spare);
  }
  for (std::size_t lo = 0; lo < n;) {
    std::size_t hi = lo + 1;
    while (hi < n && e[hi].key == e[lo].key)
      ++hi;
    if (hi - lo > 1) std::sort(e.begin() + lo, e.begin() + hi, byKeyThenIndex);
    lo = hi;
  }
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
double frameBlock(std::span<const Vec3d> positions, std::span<const float> radii, const Box3d& box,
                  detail::PointBlock& block, detail::PointOffset* offsets) {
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

}  // namespace

void detail::checkChunk(const detail::PointChunk& c, const std::string& source) {
  const auto goodColor = [](const Rgb& k) {
    return k.r >= 0.0f && k.r <= 1.0f && k.g >= 0.0f && k.g <= 1.0f && k.b >= 0.0f && k.b <= 1.0f;
  };
  for (std::size_t j = 0; j < c.count; ++j) {
    const std::size_t i = c.first + j;
    if (!isFinite(c.positions[j]))
      fail(source, i, "non-finite coordinate " + describe(c.positions[j]));
    if (!(std::isfinite(c.radii[j]) && c.radii[j] > 0))
      fail(source, i,
           "radius of influence must be finite and > 0, got " + formatDouble(c.radii[j]));
    if (!std::isfinite(c.values[j]))
      fail(source, i, "non-finite value " + formatDouble(c.values[j]));
    if (c.colors && !goodColor(c.colors[j]))
      for (const float ch : {c.colors[j].r, c.colors[j].g, c.colors[j].b})
        if (!(ch >= 0.0f && ch <= 1.0f))
          fail(source, i, "colour component " + formatDouble(ch) + " outside [0, 1]");
  }
}

PointSet::PointSet(PointArrays arrays, std::string source) : source_(std::move(source)) {
  checkSizes(arrays, source_);
  store(ArraySource(arrays));
}

void PointRecordLayout::pack(const Vec3d& p, float radius, float value, const Rgb& color,
                             unsigned char* out) const {
  if (floatPositions) {
    const float f[3] = {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
    std::memcpy(out, f, sizeof f);
    out += sizeof f;
  } else {
    std::memcpy(out, &p, sizeof p);
    out += sizeof p;
  }
  std::memcpy(out, &radius, 4);
  std::memcpy(out + 4, &value, 4);
  if (colors) std::memcpy(out + 8, &color, sizeof color);
}

void PointRecordLayout::unpack(const unsigned char* in, Vec3d& p, float& radius, float& value,
                               Rgb& color) const {
  if (floatPositions) {
    float f[3];
    std::memcpy(f, in, sizeof f);
    p = {f[0], f[1], f[2]};
    in += sizeof f;
  } else {
    std::memcpy(&p, in, sizeof p);
    in += sizeof p;
  }
  std::memcpy(&radius, in, 4);
  std::memcpy(&value, in + 4, 4);
  if (colors) std::memcpy(&color, in + 8, sizeof color);
}

namespace {

/// The chunks of n points decoded into per-thread arrays: decode(first, arrays) fills arrays sized
/// for the chunk starting at point `first`, then consume sees them.
template <class Decode>
void forEachDecodedChunk(std::size_t n, bool colors,
                         const std::function<void(const detail::PointChunk&)>& consume,
                         const Decode& decode) {
  tbb::enumerable_thread_specific<PointArrays> buffers;
  const std::size_t chunks = (n + detail::kChunkPoints - 1) / detail::kChunkPoints;
  detail::forEachChunkInOrder(chunks, [&](std::size_t c) {
    const std::size_t first = c * detail::kChunkPoints,
                      count = std::min(detail::kChunkPoints, n - first);
    PointArrays& a = buffers.local();
    a.positions.resize(count);
    a.radii.resize(count);
    a.values.resize(count);
    if (colors) a.colors.resize(count);
    decode(first, a);
    consume(detail::PointChunk{first, count, a.positions.data(), a.radii.data(), a.values.data(),
                               colors ? a.colors.data() : nullptr});
  });
}

/// Records decoded chunk by chunk into per-thread arrays.
class RecordSource final : public detail::PointSource {
 public:
  explicit RecordSource(const PointRecords& r) : r_(r) {}
  std::size_t size() const override { return r_.size(); }
  bool hasColors() const override { return r_.layout.colors; }
  void forEachChunk(const std::function<void(const detail::PointChunk&)>& consume) const override {
    const std::size_t bytes = r_.layout.bytes();
    forEachDecodedChunk(size(), hasColors(), consume, [&](std::size_t first, PointArrays& a) {
      Rgb unused;
      for (std::size_t j = 0; j < a.positions.size(); ++j)
        r_.layout.unpack(r_.bytes.data() + (first + j) * bytes, a.positions[j], a.radii[j],
                         a.values[j], hasColors() ? a.colors[j] : unused);
    });
  }

 private:
  const PointRecords& r_;
};

/// Strided attributes converted chunk by chunk into per-thread arrays.
class ViewSource final : public detail::PointSource {
 public:
  ViewSource(const PointViews& v, const std::string& source) : v_(v), source_(source) {}
  std::size_t size() const override { return v_.size; }
  bool hasColors() const override { return v_.colors.data != nullptr; }
  void forEachChunk(const std::function<void(const detail::PointChunk&)>& consume) const override {
    forEachDecodedChunk(size(), hasColors(), consume, [&](std::size_t first, PointArrays& a) {
      for (std::size_t j = 0; j < a.positions.size(); ++j) {
        const std::size_t i = first + j;
        a.positions[j] = {at(v_.positions, i, 0), at(v_.positions, i, 1), at(v_.positions, i, 2)};
        a.radii[j] = toFloat(at(v_.radii, i, 0), i, "radius of influence");
        a.values[j] = toFloat(at(v_.values, i, 0), i, "value");
        if (hasColors())
          a.colors[j] = {static_cast<float>(at(v_.colors, i, 0)),
                         static_cast<float>(at(v_.colors, i, 1)),
                         static_cast<float>(at(v_.colors, i, 2))};
      }
    });
  }

 private:
  static double at(const StridedAttribute& a, std::size_t i, int component) {
    if (!a.data) return a.constant;
    const auto* p = static_cast<const unsigned char*>(a.data) +
                    static_cast<std::ptrdiff_t>(i) * a.stride + component * a.componentStride;
    if (a.type == StridedAttribute::Type::Float32) {
      float f;
      std::memcpy(&f, p, sizeof f);
      return f;
    }
    double d;
    std::memcpy(&d, p, sizeof d);
    return d;
  }
  // A finite double outside float's normal range would become 0 or infinite in the store (the
  // non-finite and non-positive ones are left to the store's own checks, with their messages).
  float toFloat(double v, std::size_t i, const char* what) const {
    constexpr double kMin = std::numeric_limits<float>::min(),
                     kMax = std::numeric_limits<float>::max();
    if (std::isfinite(v) && v != 0 && !(std::abs(v) >= kMin && std::abs(v) <= kMax))
      fail(source_, i,
           std::string(what) + " " + formatDouble(v) + " outside the stored float range [" +
               formatDouble(kMin) + ", " + formatDouble(kMax) + "]");
    return static_cast<float>(v);
  }

  const PointViews& v_;
  const std::string& source_;
};

}  // namespace

PointSet::PointSet(const PointViews& views, std::string source) : source_(std::move(source)) {
  store(ViewSource(views, source_));
}

PointSet::PointSet(const PointRecords& records, std::string source, const PointSetFrame& frame)
    : source_(std::move(source)) {
  store(RecordSource(records), &frame);
}

PointSet::PointSet(PointArrays arrays, std::string source, const PointSetFrame& frame)
    : source_(std::move(source)) {
  checkSizes(arrays, source_);
  store(ArraySource(arrays), &frame);
}

PointSet::PointSet(const detail::PointSource& points, std::string source)
    : source_(std::move(source)) {
  store(points);
}

PointSet::PointSet(std::vector<Vec3d> positions, std::vector<double> radii,
                   std::vector<double> values, std::vector<Rgb> colors, std::string source)
    : source_(std::move(source)) {
  const std::size_t n = std::min(radii.size(), values.size());
  // Radii and values must survive the float storage: a radius below float's normal range would
  // lose its relative precision (or become 0), a value beyond it would become infinite.
  constexpr double kMin = std::numeric_limits<float>::min(),
                   kMax = std::numeric_limits<float>::max();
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
  checkSizes(a, source_);
  store(ArraySource(a));
}

// Construction reads the source three times, each pass in parallel chunks: (1) validation, the
// bounding box and whether every coordinate is a float; (2) how many points fall in each coarse
// Morton bucket; (3) each point into its bucket's range of one array of sort records. Each bucket
// is then sorted in cache by (Morton key, input index), so the order is the one a stable sort of
// the whole cloud would give, and the blocks are framed from the sorted records in one
// sequential pass. Only the records (24 bytes per point for float input, 36 for double, plus 12
// for colours) exist besides the source and the store: no key or permutation array of the whole
// cloud and no random reads of it, which at 10^8 points cost more than the rest together.
void PointSet::store(const detail::PointSource& points, const PointSetFrame* frame) {
  const FileLoc where{source_};
  const std::size_t n = points.size();
  if (n == 0) throw Error(where, "the point set is empty");
  if (n >= std::numeric_limits<std::uint32_t>::max())
    throw Error(where, std::to_string(n) + " points exceed the limit of 2^32 - 2");
  struct Scan {
    Box3d box;
    bool floats = true;
  };
  tbb::combinable<Scan> scans;
  points.forEachChunk([&](const detail::PointChunk& c) {
    checkChunk(c, source_);
    Scan& s = scans.local();
    for (std::size_t j = 0; j < c.count; ++j) {
      const Vec3d& p = c.positions[j];
      s.box.expand(p);
      s.floats = s.floats && static_cast<float>(p.x) == p.x && static_cast<float>(p.y) == p.y &&
                 static_cast<float>(p.z) == p.z;
    }
  });
  Box3d box;
  bool floats = true;
  scans.combine_each([&](const Scan& s) {
    floats = floats && s.floats;
    if (s.box.empty()) return;
    box.expand(s.box.lo);
    box.expand(s.box.hi);
  });
  if (frame) {
    if (!(frame->positions.contains(box.lo) && frame->positions.contains(box.hi)))
      throw Error(where, "the points lie outside the positions of the frame they belong to");
    box = frame->positions;
  }
  if (floats)
    storeSorted<float>(points, box);
  else
    storeSorted<double>(points, box);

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
  if (frame) {
    domain_ = frame->domain;
    minRadius_ = frame->minRadius;
  }
}

template <class Coordinate>
void PointSet::storeSorted(const detail::PointSource& points, const Box3d& box) {
  const std::size_t n = points.size();
  const MortonKey key(box);
  const unsigned levels = coarseLevels(n), drop = 63 - 3 * levels;  // keys have 63 bits
  const std::size_t buckets = std::size_t{1} << (3 * levels);
  using Counts = std::vector<std::uint32_t>;
  tbb::enumerable_thread_specific<Counts> counts([&] { return Counts(buckets, 0); });
  points.forEachChunk([&](const detail::PointChunk& c) {
    Counts& h = counts.local();
    for (std::size_t j = 0; j < c.count; ++j)
      ++h[key(c.positions[j]) >> drop];
  });
  std::vector<std::uint32_t> start(buckets + 1, 0);
  for (const Counts& h : counts)
    for (std::size_t b = 0; b < buckets; ++b)
      start[b + 1] += h[b];
  for (std::size_t b = 1; b <= buckets; ++b)
    start[b] += start[b - 1];

  // The points are sorted in the store's own arrays: a float position in the 12 bytes of its
  // offset until the block is framed (a double one in a transient array), so that construction
  // needs no memory beyond the store's.
  detail::resizeHuge(offsets_, n);
  detail::resizeHuge(radii_, n);
  detail::resizeHuge(values_, n);
  detail::resizeHuge(inputIndex_, n);
  if (points.hasColors()) detail::resizeHuge(colors_, n);
  using Position = std::array<Coordinate, 3>;
  static_assert(sizeof(Position) == sizeof(Offset) || std::is_same_v<Coordinate, double>);
  std::vector<Position> wide;
  if constexpr (std::is_same_v<Coordinate, double>) detail::resizeHuge(wide, n);
  Position* const positions = std::is_same_v<Coordinate, double>
                                  ? wide.data()
                                  : reinterpret_cast<Position*>(offsets_.data());
  const auto setPosition = [&](std::size_t at, const Position& p) {
    std::memcpy(positions + at, &p, sizeof(Position));
  };
  const auto getPosition = [&](std::size_t at) {
    Position p;
    std::memcpy(&p, positions + at, sizeof(Position));
    return Vec3d{p[0], p[1], p[2]};
  };

  // Each chunk reserves its share of every bucket it touches at once; the order inside a bucket
  // does not matter, the sort below restores the input order among equal keys.
  std::vector<std::atomic<std::uint32_t>> cursor(buckets);
  for (std::size_t b = 0; b < buckets; ++b)
    cursor[b].store(start[b], std::memory_order_relaxed);
  struct Scratch {
    std::vector<std::uint32_t> bucket, slot, touched;
  };
  tbb::enumerable_thread_specific<Scratch> scratch([&] {
    Scratch s;
    s.slot.assign(buckets, 0);
    return s;
  });
  points.forEachChunk([&](const detail::PointChunk& c) {
    Scratch& s = scratch.local();
    s.bucket.resize(c.count);
    s.touched.clear();
    for (std::size_t j = 0; j < c.count; ++j) {
      const auto b = static_cast<std::uint32_t>(key(c.positions[j]) >> drop);
      s.bucket[j] = b;
      if (s.slot[b]++ == 0) s.touched.push_back(b);
    }
    for (const std::uint32_t b : s.touched)
      s.slot[b] = cursor[b].fetch_add(s.slot[b], std::memory_order_relaxed);
    for (std::size_t j = 0; j < c.count; ++j) {
      const std::uint32_t at = s.slot[s.bucket[j]]++;
      const Vec3d& p = c.positions[j];
      setPosition(at, Position{static_cast<Coordinate>(p.x), static_cast<Coordinate>(p.y),
                               static_cast<Coordinate>(p.z)});
      radii_[at] = c.radii[j];
      values_[at] = c.values[j];
      inputIndex_[at] = static_cast<std::uint32_t>(c.first + j);
      if (c.colors) colors_[at] = c.colors[j];
    }
    for (const std::uint32_t b : s.touched)
      s.slot[b] = 0;
  });

  struct Bucket {
    std::vector<SortEntry> entries, spare;
    std::vector<Position> positions;
    std::vector<float> radii, values;
    std::vector<Rgb> colors;
  };
  // Applies the sorted entries' permutation to [lo, lo + count) of `data` through `copy`.
  const auto permute = [](auto* data, auto& copy, const std::vector<SortEntry>& entries) {
    copy.assign(data, data + entries.size());
    for (std::size_t j = 0; j < entries.size(); ++j)
      data[j] = copy[entries[j].at];
  };
  tbb::enumerable_thread_specific<Bucket> sorting;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, buckets, 16),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      Bucket& s = sorting.local();
                      for (std::size_t b = r.begin(); b != r.end(); ++b) {
                        const std::uint32_t lo = start[b], count = start[b + 1] - lo;
                        if (count < 2) continue;
                        s.entries.clear();
                        for (std::uint32_t j = 0; j < count; ++j)
                          s.entries.push_back({key(getPosition(lo + j)), inputIndex_[lo + j], j});
                        sortByKeyThenIndex(s.entries, s.spare, drop);
                        permute(positions + lo, s.positions, s.entries);
                        permute(radii_.data() + lo, s.radii, s.entries);
                        permute(values_.data() + lo, s.values, s.entries);
                        for (std::uint32_t j = 0; j < count; ++j)
                          inputIndex_[lo + j] = s.entries[j].index;
                        if (!colors_.empty()) permute(colors_.data() + lo, s.colors, s.entries);
                      }
                    });

  // Each block's frame and offsets; a block whose worst error exceeds the tolerance keeps its
  // positions exactly (quantum 0), collected per thread and appended in block order.
  const std::size_t blocks = (n + kBlockPoints - 1) / kBlockPoints;
  blocks_.assign(blocks, Block{});
  using ExactBlock = std::pair<std::size_t, std::vector<Vec3d>>;
  tbb::enumerable_thread_specific<std::vector<ExactBlock>> exactBlocks;
  tbb::combinable<double> worst([] { return 0.0; });
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, blocks, 256),
      [&](const tbb::blocked_range<std::size_t>& r) {
        double& w = worst.local();
        for (std::size_t b = r.begin(); b != r.end(); ++b) {
          const std::size_t lo = b * kBlockPoints;
          const std::size_t count = std::min(n, lo + kBlockPoints) - lo;
          std::array<Vec3d, kBlockPoints> p;
          Box3d blockBox;
          for (std::size_t j = 0; j < count; ++j) {
            p[j] = getPosition(lo + j);
            blockBox.expand(p[j]);
          }
          const double e =
              frameBlock(std::span(p.data(), count), std::span(radii_.data() + lo, count), blockBox,
                         blocks_[b], offsets_.data() + lo);
          if (e <= kPositionTolerance) {
            w = std::max(w, e);
            continue;
          }
          blocks_[b].quantum = 0;
          std::fill_n(offsets_.data() + lo, count, Offset{});
          exactBlocks.local().emplace_back(b, std::vector<Vec3d>(p.data(), p.data() + count));
        }
      });
  std::vector<Position>().swap(wide);
  positionError_ = worst.combine([](double x, double y) { return std::max(x, y); });
  std::vector<ExactBlock> exact;
  for (std::vector<ExactBlock>& e : exactBlocks)
    std::move(e.begin(), e.end(), std::back_inserter(exact));
  std::sort(exact.begin(), exact.end(),
            [](const ExactBlock& a, const ExactBlock& b) { return a.first < b.first; });
  for (const ExactBlock& e : exact) {
    blocks_[e.first].exact = static_cast<std::uint32_t>(exact_.size());
    exact_.insert(exact_.end(), e.second.begin(), e.second.end());
  }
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

std::size_t PointSet::blockPositions(std::size_t b, double* x, double* y, double* z) const {
  const std::size_t lo = b * kBlockPoints, count = std::min(kBlockPoints, size() - lo);
  const Block& k = blocks_[b];
  if (k.quantum == 0) {
    for (std::size_t j = 0; j < count; ++j) {
      const Vec3d& p = exact_[k.exact + j];
      x[j] = p.x;
      y[j] = p.y;
      z[j] = p.z;
    }
    return count;
  }
  // position()'s arithmetic, block by block. GCC does not vectorise it (stride-3 int32 loads), so
  // full blocks take SSE2 by hand: four points' twelve offsets in three loads, shuffled into
  // pairs per axis; exact int32 -> double conversion, then the same multiply and add per lane,
  // bit for bit the scalar result.
  const Offset* o = offsets_.data() + lo;
  const double ox = k.origin.x, oy = k.origin.y, oz = k.origin.z, quantum = k.quantum;
  std::size_t j = 0;
#ifdef __SSE2__
  if (count == kBlockPoints) {
    static_assert(sizeof(Offset) == 12 && kBlockPoints % 4 == 0);
    const __m128d q = _mm_set1_pd(quantum),
                  origin[3] = {_mm_set1_pd(ox), _mm_set1_pd(oy), _mm_set1_pd(oz)};
    double* out[3] = {x, y, z};
    const auto store = [&](int axis, std::size_t at, __m128i pair) {
      _mm_storeu_pd(out[axis] + at, _mm_add_pd(origin[axis], _mm_mul_pd(_mm_cvtepi32_pd(pair), q)));
    };
    for (; j < kBlockPoints; j += 4) {
      const auto* v = reinterpret_cast<const __m128i*>(o + j);
      const __m128i a = _mm_loadu_si128(v);      // x0 y0 z0 x1
      const __m128i b = _mm_loadu_si128(v + 1);  // y1 z1 x2 y2
      const __m128i c = _mm_loadu_si128(v + 2);  // z2 x3 y3 z3
      store(0, j, _mm_shuffle_epi32(a, _MM_SHUFFLE(0, 0, 3, 0)));
      store(0, j + 2, _mm_unpacklo_epi32(_mm_shuffle_epi32(b, 2), _mm_shuffle_epi32(c, 1)));
      store(1, j, _mm_unpacklo_epi32(_mm_shuffle_epi32(a, 1), b));
      store(1, j + 2, _mm_unpacklo_epi32(_mm_shuffle_epi32(b, 3), _mm_shuffle_epi32(c, 2)));
      store(2, j, _mm_unpacklo_epi32(_mm_shuffle_epi32(a, 2), _mm_shuffle_epi32(b, 1)));
      store(2, j + 2, _mm_shuffle_epi32(c, _MM_SHUFFLE(0, 0, 3, 0)));
    }
  }
#endif
  for (; j < count; ++j) {
    x[j] = ox + o[j].x * quantum;
    y[j] = oy + o[j].y * quantum;
    z[j] = oz + o[j].z * quantum;
  }
  return count;
}

std::size_t PointSet::memoryBytes() const {
  return blocks_.capacity() * sizeof(Block) + offsets_.capacity() * sizeof(Offset) +
         exact_.capacity() * sizeof(Vec3d) + radii_.capacity() * sizeof(float) +
         values_.capacity() * sizeof(float) + colors_.capacity() * sizeof(Rgb) +
         inputIndex_.capacity() * sizeof(std::uint32_t);
}

}  // namespace pbvo
