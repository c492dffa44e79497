// cvg-render's options and the parts of a run that the single-process and the distributed (MPI)
// paths share: the render settings from the scene and the command line, the progress bar, the
// summary line and the stats JSON.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "pbvo/render/render.hpp"
#include "pbvo/scene/scene.hpp"

namespace pbvo::tools {

/// @brief The command line's render settings. Each one given overrides the scene's camera and
/// render sections (or RenderSettings' default), and the size, spp and step are also the job
/// that the scene is loaded for: both come from these values, here and nowhere else.
struct RenderOverrides {
  std::optional<int> width, height, spp, tile;
  std::optional<double> step, referenceStep, iso, earlyTermination, refineThreshold, fov;
  std::string camera;                ///< "auto" (frame the scene's bounds), or empty
  std::vector<double> eye, at, up;   ///< three values each, or empty
  std::optional<int> refineFactor;
  std::string mode;  ///< a render mode's name (CLI11 checked it), or empty
  std::string skip;  ///< a skipping level's name (CLI11 checked it), or empty
  bool noSkip = false, sweep = false;
  std::string columnScale;          ///< "log" or "linear" (CLI11 checked it), or empty
  std::vector<double> columnRange;  ///< lo and hi, or empty

  /// The given values in place of the settings' own; the camera made concrete (framed for
  /// the final image size when the scene has no camera or with --camera auto, then
  /// --eye/--at/--up in place of the framed ones).
  void applyTo(RenderSettings& s, const Scene& scene) const;
  /// The job `index: auto` weighs at load: the image size, spp and step given here (the rest
  /// it takes from the scene file).
  RenderJob job() const;
};

/// @brief cvg-render's command line.
struct RenderOptions {
  std::string scene, out, stats;
  RenderOverrides render;
  int threads = 0;
  bool quiet = false;
  SceneOptions load;
};

/// @brief The --mode help: every render mode of the registry with its synopsis.
std::string modeHelp();
/// @brief The --skip help: every skipping level of the registry with what it leaves out.
std::string skipHelp();

/// @brief How to load the scene: the command line's load options with its job
/// (RenderOverrides::job).
SceneOptions sceneOptions(const RenderOptions& o);

/// @brief The scene's camera and render sections with the command line's overrides. With
/// `report` (the process that talks to the user) and unless quiet, the framed camera on stderr
/// (as a camera section to paste) and, on a terminal, a progress bar.
RenderSettings renderSettings(const RenderOptions& o, const Scene& scene, bool report);

/// @brief "cvg-render: OUT: WxH, MODE, step S (what set it: `featureOrigin`, the scene's
/// smallestFeatureOrigin), T s" and, for an image no ray covered, a warning saying why (unless
/// quiet).
void printSummary(const RenderOptions& o, const RenderSettings& s, const RenderStats& rs,
                  const std::string& featureOrigin);

/// @brief The stats JSON sections of one render (docs/stats.md) for writeStats.
nlohmann::json renderStatsSections(const RenderOptions& o, const Scene& scene,
                                   const RenderSettings& s, const RenderStats& rs,
                                   double writeSeconds);

}  // namespace pbvo::tools
