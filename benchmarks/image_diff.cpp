// pbvo-image-diff: RMSE, PSNR and max |difference| between two images over RGBA (premultiplied
// float EXR or 8/16-bit, all scaled to [0, 1]); prints one JSON object.
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <iostream>
#include <string>
#include <vector>

namespace {

bool read(const std::string& path, OIIO::ImageSpec& spec, std::vector<float>& rgba) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) {
    std::cerr << "pbvo-image-diff: error: " << path << ": " << OIIO::geterror() << "\n";
    return false;
  }
  spec = in->spec();
  std::vector<float> all(static_cast<std::size_t>(spec.width) * spec.height * spec.nchannels);
  in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data());
  rgba.assign(static_cast<std::size_t>(spec.width) * spec.height * 4, 1.0f);
  for (std::size_t i = 0; i < static_cast<std::size_t>(spec.width) * spec.height; ++i)
    for (int c = 0; c < std::min(4, spec.nchannels); ++c)
      rgba[4 * i + c] = all[i * spec.nchannels + c];
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: pbvo-image-diff REFERENCE IMAGE   (prints {\"rmse\", \"psnr\", "
                 "\"max_abs\"} over RGBA)\n";
    return 2;
  }
  OIIO::ImageSpec sa, sb;
  std::vector<float> a, b;
  if (!read(argv[1], sa, a) || !read(argv[2], sb, b)) return 2;
  if (sa.width != sb.width || sa.height != sb.height) {
    std::cerr << "pbvo-image-diff: error: sizes differ\n";
    return 2;
  }
  double sum = 0, maxAbs = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = static_cast<double>(a[i]) - b[i];
    sum += d * d;
    maxAbs = std::max(maxAbs, std::fabs(d));
  }
  const double rmse = std::sqrt(sum / static_cast<double>(a.size()));
  const double psnr = rmse > 0 ? 20 * std::log10(1.0 / rmse) : INFINITY;
  std::cout << "{\"rmse\": " << rmse
            << ", \"psnr\": " << (std::isinf(psnr) ? std::string("null") : std::to_string(psnr))
            << ", \"max_abs\": " << maxAbs << "}\n";
  return 0;
}
