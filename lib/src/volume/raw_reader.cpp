// The raw format: headerless voxels whose layout (dims, type, byte order, offset) the caller gives.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "volume/reader_support.hpp"
#include "volume/volume_formats.hpp"

namespace pbvo {

namespace {

std::string layoutText(const std::array<std::int64_t, 3>& dims, VoxelType type) {
  return std::to_string(dims[0]) + " x " + std::to_string(dims[1]) + " x " +
         std::to_string(dims[2]) + " " + voxelTypeName(type);
}

// The layouts whose voxels fill `bytes` exactly: for each voxel type, the given x and y with the
// z that fills them, and a cube.
std::string fittingLayouts(const RawLayout& layout, std::uint64_t bytes) {
  std::vector<std::string> fits;
  const auto plane = static_cast<std::uint64_t>(layout.dims[0] * layout.dims[1]);
  for (const VoxelType type : voxelTypes()) {
    const std::uint64_t size = voxelBytes(type);
    if (bytes % size != 0) continue;
    const std::uint64_t n = bytes / size;
    if (n % plane == 0)
      fits.push_back(layoutText({layout.dims[0], layout.dims[1],
                                 static_cast<std::int64_t>(n / plane)}, type));
    const auto side = static_cast<std::int64_t>(std::llround(std::cbrt(static_cast<double>(n))));
    const std::string cube = layoutText({side, side, side}, type);
    if (static_cast<std::uint64_t>(side * side * side) == n &&
        std::find(fits.begin(), fits.end(), cube) == fits.end())
      fits.push_back(cube);
  }
  return fits.empty() ? "no dims x type fills it (an offset, a header?)"
                      : "layouts that fill it: " + oneOf(fits);
}

// Magnitudes a float voxel of any real data set has; a float read in the wrong byte order takes
// its exponent from a mantissa byte and lands outside them (or on inf/NaN) for about half the
// voxels.
bool plausible(float v) {
  const float a = std::fabs(v);
  return a == 0 || (a >= 1e-30f && a <= 1e30f);
}

// A float volume that is implausible in the given byte order and plausible in the other one was
// written in the other one: refused, naming it (rather than as non-finite voxels).
void checkByteOrder(const std::string& path, const RawLayout& layout,
                    const std::vector<unsigned char>& bytes, std::uint64_t n,
                    const std::vector<float>& values) {
  if (layout.type != VoxelType::Float32 && layout.type != VoxelType::Float64) return;
  const auto bad = std::find_if_not(values.begin(), values.end(), plausible);
  if (bad == values.end()) return;
  std::vector<float> swapped;
  convertVoxels(bytes.data(), n, layout.type, !layout.bigEndian, swapped);
  if (!std::all_of(swapped.begin(), swapped.end(), plausible)) return;
  const auto [lo, hi] = std::minmax_element(swapped.begin(), swapped.end());
  const char* given = layout.bigEndian ? "big" : "little";
  const char* other = layout.bigEndian ? "little" : "big";
  throw Error(FileLoc{path},
              "wrong byte order: read as " + std::string(given) + "-endian " +
                  voxelTypeName(layout.type) + " voxel " +
                  std::to_string(bad - values.begin()) + " is " + formatDouble(*bad) +
                  ", read as " + other + "-endian every voxel is finite, in [" +
                  formatDouble(*lo) + ", " + formatDouble(*hi) + "] (raw: endian: " + other +
                  ", pbvo-extract --endian " + other + ")");
}

}  // namespace

void readRaw(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume) {
  const RawLayout& layout = *options.raw;  // the registry picks raw only with a layout
  const std::uint64_t n = checkDims(path, layout.dims, options);
  const std::uint64_t bytes = n * voxelBytes(layout.type);
  const std::uintmax_t size = std::filesystem::file_size(path);
  if (size < layout.offset || size - layout.offset < bytes)
    throw Error(FileLoc{path},
                "truncated raw volume: " + std::to_string(layout.dims[0]) + " x " +
                    std::to_string(layout.dims[1]) + " x " + std::to_string(layout.dims[2]) +
                    " voxels need " + std::to_string(bytes) + " bytes after offset " +
                    std::to_string(layout.offset) + ", the file has " + std::to_string(size));
  if (size - layout.offset > bytes)
    throw Error(FileLoc{path},
                "raw volume larger than its layout: " + layoutText(layout.dims, layout.type) +
                    " needs " + std::to_string(bytes) + " bytes after offset " +
                    std::to_string(layout.offset) + ", the file has " +
                    std::to_string(size - layout.offset) + "; " +
                    fittingLayouts(layout, size - layout.offset));
  std::ifstream is(path, std::ios::binary);
  is.seekg(static_cast<std::streamoff>(layout.offset));
  std::vector<unsigned char> buffer(bytes);
  is.read(reinterpret_cast<char*>(buffer.data()), static_cast<std::streamsize>(bytes));
  if (!is) throw Error(FileLoc{path}, "read error");
  DenseVolume d;
  d.dims = layout.dims;
  d.voxelSize = voxelSizeOr(options, {1, 1, 1});
  convertVoxels(buffer.data(), n, layout.type, layout.bigEndian, d.values);
  checkByteOrder(path, layout, buffer, n, d.values);
  storeDense(std::move(d), path, options.nonFinite, volume);
}

}  // namespace pbvo
