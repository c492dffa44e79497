// The OpenVDB side of VolumeData, shared by the volume translation units. Private.
#pragma once

#include "core/openvdb.hpp"

#include <string>

#include "pbvo/volume/volume.hpp"

namespace pbvo {

struct VolumeData::Impl {
  openvdb::FloatGrid::Ptr grid;
  Box3d domain;
  std::array<std::int64_t, 3> dims{};
  Vec3d voxelSize{1, 1, 1};
  double minValue = 0, maxValue = 0;
  std::size_t nonFiniteVoxels = 0;
  Affine3 frame;           ///< the file's placement, index -> world (VolumeData::fileFrame)
  std::string frameIssue;  ///< why the file's placement is not an affine map; empty if it is
  std::string source, format;
};

}  // namespace pbvo
