// TIFF stacks (a multi-page TIFF, one page per z slice, as microscopy and CT exports write them)
// through OpenImageIO in the image codec module (core/image_codec.hpp): single-channel pages of
// one size, samples in their stored type (integers not normalised), x along a row, y down the
// rows from the top, voxel size 1 unless voxel_size is given.
#include "core/image_codec.hpp"
#include "pbvo/core/error.hpp"
#include "volume/reader_support.hpp"
#include "volume/volume_formats.hpp"

namespace pbvo {

void readTiffStack(const std::string& path, const VolumeLoadOptions& options,
                   VolumeData::Impl& volume) {
  detail::DecodedStack stack = detail::readImageStack(path);
  DenseVolume d;
  d.dims = {stack.width, stack.height, stack.depth};
  checkDims(path, d.dims, options);
  d.values = std::move(stack.values);
  d.voxelSize = voxelSizeOr(options, {1, 1, 1});
  storeDense(std::move(d), path, options.nonFinite, volume);
}

}  // namespace pbvo
