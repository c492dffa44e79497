#include "pbvo/core/image.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <utility>

#include "core/image_codec.hpp"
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

/// An object of this library, for dladdr to name the file it was loaded from.
const int kThisLibrary = 0;

/// The codec module beside this library, loaded on first use (image_codec.hpp says why): the
/// writer, or nothing and why.
const std::pair<detail::WriteEncodedImage, std::string>& loadedCodec() {
  static const std::pair<detail::WriteEncodedImage, std::string> loaded =
      []() -> std::pair<detail::WriteEncodedImage, std::string> {
    Dl_info self{};
    if (dladdr(&kThisLibrary, &self) == 0 || self.dli_fname == nullptr)
      return {nullptr, "cannot find the folder of libpbvo to load the image codec from"};
    const std::string module =
        (std::filesystem::path(self.dli_fname).parent_path() / detail::kImageCodecModule).string();
    void* handle = ::dlopen(module.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr)
      return {nullptr, std::string("cannot load the image codec: ") + ::dlerror()};
    using Entry = detail::WriteEncodedImage (*)();
    const auto entry = reinterpret_cast<Entry>(::dlsym(handle, detail::kImageCodecSymbol));
    if (entry == nullptr)
      return {nullptr, "the image codec " + module + " lacks " + detail::kImageCodecSymbol};
    return {entry(), std::string()};
  }();
  return loaded;
}

}  // namespace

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
