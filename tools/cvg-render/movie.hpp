// cvg-render's movies: a scene with an `animation` section rendered frame by frame into an image
// sequence (-o frames/f_%04d.png) or a video (-o movie.mp4, .webm), the scene loaded and indexed
// once for all its frames, or, for a time series, each frame's scene loaded while the frame
// before it renders. The pieces (FramePlan, FrameSink, SceneSeries) serve the single process
// (renderFrames) and the ranks of an MPI run that share out the frames (distributed.cpp).
#pragma once

#include <nlohmann/json.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pbvo/core/video.hpp"
#include "pbvo/scene/scene.hpp"
#include "render_options.hpp"

namespace pbvo::tools {

/// @brief What the command line asks of the frames: --frames FIRST:LAST (or one frame),
/// --resume, and a video's --rate (else the animation's), --video-quality and --video-codec.
struct FrameOptions {
  std::string range;
  bool resume = false;
  std::optional<double> rate;
  VideoSettings video;  ///< its rate is set from `rate` or the animation
  /// Under mpirun: "frames" (whole frames shared out among the ranks), "image" (each frame
  /// across the ranks' bricks, as a still), or empty: frames for a movie.
  std::string distribute;
};

/// @brief Whether -o names frames: an image sequence (one printf-style frame number, %d or
/// %04d, and no other conversion: a still image's name may hold other '%'s) or a video.
bool namesFrames(const std::string& out);

/// @brief Whether the command line asks for a movie's frames before the scene is read: -o names
/// frames, or --frames or --resume is given (a scene with an animation asks for one too).
bool movieRequested(const RenderOptions& o, const FrameOptions& f);

/// @brief The first frame of --frames (0 when none is given or it does not read as a number:
/// planFrames refuses it then), the frame the scene is loaded for.
int firstFrameOf(const FrameOptions& f);

/// @brief The frames to render and the camera the animation moves.
struct FramePlan {
  AnimationSpec animation;
  int first = 0, last = 0;
  RenderSettings settings;  ///< of the scene loaded first, with the camera `base`
  CameraSpec base;
};

/// @brief The plan of the scene's animation and --frames; `report` as renderSettings.
/// @throws Error for a scene without animation or a bad range.
FramePlan planFrames(const RenderOptions& o, const Scene& scene, const FrameOptions& f,
                     bool report);

/// @brief The settings of frame k of `scene`: its own (a series' snapshot has its own step) with
/// the frame's camera. @throws Error for a frame whose eye and at coincide.
RenderSettings frameSettings(const RenderOptions& o, const FramePlan& plan, const Scene& scene,
                             int k);

/// @brief Where the frames go: the files of a pattern, or one video (made before the first frame
/// renders, so that a size or codec it refuses stops the run before any work).
class FrameSink {
 public:
  /// `encode`: this process writes the video (in an MPI run only rank 0 does; the others only
  /// check what -o names).
  /// @throws Error for an -o that names neither, --resume with a video, or what VideoWriter refuses.
  FrameSink(const RenderOptions& o, const FrameOptions& f, const FramePlan& plan, bool encode);
  ~FrameSink();
  bool video() const { return !pattern_; }
  std::string name(int k) const;
  bool written(int k) const;  ///< an image sequence's file for frame k exists
  /// Writes or encodes frame k (frames of a video in order); the seconds it took.
  double put(int k, const Image& image, const Rgbd& background);
  double finish();  ///< a video's end: flushed and renamed onto -o; the seconds it took
  nlohmann::json stats(double rate) const;  ///< the video's codec, quality, rate, or null

 private:
  struct Pattern;
  std::string out_;
  std::unique_ptr<Pattern> pattern_;
  std::unique_ptr<VideoWriter> video_;
};

/// @brief The frames of [first, last] to render: all, or with --resume those whose files are not
/// written yet (the others go to `skipped`).
std::vector<int> framesToRender(const FramePlan& plan, bool resume, const FrameSink& sink,
                                nlohmann::json& skipped);

/// @brief The scene of each frame: for a still scene the one loaded; for a time series the
/// frame's own, the next one loading in the background (prefetch: Scene::loadFrameInBackground,
/// on the cores the render leaves idle) while the current one renders, so at most two are in
/// memory. A load's error reaches the frame that needs it (at), after the frames before it were
/// written.
class SceneSeries {
 public:
  explicit SceneSeries(std::unique_ptr<Scene> first) : current_(std::move(first)) {}
  /// The scene of frame k: the current, the one prefetched for k (waiting for it), or loaded now.
  const Scene& at(int k);
  /// Starts loading frame k's scene (a time series only).
  void prefetch(int k);
  /// Each frame's load after the first (its scene's parse, load and index seconds) and how long
  /// the frame loop waited for it; null for a still scene.
  nlohmann::json stats() const;

 private:
  std::unique_ptr<Scene> current_;
  // After current_: destroyed first, waiting for a load under way (which reads current_).
  SceneLoad next_;
  int nextFrame_ = -1;
  nlohmann::json loads_ = nlohmann::json::array();
};

/// @brief The stats' `camera` of a frame.
nlohmann::json cameraJson(const CameraSpec& c);

/// @brief Renders the scene's animation frames into the files -o names, each written whole or
/// not at all (writeImage writes a sibling file and renames it, so --resume skips the frames
/// already there), or into one video, renamed onto -o when its last frame is in.
/// @throws Error as planFrames, FrameSink, frameSettings, and for a snapshot that cannot be
/// loaded (the frames before it are kept, a video is not written).
int renderFrames(const RenderOptions& o, std::unique_ptr<Scene> scene, const FrameOptions& f);

}  // namespace pbvo::tools
