// The Morton-ordered compact store that PointSet builds from a validated point source (the
// "Storage" of point_set.hpp). Private to points/.
#pragma once

#include "pbvo/points/point_set.hpp"

namespace pbvo::detail {

/// Fills `store` with the points of `points` (already validated) sorted by (Morton key over `box`,
/// input index), and frames their blocks. The source is read twice more: once to count the points
/// of each coarse Morton bucket, once to place each point in its bucket's range of the store;
/// each bucket is then sorted in cache, so the order is the one a stable sort of the whole cloud
/// would give, without a key or permutation array of the whole cloud.
/// @param box the bounds of the positions (of the whole cloud, for a part of one).
/// @param floatPositions every coordinate is a float: they wait in the offsets' own memory until
///        their block is framed (doubles in a transient array).
/// @returns the largest error of a stored fixed-point position relative to its radius (blocks
///          above kPositionTolerance keep exact positions and do not count).
double storeSorted(const PointSource& points, const Box3d& box, bool floatPositions,
                   PointStore& store);

}  // namespace pbvo::detail
