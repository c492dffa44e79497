// The sorted store's phases (sorted_store.hpp), in the order storeSorted runs them: the coarse
// Morton buckets' counts, the points scattered into their buckets, each bucket sorted, each
// block framed, the exact blocks gathered.
#include "points/sorted_store.hpp"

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
#include <vector>

#include "core/huge_pages.hpp"
#include "points/point_source.hpp"

namespace pbvo::detail {

namespace {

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
                  PointBlock& block, PointOffset* offsets) {
  const std::pair<Vec3d, double> frame = blockFrame(box);
  const Vec3d& o = frame.first;
  const double quantum = frame.second;
  block = PointBlock{o, quantum, 0};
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
    const PointOffset k{quantise(p.x, o.x), quantise(p.y, o.y), quantise(p.z, o.z)};
    offsets[j] = k;
    const Vec3d stored{o.x + k.x * quantum, o.y + k.y * quantum, o.z + k.z * quantum};
    const double e = std::sqrt(distance2(stored, p)) / radii[j];
    if (!ok || !(e <= worst || e > worst)) return std::numeric_limits<double>::infinity();
    worst = std::max(worst, e);
  }
  return worst;
}
/// The coarse Morton buckets of a cloud: bucket b holds the points whose key, shifted right by
/// `drop` bits, is b, at [start[b], start[b + 1]) of the store.
struct Buckets {
  MortonKey key;
  unsigned drop;
  std::size_t count;
  std::vector<std::uint32_t> start;
};

/// Counts the points of each bucket (a pass over the source) into the buckets' ranges.
Buckets countBuckets(const PointSource& points, const Box3d& box) {
  const unsigned levels = coarseLevels(points.size());
  Buckets b{MortonKey(box), 63 - 3 * levels, std::size_t{1} << (3 * levels), {}};  // 63-bit keys
  using Counts = std::vector<std::uint32_t>;
  tbb::enumerable_thread_specific<Counts> counts([&] { return Counts(b.count, 0); });
  points.forEachChunk([&](const PointChunk& c) {
    Counts& h = counts.local();
    for (std::size_t j = 0; j < c.count; ++j)
      ++h[b.key(c.positions[j]) >> b.drop];
  });
  b.start.assign(b.count + 1, 0);
  for (const Counts& h : counts)
    for (std::size_t k = 0; k < b.count; ++k)
      b.start[k + 1] += h[k];
  for (std::size_t k = 1; k <= b.count; ++k)
    b.start[k] += b.start[k - 1];
  return b;
}

/// Sizes the store's per-point arrays for n points.
void allocate(PointStore& store, std::size_t n, bool colors, bool weights) {
  resizeHuge(store.offsets, n);
  resizeHuge(store.radii, n);
  resizeHuge(store.values, n);
  resizeHuge(store.inputIndex, n);
  if (colors) resizeHuge(store.colors, n);
  if (weights) resizeHuge(store.weights, n);
}

/// The positions as given while they are sorted, until their block is framed: a float position in
/// the 12 bytes of its own offset, a double one in a transient array, so that construction from
/// float input needs no memory beyond the store's.
template <class Coordinate>
class StagedPositions {
 public:
  using Position = std::array<Coordinate, 3>;
  static constexpr bool kWide = std::is_same_v<Coordinate, double>;
  static_assert(sizeof(Position) == sizeof(PointOffset) || kWide);

  explicit StagedPositions(std::vector<PointOffset>& offsets) {
    if constexpr (kWide) resizeHuge(wide_, offsets.size());
    data_ = kWide ? wide_.data() : reinterpret_cast<Position*>(offsets.data());
  }
  StagedPositions(const StagedPositions&) = delete;
  StagedPositions& operator=(const StagedPositions&) = delete;

  Position* data() const { return data_; }
  void set(std::size_t at, const Vec3d& p) {
    const Position q{static_cast<Coordinate>(p.x), static_cast<Coordinate>(p.y),
                     static_cast<Coordinate>(p.z)};
    std::memcpy(data_ + at, &q, sizeof(Position));
  }
  Vec3d get(std::size_t at) const {
    Position p;
    std::memcpy(&p, data_ + at, sizeof(Position));
    return Vec3d{p[0], p[1], p[2]};
  }

 private:
  std::vector<Position> wide_;
  Position* data_ = nullptr;
};

/// Places each point (a pass over the source) in its bucket's range of the store. Each chunk
/// reserves its share of every bucket it touches at once; the order inside a bucket does not
/// matter, sortBuckets restores the input order among equal keys.
template <class Coordinate>
void scatterIntoBuckets(const PointSource& points, const Buckets& buckets,
                        StagedPositions<Coordinate>& staged, PointStore& store) {
  std::vector<std::atomic<std::uint32_t>> cursor(buckets.count);
  for (std::size_t b = 0; b < buckets.count; ++b)
    cursor[b].store(buckets.start[b], std::memory_order_relaxed);
  struct Scratch {
    std::vector<std::uint32_t> bucket, slot, touched;
  };
  tbb::enumerable_thread_specific<Scratch> scratch([&] {
    Scratch s;
    s.slot.assign(buckets.count, 0);
    return s;
  });
  points.forEachChunk([&](const PointChunk& c) {
    Scratch& s = scratch.local();
    s.bucket.resize(c.count);
    s.touched.clear();
    for (std::size_t j = 0; j < c.count; ++j) {
      const auto b = static_cast<std::uint32_t>(buckets.key(c.positions[j]) >> buckets.drop);
      s.bucket[j] = b;
      if (s.slot[b]++ == 0) s.touched.push_back(b);
    }
    for (const std::uint32_t b : s.touched)
      s.slot[b] = cursor[b].fetch_add(s.slot[b], std::memory_order_relaxed);
    for (std::size_t j = 0; j < c.count; ++j) {
      const std::uint32_t at = s.slot[s.bucket[j]]++;
      staged.set(at, c.positions[j]);
      store.radii[at] = c.radii[j];
      store.values[at] = c.values[j];
      store.inputIndex[at] = static_cast<std::uint32_t>(c.first + j);
      if (c.colors) store.colors[at] = c.colors[j];
      if (c.weights) store.weights[at] = c.weights[j];
    }
    for (const std::uint32_t b : s.touched)
      s.slot[b] = 0;
  });
}

