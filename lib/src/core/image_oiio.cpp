// The image codec module: OpenImageIO behind the interface of image_codec.hpp.
#include <OpenImageIO/imageio.h>

#include "core/image_codec.hpp"

namespace {

std::string writeWithOiio(const std::string& file, const pbvo::detail::EncodedImage& image) {
  using Type = pbvo::detail::EncodedImage::Type;
  const OIIO::TypeDesc type = image.type == Type::Float   ? OIIO::TypeDesc::FLOAT
                              : image.type == Type::UInt8 ? OIIO::TypeDesc::UINT8
                                                          : OIIO::TypeDesc::UINT16;
  auto out = OIIO::ImageOutput::create(file);
  if (!out) return "OpenImageIO cannot write this format: " + OIIO::geterror();
  OIIO::ImageSpec spec(image.width, image.height, image.channels, type);
  if (!image.channelNames.empty()) spec.channelnames = image.channelNames;
  if (image.alphaChannel >= 0) spec.alpha_channel = image.alphaChannel;
  if (image.zChannel >= 0) spec.z_channel = image.zChannel;
  bool ok = out->open(file, spec) && out->write_image(type, image.pixels);
  ok = out->close() && ok;
  return ok ? std::string() : "writing the image failed: " + out->geterror();
}

}  // namespace

extern "C" __attribute__((visibility("default"))) pbvo::detail::WriteEncodedImage
pbvo_image_codec_writer() {
  return &writeWithOiio;
}
