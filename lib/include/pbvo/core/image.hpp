/// @file image.hpp
/// @brief Rendered images and their output: PNG by pbvo's own encoder (libdeflate), the other
/// formats through OpenImageIO (loaded when the first of them is written).
///
/// Pixels hold premultiplied RGBA as floats (colour already multiplied by alpha, as composited
/// front to back), and optionally a depth value (ray distance from the eye; +inf where nothing was
/// hit). Output formats, by extension:
/// - `.exr`: float RGBA, premultiplied, alpha = coverage (the background is left transparent),
///   plus a `Z` channel when the image has depth; an image with column integrals (render mode
///   project) writes them alone, as one float channel `Y`;
/// - `.png`: 8-bit RGBA, the colour composited over the background (C + (1 - A)·background),
///   values in [0, 1] stored as round(255·v) without a transfer curve (transfer-function colours
///   are display values), alpha = 255; rows unfiltered, deflated at libdeflate's level 1;
/// - `.tif`/`.tiff`: 16-bit RGBA composited like PNG (round(65535·v));
/// - `.jpg`/`.jpeg`: 8-bit RGB composited like PNG (JPEG has no alpha; OpenImageIO's default
///   quality), lossy: for previews, not for measurements.
/// Files are written to a temporary file and renamed.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "pbvo/core/color.hpp"

namespace pbvo {

/// @brief A premultiplied RGBA float image with optional depth.
struct Image {
  int width = 0, height = 0;
  std::vector<float> rgba;   ///< 4 floats per pixel, row-major from the top row
  std::vector<float> depth;  ///< empty, or 1 float per pixel
  /// Project mode: each pixel's column integral ∫ V dl (the mean over its rays), else empty;
  /// rgba then holds its colour map.
  std::vector<float> column;

  Image() = default;
  Image(int w, int h, bool withDepth);
  float* pixel(int x, int y) { return rgba.data() + 4 * (static_cast<std::size_t>(y) * width + x); }
  const float* pixel(int x, int y) const {
    return rgba.data() + 4 * (static_cast<std::size_t>(y) * width + x);
  }
};

/// @brief Loads the image codec (OpenImageIO, about 0.4 s of library loading) unless it is
/// loaded: writeImage does so when first called, a tool may do it earlier on a thread of its
/// own, while it loads a scene. @throws Error naming the codec module when it cannot be loaded.
void loadImageCodec();

/// @brief Whether writing `path` needs the image codec (OpenImageIO): every format but PNG,
/// which pbvo encodes itself. Tools load the codec early only when it does.
bool imageNeedsCodec(const std::string& path);

/// @brief The bytes writeImage writes for a file ending in `extension` (".png", ".jpg", ...),
/// encoded in memory, or nothing when that format's writer writes only files.
/// @throws Error for an unknown extension or a failed encoding.
std::optional<std::string> encodeImage(const std::string& extension, const Image& image,
                                       const Rgbd& background);

/// @brief The colour of a PNG's pixels without its alpha: 8-bit RGB, row-major from the top row,
/// each value round(255·clamp(C + (1 - A)·background, 0, 1)) (what video frames encode).
std::vector<unsigned char> compositeRgb8(const Image& image, const Rgbd& background);

/// @brief Writes `image` to `path` (format by extension, see the file comment).
/// @throws Error naming the file for an unknown extension or a failed write.
void writeImage(const std::string& path, const Image& image, const Rgbd& background);

}  // namespace pbvo
