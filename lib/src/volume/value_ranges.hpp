// Bounds of a volume's trilinear interpolant per cell of a coarse grid, for exact value-range
// skipping (the renderer leaves out the cells where the object's opacity is 0 for every value the
// bound allows). Private; keeps OpenVDB out of the scene's translation units.
#pragma once

#include <utility>
#include <vector>

#include "pbvo/volume/volume.hpp"

namespace pbvo {

/// For the n³ cells of `box` (x fastest; box in index coordinates, or in the coordinates
/// `indexToBox` maps the index coordinates to, covering the image of v.indexDomain()):
/// [lo, hi] with lo <= every value and hi >= every value that a trilinear sample of `v` takes
/// anywhere in the cell or in a cell within one cell of it (the margin against the rounding of
/// the ray walk that looks the cells up). The background 0 is always included, and the bounds are
/// widened by 2^-40 relative so that the interpolant's own rounding (a few ulp beyond its
/// voxels' range) stays inside.
std::vector<std::pair<double, double>> interpolantRanges(const VolumeData& v, const Box3d& box,
                                                         int n,
                                                         const Affine3* indexToBox = nullptr);

}  // namespace pbvo
