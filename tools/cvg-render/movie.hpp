// cvg-render's movies: a scene with an `animation` section rendered frame by frame into an image
// sequence (-o frames/f_%04d.png) or a video (-o movie.mp4, .webm), the scene loaded and indexed
// once for all its frames, or, for a time series, each frame's scene loaded while the frame
// before it renders.
#pragma once

#include <memory>
#include <optional>
#include <string>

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
};

/// @brief Whether -o names frames: an image sequence (one printf-style frame number, %d or
/// %04d, and no other conversion: a still image's name may hold other '%'s) or a video.
bool namesFrames(const std::string& out);

/// @brief The first frame of --frames (0 when none is given or it does not read as a number:
/// renderFrames refuses it then), the frame the scene is loaded for.
int firstFrameOf(const FrameOptions& f);

/// @brief Renders the scene's animation frames into the files -o names, each written whole or
/// not at all (writeImage writes a sibling file and renames it, so --resume skips the frames
/// already there), or into one video, renamed onto -o when its last frame is in. A time
/// series' next frame is loaded on another thread while the current one renders: at most two
/// of its scenes are in memory.
/// @throws Error for an animation and an -o that do not go together, a bad range, a frame
/// whose camera is degenerate, a snapshot that cannot be loaded (the frames before it are kept,
/// a video is not written).
int renderFrames(const RenderOptions& o, std::unique_ptr<Scene> scene, const FrameOptions& f);

}  // namespace pbvo::tools
