// Test support: reading back the images the tools write, through OpenImageIO (not pbvo's code).
#pragma once

#include <OpenImageIO/imageio.h>

#include <filesystem>
#include <vector>

namespace pbvo::test {

/// The float pixels of an EXR file, all channels (empty when it cannot be read).
inline std::vector<float> exrPixels(const std::filesystem::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) return {};
  const OIIO::ImageSpec& spec = in->spec();
  std::vector<float> pixels(static_cast<std::size_t>(spec.width) * spec.height * spec.nchannels);
  in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data());
  return pixels;
}

}  // namespace pbvo::test
