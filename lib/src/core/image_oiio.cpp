// The image codec module: OpenImageIO behind the interface of image_codec.hpp.
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <cstdint>
#include <cstring>

#include "core/image_codec.hpp"

namespace {

std::string writeWithOiio(const std::string& file, const pbvo::detail::EncodedImage& image,
                          std::vector<unsigned char>* memory, bool* encoded) {
  using Type = pbvo::detail::EncodedImage::Type;
  const OIIO::TypeDesc type = image.type == Type::Float   ? OIIO::TypeDesc::FLOAT
                              : image.type == Type::UInt8 ? OIIO::TypeDesc::UINT8
                                                          : OIIO::TypeDesc::UINT16;
  auto out = OIIO::ImageOutput::create(file);
  if (!out) return "OpenImageIO cannot write this format: " + OIIO::geterror();
  OIIO::Filesystem::IOVecOutput proxy;
  if (memory) {
    if (!out->supports("ioproxy")) return "";
    out->set_ioproxy(&proxy);
  }
  OIIO::ImageSpec spec(image.width, image.height, image.channels, type);
  if (!image.channelNames.empty()) spec.channelnames = image.channelNames;
  if (image.alphaChannel >= 0) spec.alpha_channel = image.alphaChannel;
  if (image.zChannel >= 0) spec.z_channel = image.zChannel;
  bool ok = out->open(file, spec) && out->write_image(type, image.pixels);
  ok = out->close() && ok;
  if (!ok) return "writing the image failed: " + out->geterror();
  if (memory) {
    *memory = std::move(proxy.buffer());
    *encoded = true;
  }
  return "";
}

// One page's samples in the stored type, as float without OpenImageIO's normalisation of
// integer types to [0, 1] (a CT stack keeps its Hounsfield units).
template <class T>
void appendSamples(const std::vector<unsigned char>& bytes, std::vector<float>& out) {
  const std::size_t n = bytes.size() / sizeof(T);
  for (std::size_t i = 0; i < n; ++i) {
    T v;
    std::memcpy(&v, bytes.data() + i * sizeof(T), sizeof(T));
    out.push_back(static_cast<float>(v));
  }
}

std::string readStackWithOiio(const std::string& file, pbvo::detail::DecodedStack& out) {
  auto in = OIIO::ImageInput::open(file);
  if (!in) return "OpenImageIO cannot read this file: " + OIIO::geterror();
  for (int page = 0; in->seek_subimage(page, 0); ++page) {
    const OIIO::ImageSpec& spec = in->spec();
    if (page == 0) {
      out.width = spec.width;
      out.height = spec.height;
    }
    if (spec.width != out.width || spec.height != out.height || spec.depth != 1)
      return "page " + std::to_string(page + 1) + " is " + std::to_string(spec.width) + " x " +
             std::to_string(spec.height) + " x " + std::to_string(spec.depth) + ", page 1 " +
             std::to_string(out.width) + " x " + std::to_string(out.height) + " x 1";
    if (spec.nchannels != 1)
      return "page " + std::to_string(page + 1) + " has " + std::to_string(spec.nchannels) +
             " channels (a volume's slices have one)";
    const OIIO::TypeDesc type = spec.format;
    std::vector<unsigned char> bytes(spec.image_bytes());
    if (!in->read_image(page, 0, 0, 1, type, bytes.data()))
      return "page " + std::to_string(page + 1) + ": " + in->geterror();
    switch (type.basetype) {
      case OIIO::TypeDesc::UINT8: appendSamples<std::uint8_t>(bytes, out.values); break;
      case OIIO::TypeDesc::INT8: appendSamples<std::int8_t>(bytes, out.values); break;
      case OIIO::TypeDesc::UINT16: appendSamples<std::uint16_t>(bytes, out.values); break;
      case OIIO::TypeDesc::INT16: appendSamples<std::int16_t>(bytes, out.values); break;
      case OIIO::TypeDesc::UINT32: appendSamples<std::uint32_t>(bytes, out.values); break;
      case OIIO::TypeDesc::INT32: appendSamples<std::int32_t>(bytes, out.values); break;
      case OIIO::TypeDesc::FLOAT: appendSamples<float>(bytes, out.values); break;
      case OIIO::TypeDesc::DOUBLE: appendSamples<double>(bytes, out.values); break;
      default: return std::string("samples of type ") + type.c_str() + " are not read";
    }
    ++out.depth;
  }
  return "";
}

}  // namespace

extern "C" __attribute__((visibility("default"))) pbvo::detail::WriteEncodedImage
pbvo_image_codec_writer() {
  return &writeWithOiio;
}

extern "C" __attribute__((visibility("default"))) pbvo::detail::ReadImageStack
pbvo_image_codec_stack_reader() {
  return &readStackWithOiio;
}
