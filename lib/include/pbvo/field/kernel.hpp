/// @file kernel.hpp
/// @brief The radial basis functions (RBFs) of Chen 2005, section 3.2, plus Wendland C2.
///
/// Every kernel is a function of the normalised distance u = |q - p_i| / r_i only. Inside the
/// support (u < 1) it returns a value in [0, 1]; for u >= 1 (and for NaN) it returns exactly 0,
/// and so does its derivative. The formulas, as functions of u:
///
/// | kernel      | ω(u), u < 1                                   | paper      |
/// |-------------|-----------------------------------------------|------------|
/// | Blinn       | exp(-β u²), β > 0                              | ωB [Bli82] |
/// | Nishimura   | 1 - 3u² (u < 1/3);  3(1-u)²/2 (1/3 <= u < 1)   | ωN [NHK85] |
/// | Wyvill      | 1 - (4u⁶ - 17u⁴ + 22u²)/9                      | ωW [WMW86] |
/// | SK97        | (|q-p|² - r²)⁴ / r⁸ = (1 - u²)⁴                | ωS [SK97]  |
/// | Chen        | (1 - 2u^(2α1) / (1 + u²))^α2, α1 >= 0.5, α2 >= 0 | ωC (new) |
/// | Wendland C2 | (1 - u)⁴ (4u + 1)                               | extra      |
///
/// and the SPH kernels (Dehnen & Aly 2012, Table 1), written in u = r / H with H the support
/// radius and scaled to ω(0) = 1, so that they fit Eq.(1)/(2) like the others:
///
/// | kernel      | ω(u), u < 1 (x₊ = max(x, 0))                        | σ (3D)           | γ = H/h  |
/// |-------------|-----------------------------------------------------|------------------|----------|
/// | M4 (cubic)  | 2(1-u)³ - (1-2u)³₊                                  | 8/π              | 1.825742 |
/// | M5 (quartic)| (125/46)[(1-u)⁴ - 5(3/5-u)⁴₊ + 10(1/5-u)⁴₊]          | 15.625·14.375/20π | 2.018932 |
/// | M6 (quintic)| (81/22)[(1-u)⁵ - 6(2/3-u)⁵₊ + 15(1/3-u)⁵₊]          | 27·66/120π       | 2.195775 |
/// | Wendland C2 | (1-u)⁴(1+4u)                                        | 21/2π            | 1.936492 |
/// | Wendland C4 | (1-u)⁶(1+6u+35u²/3)                                 | 495/32π          | 2.207940 |
/// | Wendland C6 | (1-u)⁸(1+8u+25u²+32u³)                              | 1365/64π         | 2.449490 |
///
/// The physical SPH kernel is W(r, H) = σ ω(r/H) / H³, with ∫ W d³x = 1 (σ = 1 / (4π ∫₀¹ ω u²
/// du)); the `sph` blends (blend.hpp) apply σ, Eq.(1)/(2) do not. The M-splines' textbook forms
/// in q = r/h are these at q = (H/h) u with H/h = 2, 2.5, 3 and σ_h = 1/π, 1/20π, 1/120π. γ is
/// H over the kernel's standard deviation, SWIFT's kernel_gamma (its files store h = H/γ).
///
/// **ωC uses u, not the raw distance.** The paper prints ωC with |q - p_i|. With the raw distance
/// ωC is not zero at |q - p_i| = r_i (so the G0 continuity the paper claims fails) and its base
/// 1 - 2d^(2α1)/(1 + d²) goes negative for d > 1. With u the base is 0 at u = 1 and, because
/// 2u^(2α1) <= 2u <= 1 + u² on [0, 1] when α1 >= 0.5, it lies in [0, 1] for all u < 1.
///
/// **Rounding.** Near u = 1 the textbook forms cancel catastrophically (ωW and ωC subtract two
/// numbers close to 1). The evaluations below use exactly equivalent factored forms whose
/// factors are all non-negative, e.g. ωW = (1 - u²)² (9 - 4u²) / 9 and, for ωC,
/// 1 + u² - 2u^(2α1) = (1 - u)² + 2u (1 - u^(2α1 - 1)), with 1 - u^e = -expm1(e ln u). They
/// never produce NaN or a negative value, and ωC's base is clamped to [0, 1] besides. Integer α2
/// (and integer 2α1) take a repeated-multiplication path instead of std::pow.
///
/// Thread safety: kernels are immutable values; all member functions are const and reentrant.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <algorithm>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "pbvo/core/math.hpp"
#include "pbvo/core/registry.hpp"

