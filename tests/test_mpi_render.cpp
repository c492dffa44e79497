// cvg-render over MPI (built when CMake finds MPI): for 1-4 ranks, the distributed image of
// scenes/distributed.yaml (a point cloud cut by the brick faces, a volume, a procedural field,
// transforms and the four CVG operators) against the single-process image of the same build, in
// DVR with and without refinement, in iso (depths identical) and with early termination below 1
// (within its bound), with ray sweeps too; and errors on one rank ending every rank with one
// message and no file.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "sanitized.hpp"
#include "series_scenes.hpp"
#include "test_data.hpp"
#include "tool_run.hpp"
#include "video_decode.hpp"

namespace {

namespace fs = std::filesystem;

const std::string kScene = (fs::path(PBVO_SOURCE_DIR) / "scenes" / "distributed.yaml").string();

// mpirun as the tests need it here: as root, more ranks than cores, no binding (ctest runs
// several at once). Under LeakSanitizer (scripts/test --sanitize) OpenMPI's own allocations kept
// until exit are suppressed (tests/sanitizers/openmpi-leaks.supp), which needs its plugins kept
// loaded and the slow unwinder to name their frames; other builds ignore these variables.
std::string mpirun(int ranks) {
  const char* asan = std::getenv("ASAN_OPTIONS");
  return "env OMPI_MCA_mca_base_component_disable_dlclose=1 ASAN_OPTIONS='" +
         std::string(asan ? asan : "") + ":fast_unwind_on_malloc=0' LSAN_OPTIONS='suppressions=" +
         (fs::path(PBVO_SOURCE_DIR) / "tests" / "sanitizers" / "openmpi-leaks.supp").string() +
         ":print_suppressions=0' " + PBVO_MPIEXEC +
         " --allow-run-as-root --oversubscribe --bind-to none -np " + std::to_string(ranks) + " " +
         PBVO_RENDER_EXE;
}

struct Exr {
  int width = 0, height = 0, channels = 0;
  std::vector<float> data;
};

Exr readExr(const fs::path& p) {
  Exr e;
  auto in = OIIO::ImageInput::open(p.string());
  if (!in) return e;
  e.width = in->spec().width;
  e.height = in->spec().height;
  e.channels = in->spec().nchannels;
  e.data.resize(static_cast<std::size_t>(e.width) * e.height * e.channels);
  in->read_image(0, 0, 0, e.channels, OIIO::TypeDesc::FLOAT, e.data.data());
  return e;
}

struct Case {
  const char* name;
  const char* args;
  double earlyTermination;
  bool iso;
};

// Refinement and iso bisection look up to a step beyond a brick: with a step of 0.005, around
// the radii (0.002 to 0.006), those samples need the ghosts of the margin (2 steps): without it
// these two cases differ by up to 5e-5 and 1e-2.
const Case kCases[] = {
#ifndef PBVO_TEST_SANITIZED
    {"dvr", "", 1.0, false},
    {"iso-fine", "--mode iso", 1.0, true},
    {"dvr-early-termination-0.9", "--early-termination 0.9", 0.9, false},
    // Ray sweeps (a brick's samples are its rays' runs) with refinement's off-lattice samples.
    {"dvr-refined-swept", "--step 0.005 --refine-threshold 0.02 --sweep", 1.0, false},
#endif
    // Under the sanitizers (every rank 5-20 times slower), only the cases that need the ghosts.
    {"dvr-refined", "--step 0.005 --refine-threshold 0.02", 1.0, false},
    {"iso", "--step 0.005 --mode iso", 1.0, true},
};

class MpiRender : public ::testing::TestWithParam<int> {};

TEST_P(MpiRender, TheDistributedImageIsTheSingleProcessImage) {
  const int ranks = GetParam();
  const fs::path dir = pbvo::test::scratchDir("mpi-render-" + std::to_string(ranks));
  for (const Case& c : kCases) {
    const fs::path one = dir / (std::string(c.name) + "-single.exr"),
                   many = dir / (std::string(c.name) + "-mpi.exr");
    const std::string args = "'" + kScene + "' " + c.args + " --quiet --threads 1 -o ";
    ASSERT_EQ(pbvo::test::runTool(PBVO_RENDER_EXE, args + "'" + one.string() + "'", dir).status, 0);
    const pbvo::test::ToolRun run =
        pbvo::test::runTool(mpirun(ranks), args + "'" + many.string() + "'", dir);
    ASSERT_EQ(run.status, 0) << run.err;
    const Exr a = readExr(one), b = readExr(many);
    ASSERT_EQ(a.channels, c.iso ? 5 : 4);
    ASSERT_EQ(b.channels, a.channels);
    ASSERT_EQ(b.data.size(), a.data.size());
    double lo = 0, hi = 0, alpha = 0;
    std::size_t depthsDiffer = 0, hits = 0;
    for (std::size_t i = 0; i < a.data.size(); ++i) {
      const int ch = static_cast<int>(i % static_cast<std::size_t>(a.channels));
      if (ch == 4) {
        depthsDiffer +=
            !(a.data[i] == b.data[i] || (std::isinf(a.data[i]) && std::isinf(b.data[i])));
        hits += std::isfinite(a.data[i]);
        continue;
      }
      if (ch == 3) alpha += a.data[i];
      const double d = static_cast<double>(b.data[i]) - a.data[i];
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    EXPECT_GT(alpha, 300) << c.name << ": the view shows the scene";
    // Early termination at τ_e < 1: 0 <= D - S <= 1 - τ_e (render.hpp); otherwise rounding.
    const double bound = 1e-6 + (1.0 - c.earlyTermination);
    EXPECT_GE(lo, -1e-6) << c.name;
    EXPECT_LE(hi, bound) << c.name;
    if (c.iso) {
      EXPECT_EQ(depthsDiffer, 0u) << c.name;
      EXPECT_GT(hits, 1000u);
    }
    std::printf("[ mpi ] %d rank%s, %-26s max |D - S| = %.3g (bound %.3g)%s\n", ranks,
                ranks == 1 ? " " : "s", c.name, std::max(std::fabs(lo), std::fabs(hi)), bound,
                c.iso ? (", depths differing: " + std::to_string(depthsDiffer) + " of " +
                         std::to_string(hits) + " hits")
                            .c_str()
                      : "");
  }
}

// Under the sanitizers, 2 and 3 ranks: an even and an odd split of the bricks (each count takes
// about a minute there); 1 and 4 are the unsanitized suite's.
#ifdef PBVO_TEST_SANITIZED
INSTANTIATE_TEST_SUITE_P(Ranks, MpiRender, ::testing::Values(2, 3));
#else
INSTANTIATE_TEST_SUITE_P(Ranks, MpiRender, ::testing::Values(1, 2, 3, 4));
#endif

// A volume in its file's frame (the MRI head at its sform, in millimetres, turned on top): each
// rank clips the voxels of its brick in index coordinates, so 3 ranks give the one-process image.
TEST(MpiRenderFrames, AVolumeInItsFileFrameRendersAsInOneProcess) {
  const fs::path dir = pbvo::test::scratchDir("mpi-render-frame");
  const fs::path scene = dir / "frame.yaml";
  std::ofstream(scene) << "objects:\n  head: {type: volume, file: '"
                       << pbvo::test::dataFile("mri/ch2.nii.gz")
                       << "', frame: file, opacity: [[0, 0], [30, 0], [45, 0.3], [255, 1]],\n"
                          "         transform: {rotate: {axis: [1, 1, 0], degrees: 35}}}\n"
                          "scene: head\n"
                          "camera: {type: perspective, eye: [120, 420, 50], at: [0, -15, 5], "
                          "up: [0, 0, 1], fov: 40, width: 64, height: 64}\n"
                          "render: {mode: dvr, step: 1, early_termination: 1}\n";
  const fs::path one = dir / "single.exr", many = dir / "mpi.exr";
  const std::string args = "'" + scene.string() + "' --quiet --threads 1 -o ";
  ASSERT_EQ(pbvo::test::runTool(PBVO_RENDER_EXE, args + "'" + one.string() + "'", dir).status, 0);
  const pbvo::test::ToolRun run =
      pbvo::test::runTool(mpirun(3), args + "'" + many.string() + "'", dir);
  ASSERT_EQ(run.status, 0) << run.err;
  const Exr a = readExr(one), b = readExr(many);
  ASSERT_EQ(b.data.size(), a.data.size());
  double worst = 0, alpha = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    worst = std::max(worst, std::fabs(static_cast<double>(b.data[i]) - a.data[i]));
    if (i % 4 == 3) alpha += a.data[i];
  }
  EXPECT_GT(alpha, 300) << "the view shows the head";
  EXPECT_LE(worst, 1e-6);
  std::printf("[ mpi ] 3 ranks, a volume in its file frame: max |D - S| = %.3g\n", worst);
}

// Occurrences of `what` in `text`.
std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
    ++n;
  return n;
}

// The distributed scene with its point file replaced.
fs::path sceneWithPoints(const fs::path& dir, const std::string& points) {
  std::ifstream is(kScene);
  std::string text((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
  text.replace(text.find("stanford-bunny/bun_zipper.ply"), 29, points);
  text.replace(text.find("data_path: [../data]"), 20,
               "data_path: [" + (fs::path(PBVO_SOURCE_DIR) / "data").string() + "]");
  const fs::path out = dir / "scene.yaml";
  std::ofstream(out) << text;
  return out;
}

TEST(MpiRenderErrors, ACorruptSliceEndsEveryRankWithOneMessageAndNoFile) {
  const fs::path dir = pbvo::test::scratchDir("mpi-render-corrupt");
  // The bunny with a NaN x at vertex 30000 (of 35947), in the slice of rank 2 of 3.
  std::string ply = pbvo::test::slurp(pbvo::test::bunnyPath());
  const std::size_t data = ply.find("end_header\n") + 11;
  const float nan = NAN;
  std::memcpy(ply.data() + data + 30000 * 20, &nan, sizeof nan);
  std::ofstream(dir / "bad.ply", std::ios::binary) << ply;
  const fs::path out = dir / "out.exr";
  const auto start = std::chrono::steady_clock::now();
  const pbvo::test::ToolRun run =
      pbvo::test::runTool(mpirun(3),
                          "'" + sceneWithPoints(dir, (dir / "bad.ply").string()).string() +
                              "' -o '" + out.string() + "'",
                          dir);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(run.status, 2) << run.err;
  EXPECT_EQ(count(run.err, "cvg-render: error:"), 2u) << run.err;  // the message and its rank
  EXPECT_EQ(count(run.err, "vertex 30000: non-finite coordinate"), 1u) << run.err;
  EXPECT_EQ(count(run.err, "(on rank 2 of 3)"), 1u) << run.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_LT(seconds, 30);
  std::printf("[ mpi ] corrupt slice: exit %d after %.2f s, no file; %s", run.status, seconds,
              run.err.substr(0, run.err.find("-----")).c_str());
}

TEST(MpiRenderErrors, AMissingFileEndsEveryRankWithOneMessageAndNoFile) {
  const fs::path dir = pbvo::test::scratchDir("mpi-render-missing");
  const fs::path out = dir / "out.exr";
  const pbvo::test::ToolRun run = pbvo::test::runTool(
      mpirun(4),
      "'" + sceneWithPoints(dir, "no-such-cloud.ply").string() + "' -o '" + out.string() + "'",
      dir);
  EXPECT_EQ(run.status, 2) << run.err;
  EXPECT_EQ(count(run.err, "cvg-render: error:"), 1u) << run.err;  // every rank failed alike
  EXPECT_EQ(count(run.err, "no-such-cloud.ply"), 1u) << run.err;
  EXPECT_FALSE(fs::exists(out));
  std::printf("[ mpi ] missing file: exit %d, no file; %s", run.status,
              run.err.substr(0, run.err.find("-----")).c_str());
}

// A movie over MPI. --distribute frames (the default): each rank renders whole frames, so every
// frame is the single process's bit for bit, and so is every frame of the video rank 0 encodes
// from the frames the ranks send it; --distribute image: each frame across the bricks, within the
// still's bound.
TEST(MpiRenderMovies, SharedOutFramesAreTheSingleProcessFrames) {
  const fs::path dir = pbvo::test::scratchDir("mpi-render-movie");
  const fs::path scene = sceneWithPoints(dir, "stanford-bunny/bun_zipper.ply");
  std::ofstream(scene, std::ios::app)
      << "animation: {frames: 5, orbit: {axis: [0, 1, 0], degrees: 60}}\n";
  const std::string args = "'" + scene.string() + "' --quiet --threads 1 --width 48 --height 48 -o ";
  const auto ok = [&](const std::string& exe, const std::string& rest) {
    const pbvo::test::ToolRun run = pbvo::test::runTool(exe, args + rest, dir);
    ASSERT_EQ(run.status, 0) << run.err;
  };
  ok(PBVO_RENDER_EXE, "'" + (dir / "one_%d.exr").string() + "'");
  ok(PBVO_RENDER_EXE, "'" + (dir / "one.mp4").string() + "'");
  ok(mpirun(3), "'" + (dir / "fr_%d.exr").string() + "' --stats '" + (dir / "s.json").string() + "'");
  ok(mpirun(3), "'" + (dir / "fr.mp4").string() + "'");
  ok(mpirun(2), "'" + (dir / "im_%d.exr").string() + "' --distribute image");
  double worst = 0;
  for (int k = 0; k < 5; ++k) {
    const Exr one = readExr(dir / ("one_" + std::to_string(k) + ".exr"));
    ASSERT_FALSE(one.data.empty());
    EXPECT_EQ(readExr(dir / ("fr_" + std::to_string(k) + ".exr")).data, one.data) << k;
    const Exr im = readExr(dir / ("im_" + std::to_string(k) + ".exr"));
    ASSERT_EQ(im.data.size(), one.data.size());
    for (std::size_t i = 0; i < one.data.size(); ++i)
      worst = std::max(worst, std::fabs(static_cast<double>(im.data[i]) - one.data[i]));
  }
  EXPECT_LE(worst, 1e-6);  // early_termination 1: rounding only
  const pbvo::test::DecodedVideo one = pbvo::test::decodeVideo((dir / "one.mp4").string());
  const pbvo::test::DecodedVideo shared = pbvo::test::decodeVideo((dir / "fr.mp4").string());
  ASSERT_EQ(one.frames.size(), 5u);
  EXPECT_EQ(shared.frames, one.frames);
  const nlohmann::json frames = nlohmann::json::parse(pbvo::test::slurp(dir / "s.json"))["frames"];
  ASSERT_EQ(frames["rendered"].size(), 5u);
  EXPECT_EQ(frames["rendered"][4]["rank"], 1);  // round-robin: frame 4 is rank 1's
  std::printf("[ mpi ] movie: 3 ranks' frames equal the single process's; by bricks max |D - S| "
              "= %.3g\n", worst);
}

// A time series over MPI with a snapshot missing: every rank stops after the same round with one
// message naming it, the rounds before kept.
TEST(MpiRenderMovies, AMissingSnapshotEndsEveryRankAfterTheFramesBeforeIt) {
  const fs::path dir = pbvo::test::scratchDir("mpi-render-series");
  for (int k = 0; k < 6; ++k)
    if (k != 3) pbvo::test::writeSnapshot(dir / ("snap_00" + std::to_string(k) + ".csv"), k);
  std::ofstream(dir / "series.yaml") << pbvo::test::seriesScene("snap_{frame:03d}.csv", 6);
  const pbvo::test::ToolRun run = pbvo::test::runTool(
      mpirun(2), "'" + (dir / "series.yaml").string() + "' -o '" + (dir / "f_%d.exr").string() + "'",
      dir);
  EXPECT_EQ(run.status, 2) << run.err;
  EXPECT_EQ(count(run.err, "cvg-render: error:"), 2u) << run.err;  // the message and its rank
  EXPECT_EQ(count(run.err, "'snap_003.csv' not found"), 1u) << run.err;
  EXPECT_EQ(count(run.err, "(on rank 1 of 2)"), 1u) << run.err;
  // Rounds of two: frames 0 and 1, then 2 and 3, where rank 1 fails: 2 is written, by rank 0.
  for (int k = 0; k < 6; ++k)
    EXPECT_EQ(fs::exists(dir / ("f_" + std::to_string(k) + ".exr")), k < 3) << k;
}

}  // namespace
