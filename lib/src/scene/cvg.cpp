#include "pbvo/scene/cvg.hpp"

#include "core/row_names.hpp"

namespace pbvo {

const std::vector<std::string>& cvgOperatorNames() {
  static const std::vector<std::string> names = detail::rowNames(kCvgOperators);
  return names;
}

}  // namespace pbvo
