#include "pbvo/field/kernel.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "core/spec.hpp"
#include "field/lanes.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "pbvo/points/point_io.hpp"

namespace pbvo {

BlinnKernel::BlinnKernel(double beta) : beta_(beta) {
  if (!(std::isfinite(beta) && beta > 0.0))
    throw Error("kernel blinn: beta must be a finite number > 0, got " + formatDouble(beta));
}

ChenKernel::ChenKernel(double alpha1, double alpha2) : alpha1_(alpha1), alpha2_(alpha2) {
  if (!(std::isfinite(alpha1) && alpha1 >= 0.5))
    throw Error("kernel chen: alpha1 must be a finite number >= 0.5, got " + formatDouble(alpha1));
  if (!(std::isfinite(alpha2) && alpha2 >= 0.0))
    throw Error("kernel chen: alpha2 must be a finite number >= 0, got " + formatDouble(alpha2));
  const double k = 2.0 * alpha1;
  if (k == std::floor(k) && k <= 64.0) twoAlpha1_ = static_cast<int>(k);
  if (alpha2 == std::floor(alpha2) && alpha2 <= 9007199254740992.0) {
    integerAlpha2_ = true;
    alpha2Int_ = static_cast<std::uint64_t>(alpha2);
  }
}

namespace {

/// ωC with non-integer 2α1 at u (lanes with u >= 1 or NaN give 0, lanes with u <= 0 give u = 0).
template <class T>
struct ChenLanes {
  T base, value, derivative;
};

template <class T>
PBVO_LANES_INLINE ChenLanes<T> chenGeneral(double alpha1, double alpha2, bool integerAlpha2,
                                           std::uint64_t n2, T u) {
  using lanes::select;
  using lanes::splat;
  const T zero = splat<T>(0.0), one = splat<T>(1.0);
  const auto positive = u > 0.0;
  u = select(positive, u, zero);
  // expm1 takes [-700, 709]: below, u^(2α1 - 1) - 1 rounds to -1 either way; above (u far
  // beyond the support, whose lanes give 0) 2^k would overflow.
  T x = (2.0 * alpha1 - 1.0) * lanes::log(select(positive, u, one));
  x = select(x < -700.0, splat<T>(-700.0), select(x > 709.0, splat<T>(709.0), x));
  const T em1 = select(positive, lanes::expm1(x), zero);
  const T v = 1.0 - u;
  const T q = (v * v - 2.0 * u * em1) / (1.0 + u * u);
  const T b = select(q > 0.0, select(q < 1.0, q, one), zero);  // clamp01, NaN to 0
  const T ue = select(positive, 1.0 + em1, zero);              // u^(2α1 - 1)
  const T s = u * u, d = 1.0 + s;
  const T dbdu = -4.0 * ue * (alpha1 + (alpha1 - 1.0) * s) / (d * d);
  T value, bPowM1;
  if (integerAlpha2) {
    value = lanes::ipow(b, n2);
    bPowM1 = lanes::ipow(b, n2 - 1);
  } else {
    value = lanes::lanewise(b, [&](double y) { return std::pow(y, alpha2); });
    bPowM1 = lanes::lanewise(b, [&](double y) { return std::pow(y, alpha2 - 1.0); });
  }
  T derivative = alpha2 * bPowM1 * dbdu;
  if (alpha2 == 0.0) {
    value = one;
    derivative = zero;
  }
  return {b, value, derivative};
}

}  // namespace

ChenKernel::General ChenKernel::general(double u) const {
  const ChenLanes<double> c = chenGeneral(alpha1_, alpha2_, integerAlpha2_, alpha2Int_, u);
  if (!(u < 1.0)) return {c.base, {}, 0.0};
  return {c.base, {c.value, c.derivative}, c.value};
}

#if defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
void ChenKernel::sample(const double* u, std::size_t n, KernelSample* out) const {
  if (twoAlpha1_ != 0) {
    for (std::size_t i = 0; i < n; ++i)
      out[i] = sample(u[i]);
    return;
  }
  // Two vectors per iteration: their chains (ln, expm1, three divisions) are independent, so
  // the core overlaps them (one alone leaves it waiting on latencies). The last block is padded
  // with u = 2 (outside the support).
  for (std::size_t i = 0; i < n; i += 8) {
    const std::size_t m = std::min<std::size_t>(8, n - i);
    double in[8] = {2, 2, 2, 2, 2, 2, 2, 2};
    std::memcpy(in, u + i, m * sizeof(double));
    lanes::V4 x, y;
    std::memcpy(&x, in, sizeof x);
    std::memcpy(&y, in + 4, sizeof y);
    const ChenLanes<lanes::V4> c = chenGeneral(alpha1_, alpha2_, integerAlpha2_, alpha2Int_, x);
    const ChenLanes<lanes::V4> e = chenGeneral(alpha1_, alpha2_, integerAlpha2_, alpha2Int_, y);
    double value[8], derivative[8];
    std::memcpy(value, &c.value, sizeof c.value);
    std::memcpy(value + 4, &e.value, sizeof e.value);
    std::memcpy(derivative, &c.derivative, sizeof c.derivative);
    std::memcpy(derivative + 4, &e.derivative, sizeof e.derivative);
    for (std::size_t j = 0; j < m; ++j)
      out[i + j] = in[j] < 1.0 ? KernelSample{value[j], derivative[j]} : KernelSample{};
  }
}

TabulatedKernel::TabulatedKernel(const Kernel& base, std::size_t size)
    : n_(size), baseSpec_(base.spec()) {
  if (size < 2 || size > (std::size_t{1} << 24))
    throw Error("kernel table: size must be in [2, 2^24], got " + std::to_string(size));
  auto v = std::make_shared<std::vector<double>>(n_ + 1),
       d = std::make_shared<std::vector<double>>(n_ + 1);
  for (std::size_t k = 0; k < n_; ++k) {
    // The last entry is the left limit at u = 1 (ωB jumps there).
    const double u = k + 1 == n_ ? std::nextafter(1.0, 0.0)
                                 : static_cast<double>(k) / static_cast<double>(n_ - 1);
    const KernelSample s = base.sample(u);
    (*v)[k] = s.value;
    (*d)[k] = s.derivative;
  }
  (*v)[n_] = (*v)[n_ - 1];  // padding read by u = nextafter(1) with f ~ 0
  (*d)[n_] = (*d)[n_ - 1];
  values_ = std::move(v);
  derivatives_ = std::move(d);
  const std::size_t dense = std::size_t{1} << 20;
  for (std::size_t i = 0; i <= dense; ++i) {
    const double u = static_cast<double>(i) / static_cast<double>(dense);
    maxError_ = std::max(maxError_, std::fabs(value(u) - base.value(u)));
  }
  for (std::size_t k = 0; k + 1 < n_; ++k) {
    const double u = (k + 0.5) / static_cast<double>(n_ - 1);
    maxError_ = std::max(maxError_, std::fabs(value(u) - base.value(u)));
  }
}

namespace {

/// The factory of a kernel that takes no parameters.
template <class K>
Kernel withoutParameters(detail::RowSpec& s) {
  s.finish();
  return Kernel{K{}};
}

}  // namespace

const Registry<KernelRow>& kernels() {
  static const Registry<KernelRow> registry(
      "kernel",
      {{"blinn",
        "Blinn's Gaussian exp(-beta u^2) cut at the unit support, discontinuous there [Bli82]",
        {{"beta", formatDouble(BlinnKernel().beta()), "the Gaussian's decay", "> 0"}},
        [](detail::RowSpec& s) {
          Kernel k{BlinnKernel(s.number("beta", BlinnKernel().beta()))};
          s.finish();
          return k;
        },
        KernelType::Blinn},
       {"nishimura",
        "piecewise quadratic 1 - 3u^2, then 3(1 - u)^2 / 2 from u = 1/3 (C1) [NHK85]",
        {},
        withoutParameters<NishimuraKernel>, KernelType::Nishimura},
       {"wyvill",
        "the soft-object sextic 1 - (4u^6 - 17u^4 + 22u^2) / 9 (C1) [WMW86]",
        {},
        withoutParameters<WyvillKernel>, KernelType::Wyvill},
       {"sk97", "(1 - u^2)^4 (C3 at the boundary) [SK97]", {}, withoutParameters<SK97Kernel>, KernelType::SK97},
       {"chen",
        "Chen 2005's (1 - 2u^(2 alpha1) / (1 + u^2))^alpha2, the default",
        {{"alpha1", formatDouble(ChenKernel().alpha1()), "the exponent of u^2", ">= 0.5"},
         {"alpha2", formatDouble(ChenKernel().alpha2()), "the exponent of the base", ">= 0"}},
        [](detail::RowSpec& s) {
          const ChenKernel d;
          const double a1 = s.number("alpha1", d.alpha1()), a2 = s.number("alpha2", d.alpha2());
          s.finish();
          return Kernel{ChenKernel(a1, a2)};
        },
        KernelType::Chen},
       {"wendland",
        "Wendland's C2 (1 - u)^4 (4u + 1), positive definite in 3D (SPH: sigma 21/2pi)",
        {},
        withoutParameters<WendlandKernel>,
        KernelType::Wendland,
        SphConstants{21.0 / (2.0 * std::numbers::pi), 1.936492}},
       {"m4",
        "the M4 cubic spline 2(1 - u)^3 - (1 - 2u)^3+ in u = r/H (SPH: sigma 8/pi)",
        {},
        withoutParameters<M4Kernel>,
        KernelType::M4,
        SphConstants{8.0 / std::numbers::pi, 1.825742}},
       {"m5",
        "the M5 quartic spline in u = r/H, scaled to 1 at 0 (SPH: sigma 15.625 14.375/20pi)",
        {},
        withoutParameters<M5Kernel>,
        KernelType::M5,
        SphConstants{15.625 * 14.375 / (20.0 * std::numbers::pi), 2.018932}},
       {"m6",
        "the M6 quintic spline in u = r/H, scaled to 1 at 0 (SPH: sigma 27 66/120pi)",
        {},
        withoutParameters<M6Kernel>,
        KernelType::M6,
        SphConstants{27.0 * 66.0 / (120.0 * std::numbers::pi), 2.195775}},
       {"wendland-c4",
        "Wendland's C4 (1 - u)^6 (1 + 6u + 35u^2/3) (SPH: sigma 495/32pi)",
        {},
        withoutParameters<WendlandC4Kernel>,
        KernelType::WendlandC4,
        SphConstants{495.0 / (32.0 * std::numbers::pi), 2.207940}},
       {"wendland-c6",
        "Wendland's C6 (1 - u)^8 (1 + 8u + 25u^2 + 32u^3) (SPH: sigma 1365/64pi)",
        {},
        withoutParameters<WendlandC6Kernel>,
        KernelType::WendlandC6,
        SphConstants{1365.0 / (64.0 * std::numbers::pi), 2.449490}}});
  return registry;
}

const Parameter& kernelTableParameter() {
  static const Parameter table{"table", "0",
                               "tabulate the kernel at this many u in [0, 1] and interpolate "
                               "linearly (TabulatedKernel); 0: evaluate it exactly",
                               "0, or an integer in [2, 2^24]"};
  return table;
}

namespace {

/// The table size a parsed spec asks for (0: none), removed from it so that the rest is the
/// tabulated kernel's own spec.
std::size_t takeTableSize(detail::Spec& s) {
  const double table = s.number(kernelTableParameter().name, 0);
  if (table != 0 && (table != std::floor(table) || table < 2 || table > 16777216))
    throw Error("kernel '" + s.text() + "': table must be an integer in [2, 2^24]");
  return static_cast<std::size_t>(table);
}

}  // namespace

Kernel Kernel::parse(std::string_view text) {
  detail::Spec s(text, "kernel");
  const std::size_t table = takeTableSize(s);
  const KernelRow* row = kernels().find(s.name());
  if (!row) s.throwUnknownName(kernels(), "name");
  detail::RowSpec declared(std::move(s), row->name, row->parameters);
  Kernel k = row->factory(declared);
  if (table == 0) return k;
  return Kernel{TabulatedKernel(k, table)};
}

double supportScale(std::string_view convention, const Kernel& kernel) {
  if (convention == "h" || convention == "auto") return 1.0;
  if (convention == "2h") return 2.0;
  if (convention == "gamma") {
    if (const SphConstants* sph = kernel.sph()) return sph->gamma;
    throw Error("support gamma: kernel '" + kernel.spec() + "' has no SPH gamma (an SPH kernel has)");
  }
  double v = 0;
  if (parseDouble(convention, v) && std::isfinite(v) && v > 0) return v;
  throw Error("support '" + std::string(convention) +
              "': expected auto (as the file states, else h), h (the file stores the support "
              "H), 2h, gamma (SWIFT's H/h of the kernel) or a number > 0");
}

void setSupport(PointLoadOptions& o, std::string_view convention, const Kernel& kernel) {
  o.supportScale = supportScale(convention, kernel);
  o.supportFromFile = convention == "auto";
  o.kernelGamma = kernel.sph() ? kernel.sph()->gamma : 0.0;
}

const SphConstants* Kernel::sph() const {
  for (const KernelRow& row : kernels().rows())
    if (row.sph && row.type == type()) return &*row.sph;
  return nullptr;
}

std::string Kernel::spec() const {
  struct Namer {
    std::string operator()(const BlinnKernel& k) const {
      return "blinn:beta=" + formatDouble(k.beta());
    }
    std::string operator()(const NishimuraKernel&) const { return "nishimura"; }
    std::string operator()(const WyvillKernel&) const { return "wyvill"; }
    std::string operator()(const SK97Kernel&) const { return "sk97"; }
    std::string operator()(const ChenKernel& k) const {
      return "chen:alpha1=" + formatDouble(k.alpha1()) + ",alpha2=" + formatDouble(k.alpha2());
    }
    std::string operator()(const WendlandKernel&) const { return "wendland"; }
    std::string operator()(const M4Kernel&) const { return "m4"; }
    std::string operator()(const M5Kernel&) const { return "m5"; }
    std::string operator()(const M6Kernel&) const { return "m6"; }
    std::string operator()(const WendlandC4Kernel&) const { return "wendland-c4"; }
    std::string operator()(const WendlandC6Kernel&) const { return "wendland-c6"; }
    std::string operator()(const TabulatedKernel& k) const {
      return k.baseSpec() + (k.baseSpec().find(':') == std::string::npos ? ":" : ",") +
             "table=" + std::to_string(k.size());
    }
  };
  return std::visit(Namer{}, k_);
}

}  // namespace pbvo
