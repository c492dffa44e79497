// The interface between libpbvo and the image codec module (libpbvo_image_oiio.so), which alone
// links OpenImageIO. OpenImageIO brings about 260 shared libraries (FFmpeg, GDAL, OpenCV, ...)
// whose loading costs every process 0.4 s on this project's machines, more than a 10^7-point
// load's sorting; the module is loaded when the first image is written. Private to core/.
#pragma once

#include <string>
#include <vector>

namespace pbvo::detail {

/// One image for the codec: interleaved channels of one sample type.
struct EncodedImage {
  enum class Type { Float, UInt8, UInt16 };
  int width = 0, height = 0, channels = 0;
  Type type = Type::Float;
  const void* pixels = nullptr;
  std::vector<std::string> channelNames;  ///< empty: the codec's defaults
  int alphaChannel = -1, zChannel = -1;
};

/// Writes `image` in the format the extension of `file` names; returns "" or the codec's error.
/// With `memory` (and `encoded`): into `memory`, setting `encoded`, when the format's writer can
/// write to memory; otherwise nothing is written and `encoded` stays false. Without: to `file`.
using WriteEncodedImage = std::string (*)(const std::string& file, const EncodedImage& image,
                                          std::vector<unsigned char>* memory, bool* encoded);

/// A stack of single-channel images as read (a multi-page TIFF: one page per z), the samples
/// in their stored type converted to float without scaling, x fastest, the top row y = 0.
struct DecodedStack {
  int width = 0, height = 0, depth = 0;
  std::vector<float> values;
};

/// Reads `file` into `out`; returns "" or the codec's error.
using ReadImageStack = std::string (*)(const std::string& file, DecodedStack& out);

/// The module's exports: the writer and the stack reader.
inline constexpr const char* kImageCodecSymbol = "pbvo_image_codec_writer";
inline constexpr const char* kImageStackSymbol = "pbvo_image_codec_stack_reader";

/// The pages of `path` through the codec module (loaded on first use).
/// @throws Error naming the file: the module cannot be loaded, or the codec's error.
DecodedStack readImageStack(const std::string& path);
inline constexpr const char* kImageCodecModule = "libpbvo_image_oiio.so";

}  // namespace pbvo::detail
