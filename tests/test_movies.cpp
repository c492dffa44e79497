// cvg-render's movies (movie.cpp): an animation's frames as an image sequence or a video, and
// time series, each frame checked against what it must equal — a single render of its camera,
// of its snapshot alone, or (a video) its PNG frame within the codec's error, decoded by FFmpeg.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pbvo/pbvo.hpp"
#include "series_scenes.hpp"
#include "test_data.hpp"
#include "test_images.hpp"
#include "tool_run.hpp"
#include "video_decode.hpp"

namespace {

namespace fs = std::filesystem;
using pbvo::test::exrPixels;
using pbvo::test::seriesScene;
using pbvo::test::writeSnapshot;

int run(const std::string& args, std::string* err = nullptr) {
  const pbvo::test::ToolRun r =
      pbvo::test::runTool(PBVO_RENDER_EXE, args, pbvo::test::scratchDir("cvg-render-stderr"));
  if (err) *err = r.err;
  return r.status;
}

bool holdsTemporaryFiles(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) return true;
  return false;
}

// An animation's frames: each the bytes of a single render with that frame's camera (the stats'
// camera of the frame through --eye, --at, --up, --fov), --frames renders a range, --resume
// skips the files already written (each is written whole or not at all), and an -o without a
// frame number, a bad range or a pattern without an animation are refused.
TEST(RenderCli, AnimationFramesAreSingleRendersOfTheirCameras) {
  const auto dir = pbvo::test::scratchDir("render-cli-animation");
  const std::string still = R"(
objects:
  s: {type: procedural, field: sphere, bbox: [[0, 0, 0], [1, 0.6, 0.8]], opacity: [[0, 0], [1, 0.5]],
      color: [[0, 0.2, 0.4, 1], [1, 1, 0.8, 0.2]]}
scene: s
camera: {eye: [0.5, 0.5, 3], at: [0.5, 0.3, 0.4], up: [0, 1, 0], fov: 35}
render: {step: 0.02}
)";
  std::ofstream(dir / "still.yaml") << still;
  std::ofstream(dir / "movie.yaml") << still
                                    << "animation: {frames: 6, orbit: {axis: [0, 1, 1], degrees: 360}}\n";
  const std::string movie = "'" + (dir / "movie.yaml").string() + "' -o '" +
                            (dir / "f_%02d.exr").string() + "' --width 32 --height 24 --quiet";
  std::string err;
  ASSERT_EQ(run(movie + " --frames 1:3 --stats '" + (dir / "s.json").string() + "'", &err), 0) << err;
  for (const int k : {0, 1, 2, 3, 4})
    EXPECT_EQ(fs::exists(dir / ("f_0" + std::to_string(k) + ".exr")), k >= 1 && k <= 3) << k;
  const nlohmann::json stats = nlohmann::json::parse(pbvo::test::slurp(dir / "s.json"));
  ASSERT_EQ(stats["frames"]["rendered"].size(), 3u);
  for (const nlohmann::json& frame : stats["frames"]["rendered"]) {
    const nlohmann::json& c = frame["camera"];
    const auto vec = [](const nlohmann::json& v) {
      char text[96];
      std::snprintf(text, sizeof text, "%.17g,%.17g,%.17g", v[0].get<double>(), v[1].get<double>(),
                    v[2].get<double>());
      return std::string(text);
    };
    char fov[32];
    std::snprintf(fov, sizeof fov, "%.17g", c["fov"].get<double>());
    ASSERT_EQ(run("'" + (dir / "still.yaml").string() + "' -o '" + (dir / "single.exr").string() +
                      "' --width 32 --height 24 --quiet --eye " + vec(c["eye"]) + " --at " +
                      vec(c["at"]) + " --up " + vec(c["up"]) + " --fov " + fov,
                  &err),
              0)
        << err;
    const std::vector<float> single = exrPixels(dir / "single.exr");
    EXPECT_GT(*std::max_element(single.begin(), single.end()), 0.1f);
    EXPECT_EQ(exrPixels(frame["file"].get<std::string>()), single) << frame["frame"];
  }
  // --resume: the frames already written are skipped, the missing one made again alike.
  const std::vector<float> second = exrPixels(dir / "f_02.exr");
  fs::remove(dir / "f_02.exr");
  ASSERT_EQ(run(movie + " --frames 0:5 --resume --stats '" + (dir / "r.json").string() + "'", &err),
            0)
      << err;
  const nlohmann::json resumed = nlohmann::json::parse(pbvo::test::slurp(dir / "r.json"));
  EXPECT_EQ(resumed["frames"]["skipped"], nlohmann::json::array({1, 3}));
  EXPECT_EQ(resumed["frames"]["rendered"].size(), 4u);
  EXPECT_EQ(exrPixels(dir / "f_02.exr"), second);
  // Refusals, exit 2 with the reason.
  const auto refused = [&](const std::string& args, const std::string& message) {
    EXPECT_EQ(run(args, &err), 2) << args;
    EXPECT_NE(err.find(message), std::string::npos) << err;
  };
  const std::string movieFile = "'" + (dir / "movie.yaml").string() + "'";
  refused(movieFile + " -o '" + (dir / "one.png").string() + "'",
          "the scene's animation has 6 frames: -o needs a frame number, such as frames/f_%04d.png");
  refused(movie + " --frames 4:2", "--frames 4:2: LAST is before FIRST");
  refused(movie + " --frames 2:9", "frames from 0 to 5 (the animation has 6)");
  refused(movieFile + " -o '" + (dir / "f_%s.png").string() + "'", "a frame pattern takes one %d");
  refused("'" + (dir / "still.yaml").string() + "' -o '" + (dir / "g_%03d.png").string() + "'",
          "names frames, but the scene has no animation section");
}

