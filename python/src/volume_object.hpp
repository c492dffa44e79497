// What a pbvo.Volume holds: the data and, for arrays given an origin, where it stands. Private.
#pragma once

#include <memory>
#include <optional>

#include "pbvo/core/math.hpp"
#include "pbvo/volume/volume.hpp"

namespace pbvo::python {

struct Volume {
  std::shared_ptr<const VolumeData> data;
  std::optional<Vec3d> origin;
  /// origin + [0, N - 1] x voxel size, when there is an origin.
  std::optional<Box3d> worldBox() const;
};

/// "refuse" or "background". @throws py::value_error naming the accepted values.
NonFinite nonFiniteOf(const std::string& name);

}  // namespace pbvo::python
