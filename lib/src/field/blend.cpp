#include "pbvo/field/blend.hpp"

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo {

Blend Blend::normalized(double eta) {
  if (!(eta >= 0.0 && eta <= 1.0))
    throw Error("blend: eta must be in [0, 1], got " + formatDouble(eta));
  return Blend(Rule::Normalized, eta);
}

const Registry<BlendRow>& blends() {
  static const Registry<BlendRow> registry(
      "blend",
      {{"eq2", "S / w_sum above w_sum = 1, S / w_sum^(1-eta) below (Chen 2005 Eq. 2)",
        {{"eta", "1", "the exponent below w_sum = 1 (1: Eq. 1 there)", "[0, 1]"}},
        Blend::Rule::Normalized, "Eq. 2"},
       {"sum", "S = sum of w_i v_i (Chen 2005 Eq. 1)", {}, Blend::Rule::Sum, "Eq. 1"},
       {"sph", "the SPH sum of (m_j / rho_j) A_j W(r, H_j) (needs an SPH kernel, masses, densities)",
        {}, Blend::Rule::Sph, "SPH"},
       {"sph-normalised", "the SPH sum over the sum of (m_j / rho_j) W(r, H_j) (Shepard)", {},
        Blend::Rule::SphNormalised, "normalised SPH"}});
  return registry;
}

Blend Blend::parse(std::string_view name, std::optional<double> eta, std::string_view option) {
  const BlendRow* row = blends().find(name);
  if (!row) {
    std::string accepted;
    for (const BlendRow& r : blends().rows())
      accepted += (accepted.empty() ? "" : " or ") + r.name + " (" + r.equation + ")";
    throw Error(std::string(option) + " must be " + accepted + ", got '" + std::string(name) +
                "'" + blends().didYouMean(name));
  }
  if (row->rule != Rule::Normalized) {
    if (eta)
      throw Error("eta applies to Eq. (2), not to " + std::string(option) + " " + row->name);
    return Blend(row->rule, row->rule == Rule::SphNormalised ? 0.0 : 1.0);
  }
  return normalized(eta.value_or(1.0));
}

std::string_view Blend::name() const {
  for (const BlendRow& row : blends().rows())
    if (row.rule == rule_) return row.name;
  throw Error("blend: rule " + std::to_string(static_cast<int>(rule_)) + " has no registry row");
}

}  // namespace pbvo
