#include "pbvo/points/point_set.hpp"

#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>

#include "core/huge_pages.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "points/point_source.hpp"
#include "points/sorted_store.hpp"

namespace pbvo {

namespace {

constexpr std::size_t kGrain = std::size_t{1} << 14;

[[noreturn]] void fail(const std::string& source, std::size_t i, const std::string& what) {
  throw Error(FileLoc{source}, "point " + std::to_string(i) + ": " + what);
}

void checkSizes(const PointArrays& a, const std::string& source) {
  const FileLoc where{source};
  const std::size_t n = a.positions.size();
  if (a.radii.size() != n || a.values.size() != n || (!a.colors.empty() && a.colors.size() != n) ||
      (!a.weights.empty() && a.weights.size() != n))
    throw Error(where, "attribute arrays differ in length");
}

/// The arrays of a PointArrays in slices.
class ArraySource final : public detail::PointSource {
 public:
  explicit ArraySource(const PointArrays& a) : a_(a) {}
  std::size_t size() const override { return a_.positions.size(); }
  bool hasColors() const override { return !a_.colors.empty(); }
  bool hasWeights() const override { return !a_.weights.empty(); }
  void forEachChunk(const std::function<void(const detail::PointChunk&)>& consume) const override {
    const std::size_t n = size(), chunks = (n + detail::kChunkPoints - 1) / detail::kChunkPoints;
    detail::forEachChunkInOrder(chunks, [&](std::size_t c) {
      const std::size_t first = c * detail::kChunkPoints;
      consume(detail::PointChunk{first, std::min(detail::kChunkPoints, n - first),
                                 a_.positions.data() + first, a_.radii.data() + first,
                                 a_.values.data() + first,
                                 hasColors() ? a_.colors.data() + first : nullptr,
                                 hasWeights() ? a_.weights.data() + first : nullptr});
    });
  }

 private:
  const PointArrays& a_;
};

}  // namespace

void detail::checkChunk(const detail::PointChunk& c, const std::string& source) {
  const auto goodColor = [](const Rgb& k) {
    return k.r >= 0.0f && k.r <= 1.0f && k.g >= 0.0f && k.g <= 1.0f && k.b >= 0.0f && k.b <= 1.0f;
  };
  for (std::size_t j = 0; j < c.count; ++j) {
    const std::size_t i = c.first + j;
    if (!isFinite(c.positions[j]))
      fail(source, i, "non-finite coordinate " + formatPoint(c.positions[j]));
    if (!(std::isfinite(c.radii[j]) && c.radii[j] > 0))
      fail(source, i,
           "radius of influence must be finite and > 0, got " + formatDouble(c.radii[j]));
    if (!std::isfinite(c.values[j]))
      fail(source, i, "non-finite value " + formatDouble(c.values[j]));
    if (c.weights && !(std::isfinite(c.weights[j]) && c.weights[j] > 0))
      fail(source, i, "particle weight m / (rho H^3) must be finite and > 0, got " +
                          formatDouble(c.weights[j]));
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

namespace {

/// The bounding box of a source's positions and whether every coordinate is a float.
struct Scan {
  Box3d box;
  bool floats = true;
};

/// Validates every point (checkChunk) and scans the box, in one pass over the source.
Scan scanPoints(const detail::PointSource& points, const std::string& source) {
  tbb::combinable<Scan> scans;
  points.forEachChunk([&](const detail::PointChunk& c) {
    detail::checkChunk(c, source);
    Scan& s = scans.local();
    for (std::size_t j = 0; j < c.count; ++j) {
      const Vec3d& p = c.positions[j];
      s.box.expand(p);
      s.floats = s.floats && static_cast<float>(p.x) == p.x && static_cast<float>(p.y) == p.y &&
                 static_cast<float>(p.z) == p.z;
    }
  });
  Scan all;
  scans.combine_each([&](const Scan& s) {
    all.floats = all.floats && s.floats;
    if (s.box.empty()) return;
    all.box.expand(s.box.lo);
    all.box.expand(s.box.hi);
  });
  return all;
}

/// The domain [min(p - r), max(p + r)] and the range of the radii.
struct Range {
  Box3d domain;
  double minR = std::numeric_limits<double>::infinity(), maxR = 0;
};

/// The Range of the stored points, in parallel.
Range storedRange(const PointSet& s) {
  tbb::combinable<Range> local;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, s.size(), kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      Range& g = local.local();
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        const Vec3d p = s.position(i);
                        const double rad = s.radius(i);
                        g.minR = std::min(g.minR, rad);
                        g.maxR = std::max(g.maxR, rad);
                        g.domain.expand(p - Vec3d{rad, rad, rad});
                        g.domain.expand(p + Vec3d{rad, rad, rad});
                      }
                    });
  Range all;
  local.combine_each([&](const Range& g) {
    all.minR = std::min(all.minR, g.minR);
    all.maxR = std::max(all.maxR, g.maxR);
    if (!g.domain.empty()) {
      all.domain.expand(g.domain.lo);
      all.domain.expand(g.domain.hi);
    }
  });
  return all;
}

}  // namespace

// Construction reads the source three times, each pass in parallel chunks: here validation, the
// bounding box and whether every coordinate is a float; then the sorted store's two passes
// (sorted_store.hpp). Besides the source and the store only the double positions of non-float
// input are held for the whole cloud: no key or permutation array and no random reads of it,
// which at 10^8 points cost more than the rest together.
void PointSet::store(const detail::PointSource& points, const PointSetFrame* frame) {
  const FileLoc where{source_};
  const std::size_t n = points.size();
  if (n == 0) throw Error(where, "the point set is empty");
  if (n >= std::numeric_limits<std::uint32_t>::max())
    throw Error(where, std::to_string(n) + " points exceed the limit of 2^32 - 2");
  Scan scan = scanPoints(points, source_);
  if (frame) {
    if (!(frame->positions.contains(scan.box.lo) && frame->positions.contains(scan.box.hi)))
      throw Error(where, "the points lie outside the positions of the frame they belong to");
    scan.box = frame->positions;
  }
  positionError_ = detail::storeSorted(points, scan.box, scan.floats, store_);
  const Range range = storedRange(*this);
  domain_ = range.domain;
  minRadius_ = range.minR;
  maxRadius_ = range.maxR;
  if (!isFinite(domain_.lo) || !isFinite(domain_.hi))
    throw Error(FileLoc{source_}, "the data domain [min(p - r), max(p + r)] overflows");
  if (frame) {
    domain_ = frame->domain;
    minRadius_ = frame->minRadius;
    period_ = frame->period;
  }
}

void detail::attachMetadata(PointSet& points, PointMetadata metadata) {
  points.metadata_ = std::move(metadata);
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
  const Block& k = store_.blocks[b];
  if (k.quantum == 0) {
    for (std::size_t j = 0; j < count; ++j) {
      const Vec3d& p = store_.exact[k.exact + j];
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
  const Offset* o = store_.offsets.data() + lo;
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
  const detail::PointStore& s = store_;
  return s.blocks.capacity() * sizeof(Block) + s.offsets.capacity() * sizeof(Offset) +
         s.exact.capacity() * sizeof(Vec3d) + s.radii.capacity() * sizeof(float) +
         s.values.capacity() * sizeof(float) + s.colors.capacity() * sizeof(Rgb) +
         s.inputIndex.capacity() * sizeof(std::uint32_t) + s.weights.capacity() * sizeof(float);
}

}  // namespace pbvo
