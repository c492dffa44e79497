// Videos (pbvo/core/video.hpp): frames rendered by pbvo, encoded through FFmpeg's libraries and
// decoded again by FFmpeg's own decoders (video_decode.hpp), against the 8-bit colour the
// documented PNG rule gives each frame.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "pbvo/pbvo.hpp"
#include "test_data.hpp"
#include "video_decode.hpp"

namespace {

namespace fs = std::filesystem;

// round(255·clamp(C + (1 − A)·background)) per colour channel (image.hpp's PNG rule), written out
// here rather than taken from compositeRgb8.
std::vector<std::uint8_t> pngColour(const pbvo::Image& image, const pbvo::Rgbd& bg) {
  std::vector<std::uint8_t> out;
  const double b[3] = {bg.r, bg.g, bg.b};
  for (std::size_t p = 0; p < image.rgba.size(); p += 4) {
    const double a = std::clamp(static_cast<double>(image.rgba[p + 3]), 0.0, 1.0);
    for (int c = 0; c < 3; ++c)
      out.push_back(static_cast<std::uint8_t>(
          std::lround(255 * std::clamp(image.rgba[p + c] + (1 - a) * b[c], 0.0, 1.0))));
  }
  return out;
}

// A turntable of two coloured, translucent spheres over a grey background: `frames` renders.
std::vector<pbvo::Image> turntable(int frames, int width, int height, pbvo::Rgbd& background) {
  const std::unique_ptr<pbvo::Scene> scene = pbvo::Scene::fromYaml(R"(
objects:
  s: {type: procedural, field: sphere, bbox: [[0, 0, 0], [1, 0.6, 0.8]], opacity: [[0, 0], [1, 0.6]],
      color: [[0, 0.1, 0.4, 0.9], [0.6, 0.9, 0.7, 0.2], [1, 1, 0.2, 0.1]]}
  t: {type: procedural, field: sphere, bbox: [[0.7, 0.4, 0.5], [1.1, 0.8, 0.9]], opacity: [[0, 0], [1, 1]],
      color: [0.2, 0.9, 0.3]}
scene: union(s, t)
camera: {eye: [0.5, 0.6, 2.4], at: [0.5, 0.3, 0.4], up: [0, 1, 0], fov: 40}
render: {step: 0.01, background: [0.3, 0.3, 0.35]}
animation: {frames: 12, orbit: {axis: [0, 1, 0], degrees: 360}}
)");
  pbvo::RenderSettings s = pbvo::RenderSettings::from(*scene);
  s.camera.width = width;
  s.camera.height = height;
  background = s.render.background;
  std::vector<pbvo::Image> images;
  for (int k = 0; k < frames; ++k) {
    s.camera = pbvo::cameraOfFrame(scene->animation(), scene->camera(), k);
    s.camera.width = width;
    s.camera.height = height;
    images.push_back(pbvo::render(*scene, s));
  }
  return images;
}

struct Case {
  std::string file;
  double rate;
  int rateNum, rateDen;
  std::string decoder;
};

// Each container decodes to as many frames of the size and rate written, tagged BT.709 limited
// range, and each frame is within 40 dB PSNR of its PNG colour at the default quality, and nearer
// to it than to any other frame's (so a frame out of order or missing fails).
TEST(Video, DecodesToItsFramesWithinTheCodecsError) {
  const auto dir = pbvo::test::scratchDir("video");
  pbvo::Rgbd background;
  const std::vector<pbvo::Image> images = turntable(12, 256, 192, background);
  for (const Case& c : {Case{"m.mp4", 29.97, 30000, 1001, "h264"}, Case{"m.webm", 24, 24, 1, "vp9"},
                        Case{"m.mkv", 25, 25, 1, "h264"}}) {
    const std::string path = (dir / c.file).string();
    pbvo::VideoSettings settings;
    settings.rate = c.rate;
    pbvo::VideoWriter writer(path, 256, 192, settings);
    for (const pbvo::Image& image : images) writer.add(image, background);
    EXPECT_FALSE(fs::exists(path)) << "written before it is finished";
    writer.finish();
    const pbvo::test::DecodedVideo v = pbvo::test::decodeVideo(path);
    EXPECT_EQ(v.codec, c.decoder);
    EXPECT_EQ(v.width, 256);
    EXPECT_EQ(v.height, 192);
    // The rate FFmpeg infers (to 4 digits: 29.97 reads 2997/100); the timestamps below are exact.
    EXPECT_NEAR(static_cast<double>(v.rateNum) / v.rateDen, c.rate, 1e-4 * c.rate);
    EXPECT_TRUE(v.bt709 && v.limitedRange) << c.file;
    ASSERT_EQ(v.frames.size(), images.size()) << c.file;
    for (std::size_t k = 0; k < images.size(); ++k)  // Matroska keeps milliseconds
      EXPECT_NEAR(v.seconds[k], static_cast<double>(k) * c.rateDen / c.rateNum, 5e-4) << k;
    double worst = INFINITY;
    for (std::size_t k = 0; k < images.size(); ++k) {
      const double own = pbvo::test::psnr(pngColour(images[k], background), v.frames[k]);
      worst = std::min(worst, own);
      for (std::size_t j = 0; j < images.size(); ++j) {
        if (j == k) continue;
        EXPECT_LT(pbvo::test::psnr(pngColour(images[j], background), v.frames[k]), own - 3)
            << "decoded frame " << k << " is as near to frame " << j;
      }
    }
    EXPECT_GE(worst, 40) << c.file;
    std::printf("%s: %s, worst frame PSNR %.2f dB, %ju bytes\n", c.file.c_str(), c.decoder.c_str(),
                worst, static_cast<std::uintmax_t>(fs::file_size(path)));
  }
}

// What cannot be encoded is refused naming the file, before a frame; a writer destroyed before
// finish() leaves no file, not even its temporary one.
TEST(Video, RefusesWhatItCannotEncodeAndLeavesNoPartialFile) {
  const auto dir = pbvo::test::scratchDir("video-refusals");
  const auto refused = [&](const std::string& file, int w, int h, pbvo::VideoSettings s,
                           const std::string& message) {
    const std::string path = (dir / file).string();
    try {
      pbvo::VideoWriter writer(path, w, h, s);
      ADD_FAILURE() << file << " was accepted";
    } catch (const pbvo::Error& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
      EXPECT_NE(what.find(message), std::string::npos) << what;
    }
  };
  refused("odd.mp4", 95, 64, {}, "needs an even width and height, not 95 x 64");
  refused("m.avi", 96, 64, {}, "not a video file: the containers are .mp4, .mov, .mkv");
  refused("m.webm", 96, 64, {24, -1, "h264"}, "a .webm file holds VP9, not h264");
  refused("m.mp4", 96, 64, {24, 52, ""}, "the quality (CRF) of h264 lies from 0 to 51");
  refused("m.mp4", 96, 64, {0, -1, ""}, "the frame rate must lie in (0, 1000]");
  refused("none/m.mp4", 96, 64, {}, "cannot create the file: the folder");
  {
    pbvo::VideoWriter writer((dir / "partial.mp4").string(), 96, 64, {});
    writer.add(pbvo::Image(96, 64, false), {0, 0, 0});
    EXPECT_THROW(writer.add(pbvo::Image(64, 64, false), {0, 0, 0}), pbvo::Error);
  }
  EXPECT_TRUE(fs::is_empty(dir)) << "a partial or temporary file was left";
}

}  // namespace
