// Index specs `name[:key=value,...]` as the registry reads them: parsed by core/spec.hpp, and
// read by a structure's factory through its row's declaration (RowSpec), so that the row (shown
// by the tools' help and the docs) is the whole truth. Private.
#pragma once

#include <memory>
#include <string>

#include "core/spec.hpp"
#include "pbvo/index/influence.hpp"

namespace pbvo::detail {

/// Spec::setDefault(key, value) when the structure the spec names declares `key`; specs of other
/// structures (and unknown names, which makeIndex reports) are left as they are. A scene's
/// memory cap reaches the structures that have one this way.
void setDeclaredDefault(Spec& spec, const std::string& key, const std::string& value);

/// makeIndex on a parsed spec. @throws Error as makeIndex.
std::unique_ptr<InfluenceIndex> makeIndex(std::shared_ptr<const PointSet> points, Spec spec);

}  // namespace pbvo::detail
