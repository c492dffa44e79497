// addBallRows (ball_rows.hpp), compiled for AVX2 and for Highway's portable baseline and chosen
// at run time (the library itself is built for baseline x86-64). A row of a ball is ~10 rays in
// a 10^7-particle 512² projection: the rows' spans come from the roots of their quadratics, and
// each row takes its rays four at a time, the last four masked, so that no ray outside the
// rectangle (another tile's, drawn by another thread) is read or written.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "render/ball_rows.cpp"
// Four lanes are the width that pays (below); AVX-512 at that width measured the same as AVX2,
// and SSSE3/SSE4 would add compilations for the few processors the baseline serves.
#define HWY_DISABLED_TARGETS (HWY_SSSE3 | HWY_SSE4 | HWY_AVX3)
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <cmath>

#include "render/ball_rows.hpp"

HWY_BEFORE_NAMESPACE();
namespace pbvo::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Rows are spanned a block at a time before any is drawn: the spans come from a chain of
// square root, rounding and conversion, and a row loop that waited on it would leave the
// processor idle at every mispredicted row end (measured: 21% of the time).
constexpr int kBlockRows = 64;

// The rays of rows y0 .. y0 + count − 1 that may lie within the ball, [xa, xb] clipped to the
// rectangle's (xa > xb when none do), and each row's coefficients `across` and `rest`. Without
// branches: the root of a row that misses is taken of 0 and its span emptied.
struct RowSpans {
  double across[kBlockRows], rest[kBlockRows];
  int xa[kBlockRows], xb[kBlockRows];
};

inline void spanRows(const BallForm& f, const RayRect& r, int y0, int count, RowSpans& s) {
  const double half = 0.5 / f.g00;
  for (int i = 0; i < count; ++i) {
    const double dy = (y0 + i) - f.yc, across = f.g01x2 * dy, rest = f.g11 * dy * dy;
    const double disc = across * across - 4 * f.g00 * (rest - f.h2);
    const double root = std::sqrt(std::max(disc, 0.0));
    const int xa = std::max(r.x0, static_cast<int>(std::ceil(f.xc + (-across - root) * half)));
    const int xb = std::min(r.x1, static_cast<int>(std::floor(f.xc + (-across + root) * half)));
    s.across[i] = across;
    s.rest[i] = rest;
    s.xa[i] = xa;
    s.xb[i] = disc > 0 ? xb : xa - 1;
  }
}