namespace pbvo {

/// @brief A kernel value ω(u) together with its derivative dω/du.
struct KernelSample {
  double value = 0;
  double derivative = 0;
};

/// @brief Blinn's Gaussian restricted to the unit support: exp(-β u²) for u < 1.
///
/// Discontinuous at u = 1 (it jumps from exp(-β) to 0): the artefact Color Plate III shows.
class BlinnKernel {
 public:
  /// @throws Error unless beta is finite and > 0.
  explicit BlinnKernel(double beta = 2.0);
  double beta() const { return beta_; }
  double value(double u) const { return u < 1.0 ? std::exp(-beta_ * u * u) : 0.0; }
  KernelSample sample(double u) const {
    if (!(u < 1.0)) return {};
    const double w = std::exp(-beta_ * u * u);
    return {w, -2.0 * beta_ * u * w};
  }

 private:
  double beta_;
};

/// @brief Nishimura's piecewise quadratic: 1 - 3u² below u = 1/3, 3(1-u)²/2 up to 1 (C1).
class NishimuraKernel {
 public:
  double value(double u) const {
    if (u < kThird) return 1.0 - 3.0 * u * u;
    if (u < 1.0) return 1.5 * sqr(1.0 - u);
    return 0.0;
  }
  KernelSample sample(double u) const {
    if (u < kThird) return {1.0 - 3.0 * u * u, -6.0 * u};
    if (u < 1.0) return {1.5 * sqr(1.0 - u), -3.0 * (1.0 - u)};
    return {};
  }

