// A table left in its files (PointTable::inPlace: an HDF5 snapshot's contiguous datasets), read
// a chunk of rows at a time with pread and decoded in parallel, as the binary PLY reader reads
// its vertices: the datasets pass neither through libhdf5, which is serial, nor through a copy
// of the cloud in memory (at 10^7 particles, 0.55 s of a 1.4 s load, half of it first touch of
// the copy's 400 MB). Private to points/.
#pragma once

#include <memory>

#include "points/attribute_plan.hpp"
#include "points/point_source.hpp"
#include "points/point_table.hpp"

namespace pbvo::detail {

/// The table's points mapped by the plan, chunk by chunk (the table must outlive it). A
/// non-finite coordinate is refused naming the file, the dataset and the particle's row in it.
std::unique_ptr<PointSource> inPlaceSource(const PointTable& table, AttributePlan plan);

/// The bounds of the table's finite positions (the load reports the others).
Box3d inPlaceBounds(const PointTable& table);

}  // namespace pbvo::detail
