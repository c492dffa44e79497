// OpenVDB set-up shared by every folder that opens grids (volumes, point data, the OpenVDB-backed
// indexes), so that none of them reaches into another's private headers. Private.
#pragma once

#include <openvdb/openvdb.h>

#include <functional>
#include <string>

namespace pbvo {

/// Calls openvdb::initialize() once.
void initializeOpenVdb();

/// Opens the .vdb file at `path` and calls `visit` with each grid's name and metadata, in file
/// order; `visit` may read the grid with file.readGrid(name).
/// @throws Error naming the file when OpenVDB cannot read it.
void forEachVdbGrid(const std::string& path,
                    const std::function<void(openvdb::io::File& file, const std::string& name,
                                             const openvdb::GridBase& metadata)>& visit);

}  // namespace pbvo