 private:
  static constexpr double kThird = 1.0 / 3.0;
};

/// @brief Wyvill's soft-object sextic 1 - (4u⁶ - 17u⁴ + 22u²)/9 = (1 - u²)²(9 - 4u²)/9 (C1).
class WyvillKernel {
 public:
  double value(double u) const {
    if (!(u < 1.0)) return 0.0;
    const double t = (1.0 - u) * (1.0 + u);  // 1 - u², accurate near u = 1
    return t * t * (9.0 - 4.0 * u * u) / 9.0;
  }
  KernelSample sample(double u) const {
    if (!(u < 1.0)) return {};
    const double s = u * u, t = (1.0 - u) * (1.0 + u);
    return {t * t * (9.0 - 4.0 * s) / 9.0, -4.0 * u * t * (11.0 - 6.0 * s) / 9.0};
  }
};

/// @brief The [SK97] kernel (|q-p|² - r²)⁴ / r⁸ = (1 - u²)⁴ (C3 at the boundary).
class SK97Kernel {
 public:
  double value(double u) const {
    if (!(u < 1.0)) return 0.0;
    const double t = (1.0 - u) * (1.0 + u);
    return sqr(sqr(t));
  }
  KernelSample sample(double u) const {
    if (!(u < 1.0)) return {};
    const double t = (1.0 - u) * (1.0 + u), t2 = t * t;
    return {t2 * t2, -8.0 * u * t2 * t};
  }
};

/// @brief Wendland's C2 kernel (1 - u)⁴ (4u + 1), positive definite in 3D.
class WendlandKernel {
 public:
  double value(double u) const {
    if (!(u < 1.0)) return 0.0;
    return sqr(sqr(1.0 - u)) * (4.0 * u + 1.0);
  }
  KernelSample sample(double u) const {
    if (!(u < 1.0)) return {};
    const double t = 1.0 - u, t2 = t * t;
    return {t2 * t2 * (4.0 * u + 1.0), -20.0 * u * t2 * t};
  }
};

/// @brief The M4 cubic spline in u = r/H (see the file comment's table).
class M4Kernel {
 public:
  double value(double u) const { return sample(u).value; }
  KernelSample sample(double u) const {
    if (!(u < 1.0)) return {};
    const double a = 1.0 - u, b = std::max(0.0, 1.0 - 2.0 * u);
    return {2.0 * a * a * a - b * b * b, 6.0 * (b * b - a * a)};
  }
};

/// @brief The M5 quartic spline in u = r/H (see the file comment's table).
class M5Kernel {
 public:
  double value(double u) const { return sample(u).value; }
  KernelSample sample(double u) const {
    if (!(u < 1.0)) return {};
    constexpr double c = 125.0 / 46.0;
    const double a = 1.0 - u, b = std::max(0.0, 0.6 - u), d = std::max(0.0, 0.2 - u);
    const double a3 = a * a * a, b3 = b * b * b, d3 = d * d * d;
    return {c * (a3 * a - 5.0 * b3 * b + 10.0 * d3 * d),
            c * (-4.0 * a3 + 20.0 * b3 - 40.0 * d3)};
  }
};

/// @brief The M6 quintic spline in u = r/H (see the file comment's table).
class M6Kernel {
 public:
  double value(double u) const { return sample(u).value; }
  KernelSample sample(double u) const {
    if (!(u < 1.0)) return {};
    constexpr double c = 81.0 / 22.0;
    const double a = 1.0 - u, b = std::max(0.0, 2.0 / 3.0 - u), d = std::max(0.0, 1.0 / 3.0 - u);
    const double a4 = sqr(a * a), b4 = sqr(b * b), d4 = sqr(d * d);
    return {c * (a4 * a - 6.0 * b4 * b + 15.0 * d4 * d),
            c * (-5.0 * a4 + 30.0 * b4 - 75.0 * d4)};
  }
};

/// @brief Wendland's C4 kernel (1 - u)⁶ (1 + 6u + 35u²/3).
class WendlandC4Kernel {
 public:
  double value(double u) const { return sample(u).value; }
  KernelSample sample(double u) const {
    if (!(u < 1.0)) return {};
    const double t = 1.0 - u, t2 = t * t, t5 = t2 * t2 * t;
    return {t5 * t * (1.0 + u * (6.0 + u * (35.0 / 3.0))), -(56.0 / 3.0) * u * t5 * (1.0 + 5.0 * u)};
  }
};

/// @brief Wendland's C6 kernel (1 - u)⁸ (1 + 8u + 25u² + 32u³).
class WendlandC6Kernel {
 public:
  double value(double u) const { return sample(u).value; }
  KernelSample sample(double u) const {
    if (!(u < 1.0)) return {};
    const double t = 1.0 - u, t2 = t * t, t4 = t2 * t2, t7 = t4 * t2 * t;
    return {t7 * t * (1.0 + u * (8.0 + u * (25.0 + 32.0 * u))),
            -22.0 * u * t7 * (1.0 + u * (7.0 + 16.0 * u))};
  }
};

/// @brief Chen's RBF (1 - 2u^(2α1)/(1 + u²))^α2 with α1 >= 0.5, α2 >= 0 (see the file comment).
///
/// α1 = 1.2, α2 = 3 resembles ωN, ωW, ωS and ωB(β = 2); α1 = 1, α2 = 20 resembles ωB(β = 6).
class ChenKernel {
 public:
  /// @throws Error unless alpha1 is finite and >= 0.5 and alpha2 is finite and >= 0.
  explicit ChenKernel(double alpha1 = 1.2, double alpha2 = 3.0);
  double alpha1() const { return alpha1_; }
  double alpha2() const { return alpha2_; }

  /// The base b(u) = 1 - 2u^(2α1)/(1 + u²), in [0, 1] for u in [0, 1].
  double base(double u) const {
    if (twoAlpha1_ == 0) return general(u).base;
    return u > 0.0 ? polynomialBase(u) : 1.0;
  }
  double value(double u) const {
    if (!(u < 1.0)) return 0.0;
    if (twoAlpha1_ == 0) return general(u).value;
    return powAlpha2(u > 0.0 ? polynomialBase(u) : 1.0);
  }
  KernelSample sample(double u) const {
    if (!(u < 1.0)) return {};
    if (twoAlpha1_ == 0) return general(u).sample;
    if (alpha2_ == 0.0) return {1.0, 0.0};
    const double b = u > 0.0 ? polynomialBase(u) : 1.0;
    // u^(2α1 - 1), 1 when the exponent is 0 (also at u = 0)
    const double ue = twoAlpha1_ == 1 ? 1.0 : ipow(u, static_cast<std::uint64_t>(twoAlpha1_ - 1));
    const double s = u * u, d = 1.0 + s;
    const double dbdu = -4.0 * ue * (alpha1_ + (alpha1_ - 1.0) * s) / (d * d);
    const double bPowM1 = integerAlpha2_ ? ipow(b, alpha2Int_ - 1) : std::pow(b, alpha2_ - 1.0);
    return {powAlpha2(b), alpha2_ * bPowM1 * dbdu};
  }
  /// sample(u[i]) for i < n, bit for bit; when 2α1 is not an integer (the log/expm1 path) eight at
  /// a time.
  void sample(const double* u, std::size_t n, KernelSample* out) const;

