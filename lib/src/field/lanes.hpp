// Four doubles at a time through GCC's vector extensions, with the same code instantiated for one
// double: every operation is an IEEE operation of the same order in both (pbvo is compiled with
// -ffp-contract=off, so neither fuses a multiply-add), so a lane of the vector gives the bits of
// the scalar call. That is what lets the renderer evaluate ωC eight influences at a time (two
// vectors per step, ChenKernel::sample(u, n, out)) while pbvo-probe, one position at a time, prints
// exactly the renderer's values.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace pbvo::lanes {

#define PBVO_LANES_INLINE inline __attribute__((always_inline))

using V4 = double __attribute__((vector_size(32)));
using V4i = std::int64_t __attribute__((vector_size(32)));

PBVO_LANES_INLINE std::int64_t bits(double x) {
  std::int64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}
PBVO_LANES_INLINE double fromBits(std::int64_t b) {
  double x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}
PBVO_LANES_INLINE V4i bits(V4 x) {
  return reinterpret_cast<V4i>(x);
}
PBVO_LANES_INLINE V4 fromBits(V4i b) {
  return reinterpret_cast<V4>(b);
}

PBVO_LANES_INLINE double select(bool mask, double a, double b) {
  return mask ? a : b;
}
PBVO_LANES_INLINE V4 select(V4i mask, V4 a, V4 b) {
  return mask ? a : b;
}

/// x broadcast to T.
template <class T>
PBVO_LANES_INLINE T splat(double x) {
  return T{} + x;
}
template <class T>
PBVO_LANES_INLINE auto splatBits(std::int64_t x) {
  if constexpr (sizeof(T) == sizeof(double))
    return x;
  else
    return V4i{} + x;
}

/// x^n by pbvo::ipow's sequence of multiplications.
template <class T>
PBVO_LANES_INLINE T ipow(T x, std::uint64_t n) {
  T result = splat<T>(1.0);
  while (n != 0) {
    if (n & 1u) result *= x;
    n >>= 1u;
    if (n != 0) x *= x;
  }
  return result;
}

template <class T, class F>
PBVO_LANES_INLINE T lanewise(T x, F f) {
  if constexpr (sizeof(T) == sizeof(double)) {
    return f(x);
  } else {
    for (std::size_t i = 0; i < sizeof(T) / sizeof(double); ++i)
      x[i] = f(x[i]);
    return x;
  }
}

/// ln x for positive finite x: fdlibm's e_log.c as musl writes it, error < 1 ulp (a subnormal x
/// is scaled by 2^54 first). x = 2^k m with m in [√2/2, √2), f = m - 1, s = f / (2 + f),
/// ln m = f - f²/2 + s (f²/2 + R(s²)) with fdlibm's minimax R.
template <class T>
PBVO_LANES_INLINE T log(T x) {
  constexpr std::int64_t sqrtHalf = 0x3fe6a09e667f3bcd;  // √2/2
  const auto subnormal = x < 0x1p-1022;
  x = select(subnormal, x * 0x1p54, x);
  const auto ix = bits(x) + (splatBits<T>(0x3ff0000000000000 - sqrtHalf));
  // k + 1023 as a double through the 2^52 trick (no int64-to-double conversion on AVX2).
  const auto biased = (ix >> 52) & splatBits<T>(0x7ff);
  const T k = fromBits(biased | splatBits<T>(0x4330000000000000)) - splat<T>(0x1p52 + 1023.0) -
              select(subnormal, splat<T>(54.0), splat<T>(0.0));
  const T f = fromBits((ix & splatBits<T>(0x000fffffffffffff)) + splatBits<T>(sqrtHalf)) - 1.0;
  const T hfsq = 0.5 * f * f;
  const T s = f / (2.0 + f);
  const T z = s * s, w = z * z;
  const T t1 = w * (3.999999999940941908e-01 +
                    w * (2.222219843214978396e-01 + w * 1.531383769920937332e-01));
  const T t2 = z * (6.666666666666735130e-01 +
                    w * (2.857142874366239149e-01 +
                         w * (1.818357216161805012e-01 + w * 1.479819860511658591e-01)));
  const T r = t2 + t1;
  constexpr double ln2Hi = 6.93147180369123816490e-01, ln2Lo = 1.90821492927058770002e-10;
  return s * (hfsq + r) + k * ln2Lo - hfsq + f + k * ln2Hi;
}

/// e^x - 1 for x in [-700, 709]: x = k ln 2 + r with |r| <= ln(2)/2 (Cody-Waite, ln 2 split so that
/// k ln2Hi is exact), e^r - 1 by its Taylor series to r^14 (remainder < 2^-61 relative), and
/// e^x - 1 = (2^k - 1) + 2^k (e^r - 1): 2^k - 1 is exact for k in [-53, 53] and the sum has no
/// cancellation, so the error stays within about 1.5 ulp (k = 0 leaves the series alone).
template <class T>
PBVO_LANES_INLINE T expm1(T x) {
  constexpr double ln2Hi = 6.93147180369123816490e-01, ln2Lo = 1.90821492927058770002e-10;
  constexpr double shifter = 0x1.8p52;  // adding it rounds to an integer, kept in the low bits
  const T t = x * 1.44269504088896338700 + shifter;
  const T k = t - shifter;
  const auto ki = bits(t) - splatBits<T>(bits(shifter));
  const T r = (x - k * ln2Hi) - k * ln2Lo;
  // Σ_{n>=2} r^n / n! = r² P(r), P = Σ_{j=0}^{12} r^j / (j + 2)! by Estrin's scheme (a depth of
  // four multiply-adds instead of Horner's twelve: the lanes are latency-bound).
  const T r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
  const T p01 = 1.0 / 2 + r * (1.0 / 6), p23 = 1.0 / 24 + r * (1.0 / 120),
          p45 = 1.0 / 720 + r * (1.0 / 5040), p67 = 1.0 / 40320 + r * (1.0 / 362880),
          p89 = 1.0 / 3628800 + r * (1.0 / 39916800),
          pab = 1.0 / 479001600 + r * (1.0 / 6227020800);
  const T p03 = p01 + r2 * p23, p47 = p45 + r2 * p67,
          p8b = p89 + r2 * pab + r4 * (1.0 / 87178291200.0);
  const T p = (p03 + r4 * p47) + r8 * p8b;
  const T em1r = r + r2 * p;
  const T scale = fromBits((ki + splatBits<T>(1023)) << 52);
  return (scale - 1.0) + scale * em1r;
}

}  // namespace pbvo::lanes
