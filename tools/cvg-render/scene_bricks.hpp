// What the distributed render reads off the plan scene to split it into bricks: where each
// file's instances put its data in the world, the volumes' share of the work grid, and the part
// of each volume a brick needs.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "pbvo/core/transform.hpp"
#include "pbvo/render/bricks.hpp"
#include "pbvo/scene/scene.hpp"

namespace pbvo::tools {

/// @brief The data-to-world maps of every instance of each file of `kind` ("points" or
/// "volume"), by file (in load order); for volumes from voxel index coordinates (through a
/// file's frame: the clips are index boxes). With `paths`, the files' paths in that order.
std::vector<std::vector<Affine3>> fileInstances(const Scene& plan, const std::string& kind,
                                                std::vector<std::string>* paths = nullptr);

/// @brief Each volume file's voxels a rank needs: the brick grown by the margin, in the voxel
/// index coordinates of every instance, and one voxel more for the trilinear interpolant's
/// neighbours.
std::map<std::string, Box3d> volumeClips(const Scene& plan, const Box3d& brick, double margin);

/// @brief Adds the volumes' voxels over their instances' world boxes to `work`.
void addVolumeWork(const Scene& plan, WorkGrid& work);

/// @brief The voxels of every volume file the scene loaded.
std::uint64_t volumeVoxels(const Scene& scene);

}  // namespace pbvo::tools
