/// @file volume.hpp
/// @brief Volume datasets in sparse OpenVDB FloatGrids, loaded from the registered file formats.
///
/// A VolumeData is a scalar dataset in an OpenVDB FloatGrid (background 0; voxels equal to 0 are
/// inactive, so empty space costs nothing), sampled trilinearly by a VolumeSampler
/// (pbvo/field/volume_sampler.hpp).
/// Its data coordinates are voxel index coordinates, as in Chen 2005 section 4.1: a dense dataset
/// of Nx × Ny × Nz voxels spans [0, Nx-1] × [0, Ny-1] × [0, Nz-1] with voxel (i, j, k) at (i, j,
/// k); a .vdb grid spans its active voxels' bounding box. Each volume also keeps the file's own
/// placement, fileFrame(): voxel index -> world (scanner millimetres for NIfTI), which a scene
/// applies with `frame: file`; by default a scene places [0, N-1]·voxel size instead.
///
/// Formats: the registry volumeFormats() (one row per format: name, synopsis, file-name endings,
/// reader); VolumeData::load picks a format by the file's ending, or raw with a RawLayout.
/// Headers are checked before any allocation: dimensions must be positive and their product
/// within VolumeLoadOptions::maxVoxels, and the file must be large enough for the data.
///
/// Thread safety and lifetime: VolumeData is immutable and shared (shared_ptr).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pbvo/core/math.hpp"
#include "pbvo/core/registry.hpp"
#include "pbvo/core/transform.hpp"

namespace pbvo {

/// @brief Voxel types of raw volumes.
enum class VoxelType { UInt8, Int8, UInt16, Int16, UInt32, Int32, Float32, Float64 };

/// @brief Parses "uint8", "int16", "float32", ... (also "uchar", "short", "float", "double").
/// @throws Error listing the accepted names.
VoxelType parseVoxelType(const std::string& name);

/// @brief The layout of a headerless (raw) volume file; voxels x-fastest, then y, then z.
struct RawLayout {
  std::array<std::int64_t, 3> dims{0, 0, 0};
  VoxelType type = VoxelType::UInt8;
  bool bigEndian = false;
  std::uint64_t offset = 0;  ///< bytes to skip before the voxel data
};

/// @brief What VolumeData::load does with NaN and ±inf voxels.
enum class NonFinite {
  Refuse,     ///< an Error naming the first such voxel (the default)
  Background  ///< they become inactive background (0), counted in nonFiniteVoxels()
};

/// @brief Options for VolumeData::load.
struct VolumeLoadOptions {
  std::string grid;                ///< .vdb: grid name; empty = the first FloatGrid
  std::optional<RawLayout> raw;    ///< set for raw files (any extension)
  std::optional<Vec3d> voxelSize;  ///< overrides the file's voxel size (raw default: 1)
  std::uint64_t maxVoxels = std::uint64_t{1} << 31;  ///< refuse larger volumes before allocating
  /// Keep only the voxels in this box of index coordinates (a rank's brick of a distributed
  /// render, with its margin); the index domain, dims and value range stay the whole file's.
  std::optional<Box3d> clip;
  NonFinite nonFinite = NonFinite::Refuse;
};

/// @brief The Error message for a non-finite voxel at `where` ("voxel (i, j, k)" or "grid 'g'
/// holds a value") under NonFinite::Refuse: it names the options that accept such volumes.
std::string nonFiniteMessage(const std::string& where);

/// @brief An immutable scalar volume in an OpenVDB FloatGrid (see the file comment).
class VolumeData {
 public:
  /// @throws Error naming the file: unreadable, unknown format, bad header, too large, truncated,
  ///         non-finite voxels (unless options.nonFinite is Background), a missing or non-float
  ///         grid.
  static std::shared_ptr<const VolumeData> load(const std::string& path,
                                                const VolumeLoadOptions& options = {});
  /// A dense array, x fastest (values[i + Nx (j + Ny k)]).
  /// @throws Error on size mismatch, non-positive dims or voxel size, non-finite values.
  static std::shared_ptr<const VolumeData> fromDense(const std::array<std::int64_t, 3>& dims,
                                                     const std::vector<float>& values,
                                                     const Vec3d& voxelSize, std::string source);
  ~VolumeData();

  /// Data coordinate domain: [0, N-1] per axis for dense files, the active bbox for .vdb grids.
  const Box3d& indexDomain() const;
  /// Voxels per axis of the index domain (N).
  std::array<std::int64_t, 3> dims() const;
  Vec3d voxelSize() const;
  double minValue() const;  ///< over all voxels of the domain (background included)
  double maxValue() const;
  std::size_t activeVoxels() const;
  /// NaN and ±inf voxels made background under NonFinite::Background (0 otherwise).
  std::size_t nonFiniteVoxels() const;
  /// The file's own placement, voxel index -> world coordinates:
  /// - NIfTI-1/2: the sform when sform_code > 0, else the qform when qform_code > 0, else
  ///   diag(|pixdim|) (the NIfTI rules, matrices computed by the nifti2 library);
  /// - INR: diag(VX, VY, VZ) and the origin (TX, TY, TZ);
  /// - .vdb: the grid's affine transform, rotation and shear included;
  /// - raw and dense: diag(voxel size).
  /// @throws Error naming the file when that placement is not an affine map (a .vdb frustum
  ///         transform, an INR rotation RX/RY/RZ) or is singular.
  const Affine3& fileFrame() const;
  std::size_t memoryBytes() const;
  const std::string& source() const;
  /// The name of the VolumeFormat it was read with (volumeFormats()), or "dense" (fromDense).
  const std::string& format() const;

  /// The voxels of the index domain, x fastest (values[i + Nx (j + Ny k)] is voxel
  /// indexDomain().lo + (i, j, k)), background (inactive) voxels as 0.
  std::vector<float> dense() const;

  /// Writes the grid to a .vdb file (named `gridName`), atomically.
  void writeVdb(const std::string& path, const std::string& gridName = "density") const;
  /// Writes the voxels (dense()) to a NIfTI-1 file (.nii or .nii.gz), float32, atomically:
  /// pixdim the voxel size, the sform the file's placement (fileFrame; diag(voxel size) when it
  /// is not affine), qform unset. @throws Error naming the file.
  void writeNifti(const std::string& path) const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  explicit VolumeData(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// @brief A file format that VolumeData::load reads: one row of the volume format registry.
struct VolumeFormat {
  std::string name;      ///< VolumeData::format() of the volumes it reads: "inr", "nifti", ...
  std::string synopsis;  ///< what it reads, one line (help texts, docs/scene-format.md)
  /// Lower-case file-name endings (".nii.gz"), matched ignoring case; none for raw, which reads
  /// any file name with a RawLayout.
  std::vector<std::string> endings;
  /// Reads `path` into `volume`: grid, domain, dims, voxel size and value range (VolumeData::load
  /// sets the source and the format name). The library's own: Impl is private to it.
  /// @throws Error naming the file.
  void (*read)(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume);
  /// The library that parses the file ("VTK"), or empty for pbvo's own parser (the ones the
  /// fuzz harness feeds).
  std::string library;
};

/// @brief The registered volume formats, in the order their endings are matched and listed.
const Registry<VolumeFormat>& volumeFormats();

/// @brief The registered file-name endings, comma-separated: ".inr, .inr.gz, .nii, ...".
std::string volumeFileEndings();

}  // namespace pbvo
