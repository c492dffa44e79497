#include "pbvo/kernel.hpp"

#include <cmath>

#include "pbvo/error.hpp"
#include "pbvo/format.hpp"
#include "spec.hpp"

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

Kernel Kernel::parse(std::string_view text) {
  detail::Spec s(text, "kernel");
  const std::string& n = s.name();
  if (n == "blinn") {
    Kernel k{BlinnKernel(s.number("beta", 2.0))};
    s.finish("beta");
    return k;
  }
  if (n == "chen") {
    const double a1 = s.number("alpha1", 1.2), a2 = s.number("alpha2", 3.0);
    s.finish("alpha1, alpha2");
    return Kernel{ChenKernel(a1, a2)};
  }
  Kernel k;
  if (n == "nishimura")
    k = NishimuraKernel{};
  else if (n == "wyvill")
    k = WyvillKernel{};
  else if (n == "sk97")
    k = SK97Kernel{};
  else if (n == "wendland")
    k = WendlandKernel{};
  else
    throw Error("kernel '" + std::string(text) +
                "': unknown name (expected blinn, nishimura, wyvill, sk97, chen or wendland)");
  s.finish("");
  return k;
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
  };
  return std::visit(Namer{}, k_);
}

}  // namespace pbvo
