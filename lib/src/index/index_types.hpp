// The registry's entries, each defined beside its structure (the OpenVDB, Embree and nanoflann
// ones beside their heavy dependencies); index_registry.cpp lists them. Private.
#pragma once

#include "pbvo/index/influence.hpp"

namespace pbvo::detail {

IndexType autoIndexType();
IndexType bruteForceIndexType();
IndexType octreeIndexType();
IndexType vdbGridIndexType();
IndexType particleAtlasIndexType();
IndexType pointIndexGridIndexType();
IndexType embreeBvhIndexType();
IndexType kdTreeIndexType();
IndexType cellGridIndexType();

}  // namespace pbvo::detail