// A turntable as a video: FFmpeg decodes as many frames as the animation has, of its size, at its
// rate (or --rate), each within 40 dB PSNR of the same frame written as PNG (decoded by FFmpeg's
// PNG decoder); what a video cannot be is refused before a frame renders, leaving no file.
TEST(RenderCli, AnimationVideoDecodesToItsPngFrames) {
  const auto dir = pbvo::test::scratchDir("render-cli-video");
  std::ofstream(dir / "movie.yaml") << R"(
objects:
  s: {type: procedural, field: sphere, bbox: [[0, 0, 0], [1, 0.6, 0.8]], opacity: [[0, 0], [1, 0.5]],
      color: [[0, 0.2, 0.4, 1], [1, 1, 0.8, 0.2]]}
scene: s
camera: {eye: [0.5, 0.5, 3], at: [0.5, 0.3, 0.4], up: [0, 1, 0], fov: 35, width: 160, height: 120}
render: {step: 0.02}
animation: {frames: 6, orbit: {axis: [0, 1, 1], degrees: 360}}
)";
  const std::string scene = "'" + (dir / "movie.yaml").string() + "'";
  std::string err;
  ASSERT_EQ(run(scene + " -o '" + (dir / "m.mp4").string() + "' --quiet", &err), 0) << err;
  ASSERT_EQ(run(scene + " -o '" + (dir / "f_%d.png").string() + "' --quiet", &err), 0) << err;
  const pbvo::test::DecodedVideo v = pbvo::test::decodeVideo((dir / "m.mp4").string());
  EXPECT_EQ(v.codec, "h264");
  EXPECT_EQ(v.width, 160);
  EXPECT_EQ(v.height, 120);
  ASSERT_EQ(v.frames.size(), 6u);
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_NEAR(v.seconds[k], k / 24.0, 1e-6) << k;  // the animation's default rate
    const pbvo::test::DecodedVideo png =
        pbvo::test::decodeVideo((dir / ("f_" + std::to_string(k) + ".png")).string());
    ASSERT_EQ(png.frames.size(), 1u);
    const double db = pbvo::test::psnr(png.frames[0], v.frames[k]);
    EXPECT_GE(db, 40) << k;
    std::printf("frame %zu: PSNR %.2f dB against its PNG\n", k, db);
  }
  ASSERT_EQ(run(scene + " -o '" + (dir / "r.webm").string() + "' --quiet --rate 30 --frames 2:4",
                &err),
            0)
      << err;
  const pbvo::test::DecodedVideo webm = pbvo::test::decodeVideo((dir / "r.webm").string());
  EXPECT_EQ(webm.codec, "vp9");
  ASSERT_EQ(webm.frames.size(), 3u);
  EXPECT_NEAR(webm.seconds[2], 2 / 30.0, 1e-3);  // WebM keeps milliseconds
  const auto refused = [&](const std::string& args, const std::string& message) {
    EXPECT_EQ(run(args, &err), 2) << args;
    EXPECT_NE(err.find(message), std::string::npos) << err;
  };
  refused(scene + " -o '" + (dir / "odd.mp4").string() + "' --width 159",
          "odd.mp4: a video's frames are Y'CbCr 4:2:0, which needs an even width and height");
  refused(scene + " -o '" + (dir / "m.mp4").string() + "' --resume",
          "is written whole in one run");
  refused(scene + " -o '" + (dir / "h.webm").string() + "' --video-codec h264",
          "a .webm file holds VP9, not h264");
  EXPECT_FALSE(fs::exists(dir / "odd.mp4"));
  EXPECT_FALSE(fs::exists(dir / "h.webm"));
  EXPECT_FALSE(holdsTemporaryFiles(dir));
}

