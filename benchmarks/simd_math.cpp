// pbvo-simd-math: the transcendental chain of ωC with a non-integer 2α1, u^(2α1 - 1) - 1 =
// expm1((2α1 - 1) ln u), through pbvo's own lanes (lib/src/field/lanes.hpp: fdlibm's ln and a
// Cody-Waite expm1 in GCC vector extensions, the same bits per lane as one at a time), SLEEF 3.5
// (deterministic "cinz" AVX and scalar functions, whose bits agree with each other; "finz" AVX2
// with FMA), Highway 1.0's contrib/math (its static AVX2 target) and glibc. Per variant: ns per
// evaluation (Google Benchmark, items = evaluations) and, as counters, the largest error in ulp
// against long double over 2^16 values of u in (0, 1), and the values whose bits differ from the
// scalar form of the same library. This translation unit is compiled for AVX2 + FMA (the only
// way SLEEF's header declares its 256-bit functions and Highway picks its AVX2 target); main()
// refuses to run on a processor without them.
#include <benchmark/benchmark.h>
#include <sleef.h>

#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "field/lanes.hpp"

namespace {

namespace hn = hwy::HWY_NAMESPACE;

constexpr double kExponent = 1.4;  // 2α1 - 1 for the paper's α1 = 1.2
constexpr std::size_t kValues = 1 << 16;

std::vector<double> unitValues() {
  std::vector<double> u(kValues);
  for (std::size_t i = 0; i < kValues; ++i)
    u[i] = (static_cast<double>(i) + 0.5) / static_cast<double>(kValues);
  return u;
}

// The variants: each maps u[0..n) to out[0..n), n a multiple of 4.
void pbvoLanes(const double* u, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; i += 4) {
    pbvo::lanes::V4 x;
    std::memcpy(&x, u + i, sizeof x);
    const pbvo::lanes::V4 y = pbvo::lanes::expm1(kExponent * pbvo::lanes::log(x));
    std::memcpy(out + i, &y, sizeof y);
  }
}
void pbvoScalar(const double* u, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    out[i] = pbvo::lanes::expm1(kExponent * pbvo::lanes::log(u[i]));
}
// SLEEF's 4-lane ln and expm1 of one flavour (cinz: no FMA, finz: FMA); they are calls into
// the library either way.
using SleefAvxFunction = decltype(&Sleef_cinz_logd4_u10avx);
void sleefAvx(const double* u, double* out, std::size_t n, SleefAvxFunction log,
              SleefAvxFunction expm1) {
  const __m256d k = _mm256_set1_pd(kExponent);
  for (std::size_t i = 0; i < n; i += 4)
    _mm256_storeu_pd(out + i, expm1(_mm256_mul_pd(k, log(_mm256_loadu_pd(u + i)))));
}
void sleefCinzAvx(const double* u, double* out, std::size_t n) {
  sleefAvx(u, out, n, Sleef_cinz_logd4_u10avx, Sleef_cinz_expm1d4_u10avx);
}
void sleefFinzAvx2(const double* u, double* out, std::size_t n) {
  sleefAvx(u, out, n, Sleef_finz_logd4_u10avx2, Sleef_finz_expm1d4_u10avx2);
}
void sleefCinzScalar(const double* u, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    out[i] = Sleef_cinz_expm1d1_u10purec(kExponent * Sleef_cinz_logd1_u10purec(u[i]));
}
void highway(const double* u, double* out, std::size_t n) {
  const hn::FixedTag<double, 4> d;
  const auto k = hn::Set(d, kExponent);
  for (std::size_t i = 0; i < n; i += 4)
    hn::StoreU(hn::Expm1(d, hn::Mul(k, hn::Log(d, hn::LoadU(d, u + i)))), d, out + i);
}
void highwayScalar(const double* u, double* out, std::size_t n) {
  const hn::FixedTag<double, 1> d;
  const auto k = hn::Set(d, kExponent);
  for (std::size_t i = 0; i < n; ++i)
    hn::StoreU(hn::Expm1(d, hn::Mul(k, hn::Log(d, hn::LoadU(d, u + i)))), d, out + i);
}
void glibc(const double* u, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    out[i] = std::expm1(kExponent * std::log(u[i]));
}

using Variant = void (*)(const double*, double*, std::size_t);

// The error of y against the exact value in units of the last place of the exact value.
double ulpError(double y, long double exact) {
  const double e = static_cast<double>(exact);
  const double ulp = std::nextafter(std::fabs(e), INFINITY) - std::fabs(e);
  return static_cast<double>(std::fabs(static_cast<long double>(y) - exact) / ulp);
}

void chain(benchmark::State& state, Variant f, Variant scalar) {
  const std::vector<double> u = unitValues();
  std::vector<double> out(kValues), ref(kValues);
  constexpr std::size_t kBatch = 256;  // a run's influences: from cache, as in the renderer
  std::size_t offset = 0;
  for (auto _ : state) {
    f(u.data() + offset, out.data() + offset, kBatch);
    benchmark::DoNotOptimize(out.data());
    offset = (offset + kBatch) % kValues;
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kBatch));
  f(u.data(), out.data(), kValues);
  scalar(u.data(), ref.data(), kValues);
  double worst = 0;
  std::size_t differ = 0;
  for (std::size_t i = 0; i < kValues; ++i) {
    const long double x = u[i];
    worst = std::max(worst, ulpError(out[i], expm1l(static_cast<long double>(kExponent) * logl(x))));
    differ += std::memcmp(&out[i], &ref[i], sizeof(double)) != 0;
  }
  state.counters["max_ulp"] = worst;
  state.counters["bits_differ_from_scalar"] = static_cast<double>(differ);
}

BENCHMARK_CAPTURE(chain, pbvo_lanes, pbvoLanes, pbvoScalar);
BENCHMARK_CAPTURE(chain, pbvo_scalar, pbvoScalar, pbvoScalar);
BENCHMARK_CAPTURE(chain, sleef_cinz_avx, sleefCinzAvx, sleefCinzScalar);
BENCHMARK_CAPTURE(chain, sleef_cinz_scalar, sleefCinzScalar, sleefCinzScalar);
BENCHMARK_CAPTURE(chain, sleef_finz_avx2_fma, sleefFinzAvx2, sleefCinzScalar);
BENCHMARK_CAPTURE(chain, highway_avx2, highway, highwayScalar);
BENCHMARK_CAPTURE(chain, highway_one_lane, highwayScalar, highwayScalar);
BENCHMARK_CAPTURE(chain, glibc, glibc, glibc);

}  // namespace

int main(int argc, char** argv) {
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) {
    std::fprintf(stderr, "pbvo-simd-math: this processor has no AVX2 + FMA\n");
    return 2;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
