#include "pbvo/cvg.hpp"

namespace pbvo {

const std::vector<std::string>& cvgOperatorNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const CvgOperatorRule& r : kCvgOperators)
      v.emplace_back(r.name);
    return v;
  }();
  return names;
}

}  // namespace pbvo
