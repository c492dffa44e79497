#include "pbvo/core/video.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include "core/module.hpp"
#include "core/video_codec.hpp"
#include "pbvo/core/atomic_file.hpp"
#include "pbvo/core/error.hpp"

namespace pbvo {

namespace {

// A codec of the containers, by name: its FFmpeg encoder, default and largest CRF.
struct VideoCodecRow {
  const char* name;
  const char* encoder;
  int defaultCrf, maxCrf;
};
constexpr VideoCodecRow kCodecs[] = {{"h264", "libx264", 16, 51}, {"vp9", "libvpx-vp9", 24, 63}};

// The containers by extension and the codec each defaults to.
struct ContainerRow {
  const char* extension;
  const char* codec;
};
constexpr ContainerRow kContainers[] = {
    {".mp4", "h264"}, {".mov", "h264"}, {".mkv", "h264"}, {".webm", "vp9"}};

const ContainerRow* containerOf(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const ContainerRow& row : kContainers)
    if (ext == row.extension) return &row;
  return nullptr;
}

const detail::VideoCodec& videoCodec(const std::string& path) {
  static std::string error;
  static const detail::VideoCodec* codec = [] {
    using Entry = const detail::VideoCodec* (*)();
    const auto entry =
        reinterpret_cast<Entry>(detail::moduleSymbol(detail::kVideoModule, detail::kVideoModuleSymbol, error));
    return entry ? entry() : nullptr;
  }();
  if (codec == nullptr) throw Error(FileLoc{path}, error);
  return *codec;
}

}  // namespace

bool namesVideo(const std::string& path) {
  return containerOf(path) != nullptr;
}

struct VideoWriter::Impl {
  std::string path;
  PendingFile file;
  detail::VideoParams params;
  std::string codecName;
  const detail::VideoCodec* codec = nullptr;
  detail::VideoStream* stream = nullptr;
  int frames = 0;
  bool finished = false;

  explicit Impl(const std::string& p) : path(p), file(p) {}
  ~Impl() {
    if (stream) codec->close(stream);
  }
  void check(const std::string& error) const {
    if (!error.empty()) throw Error(FileLoc{path}, error);
  }
};

namespace {

const VideoCodecRow& codecFor(const std::string& path, const VideoSettings& s) {
  const ContainerRow* container = containerOf(path);
  if (container == nullptr)
    throw Error(FileLoc{path}, "not a video file: the containers are .mp4, .mov, .mkv (H.264) "
                               "and .webm (VP9)");
  const std::string name = s.codec.empty() ? container->codec : s.codec;
  for (const VideoCodecRow& row : kCodecs)
    if (name == row.name) {
      if (std::string(container->extension) == ".webm" && name != "vp9")
        throw Error(FileLoc{path}, "a .webm file holds VP9, not " + name);
      return row;
    }
  throw Error(FileLoc{path}, "unknown video codec '" + name + "': h264 or vp9");
}

void checkFrameSize(const std::string& path, int width, int height) {
  if (width <= 0 || height <= 0 || width % 2 != 0 || height % 2 != 0)
    throw Error(FileLoc{path}, "a video's frames are Y'CbCr 4:2:0, which needs an even width "
                               "and height, not " + std::to_string(width) + " x " +
                               std::to_string(height));
}

}  // namespace

VideoWriter::VideoWriter(const std::string& path, int width, int height,
                         const VideoSettings& settings) {
  const VideoCodecRow& row = codecFor(path, settings);
  checkFrameSize(path, width, height);
  if (!(settings.rate > 0 && settings.rate <= 1000))
    throw Error(FileLoc{path}, "the frame rate must lie in (0, 1000] frames per second");
  const int crf = settings.quality < 0 ? row.defaultCrf : settings.quality;
  if (crf > row.maxCrf)
    throw Error(FileLoc{path}, std::string("the quality (CRF) of ") + row.name +
                                   " lies from 0 to " + std::to_string(row.maxCrf));
  impl_ = std::make_unique<Impl>(path);
  Impl& m = *impl_;
  m.codecName = row.name;
  m.params = {width, height, row.encoder, crf, 1, 1};
  // Rates as exact fractions: a whole number of frames per second, else over 1001 (29.97 is
  // 30000/1001) or, failing that, over 1000.
  const double whole = std::round(settings.rate), ntsc = std::round(settings.rate * 1001);
  if (std::abs(settings.rate - whole) < 1e-9) {
    m.params.rateNum = static_cast<int>(whole);
  } else if (std::abs(settings.rate * 1001 - ntsc) < 1e-6) {
    m.params.rateNum = static_cast<int>(ntsc);
    m.params.rateDen = 1001;
  } else {
    m.params.rateNum = static_cast<int>(std::round(settings.rate * 1000));
    m.params.rateDen = 1000;
  }
  m.codec = &videoCodec(path);
  m.check(m.codec->open(m.file.temporary(), m.params, &m.stream));
}

VideoWriter::~VideoWriter() = default;

void VideoWriter::add(const Image& image, const Rgbd& background) {
  Impl& m = *impl_;
  if (m.finished) throw Error(FileLoc{m.path}, "the video is finished");
  if (image.width != m.params.width || image.height != m.params.height)
    throw Error(FileLoc{m.path}, "frame " + std::to_string(m.frames) + " is " +
                                     std::to_string(image.width) + " x " +
                                     std::to_string(image.height) + ", the video " +
                                     std::to_string(m.params.width) + " x " +
                                     std::to_string(m.params.height));
  const std::vector<unsigned char> rgb = compositeRgb8(image, background);
  m.check(m.codec->add(m.stream, rgb.data()));
  ++m.frames;
}

void VideoWriter::finish() {
  Impl& m = *impl_;
  if (m.finished) return;
  if (m.frames == 0) throw Error(FileLoc{m.path}, "a video needs at least one frame");
  m.check(m.codec->finish(m.stream));
  m.codec->close(m.stream);
  m.stream = nullptr;
  m.file.commit();
  m.finished = true;
}

const std::string& VideoWriter::codec() const { return impl_->codecName; }
int VideoWriter::quality() const { return impl_->params.crf; }
int VideoWriter::framesWritten() const { return impl_->frames; }

}  // namespace pbvo
