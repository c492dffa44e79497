// The index registry and makeIndex, which looks specs up in it. Each row is defined beside its
// structure (the OpenVDB, Embree and nanoflann ones beside their heavy dependencies).
#include "index/index_spec.hpp"

namespace pbvo {

namespace detail {

IndexType autoIndexType(), bruteForceIndexType(), cellGridIndexType(), octreeIndexType(),
    vdbGridIndexType(), particleAtlasIndexType(), pointIndexGridIndexType(), embreeBvhIndexType(),
    kdTreeIndexType();

void setDeclaredDefault(Spec& spec, const std::string& key, const std::string& value) {
  const IndexType* type = indexTypes().find(spec.name());
  if (type && declares(type->parameters, key)) spec.setDefault(key, value);
}

std::unique_ptr<InfluenceIndex> makeIndex(std::shared_ptr<const PointSet> points, Spec spec) {
  const IndexType* type = indexTypes().find(spec.name());
  if (!type) spec.throwUnknownName(indexTypes(), "structure");
  RowSpec declared(std::move(spec), type->name, type->parameters);
  return type->factory(std::move(points), declared);
}

}  // namespace detail

const Registry<IndexType>& indexTypes() {
  static const Registry<IndexType> registry(
      "index structure",
      {detail::autoIndexType(), detail::bruteForceIndexType(), detail::cellGridIndexType(),
       detail::octreeIndexType(), detail::vdbGridIndexType(), detail::particleAtlasIndexType(),
       detail::pointIndexGridIndexType(), detail::embreeBvhIndexType(), detail::kdTreeIndexType()});
  return registry;
}

std::unique_ptr<InfluenceIndex> makeIndex(std::shared_ptr<const PointSet> points,
                                          std::string_view spec) {
  return detail::makeIndex(std::move(points), detail::Spec(spec, "index"));
}

}  // namespace pbvo
