#include "pbvo/core/image.hpp"


#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <utility>

#include "core/image_codec.hpp"
#include "core/module.hpp"
#include "pbvo/core/atomic_file.hpp"
#include "pbvo/core/error.hpp"

namespace pbvo {

Image::Image(int w, int h, bool withDepth)
    : width(w), height(h), rgba(static_cast<std::size_t>(w) * h * 4, 0.0f) {
  if (withDepth)
    depth.assign(static_cast<std::size_t>(w) * h, std::numeric_limits<float>::infinity());
}

namespace {

std::string extensionOf(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// The colour over the background, `channels` per pixel: RGB, and with 4 an opaque alpha.
template <class T>
std::vector<T> composite(const Image& im, const Rgbd& bg, double scale, int channels = 4) {
  const auto k = static_cast<std::size_t>(channels);
  std::vector<T> out(static_cast<std::size_t>(im.width) * im.height * k);
  const double b[3] = {bg.r, bg.g, bg.b};
  for (std::size_t i = 0; i < out.size() / k; ++i) {
    const float* p = im.rgba.data() + 4 * i;
    const double a = std::clamp(static_cast<double>(p[3]), 0.0, 1.0);
    for (int c = 0; c < 3; ++c) {
      const double v = std::clamp(p[c] + (1.0 - a) * b[c], 0.0, 1.0);
      out[k * i + c] = static_cast<T>(std::lround(v * scale));
    }
    if (k == 4) out[k * i + 3] = static_cast<T>(scale);
  }
  return out;
}

/// The codec module beside this library, loaded on first use (image_codec.hpp says why): the
/// writer, or nothing and why.
const std::pair<detail::WriteEncodedImage, std::string>& loadedCodec() {
  static const std::pair<detail::WriteEncodedImage, std::string> loaded = [] {
    std::string error;
    using Entry = detail::WriteEncodedImage (*)();
    const auto entry = reinterpret_cast<Entry>(
        detail::moduleSymbol(detail::kImageCodecModule, detail::kImageCodecSymbol, error));
    return std::pair(entry ? entry() : nullptr, error);
  }();
  return loaded;
}

}  // namespace

detail::DecodedStack detail::readImageStack(const std::string& path) {
  static std::string error;
  static const ReadImageStack reader = [] {
    using Entry = ReadImageStack (*)();
    const auto entry = reinterpret_cast<Entry>(moduleSymbol(kImageCodecModule, kImageStackSymbol, error));
    return entry ? entry() : nullptr;
  }();
  if (reader == nullptr) throw Error(FileLoc{path}, error);
  DecodedStack stack;
  if (const std::string e = reader(path, stack); !e.empty()) throw Error(FileLoc{path}, e);
  return stack;
}

void loadImageCodec() {
  if (loadedCodec().first == nullptr) throw Error(loadedCodec().second);
}

void writeImage(const std::string& path, const Image& image, const Rgbd& background) {
  const std::string ext = extensionOf(path);
  const bool jpeg = ext == ".jpg" || ext == ".jpeg";
  if (ext != ".exr" && ext != ".png" && ext != ".tif" && ext != ".tiff" && !jpeg)
    throw Error(FileLoc{path},
                "unknown image format '" + ext + "' (expected .png, .exr, .tif or .jpg)");
  // A named pair, not a structured binding: C++17 lambdas cannot capture bindings (clang).
  const auto& codec = loadedCodec();
  if (codec.first == nullptr) throw Error(FileLoc{path}, codec.second);
  const auto write = codec.first;
  using Type = detail::EncodedImage::Type;
  detail::EncodedImage encoded{image.width, image.height, 4, Type::Float, nullptr, {}, -1, -1};
  std::vector<float> floats;
  std::vector<unsigned char> bytes;
  std::vector<unsigned short> words;
  if (ext == ".exr") {
    encoded.channels = image.depth.empty() ? 4 : 5;
    encoded.channelNames = {"R", "G", "B", "A"};
    encoded.alphaChannel = 3;
    if (encoded.channels == 5) {
      encoded.channelNames.push_back("Z");
      encoded.zChannel = 4;
    }
    const std::size_t channels = static_cast<std::size_t>(encoded.channels);
    floats.resize(static_cast<std::size_t>(image.width) * image.height * channels);
    for (std::size_t i = 0; i < floats.size() / channels; ++i) {
      std::copy_n(image.rgba.data() + 4 * i, 4, floats.data() + channels * i);
      if (channels == 5) floats[channels * i + 4] = image.depth[i];
    }
    encoded.pixels = floats.data();
  } else if (jpeg) {  // no alpha in JPEG: RGB over the background
    encoded.channels = 3;
    bytes = composite<unsigned char>(image, background, 255.0, 3);
    encoded.type = Type::UInt8;
    encoded.pixels = bytes.data();
  } else if (ext == ".png") {
    bytes = composite<unsigned char>(image, background, 255.0);
    encoded.type = Type::UInt8;
    encoded.pixels = bytes.data();
  } else {
    words = composite<unsigned short>(image, background, 65535.0);
    encoded.type = Type::UInt16;
    encoded.pixels = words.data();
  }
  writeFileViaTemporary(path, [&](const std::string& tmp) {
    if (const std::string error = write(tmp, encoded); !error.empty())
      throw Error(FileLoc{path}, error);
  });
}

}  // namespace pbvo
