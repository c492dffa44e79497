/// @file volume_sampler.hpp
/// @brief The field of a VolumeData: its trilinear interpolant and that interpolant's gradient.
///
/// openvdb::tools::BoxSampler fetches the eight voxels around a position; the interpolation runs
/// in double (BoxSampler's own rounds to float at each lerp). Positions are data (index)
/// coordinates; the field is 0 outside the active voxels.
///
/// Thread safety: one VolumeSampler per thread (each keeps an OpenVDB accessor cache); any number
/// may sample one VolumeData at once.
#pragma once

#include <memory>

#include "pbvo/core/math.hpp"
#include "pbvo/volume/volume.hpp"

namespace pbvo {

/// @brief Per-thread trilinear sampling of a VolumeData (BoxSampler over a cached accessor).
class VolumeSampler {
 public:
  explicit VolumeSampler(const VolumeData& volume);
  ~VolumeSampler();
  VolumeSampler(const VolumeSampler&) = delete;
  VolumeSampler& operator=(const VolumeSampler&) = delete;

  /// The trilinear interpolant at data (index) coordinates; 0 outside the active voxels.
  double sample(const Vec3d& index);
  /// Value and the exact gradient of the trilinear interpolant (per index unit).
  ValueGradient sampleGradient(const Vec3d& index);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbvo
