#include "pbvo/core/image.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <utility>

#include "core/image_codec.hpp"
#include "core/module.hpp"
#include "core/png.hpp"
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

// The colour over the background, `channels` per pixel: RGB, and with 4 an opaque alpha; row y
// at out + y·stride. In parallel over rows, rounding by v·scale + ½ (v >= 0) rather than
// std::lround: a 512² PNG's writeImage took 10.3 ms before, 8.2 ms after (2 threads).
template <class T>
void compositeInto(const Image& im, const Rgbd& bg, double scale, int channels, T* out,
                   std::size_t stride) {
  const auto k = static_cast<std::size_t>(channels), w = static_cast<std::size_t>(im.width);
  const double b[3] = {bg.r, bg.g, bg.b};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, static_cast<std::size_t>(im.height), 8),
                    [&](const tbb::blocked_range<std::size_t>& rows) {
                      for (std::size_t y = rows.begin(); y != rows.end(); ++y)
                        for (std::size_t x = 0; x < w; ++x) {
                          const float* p = im.rgba.data() + 4 * (y * w + x);
                          T* o = out + y * stride + k * x;
                          const double a = std::clamp(static_cast<double>(p[3]), 0.0, 1.0);
                          for (int c = 0; c < 3; ++c) {
                            const double v = std::clamp(p[c] + (1.0 - a) * b[c], 0.0, 1.0);
                            o[c] = static_cast<T>(v * scale + 0.5);
                          }
                          if (k == 4) o[3] = static_cast<T>(scale);
                        }
                    });
}

template <class T>
std::vector<T> composite(const Image& im, const Rgbd& bg, double scale, int channels = 4) {
  const auto k = static_cast<std::size_t>(channels);
  std::vector<T> out(static_cast<std::size_t>(im.width) * im.height * k);
  compositeInto(im, bg, scale, channels, out.data(), static_cast<std::size_t>(im.width) * k);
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

std::vector<unsigned char> compositeRgb8(const Image& image, const Rgbd& background) {
  return composite<unsigned char>(image, background, 255.0, 3);
}

bool imageNeedsCodec(const std::string& path) {
  return extensionOf(path) != ".png";
}

void loadImageCodec() {
  if (loadedCodec().first == nullptr) throw Error(loadedCodec().second);
}

namespace {

// An image as the codec takes it for a format (by its file ending), with the samples it points to.
struct Prepared {
  const Image* image;
  Rgbd background;
  detail::EncodedImage encoded;
  std::vector<float> floats;
  std::vector<unsigned char> bytes;
  std::vector<unsigned short> words;
};

// EXR: float RGBA (+ Z), or the column integrals as Y; JPEG: 8-bit RGB over the background; PNG: 8-bit RGBA over it (opaque);
// TIFF: 16-bit RGBA over it. @throws Error naming `where` for another ending.
std::unique_ptr<Prepared> prepare(const std::string& where, const std::string& ext,
                                  const Image& image, const Rgbd& background) {
  const bool jpeg = ext == ".jpg" || ext == ".jpeg";
  if (ext != ".exr" && ext != ".png" && ext != ".tif" && ext != ".tiff" && !jpeg)
    throw Error(FileLoc{where},
                "unknown image format '" + ext + "' (expected .png, .exr, .tif or .jpg)");
  using Type = detail::EncodedImage::Type;
  auto p = std::make_unique<Prepared>();
  p->image = &image;
  p->background = background;
  detail::EncodedImage& encoded = p->encoded;
  encoded = {image.width, image.height, 4, Type::Float, nullptr, {}, -1, -1};
  if (ext == ".exr" && !image.column.empty()) {
    encoded.channels = 1;
    encoded.channelNames = {"Y"};
    encoded.pixels = image.column.data();
  } else if (ext == ".exr") {
    encoded.channels = image.depth.empty() ? 4 : 5;
    encoded.channelNames = {"R", "G", "B", "A"};
    encoded.alphaChannel = 3;
    if (encoded.channels == 5) {
      encoded.channelNames.push_back("Z");
      encoded.zChannel = 4;
    }
    const std::size_t channels = static_cast<std::size_t>(encoded.channels);
    p->floats.resize(static_cast<std::size_t>(image.width) * image.height * channels);
    for (std::size_t i = 0; i < p->floats.size() / channels; ++i) {
      std::copy_n(image.rgba.data() + 4 * i, 4, p->floats.data() + channels * i);
      if (channels == 5) p->floats[channels * i + 4] = image.depth[i];
    }
    encoded.pixels = p->floats.data();
  } else if (ext == ".png") {  // composited by the encoder into its own rows (encodePng)
    encoded.type = Type::UInt8;
  } else if (jpeg) {
    p->bytes = composite<unsigned char>(image, background, 255.0, 3);
    encoded.channels = 3;
    encoded.type = Type::UInt8;
    encoded.pixels = p->bytes.data();
  } else {
    p->words = composite<unsigned short>(image, background, 65535.0);
    encoded.type = Type::UInt16;
    encoded.pixels = p->words.data();
  }
  return p;
}

detail::WriteEncodedImage codec(const std::string& where) {
  // A named pair, not a structured binding: C++17 lambdas cannot capture bindings (clang).
  const auto& loaded = loadedCodec();
  if (loaded.first == nullptr) throw Error(FileLoc{where}, loaded.second);
  return loaded.first;
}

}  // namespace

namespace {

// The bytes of a prepared image in its format, or nothing when the codec encodes that format only
// into files.
std::optional<std::string> inMemory(const std::string& where, const std::string& ext,
                                    const Prepared& p) {
  if (ext == ".png")
    return detail::encodePngRgba8(p.encoded.width, p.encoded.height,
                                  [&](unsigned char* rows, std::size_t stride) {
                                    compositeInto(*p.image, p.background, 255.0, 4, rows, stride);
                                  });
  std::vector<unsigned char> bytes;
  bool encoded = false;
  if (const std::string error = codec(where)("image" + ext, p.encoded, &bytes, &encoded);
      !error.empty())
    throw Error(FileLoc{where}, error);
  if (!encoded) return std::nullopt;
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace

std::optional<std::string> encodeImage(const std::string& extension, const Image& image,
                                       const Rgbd& background) {
  const std::string ext = extensionOf("image" + extension);
  return inMemory(extension, ext, *prepare(extension, ext, image, background));
}

void writeImage(const std::string& path, const Image& image, const Rgbd& background) {
  const std::string ext = extensionOf(path);
  const std::unique_ptr<Prepared> p = prepare(path, ext, image, background);
  // Encoded in memory where the format allows (so that the file is, byte for byte, what
  // encodeImage gives cvg-view to send), else by the codec into the file.
  if (const std::optional<std::string> bytes = inMemory(path, ext, *p)) {
    writeFileAtomically(
        path,
        [&](std::ostream& os) {
          os.write(bytes->data(), static_cast<std::streamsize>(bytes->size()));
        },
        true);
    return;
  }
  const auto write = codec(path);
  writeFileViaTemporary(path, [&](const std::string& tmp) {
    if (const std::string error = write(tmp, p->encoded, nullptr, nullptr); !error.empty())
      throw Error(FileLoc{path}, error);
  });
}

}  // namespace pbvo
