// The volume format registry: one row per format that VolumeData::load reads. A new format is a
// row here and a reader in its own file. The row order is the order of the lists in messages and
// help texts, and of the fuzz harness's selector byte (tests/fuzz/fuzz_volume.cpp): append rows.
#include "volume/volume_formats.hpp"

#include <cctype>

#include "pbvo/core/error.hpp"

namespace pbvo {

const std::vector<VolumeFormatReader>& volumeFormatReaders() {
  static const std::vector<VolumeFormatReader> readers = {
      {{"inr",
        {".inr", ".inr.gz"},
        "INRIMAGE-4 (as in CGAL's data), plain or gzip-compressed: unsigned/signed fixed 8/16/32 "
        "bits and float 32/64, little- or big-endian per CPU=; voxel size from VX/VY/VZ, frame: "
        "file adds the origin TX/TY/TZ"},
       &readInr},
      {{"nifti",
        {".nii", ".nii.gz"},
        "NIfTI-1/2, the header via the nifti2 library: the first 3D volume, scl_slope/scl_inter "
        "applied; voxel size from pixdim, frame: file from the sform, else the qform"},
       &readNifti},
      {{"vdb",
        {".vdb"},
        "OpenVDB: the named FloatGrid (or the first FloatGrid), its domain the active voxels' "
        "bounding box; voxel size from its transform, frame: file the whole affine transform"},
       &readVdb},
      {{"raw",
        {},
        "headerless voxels, x fastest, any file name: dims, voxel type, endianness and header "
        "offset from a raw layout; voxel size 1"},
       &readRaw},
  };
  return readers;
}

const std::vector<VolumeFormat>& volumeFormats() {
  static const std::vector<VolumeFormat> formats = [] {
    std::vector<VolumeFormat> f;
    for (const VolumeFormatReader& r : volumeFormatReaders())
      f.push_back(r.format);
    return f;
  }();
  return formats;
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

const VolumeFormatReader& volumeFormatFor(const std::string& path,
                                          const VolumeLoadOptions& options) {
  for (const VolumeFormatReader& r : volumeFormatReaders()) {
    if (options.raw) {
      if (r.format.endings.empty()) return r;
      continue;
    }
    for (const std::string& ending : r.format.endings)
      if (endsWith(path, ending)) return r;
  }
  throw Error(FileLoc{path},
              "unknown volume format (expected " + volumeFileEndings() + ", or a raw layout)");
}

}  // namespace pbvo