 private:
  struct General {
    double base;
    KernelSample sample;
    double value;
  };
  /// Non-integer 2α1: u^(2α1 - 1) - 1 = expm1((2α1 - 1) ln u), accurate near u = 1, computed once
  /// for the base, b = ((1 - u)² - 2u (u^(2α1 - 1) - 1)) / (1 + u²), and (as 1 + it) for the
  /// derivative. ln and expm1 are pbvo's own (within 1 and 1.5 ulp, src/field/lanes.hpp) so that
  /// the vector batch gives the same bits.
  General general(double u) const;
  double powAlpha2(double b) const {
    return integerAlpha2_ ? ipow(b, alpha2Int_) : std::pow(b, alpha2_);
  }
  /// b(u) for u > 0 and integer k = 2α1: 1 + u² - 2u^k = (1 - u)(1 - u + 2u Σ_{j<k-1} u^j).
  double polynomialBase(double u) const {
    const double v = 1.0 - u;
    double sum = 0.0;  // Σ_{j=0}^{k-2} u^j, so that 1 - u^(k-1) = (1 - u)·sum
    for (int j = 0; j + 1 < twoAlpha1_; ++j)
      sum = sum * u + 1.0;
    return clamp01(v * (v + 2.0 * u * sum) / (1.0 + u * u));
  }

  double alpha1_, alpha2_;
  int twoAlpha1_ = 0;  ///< 2α1 when it is an integer in [1, 64] (polynomial path), else 0
  bool integerAlpha2_ = false;
  std::uint64_t alpha2Int_ = 0;
};

class Kernel;

/// @brief Any kernel tabulated at N equally spaced u in [0, 1] and linearly interpolated (values
/// and derivatives): an approximation that trades accuracy for speed (ωC's log/expm1 become a
/// lookup). The table's last entry is the left limit at u = 1, so ωB's jump is kept.
///
/// maxError() is the largest |ω_table - ω| measured on 2²⁰ + 1 evenly spaced u plus every
/// midpoint between table entries (where linear interpolation errs most); for a C2 kernel it is
/// bounded by h² max|ω''| / 8 with h = 1/(N - 1).
class TabulatedKernel {
 public:
  /// @throws Error unless 2 <= size <= 2^24.
  TabulatedKernel(const Kernel& base, std::size_t size);
  std::size_t size() const { return n_; }
  double maxError() const { return maxError_; }
  const std::string& baseSpec() const { return baseSpec_; }
  double value(double u) const {
    if (!(u < 1.0)) return 0.0;
    const double t = u * static_cast<double>(n_ - 1);
    const std::size_t k = static_cast<std::size_t>(t);
    const double f = t - static_cast<double>(k);
    const double* v = values_->data();
    return v[k] + f * (v[k + 1] - v[k]);
  }
  KernelSample sample(double u) const {
    if (!(u < 1.0)) return {};
    const double t = u * static_cast<double>(n_ - 1);
    const std::size_t k = static_cast<std::size_t>(t);
    const double f = t - static_cast<double>(k);
    const double* v = values_->data();
    const double* d = derivatives_->data();
    return {v[k] + f * (v[k + 1] - v[k]), d[k] + f * (d[k + 1] - d[k])};
  }

