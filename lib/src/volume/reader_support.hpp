// Shared by the volume format readers: the dense voxels as read, the header checks made before
// any allocation, the conversion of stored voxels to float and the voxel-size override. Private;
// no OpenVDB here, so that the dense readers compile without it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "pbvo/volume/volume.hpp"

namespace pbvo {

/// A dense volume as read from a file, before it becomes a sparse grid.
struct DenseVolume {
  std::array<std::int64_t, 3> dims{};
  std::vector<float> values;  // x fastest
  Vec3d voxelSize{1, 1, 1};
};

/// Bytes of one stored voxel of type `type`.
std::size_t voxelBytes(VoxelType type);
/// The name raw layouts give `type`: "uint8", "float32", ...
const std::string& voxelTypeName(VoxelType type);
/// Every voxel type, in the registry's order.
std::vector<VoxelType> voxelTypes();

/// Checks that the dimensions are positive and their product within options.maxVoxels.
/// @returns the voxel count. @throws Error naming `path`.
std::uint64_t checkDims(const std::string& path, const std::array<std::int64_t, 3>& dims,
                        const VolumeLoadOptions& options);

/// Converts `n` stored voxels of type `type` (big- or little-endian) to float into `out`.
void convertVoxels(const unsigned char* bytes, std::size_t n, VoxelType type, bool bigEndian,
                   std::vector<float>& out);

/// The voxel size: the options' override if set, else the file's.
Vec3d voxelSizeOr(const VolumeLoadOptions& options, const Vec3d& fromFile);

/// Makes `dense` the sparse grid of `volume` (zeros stay inactive background) with its domain,
/// dims, voxel size, value range and the frame diag(voxel size) (volume.cpp, the OpenVDB side);
/// readers whose files place their voxels set volume.frame afterwards.
/// @throws Error naming `source`: non-positive dims or voxel size, a voxel count that does not
///         match the dims, a non-finite voxel under NonFinite::Refuse.
void storeDense(DenseVolume&& dense, const std::string& source, NonFinite nonFinite,
                VolumeData::Impl& volume);

/// Sets the file's placement of `volume` to the row-major affine matrix `m` (index -> world;
/// last row 0 0 0 1), or, when it is not finite or singular, records why `frame: file` cannot use
/// it (`what` names the matrix: "the sform", ...).
void setFrame(VolumeData::Impl& volume, const double m[4][4], const std::string& what);
/// Records that the file's placement is not an affine map, and why (`frame: file` refuses it).
void setFrameIssue(VolumeData::Impl& volume, std::string why);

}  // namespace pbvo
