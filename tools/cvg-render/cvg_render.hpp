// cvg-render's options and the parts of a run that the single-process and the distributed (MPI)
// paths share: the render settings from the scene and the command line, the progress bar, the
// summary line and the stats JSON.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "pbvo/render/render.hpp"
#include "pbvo/scene/scene.hpp"

namespace pbvo::tools {

/// @brief cvg-render's command line.
struct RenderOptions {
  std::string scene, out, stats, mode;
  std::optional<int> width, height, spp, tile;
  std::optional<double> step, referenceStep, iso, earlyTermination, refineThreshold;
  std::optional<int> refineFactor;
  int threads = 0;
  std::string skip;
  bool noSkip = false, sweep = false, quiet = false;
  SceneOptions load;
};

/// @brief The scene's camera and render sections with the command line's overrides. With
/// `report` (the process that talks to the user) and unless quiet, a warning on stderr when the
/// scene has no camera and, on a terminal, a progress bar.
RenderSettings renderSettings(const RenderOptions& o, const Scene& scene, bool report);

/// @brief "cvg-render: OUT: WxH, MODE, step S, T s" (unless quiet).
void printSummary(const RenderOptions& o, const RenderSettings& s, const RenderStats& rs);

/// @brief The stats JSON sections of one render (docs/stats.md) for writeStats.
nlohmann::json renderStatsSections(const RenderOptions& o, const Scene& scene,
                                   const RenderSettings& s, const RenderStats& rs,
                                   double writeSeconds);

}  // namespace pbvo::tools
