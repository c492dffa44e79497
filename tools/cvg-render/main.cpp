// cvg-render: renders a CVG scene file to an image (DVR or direct iso-surface rendering).
#include <CLI/CLI.hpp>
#include <future>
#include <optional>
#include <string>

#include "movie.hpp"
#include "render_options.hpp"
#include "pbvo/core/image.hpp"
#include "pbvo/render/render.hpp"
#include "pbvo/scene/scene.hpp"
#include "stats_json.hpp"
#include "tool_main.hpp"
#ifdef PBVO_WITH_MPI
#include "distributed.hpp"
#endif

namespace {

using pbvo::tools::FrameOptions;
using pbvo::tools::RenderOptions;

int run(const RenderOptions& o, const FrameOptions& frames) {
  using pbvo::tools::Clock;
  using pbvo::tools::secondsSince;
  const pbvo::tools::ThreadLimit threads(o.threads);
  pbvo::SceneOptions load = pbvo::tools::sceneOptions(o);
  load.frame = pbvo::tools::firstFrameOf(frames);  // a time series' first frame to render
  std::unique_ptr<pbvo::Scene> scene = pbvo::Scene::load(o.scene, load);
  // The image codec's libraries (not needed for PNG) load while the image renders. Not earlier:
  // loading holds the dynamic loader's lock, which the scene's first worker threads wait for.
  std::future<void> codec;
  if (pbvo::imageNeedsCodec(o.out) && !pbvo::namesVideo(o.out))
    codec = std::async(std::launch::async, pbvo::loadImageCodec);
  pbvo::tools::printWarnings("cvg-render", scene->stats().warnings, o.quiet);
  if (scene->animation().given() || pbvo::tools::movieRequested(o, frames))
    return pbvo::tools::renderFrames(o, std::move(scene), frames);

  const pbvo::RenderSettings s = pbvo::tools::renderSettings(o, *scene, true);
  pbvo::RenderStats rs;
  const pbvo::Image image = pbvo::render(*scene, s, &rs);
  const auto writeStart = Clock::now();
  if (codec.valid()) codec.get();
  pbvo::writeImage(o.out, image, s.render.background);
  const double writeSeconds = secondsSince(writeStart);
  pbvo::tools::printSummary(o, s, rs, scene->smallestFeatureOrigin());
  if (!o.stats.empty())
    pbvo::tools::writeStats(o.stats, "cvg-render",
                            pbvo::tools::renderStatsSections(o, *scene, s, rs, writeSeconds));
  return 0;
}

// The options in the order --help lists them.
void addOptions(CLI::App& app, RenderOptions& o, FrameOptions& f) {
  pbvo::tools::RenderOverrides& r = o.render;
  app.add_option("scene", o.scene, "Scene file (.yaml or .json)")->required();
  app.add_option("-o,--out", o.out,
                 "Output image (.png, .exr, .tif); for a scene with an animation section an "
                 "image sequence named with the frame number, such as frames/f_%04d.png, or a "
                 "video (.mp4, .mov, .mkv: H.264; .webm: VP9)")
      ->required();
  app.add_option("--frames", f.range,
                 "FIRST:LAST (or FRAME): render these frames of the animation only (from 0)");
  app.add_flag("--resume", f.resume,
               "Skip the frames whose files exist (each is written whole or not at all)");
  app.add_option("--rate", f.rate, "A video's frames per second (default: the animation's rate)")
      ->check(CLI::Range(1e-3, 1000.0));
  app.add_option("--video-quality", f.video.quality,
                 "A video's constant quality, the CRF: lower is better (H.264 0-51, default 16; "
                 "VP9 0-63, default 24)")
      ->check(CLI::Range(0, 63));
  app.add_option("--video-codec", f.video.codec,
                 "h264 or vp9 (default: by the container: .mp4, .mov, .mkv H.264; .webm VP9)")
      ->check(CLI::IsMember({"h264", "vp9"}));
  app.add_option("--distribute", f.distribute,
                 "Under mpirun, a movie's frames: frames (whole frames shared out among the "
                 "ranks, the default) or image (each frame across the ranks' bricks, as a still)")
      ->check(CLI::IsMember({"frames", "image"}));
  app.add_option("--width", r.width, "Image width in pixels")->check(CLI::Range(1, 32768));
  app.add_option("--height", r.height, "Image height in pixels")->check(CLI::Range(1, 32768));
  app.add_option("--spp", r.spp, "Samples per pixel (a square number: stratified)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--camera", r.camera,
                 "auto: frame the scene's bounds (a 3/4 view fitted to the field of view) even "
                 "when the scene has a camera section (without one it is framed anyway)")
      ->check(CLI::IsMember({"auto"}));
  app.add_option("--eye", r.eye, "Camera position X,Y,Z (in place of the scene's or the framed)")
      ->expected(3)->delimiter(',');
  app.add_option("--at", r.at, "Point the camera looks at, X,Y,Z")->expected(3)->delimiter(',');
  app.add_option("--up", r.up, "Camera up direction X,Y,Z")->expected(3)->delimiter(',');
  app.add_option("--fov", r.fov, "Vertical field of view in degrees (perspective)")
      ->check(CLI::Range(1e-3, 179.999));
  app.add_option("--step", r.step, "Sampling step along rays, world units")
      ->check(CLI::PositiveNumber);
  app.add_option("--reference-step", r.referenceStep, "Reference step of the opacity correction")
      ->check(CLI::PositiveNumber);
  app.add_option("--mode", r.mode, pbvo::tools::modeHelp())
      ->check(CLI::IsMember(pbvo::renderModeNames()));
  app.add_option("--iso", r.iso, "Iso-surface threshold on O, in (0, 1]")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--early-termination", r.earlyTermination,
                 "Accumulated alpha that ends a ray (1 disables)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--refine-threshold", r.refineThreshold,
                 "DVR: refine segments where O changes by more than this between samples")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--refine-factor", r.refineFactor, "DVR: sub-segments per refined segment")
      ->check(CLI::Range(2, pbvo::kMaxRefineFactor));
  app.add_option("--tile", r.tile, "Tile size in pixels")->check(CLI::Range(1, 4096));
  app.add_option("--column-scale", r.columnScale,
                 "Project: colour map the column integrals in log10 or linearly")
      ->check(CLI::IsMember({"log", "linear"}));
  app.add_option("--column-range", r.columnRange,
                 "Project: LO,HI of the colour map (default: the image's own)")
      ->expected(2)->delimiter(',');
  pbvo::tools::addThreadsOption(app, o.threads);
  pbvo::tools::addStatsOption(app, o.stats);
  app.add_option("--max-nesting", o.load.maxNesting,
                 "Refuse scene graphs nested deeper than this many operator levels")
      ->check(CLI::Range(std::size_t{1}, pbvo::kMaxNestingLimit))
      ->capture_default_str();
  app.add_option("--max-voxels", o.load.maxVoxels,
                 "Refuse volumes and rasters with more voxels than this")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1} << 40))
      ->capture_default_str();
  auto* noSkip = app.add_flag("--no-skip", r.noSkip,
                              "Evaluate every sample (no Embree box or empty-segment skipping)");
  app.add_option("--skip", r.skip, pbvo::tools::skipHelp())
      ->check(CLI::IsMember(pbvo::skippingNames()))
      ->excludes(noSkip);
  app.add_flag("--sweep", r.sweep,
               "Answer a ray's samples of a point object from the balls gathered along the ray "
               "once instead of an index query per sample (the same image bit for bit)");
  app.add_flag("--quiet", o.quiet, "No progress bar, warnings or summary");
}

}  // namespace

