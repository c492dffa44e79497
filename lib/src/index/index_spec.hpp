// Index specs `name[:key=value,...]` as the registry reads them: parsed by core/spec.hpp, and
// read by a structure's factory through its row's declaration (RowSpec), so that the row (shown
// by the tools' help and the docs) is the whole truth. Private.
#pragma once

#include <memory>
#include <string>

#include "core/spec.hpp"
#include "pbvo/index/influence.hpp"

namespace pbvo::detail {

/// makeIndex on a parsed spec. @throws Error as makeIndex.
std::unique_ptr<InfluenceIndex> makeIndex(std::shared_ptr<const PointSet> points, Spec spec);

}  // namespace pbvo::detail
