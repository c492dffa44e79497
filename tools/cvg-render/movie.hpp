// cvg-render's movies: a scene with an `animation` section rendered frame by frame into an image
// sequence (-o frames/f_%04d.png), the scene loaded and indexed once for all its frames.
#pragma once

#include <optional>
#include <string>

#include "pbvo/scene/scene.hpp"
#include "render_options.hpp"

namespace pbvo::tools {

/// @brief What the command line asks of the frames: --frames FIRST:LAST (or one frame), --resume.
struct FrameOptions {
  std::string range;
  bool resume = false;
};

/// @brief Whether -o names an image sequence: one printf-style frame number (%d, %04d) in it and
/// no other conversion (a still image's name may hold other '%'s).
bool namesFrames(const std::string& out);

/// @brief Renders the scene's animation frames into the files -o names: each written whole or
/// not at all (writeImage writes a sibling file and renames it), so --resume skips the frames
/// already there.
/// @throws Error for an animation and an -o that do not go together, a bad range, a frame
/// whose camera is degenerate (the frames before it are kept).
int renderFrames(const RenderOptions& o, const Scene& scene, const FrameOptions& f);

}  // namespace pbvo::tools