std::uint64_t AddBallRows(double* HWY_RESTRICT values, std::size_t stride, const RayRect& r,
                          const BallForm& f, const PackedLineTable& table) {
  // Four rays at a time at most: a row is ~10 rays, and wider vectors would compute more lanes
  // beyond its end (measured: 8 lanes of AVX-512 took 1.35× the time of 4).
  const hn::CappedTag<double, 4> d;
  const hn::RebindToSigned<decltype(d)> di;
  const hn::RebindToUnsigned<decltype(d)> du;
  const hn::Rebind<std::int32_t, decltype(d)> d32;
  const int lanes = static_cast<int>(hn::Lanes(d));
  const auto xc = hn::Set(d, f.xc), g00 = hn::Set(d, f.g00), h2 = hn::Set(d, f.h2),
             invH2 = hn::Set(d, f.invH2), weight = hn::Set(d, f.weight),
             intervals = hn::Set(d, static_cast<double>(table.n)), zero = hn::Zero(d),
             one = hn::Set(d, 1.0);
  // A packed field decodes exactly: the bits 2^52 + field make the double 2^52 + field, and
  // (2^52 + field) q − (2^52 + bias) q = (field − bias) q, every step exact for field < 2^40.
  const auto magic = hn::Set(du, 0x4330000000000000ull), low = hn::Set(du, 0xffffffull);
  const auto fq = hn::Set(d, table.fQuantum), sq = hn::Set(d, table.sQuantum),
             fOffset = hn::Set(d, (0x1p52 + 0x1p39) * table.fQuantum),
             sOffset = hn::Set(d, (0x1p52 + 0x1p23) * table.sQuantum);
  const auto* words = table.words.data();
  // weight · F(b / h) of lanes x .. x + lanes − 1 of a row from the table in u² = b² / h²,
  // clamped to [0, 1] (F(1) = 0); `inside` the lanes that crossed the ball.
  const auto contribution = [&](int x, decltype(xc) across, decltype(xc) rest, auto& inside) {
    const auto dx = hn::Sub(hn::Iota(d, static_cast<double>(x)), xc);
    const auto b2 = hn::MulAdd(hn::MulAdd(g00, dx, across), dx, rest);
    inside = hn::Lt(b2, h2);
    const auto t = hn::Mul(hn::Min(hn::Max(hn::Mul(b2, invH2), zero), one), intervals);
    const auto cell = hn::Floor(t);
    const auto word = hn::GatherIndex(du, words, hn::PromoteTo(di, hn::DemoteTo(d32, cell)));
    const auto F = hn::MulSub(hn::BitCast(d, hn::Or(hn::ShiftRight<24>(word), magic)), fq, fOffset);
    const auto step = hn::MulSub(hn::BitCast(d, hn::Or(hn::And(word, low), magic)), sq, sOffset);
    return hn::Mul(weight, hn::MulAdd(hn::Sub(t, cell), step, F));
  };
  std::uint64_t crossed = 0;
  RowSpans spans;
  for (int y0 = r.y0; y0 <= r.y1; y0 += kBlockRows) {
    const int count = std::min(kBlockRows, r.y1 - y0 + 1);
    spanRows(f, r, y0, count, spans);
    for (int i = 0; i < count; ++i) {
      const int xb = spans.xb[i];
      const auto across = hn::Set(d, spans.across[i]), rest = hn::Set(d, spans.rest[i]);
      double* HWY_RESTRICT row = values + static_cast<std::size_t>(y0 + i) * stride;
      int x = spans.xa[i];
      for (; x + lanes - 1 <= xb; x += lanes) {
        hn::Mask<decltype(d)> inside;
        const auto add = contribution(x, across, rest, inside);
        hn::StoreU(hn::Add(hn::LoadU(d, row + x), add), d, row + x);
        crossed += hn::CountTrue(d, inside);
      }
      if (x <= xb) {
        const auto tail = hn::FirstN(d, static_cast<std::size_t>(xb - x + 1));
        hn::Mask<decltype(d)> inside;
        const auto add = contribution(x, across, rest, inside);
        hn::BlendedStore(hn::Add(hn::MaskedLoad(tail, d, row + x), add), tail, d, row + x);
        crossed += hn::CountTrue(d, hn::And(inside, tail));
      }
    }
  }
  return crossed;
}

}  // namespace pbvo::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace pbvo::detail {

namespace {

// The power of two q with |v| / q < 2^bits for every |v| <= largest (1 when largest is 0).
double quantum(double largest, int bits) {
  if (!(largest > 0)) return 1.0;
  int e;
  std::frexp(largest, &e);  // largest < 2^e
  return std::ldexp(1.0, e - bits);
}

}  // namespace

PackedLineTable::PackedLineTable(const double* F, const double* steps, std::size_t intervals)
    : words(intervals + 1), n(intervals) {
  double fMax = 0, sMax = 0;
  for (std::size_t k = 0; k <= n; ++k) {
    fMax = std::max(fMax, std::fabs(F[k]));
    sMax = std::max(sMax, std::fabs(steps[k]));
  }
  fQuantum = quantum(fMax, 38);  // |F| / q < 2^38: with the bias 2^39, within 40 bits
  sQuantum = quantum(sMax, 22);  // |step| / q < 2^22: with the bias 2^23, within 24 bits
  for (std::size_t k = 0; k <= n; ++k) {
    const auto fField = static_cast<std::uint64_t>(std::llround(F[k] / fQuantum) + (1ll << 39));
    const auto sField = static_cast<std::uint64_t>(std::llround(steps[k] / sQuantum) + (1ll << 23));
    words[k] = fField << 24 | sField;
  }
}

HWY_EXPORT(AddBallRows);

std::uint64_t addBallRows(double* values, std::size_t stride, const RayRect& rect,
                          const BallForm& ball, const PackedLineTable& table) {
  return HWY_DYNAMIC_DISPATCH(AddBallRows)(values, stride, rect, ball, table);
}

}  // namespace pbvo::detail
#endif
