// The raw format: headerless voxels whose layout (dims, type, byte order, offset) the caller gives.
#include <filesystem>
#include <fstream>

#include "pbvo/core/error.hpp"
#include "volume/reader_support.hpp"
#include "volume/volume_formats.hpp"

namespace pbvo {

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
  std::ifstream is(path, std::ios::binary);
  is.seekg(static_cast<std::streamoff>(layout.offset));
  std::vector<unsigned char> buffer(bytes);
  is.read(reinterpret_cast<char*>(buffer.data()), static_cast<std::streamsize>(bytes));
  if (!is) throw Error(FileLoc{path}, "read error");
  DenseVolume d;
  d.dims = layout.dims;
  d.voxelSize = voxelSizeOr(options, {1, 1, 1});
  convertVoxels(buffer.data(), n, layout.type, layout.bigEndian, d.values);
  storeDense(std::move(d), path, options.nonFinite, volume);
}

}  // namespace pbvo
