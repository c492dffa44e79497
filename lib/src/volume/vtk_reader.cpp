// The volume formats VTK reads (.vti, legacy .vtk, .mha/.mhd), through the VTK
// reader module (core/vtk_module.hpp): the voxels, the voxel size from the spacing and, for
// frame: file, the file's origin, spacing and direction (a MetaImage's TransformMatrix read here:
// VTK's reader leaves it out). VTK allocates the voxels while it reads, so the voxel limit is
// checked after the read.
#include <array>
#include <cctype>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "core/vtk_module.hpp"
#include "pbvo/core/error.hpp"
#include "volume/reader_support.hpp"
#include "volume/volume_formats.hpp"
#include "volume/volume_impl.hpp"

namespace pbvo {

namespace {

// What pbvo reads of a MetaImage header itself: the TransformMatrix (or its synonyms Rotation,
// Orientation), which VTK's reader does not apply, and the voxel bytes the data needs, which VTK's
// reader does not check (a short file would read as zeros).
struct MetaImageHeader {
  std::optional<std::array<double, 9>> direction;  ///< row-major, from the TransformMatrix
  std::uint64_t voxelBytes = 0;  ///< of uncompressed data; 0: not checked
  std::string dataFile;          ///< "LOCAL" or the data file's name
  std::uintmax_t headerBytes = 0;
};

std::uint64_t metaElementBytes(const std::string& type) {
  if (type == "MET_UCHAR" || type == "MET_CHAR") return 1;
  if (type == "MET_USHORT" || type == "MET_SHORT") return 2;
  if (type == "MET_UINT" || type == "MET_INT" || type == "MET_FLOAT") return 4;
  if (type == "MET_ULONG" || type == "MET_LONG" || type == "MET_DOUBLE" ||
      type == "MET_ULONG_LONG" || type == "MET_LONG_LONG")
    return 8;
  return 0;
}

MetaImageHeader readMetaImageHeader(const std::string& path) {
  MetaImageHeader h;
  std::ifstream is(path, std::ios::binary);
  std::uint64_t voxels = 1, element = 0, channels = 1;
  bool compressed = false;
  for (std::string line; std::getline(is, line);) {
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    std::istringstream key(line.substr(0, eq)), values(line.substr(eq + 1));
    std::string name;
    key >> name;
    if (name == "TransformMatrix" || name == "Rotation" || name == "Orientation") {
      std::array<double, 9> m{};
      for (double& v : m)
        if (!(values >> v)) throw Error(FileLoc{path}, name + " needs 9 numbers");
      std::array<double, 9> d{};  // row i of the matrix is the direction of axis i (ITK)
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          d[3 * r + c] = m[3 * c + r];
      h.direction = d;
    } else if (name == "DimSize") {
      for (double v; values >> v;)
        voxels *= static_cast<std::uint64_t>(std::max(0.0, v));
    } else if (name == "ElementType") {
      std::string t;
      values >> t;
      element = metaElementBytes(t);
    } else if (name == "ElementNumberOfChannels") {
      values >> channels;
    } else if (name == "CompressedData") {
      std::string v;
      values >> v;
      compressed = v == "True" || v == "true";
    } else if (name == "ElementDataFile") {
      values >> h.dataFile;
      h.headerBytes = static_cast<std::uintmax_t>(is.tellg());
      break;
    }
  }
  if (!compressed) h.voxelBytes = voxels * element * channels;
  return h;
}

// The MetaImage's data must hold its voxels (LOCAL: after the header; else the data file).
void checkMetaImageData(const std::string& path, const MetaImageHeader& h) {
  if (h.voxelBytes == 0 || h.dataFile.empty()) return;
  namespace fs = std::filesystem;
  const bool local = h.dataFile == "LOCAL";
  const fs::path data = local ? fs::path(path) : fs::path(path).parent_path() / h.dataFile;
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(data, ec);
  if (ec) return;  // VTK's reader names a missing data file
  const std::uintmax_t held = local ? (size > h.headerBytes ? size - h.headerBytes : 0) : size;
  if (held < h.voxelBytes)
    throw Error(FileLoc{path}, "truncated MetaImage data: " + std::to_string(h.voxelBytes) +
                                   " bytes needed, " + std::to_string(held) + " in " +
                                   (local ? std::string("the file") : data.string()));
}

bool isMetaImage(const std::string& path) {
  std::string lower = path;
  for (char& c : lower)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return lower.ends_with(".mha") || lower.ends_with(".mhd");
}

}  // namespace

void readVtkVolume(const std::string& path, const VolumeLoadOptions& options,
                   VolumeData::Impl& volume) {
  MetaImageHeader meta;
  if (isMetaImage(path)) {
    meta = readMetaImageHeader(path);
    checkMetaImageData(path, meta);
  }
  detail::VtkVolume v;
  if (const std::string error = detail::vtkReaders(path).readVolume(path, v); !error.empty())
    throw Error(FileLoc{path}, error);
  checkDims(path, v.dims, options);
  if (meta.direction) v.direction = *meta.direction;
  DenseVolume d;
  d.dims = v.dims;
  d.values = std::move(v.values);
  // The voxel size is the spacing's magnitude; its sign (a flipped axis) is the frame's.
  d.voxelSize = voxelSizeOr(options, {std::fabs(v.spacing[0]), std::fabs(v.spacing[1]),
                                      std::fabs(v.spacing[2])});
  storeDense(std::move(d), path, options.nonFinite, volume);
  // index -> world: origin + D diag(spacing) (index + first).
  double m[4][4] = {{0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 1}};
  for (int r = 0; r < 3; ++r) {
    m[r][3] = v.origin[r];
    for (int c = 0; c < 3; ++c) {
      m[r][c] = v.direction[3 * r + c] * v.spacing[c];
      m[r][3] += m[r][c] * static_cast<double>(v.first[c]);
    }
  }
  setFrame(volume, m, "the file's origin, spacing and direction");
}

}  // namespace pbvo
