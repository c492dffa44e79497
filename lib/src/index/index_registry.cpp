// The index registry and makeIndex, which looks specs up in it.
#include <algorithm>

#include "core/closest.hpp"
#include "core/row_names.hpp"
#include "index/index_spec.hpp"
#include "index/index_types.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo {

const std::vector<IndexType>& indexTypes() {
  static const std::vector<IndexType> types = {
      detail::autoIndexType(),          detail::bruteForceIndexType(),
      detail::cellGridIndexType(),      detail::octreeIndexType(),
      detail::vdbGridIndexType(),
      detail::particleAtlasIndexType(), detail::pointIndexGridIndexType(),
      detail::embreeBvhIndexType(),     detail::kdTreeIndexType()};
  return types;
}

std::string IndexType::usage() const {
  std::string s = name;
  for (std::size_t k = 0; k < parameters.size(); ++k)
    s += (k == 0 ? "[:" : ",") + parameters[k].name + "=" + parameters[k].defaultValue;
  return parameters.empty() ? s : s + "]";
}

std::unique_ptr<InfluenceIndex> makeIndex(std::shared_ptr<const PointSet> points,
                                          std::string_view text) {
  detail::Spec parsed(text, "index");
  const std::vector<IndexType>& types = indexTypes();
  const auto type = std::find_if(types.begin(), types.end(),
                                 [&](const IndexType& t) { return t.name == parsed.name(); });
  if (type == types.end()) {
    const std::vector<std::string> names = detail::rowNames(types);
    const std::string best = detail::closest(parsed.name(), names);
    throw Error("index '" + std::string(text) + "': unknown structure (expected " + oneOf(names) +
                ")" + (best.empty() ? "" : "; did you mean '" + best + "'?"));
  }
  detail::IndexSpec spec(std::move(parsed), text, *type);
  return type->factory(std::move(points), spec);
}

}  // namespace pbvo
