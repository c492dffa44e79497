#include "pbvo/image.hpp"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "pbvo/atomic_file.hpp"
#include "pbvo/error.hpp"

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

template <class T>
std::vector<T> composite(const Image& im, const Rgbd& bg, double scale) {
  std::vector<T> out(static_cast<std::size_t>(im.width) * im.height * 4);
  const double b[3] = {bg.r, bg.g, bg.b};
  for (std::size_t i = 0; i < out.size() / 4; ++i) {
    const float* p = im.rgba.data() + 4 * i;
    const double a = std::clamp(static_cast<double>(p[3]), 0.0, 1.0);
    for (int c = 0; c < 3; ++c) {
      const double v = std::clamp(p[c] + (1.0 - a) * b[c], 0.0, 1.0);
      out[4 * i + c] = static_cast<T>(std::lround(v * scale));
    }
    out[4 * i + 3] = static_cast<T>(scale);
  }
  return out;
}

}  // namespace

void writeImage(const std::string& path, const Image& image, const Rgbd& background) {
  const std::string ext = extensionOf(path);
  if (ext != ".exr" && ext != ".png" && ext != ".tif" && ext != ".tiff")
    throw Error(FileLoc{path}, "unknown image format '" + ext + "' (expected .png, .exr or .tif)");
  writeFileViaTemporary(path, [&](const std::string& tmp) {
    auto out = OIIO::ImageOutput::create(tmp);
    if (!out)
      throw Error(FileLoc{path},
                  "OpenImageIO cannot write '" + ext + "' files: " + OIIO::geterror());
    bool ok;
    if (ext == ".exr") {
      const int channels = image.depth.empty() ? 4 : 5;
      OIIO::ImageSpec spec(image.width, image.height, channels, OIIO::TypeDesc::FLOAT);
      spec.channelnames = {"R", "G", "B", "A"};
      spec.alpha_channel = 3;
      if (channels == 5) {
        spec.channelnames.push_back("Z");
        spec.z_channel = 4;
      }
      std::vector<float> data(static_cast<std::size_t>(image.width) * image.height * channels);
      for (std::size_t i = 0; i < data.size() / channels; ++i) {
        std::copy_n(image.rgba.data() + 4 * i, 4, data.data() + channels * i);
        if (channels == 5) data[channels * i + 4] = image.depth[i];
      }
      ok = out->open(tmp, spec) && out->write_image(OIIO::TypeDesc::FLOAT, data.data());
    } else if (ext == ".png") {
      OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
      const std::vector<unsigned char> data = composite<unsigned char>(image, background, 255.0);
      ok = out->open(tmp, spec) && out->write_image(OIIO::TypeDesc::UINT8, data.data());
    } else {
      OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT16);
      const std::vector<unsigned short> data =
          composite<unsigned short>(image, background, 65535.0);
      ok = out->open(tmp, spec) && out->write_image(OIIO::TypeDesc::UINT16, data.data());
    }
    ok = out->close() && ok;
    if (!ok) throw Error(FileLoc{path}, "writing the image failed: " + out->geterror());
  });
}

}  // namespace pbvo