 private:
  std::size_t n_;
  std::string baseSpec_;
  std::shared_ptr<const std::vector<double>> values_, derivatives_;  // n_ + 1 entries (padding)
  double maxError_ = 0;
};

/// @brief Identifies a kernel family.
enum class KernelType {
  Blinn, Nishimura, Wyvill, SK97, Chen, Wendland, Tabulated, M4, M5, M6, WendlandC4, WendlandC6
};

/// @brief One of the six kernels, chosen at run time and dispatched once per batch via visit().
///
/// Spec strings (used by tools and scene files) name a row of kernels(): `blinn:beta=2`,
/// `nishimura`, `wyvill`, `sk97`, `chen:alpha1=1.2,alpha2=3`, `wendland`. Omitted parameters take
/// the defaults the rows declare (shown). Any of them with `table=N` (kernelTableParameter(), e.g.
/// `chen:alpha1=1.2,alpha2=3,table=4096`) is tabulated.
class Kernel {
 public:
  using Variant = std::variant<BlinnKernel, NishimuraKernel, WyvillKernel, SK97Kernel, ChenKernel,
                               WendlandKernel, TabulatedKernel, M4Kernel, M5Kernel, M6Kernel,
                               WendlandC4Kernel, WendlandC6Kernel>;

  /// The paper's recommended default, ωC with α1 = 1.2, α2 = 3.
  Kernel() : k_(ChenKernel{}) {}
  template <class K>
  Kernel(K k) : k_(std::move(k)) {}

  /// Parses a spec string (see the class comment). @throws Error naming the bad part: an
  /// unknown name as "kernel 'SPEC': unknown name (expected blinn, ...)" with "did you mean".
  static Kernel parse(std::string_view spec);
  /// The canonical spec string, e.g. "chen:alpha1=1.2,alpha2=3"; parse(spec()) round-trips.
  std::string spec() const;
  KernelType type() const { return static_cast<KernelType>(k_.index()); }
  /// The SPH kernels' 3D normalisation σ and γ = H/h (the file comment's table), from the row of
  /// kernels(); null for the others (and tabulated ones), which have no SPH normalisation here.
  const struct SphConstants* sph() const;

  double value(double u) const {
    return std::visit([u](const auto& k) { return k.value(u); }, k_);
  }
  KernelSample sample(double u) const {
    return std::visit([u](const auto& k) { return k.sample(u); }, k_);
  }
  /// Calls f(concreteKernel) so that hot loops are compiled per kernel, without per-call dispatch.
  template <class F>
  decltype(auto) visit(F&& f) const {
    return std::visit(std::forward<F>(f), k_);
  }

 private:
  Variant k_;
};

namespace detail {
class RowSpec;
}

/// @brief An SPH kernel's constants: ∫ σ ω(|x|) d³x = 1 over the unit ball (so W(r, H) = σ
/// ω(r/H) / H³ has unit integral) and SWIFT's γ = H / h.
struct SphConstants {
  double sigma = 0;
  double gamma = 0;
};

/// @brief One row of the kernel registry: a kernel family with its declared parameters (defaults
/// and ranges) and how Kernel::parse builds it.
struct KernelRow {
  std::string name;
  std::string synopsis;
  std::vector<Parameter> parameters;
  /// Builds the kernel from its parsed spec, of which it reads only the declared parameters.
  Kernel (*factory)(detail::RowSpec& spec);
  KernelType type;
  /// Set for the SPH kernels: the `sph` blends need it.
  std::optional<SphConstants> sph;
};

/// @brief The kernels Kernel::parse takes, in the order of the file comment's table. Adding one:
/// its class above (with its alternative in Kernel::Variant and KernelType), its row here and its
/// canonical spec in Kernel::spec() (kernel.cpp).
const Registry<KernelRow>& kernels();

/// @brief The support radius H over the smoothing length a file stores, by its convention: "h"
/// gives 1 (Gadget stores H), "2h" 2 (SPLASH and Monaghan store h, H = 2h), "gamma" the kernel's
/// γ (SWIFT stores h = H/γ), a number > 0 itself, and "auto" 1 unless the file says otherwise
/// (setSupport).
/// @throws Error naming the convention: another word, a number not > 0, gamma of a kernel
///         without SphConstants.
double supportScale(std::string_view convention, const Kernel& kernel);

struct PointLoadOptions;
/// @brief Sets how `o` scales radii for `convention` (supportScale) under `kernel`: for "auto" a
/// file that states its convention decides (a SWIFT snapshot: the kernel's γ), any other takes 1.
/// @throws Error as supportScale.
void setSupport(PointLoadOptions& o, std::string_view convention, const Kernel& kernel);

/// @brief `table=N`, which every kernel's spec takes besides its row's parameters: the kernel
/// tabulated at N points (TabulatedKernel); 0, the default, evaluates it exactly.
const Parameter& kernelTableParameter();

}  // namespace pbvo
