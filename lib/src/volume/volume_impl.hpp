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

/// A dense volume as read from a file, before it becomes a sparse grid.
struct DenseVolume {
  std::array<std::int64_t, 3> dims{};
  std::vector<float> values;  // x fastest
  Vec3d voxelSize{1, 1, 1};
  std::string format;
};

/// Readers of the dense formats (volume_readers.cpp). @throws Error naming the file.
DenseVolume readNifti(const std::string& path, const VolumeLoadOptions& options);
DenseVolume readInr(const std::string& path, const VolumeLoadOptions& options);
DenseVolume readRaw(const std::string& path, const RawLayout& layout,
                    const VolumeLoadOptions& options);

/// Calls openvdb::initialize() once.
void initializeOpenVdb();

}  // namespace pbvo
