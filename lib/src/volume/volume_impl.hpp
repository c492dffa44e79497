// The OpenVDB side of VolumeData, shared by the volume translation units. Private.
#pragma once

#include <openvdb/openvdb.h>

#include <functional>
#include <string>

#include "pbvo/volume.hpp"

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

/// Calls openvdb::initialize() once.
void initializeOpenVdb();

/// Opens the .vdb file at `path` and calls `visit` with each grid's name and metadata, in file
/// order; `visit` may read the grid with file.readGrid(name) (vdb_reader.cpp).
/// @throws Error naming the file when OpenVDB cannot read it.
void forEachVdbGrid(const std::string& path,
                    const std::function<void(openvdb::io::File& file, const std::string& name,
                                             const openvdb::GridBase& metadata)>& visit);

}  // namespace pbvo