// A time series (`file` with {frame}, or a list): frame k is snapshot k rendered alone, bit for
// bit, each next snapshot loaded while the frame before renders.
TEST(RenderCli, TimeSeriesFramesAreTheirSnapshotsAlone) {
  const auto dir = pbvo::test::scratchDir("render-cli-series");
  for (int k = 0; k < 4; ++k) writeSnapshot(dir / ("snap_00" + std::to_string(k) + ".csv"), k);
  std::ofstream(dir / "pattern.yaml") << seriesScene("snap_{frame:03d}.csv", 4);
  std::ofstream(dir / "list.yaml")
      << seriesScene("[snap_000.csv, snap_001.csv, snap_002.csv, snap_003.csv]", 4);
  std::string err;
  ASSERT_EQ(run("'" + (dir / "pattern.yaml").string() + "' -o '" + (dir / "p_%d.exr").string() +
                    "' --quiet --stats '" + (dir / "s.json").string() + "'",
                &err),
            0)
      << err;
  ASSERT_EQ(run("'" + (dir / "list.yaml").string() + "' -o '" + (dir / "l_%d.exr").string() +
                    "' --quiet",
                &err),
            0)
      << err;
  std::vector<float> previous;
  for (int k = 0; k < 4; ++k) {
    const std::string snap = "snap_00" + std::to_string(k) + ".csv";
    std::ofstream(dir / "alone.yaml") << seriesScene(snap, 0);
    ASSERT_EQ(run("'" + (dir / "alone.yaml").string() + "' -o '" + (dir / "alone.exr").string() +
                      "' --quiet",
                  &err),
              0)
        << err;
    const std::vector<float> alone = exrPixels(dir / "alone.exr");
    ASSERT_FALSE(alone.empty());
    EXPECT_EQ(exrPixels(dir / ("p_" + std::to_string(k) + ".exr")), alone) << k;
    EXPECT_EQ(exrPixels(dir / ("l_" + std::to_string(k) + ".exr")), alone) << k;
    EXPECT_NE(alone, previous) << "snapshot " << k << " renders as the one before";
    previous = alone;
  }
  const nlohmann::json series =
      nlohmann::json::parse(pbvo::test::slurp(dir / "s.json"))["frames"]["series"];
  ASSERT_EQ(series["loads"].size(), 3u);  // frames 1 to 3; frame 0 with the scene
  EXPECT_EQ(series["loads"][2]["frame"], 3);
  EXPECT_GT(series["loads"][0]["load_seconds"].get<double>(), 0);
}

// A snapshot missing in the middle of a series: exit 2 naming it at the scene's `file:`, the
// frames before it kept, no file of it or after it, no video at all; --resume then continues.
TEST(RenderCli, TimeSeriesStopsAtAMissingSnapshotAndResumes) {
  const auto dir = pbvo::test::scratchDir("render-cli-series-missing");
  for (int k = 0; k < 4; ++k)
    if (k != 2) writeSnapshot(dir / ("snap_00" + std::to_string(k) + ".csv"), k);
  std::ofstream(dir / "series.yaml") << seriesScene("snap_{frame:03d}.csv", 4);
  const std::string scene = "'" + (dir / "series.yaml").string() + "'";
  std::string err;
  EXPECT_EQ(run(scene + " -o '" + (dir / "f_%d.exr").string() + "' --quiet", &err), 2);
  EXPECT_NE(err.find((dir / "series.yaml").string() + ":2:29: object 'gas': data file "
                                                       "'snap_002.csv' not found"),
            std::string::npos)
      << err;
  for (int k = 0; k < 4; ++k) EXPECT_EQ(fs::exists(dir / ("f_" + std::to_string(k) + ".exr")), k < 2);
  EXPECT_EQ(run(scene + " -o '" + (dir / "m.mp4").string() + "' --width 32 --quiet", &err), 2);
  EXPECT_NE(err.find("'snap_002.csv' not found"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "m.mp4"));
  EXPECT_FALSE(holdsTemporaryFiles(dir));
  writeSnapshot(dir / "snap_002.csv", 2);
  ASSERT_EQ(run(scene + " -o '" + (dir / "f_%d.exr").string() + "' --quiet --resume --stats '" +
                    (dir / "r.json").string() + "'",
                &err),
            0)
      << err;
  const nlohmann::json frames = nlohmann::json::parse(pbvo::test::slurp(dir / "r.json"))["frames"];
  EXPECT_EQ(frames["skipped"], nlohmann::json::array({0, 1}));
  ASSERT_EQ(frames["rendered"].size(), 2u);
  EXPECT_EQ(frames["rendered"][0]["frame"], 2);
  std::ofstream(dir / "alone.yaml") << seriesScene("snap_003.csv", 0);
  ASSERT_EQ(run("'" + (dir / "alone.yaml").string() + "' -o '" + (dir / "alone.exr").string() +
                    "' --quiet",
                &err),
            0)
      << err;
  EXPECT_EQ(exrPixels(dir / "f_3.exr"), exrPixels(dir / "alone.exr"));
  // A list shorter than the animation, and a malformed frame number, refused at `file:`.
  for (const auto& [file, message] :
       {std::pair{"[snap_000.csv, snap_001.csv]",
                  "object 'gas': file: the series lists 2 files, the animation has 4 frames"},
        std::pair{"snap_{frame:3d}.csv",
                  "object 'gas': file: a series' file names its frame as {frame} or {frame:0Nd}"}}) {
    std::ofstream(dir / "bad.yaml") << seriesScene(file, 4);
    EXPECT_EQ(run("'" + (dir / "bad.yaml").string() + "' -o '" + (dir / "g_%d.exr").string() + "'",
                  &err),
              2);
    EXPECT_NE(err.find("bad.yaml:2:29: " + std::string(message)), std::string::npos) << err;
  }
}

}  // namespace
