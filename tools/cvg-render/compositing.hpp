// Direct-send compositing of a distributed render: rank j receives rows [jH/N, (j+1)H/N) of
// every rank's rays (MPI_Alltoallv), composites them front to back (compositeRays), resolves its
// pixels and sends them to rank 0 (MPI_Gatherv), which then holds the image.
#pragma once

#include <vector>

#include "pbvo/core/image.hpp"
#include "pbvo/render/render.hpp"
#include "ranks.hpp"

namespace pbvo::tools {

/// @brief Composites every rank's rays `mine` (all rows of the image) of the bricks in `order`,
/// front to back (KdBricks::frontToBack). Returns the image on rank 0 (empty elsewhere).
Image compositeOnRanks(Ranks& ranks, const RayImage& mine, const std::vector<int>& order);

}  // namespace pbvo::tools