int main(int argc, char** argv) {
  RenderOptions o;
  FrameOptions frames;
  CLI::App app{
      "cvg-render: render a CVG volume scene graph (point clouds, volumes, procedural "
      "fields) by ray casting: direct volume rendering or direct iso-surface rendering; or the\n"
      "column integrals of a point object's field (--mode project, e.g. SPH column densities)."};
  app.footer(
      "Example:\n"
      "  cvg-render scenes/plate2c.yaml -o plate2c.png --width 512 --height 512 --stats "
      "stats.json\n"
      "  cvg-render scenes/figure3.yaml -o fig3.exr --mode iso --iso 0.95   (EXR with depth Z)\n"
      "  cvg-render gas.yaml -o column.exr --mode project   (SPH column densities, EXR Y)\n"
      "  cvg-render turntable.yaml -o frames/f_%04d.png [--frames 0:9] [--resume]   (animation)\n"
      "  cvg-render turntable.yaml -o turntable.mp4 [--video-quality 18] [--rate 30]   (video)\n"
      "Command-line values override the scene's camera and render sections. Output by extension:\n"
      ".png (8-bit, composited over the background), .exr (float RGBA premultiplied, + Z in iso\n"
      "mode; the column integrals alone as Y in project mode), .tif (16-bit). Exit status: 0 on success, 2 on bad options or input.");
  addOptions(app, o, frames);
#ifdef PBVO_WITH_MPI
  // Started by mpirun: the distributed render (distributed.cpp), one brick per rank.
  if (pbvo::tools::launchedByMpirun())
    return pbvo::tools::distributedMain(app, argc, argv, o, frames);
#endif
  return pbvo::tools::toolMain("cvg-render", app, argc, argv, [&] { return run(o, frames); });
}
