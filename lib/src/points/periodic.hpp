// Periodic boxes: a cloud's particles wrapped into the box and their images across its faces
// added, so that every index, field and renderer sums the periodic images exactly without
// knowing of them. Private to points/.
#pragma once

#include <string>

#include "pbvo/points/point_set.hpp"

namespace pbvo::detail {

/// Wraps each position of `a` into [box.lo, box.hi) and appends, for each particle whose ball
/// reaches a face (its distance to the face below its radius), its images shifted by ±L along
/// those axes and their combinations (corners: up to 7), with its radius, value, colour and
/// weight. Queries inside the closed box then meet every image of the 27 whose ball reaches
/// them. Returns the frame to build the PointSet with: the box as domain and period, the
/// positions' bounds, the smallest radius. @throws Error naming `path` and the particle for a
/// radius not below the box's smallest side (more than 27 images would reach), or a box that is
/// empty or not finite.
PointSetFrame addPeriodicImages(PointArrays& a, const Box3d& box, const std::string& path);

}  // namespace pbvo::detail
