// Constructors of the acceleration structures implemented beside their heavy dependencies
// (OpenVDB, Embree, nanoflann), for makeIndex. Private.
#pragma once

#include <memory>

#include "pbvo/influence.hpp"

namespace pbvo::detail {

class Spec;

std::unique_ptr<InfluenceIndex> makeVdbGridIndex(std::shared_ptr<const PointSet> points,
                                                 Spec& spec);
std::unique_ptr<InfluenceIndex> makeParticleAtlasIndex(std::shared_ptr<const PointSet> points,
                                                       Spec& spec);
std::unique_ptr<InfluenceIndex> makePointIndexGridIndex(std::shared_ptr<const PointSet> points,
                                                        Spec& spec);
std::unique_ptr<InfluenceIndex> makeEmbreeIndex(std::shared_ptr<const PointSet> points, Spec& spec);
std::unique_ptr<InfluenceIndex> makeKdTreeIndex(std::shared_ptr<const PointSet> points, Spec& spec);

}  // namespace pbvo::detail
