#include "pbvo/scene/cvg.hpp"

namespace pbvo {

const Registry<CvgOperatorRule>& cvgOperators() {
  static const Registry<CvgOperatorRule> registry(
      "operator", std::vector<CvgOperatorRule>(kCvgOperators.begin(), kCvgOperators.end()));
  return registry;
}

}  // namespace pbvo
