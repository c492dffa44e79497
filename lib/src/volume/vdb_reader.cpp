// The OpenVDB format: a FloatGrid of a .vdb file, kept sparse (no dense copy).
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "pbvo/core/error.hpp"
#include "volume/reader_support.hpp"
#include "volume/volume_formats.hpp"
#include "volume/volume_impl.hpp"

namespace pbvo {

namespace {

// The grid options.grid names, or the first FloatGrid. @throws Error listing the file's grids.
openvdb::FloatGrid::Ptr readFloatGrid(const std::string& path, const VolumeLoadOptions& options) {
  const FileLoc where{path};
  openvdb::GridBase::Ptr base;
  std::string available;
  forEachVdbGrid(path, [&](openvdb::io::File& file, const std::string& name,
                           const openvdb::GridBase& metadata) {
    available += (available.empty() ? "" : ", ") + name + " (" + metadata.valueType() + ")";
    if (base) return;
    if (options.grid.empty() ? metadata.isType<openvdb::FloatGrid>() : name == options.grid)
      base = file.readGrid(name);
  });
  if (!base)
    throw Error(where, (options.grid.empty() ? std::string("no float grid")
                                             : "no grid named '" + options.grid + "'") +
                           " (grids: " + (available.empty() ? "none" : available) + ")");
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
  if (!grid)
    throw Error(where,
                "grid '" + base->getName() + "' is not a float grid (grids: " + available + ")");
  return grid;
}

// Non-finite values: refused (a background always, active values under NonFinite::Refuse), or
// the active ones made inactive background before the bounding box is taken. Tiles are filled
// whole (a root tile holds 4096³ voxels: never listed voxel by voxel).
void dropNonFinite(openvdb::FloatGrid& grid, const std::string& path, NonFinite policy,
                   VolumeData::Impl& volume) {
  const FileLoc where{path};
  if (!std::isfinite(grid.background()))
    throw Error(where, "grid '" + grid.getName() + "' has a non-finite background value");
  std::vector<openvdb::CoordBBox> nonFinite;
  for (auto it = grid.cbeginValueOn(); it; ++it)
    if (!std::isfinite(*it)) {
      if (policy == NonFinite::Refuse)
        throw Error(where, nonFiniteMessage("grid '" + grid.getName() + "' holds a value that"));
      nonFinite.push_back(it.getBoundingBox());
    }
  volume.nonFiniteVoxels = 0;
  for (const openvdb::CoordBBox& b : nonFinite) {
    grid.tree().fill(b, grid.background(), false);
    volume.nonFiniteVoxels += b.volume();
  }
  if (!nonFinite.empty()) grid.pruneGrid();
}

// The active voxels' bounding box as the domain, its dims, the voxel size and the value range
// (the background counts where the box holds inactive voxels).
// @throws Error for an empty grid or a box above options.maxVoxels.
void setExtent(const openvdb::FloatGrid& grid, const std::string& path,
               const VolumeLoadOptions& options, VolumeData::Impl& volume) {
  const FileLoc where{path};
  const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
  if (box.empty()) throw Error(where, "grid '" + grid.getName() + "' has no active voxels");
  const openvdb::Index64 voxels = box.volume();
  if (voxels > options.maxVoxels)
    throw Error(where, "the active bounding box holds " + std::to_string(voxels) +
                           " voxels, more than the limit of " + std::to_string(options.maxVoxels));
  const openvdb::Vec3d vs = grid.voxelSize();
  volume.voxelSize = voxelSizeOr(options, {vs.x(), vs.y(), vs.z()});
  volume.domain = Box3d{{double(box.min().x()), double(box.min().y()), double(box.min().z())},
                        {double(box.max().x()), double(box.max().y()), double(box.max().z())}};
  for (int a = 0; a < 3; ++a)
    volume.dims[a] = box.dim()[a];
  volume.minValue = std::numeric_limits<double>::infinity();
  volume.maxValue = -std::numeric_limits<double>::infinity();
  if (grid.activeVoxelCount() < voxels) volume.minValue = volume.maxValue = grid.background();
  for (auto it = grid.cbeginValueOn(); it; ++it) {
    volume.minValue = std::min<double>(volume.minValue, *it);
    volume.maxValue = std::max<double>(volume.maxValue, *it);
  }
}

// The grid's own placement: the images of the origin and of the unit index vectors.
void setVdbFrame(const openvdb::FloatGrid& grid, VolumeData::Impl& volume) {
  const openvdb::math::MapBase::ConstPtr map = grid.transform().baseMap();
  if (!map->isLinear()) {
    setFrameIssue(volume, "grid '" + grid.getName() + "' has a " + map->type() +
                              " transform, not an affine one: frame: file needs an affine map");
    return;
  }
  const openvdb::Vec3d o = map->applyMap(openvdb::Vec3d(0, 0, 0));
  double m[4][4] = {{0, 0, 0, o.x()}, {0, 0, 0, o.y()}, {0, 0, 0, o.z()}, {0, 0, 0, 1}};
  for (int c = 0; c < 3; ++c) {
    openvdb::Vec3d e(0, 0, 0);
    e[c] = 1;
    const openvdb::Vec3d col = map->applyMap(e) - o;
    for (int r = 0; r < 3; ++r)
      m[r][c] = col[r];
  }
  setFrame(volume, m, "the grid's transform");
}

}  // namespace

void readVdb(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume) {
  const openvdb::FloatGrid::Ptr grid = readFloatGrid(path, options);
  dropNonFinite(*grid, path, options.nonFinite, volume);
  setExtent(*grid, path, options, volume);
  setVdbFrame(*grid, volume);
  volume.grid = grid;
}

}  // namespace pbvo
