#include "pbvo/blend.hpp"

#include "pbvo/error.hpp"
#include "pbvo/format.hpp"

namespace pbvo {

Blend Blend::normalized(double eta) {
  if (!(eta >= 0.0 && eta <= 1.0))
    throw Error("blend: eta must be in [0, 1], got " + formatDouble(eta));
  return Blend(Rule::Normalized, eta);
}

}  // namespace pbvo
