// The OpenVDB side of VolumeData, shared by the volume translation units. Private.
#pragma once

#include <openvdb/openvdb.h>

#include "pbvo/volume.hpp"

namespace pbvo {

struct VolumeData::Impl {
  openvdb::FloatGrid::Ptr grid;
  Box3d domain;
  std::array<std::int64_t, 3> dims{};
  Vec3d voxelSize{1, 1, 1};
  double minValue = 0, maxValue = 0;
  std::string source, format;
};

/// Calls openvdb::initialize() once.
void initializeOpenVdb();

}  // namespace pbvo
