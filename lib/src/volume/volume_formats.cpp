// The volume format registry: one row per format that VolumeData::load reads. A new format is a
// row here and a reader in its own file (declared in volume_formats.hpp). The row order is the
// order of the lists in messages and help texts, and of the fuzz harness's selector byte
// (tests/fuzz/fuzz_volume.cpp): append rows.
#include "volume/volume_formats.hpp"

#include <cctype>

#include "pbvo/core/error.hpp"

namespace pbvo {

const Registry<VolumeFormat>& volumeFormats() {
  static const Registry<VolumeFormat> registry(
      "volume format",
      {{"inr",
        "INRIMAGE-4 (as in CGAL's data), plain or gzip-compressed: unsigned/signed fixed 8/16/32 "
        "bits and float 32/64, little- or big-endian per CPU=; voxel size from VX/VY/VZ, frame: "
        "file adds the origin TX/TY/TZ",
        {".inr", ".inr.gz"},
        &readInr,
        ""},
       {"nifti",
        "NIfTI-1/2, the header via the nifti2 library: the first 3D volume, scl_slope/scl_inter "
        "applied; voxel size from pixdim, frame: file from the sform, else the qform",
        {".nii", ".nii.gz"},
        &readNifti,
        ""},
       {"vdb",
        "OpenVDB: the named FloatGrid (or the first FloatGrid), its domain the active voxels' "
        "bounding box; voxel size from its transform, frame: file the whole affine transform",
        {".vdb"},
        &readVdb,
        ""},
       {"raw",
        "headerless voxels, x fastest, any file name: dims, voxel type, endianness and header "
        "offset from a raw layout; voxel size 1",
        {},
        &readRaw,
        ""},
       {"vti",
        "VTK XML image data, through VTK's reader: the point-data scalars (one component); voxel "
        "size from Spacing, frame: file from Origin, Spacing and Direction",
        {".vti"},
        &readVtkVolume,
        "VTK"},
       {"vtk-legacy",
        "legacy VTK STRUCTURED_POINTS, through VTK's reader: the scalars; voxel size from "
        "SPACING, frame: file adds ORIGIN",
        {".vtk"},
        &readVtkVolume,
        "VTK"},
       {"metaimage",
        "MetaImage (ITK's .mha, or .mhd with its raw file), through VTK's reader: voxel size "
        "from ElementSpacing, frame: file adds Offset and TransformMatrix",
        {".mha", ".mhd"},
        &readVtkVolume,
        "VTK"},
       {"nrrd",
        "NRRD (.nrrd, or .nhdr with its data file; raw, ascii, gzip or bzip2), through Teem's "
        "nrrd library: 3 axes of scalars; voxel size from the space directions (or spacings), "
        "frame: file from the space directions and origin",
        {".nrrd", ".nhdr"},
        &readNrrd,
        "Teem"},
       {"tiff-stack",
        "a TIFF stack, through OpenImageIO: one single-channel page per z slice, the samples in "
        "their stored type; voxel size 1",
        {".tif", ".tiff"},
        &readTiffStack,
        "OpenImageIO"}});
  return registry;
}

std::string volumeFileEndings() {
  std::string list;
  for (const VolumeFormat& f : volumeFormats())
    for (const std::string& ending : f.endings)
      list += (list.empty() ? "" : ", ") + ending;
  return list;
}

namespace {

bool endsWith(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i])
      return false;
  return true;
}

}  // namespace

const VolumeFormat& volumeFormatFor(const std::string& path, const VolumeLoadOptions& options) {
  for (const VolumeFormat& f : volumeFormats()) {
    if (options.raw) {
      if (f.endings.empty()) return f;
      continue;
    }
    for (const std::string& ending : f.endings)
      if (endsWith(path, ending)) return f;
  }
  throw Error(FileLoc{path},
              "unknown volume format (expected " + volumeFileEndings() +
                  ", or a raw layout: `raw: {dims: [NX, NY, NZ], type: T}` in a scene, "
                  "pbvo-extract --dims NX,NY,NZ --type T, Volume.load(path, dims=..., type=...))");
}

}  // namespace pbvo