/// Applies the sorted entries' permutation to data[0, entries.size()) through `copy`.
template <class T, class Copy>
void permute(T* data, Copy& copy, const std::vector<SortEntry>& entries) {
  copy.assign(data, data + entries.size());
  for (std::size_t j = 0; j < entries.size(); ++j)
    data[j] = copy[entries[j].at];
}

/// Sorts each bucket's points in place by (Morton key, input index), buckets in parallel.
template <class Coordinate>
void sortBuckets(const Buckets& buckets, const StagedPositions<Coordinate>& staged,
                 PointStore& store) {
  struct Bucket {
    std::vector<SortEntry> entries, spare;
    std::vector<typename StagedPositions<Coordinate>::Position> positions;
    std::vector<float> radii, values, weights;
    std::vector<Rgb> colors;
  };
  tbb::enumerable_thread_specific<Bucket> sorting;
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, buckets.count, 16),
      [&](const tbb::blocked_range<std::size_t>& r) {
        Bucket& s = sorting.local();
        for (std::size_t b = r.begin(); b != r.end(); ++b) {
          const std::uint32_t lo = buckets.start[b], count = buckets.start[b + 1] - lo;
          if (count < 2) continue;
          s.entries.clear();
          for (std::uint32_t j = 0; j < count; ++j)
            s.entries.push_back({buckets.key(staged.get(lo + j)), store.inputIndex[lo + j], j});
          sortByKeyThenIndex(s.entries, s.spare, buckets.drop);
          permute(staged.data() + lo, s.positions, s.entries);
          permute(store.radii.data() + lo, s.radii, s.entries);
          permute(store.values.data() + lo, s.values, s.entries);
          for (std::uint32_t j = 0; j < count; ++j)
            store.inputIndex[lo + j] = s.entries[j].index;
          if (!store.colors.empty()) permute(store.colors.data() + lo, s.colors, s.entries);
          if (!store.weights.empty()) permute(store.weights.data() + lo, s.weights, s.entries);
        }
      });
}

/// A block that keeps its positions exactly: its index and its points' positions.
using ExactBlock = std::pair<std::size_t, std::vector<Vec3d>>;
using ExactBlocks = tbb::enumerable_thread_specific<std::vector<ExactBlock>>;

/// Sets each block's frame and offsets, blocks in parallel; a block whose worst error exceeds the
/// tolerance gets quantum 0 and zero offsets, its positions collected per thread in `exact`.
/// Returns the worst error of the other blocks.
template <class Coordinate>
double frameBlocks(const StagedPositions<Coordinate>& staged, PointStore& store,
                   ExactBlocks& exact) {
  const std::size_t n = store.offsets.size();
  const std::size_t blocks = (n + kBlockPoints - 1) / kBlockPoints;
  store.blocks.assign(blocks, PointBlock{});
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
            p[j] = staged.get(lo + j);
            blockBox.expand(p[j]);
          }
          const double e =
              frameBlock(std::span(p.data(), count), std::span(store.radii.data() + lo, count),
                         blockBox, store.blocks[b], store.offsets.data() + lo);
          if (e <= kPositionTolerance) {
            w = std::max(w, e);
            continue;
          }
          store.blocks[b].quantum = 0;
          std::fill_n(store.offsets.data() + lo, count, PointOffset{});
          exact.local().emplace_back(b, std::vector<Vec3d>(p.data(), p.data() + count));
        }
      });
  return worst.combine([](double x, double y) { return std::max(x, y); });
}

/// Appends the exact blocks' positions to store.exact in block order and points their blocks at
/// them.
void gatherExactBlocks(ExactBlocks& perThread, PointStore& store) {
  std::vector<ExactBlock> exact;
  for (std::vector<ExactBlock>& e : perThread)
    std::move(e.begin(), e.end(), std::back_inserter(exact));
  std::sort(exact.begin(), exact.end(),
            [](const ExactBlock& a, const ExactBlock& b) { return a.first < b.first; });
  for (const ExactBlock& e : exact) {
    store.blocks[e.first].exact = static_cast<std::uint32_t>(store.exact.size());
    store.exact.insert(store.exact.end(), e.second.begin(), e.second.end());
  }
}

template <class Coordinate>
double storeSortedAs(const PointSource& points, const Box3d& box, PointStore& store) {
  const Buckets buckets = countBuckets(points, box);
  allocate(store, points.size(), points.hasColors(), points.hasWeights());
  ExactBlocks exact;
  double worst = 0;
  {
    StagedPositions<Coordinate> staged(store.offsets);
    scatterIntoBuckets(points, buckets, staged, store);
    sortBuckets(buckets, staged, store);
    worst = frameBlocks(staged, store, exact);
  }  // double positions staged aside are released before the exact blocks are gathered
  gatherExactBlocks(exact, store);
  return worst;
}

}  // namespace

double storeSorted(const PointSource& points, const Box3d& box, bool floatPositions,
                   PointStore& store) {
  return floatPositions ? storeSortedAs<float>(points, box, store)
                        : storeSortedAs<double>(points, box, store);
}

}  // namespace pbvo::detail
