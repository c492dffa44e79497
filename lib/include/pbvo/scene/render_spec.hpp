/// @file render_spec.hpp
/// @brief How a scene is viewed: the scene file's `camera` and `render` sections, and the render
/// modes by name.
///
/// The render-mode registry (core/registry.hpp shape) is the one list of mode names that the
/// scene loader, cvg-render's --mode, Python and their messages read. It lives on the scene floor
/// because scenes name modes; what each mode computes along a ray is the renderer's
/// (lib/src/render/integrator_registry.cpp, one integrator factory per mode, checked complete
/// against this registry). A new mode is its value in RenderSpec::Mode, its row here
/// (render_spec.cpp) and its integrator there.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pbvo/core/color.hpp"
#include "pbvo/core/math.hpp"
#include "pbvo/core/registry.hpp"
#include "pbvo/core/transfer.hpp"

namespace pbvo {

/// @brief The scene file's `camera` section.
struct CameraSpec {
  enum class Type { Perspective, Orthographic };
  Type type = Type::Perspective;
  Vec3d eye{0, 0, 1}, at{0, 0, 0}, up{0, 1, 0};
  double fov = 30;        ///< vertical field of view in degrees (perspective), in (0, 180)
  double viewHeight = 1;  ///< image height in world units (orthographic), > 0
  int width = 512, height = 512;
  int spp = 1;         ///< samples per pixel (a square number of strata is used)
  bool given = false;  ///< the scene has a camera section
};

/// @brief How render mode project maps column integrals to colours (`render: projection:`):
/// the colour map (default: viridis, sampled at 11 stops and linear between them) over the range,
/// in log10 or linearly. Pixels whose integral is 0 keep the background.
struct ProjectionSpec {
  enum class Scale { Log, Linear };
  Scale scale = Scale::Log;
  /// [lo, hi] (0 < lo < hi for log, lo < hi for linear); unset: the image's own, [smallest
  /// positive, largest] for log, [0, largest] for linear.
  std::optional<std::pair<double, double>> range;
  std::optional<ColorTransferFunction> colormap;  ///< over [0, 1]; unset: viridis
};

/// @brief The scene file's `render` section.
struct RenderSpec {
  enum class Mode { Dvr, Iso, Project };
  Mode mode = Mode::Dvr;
  std::optional<double> step;           ///< world units; default from the smallest feature
  std::optional<double> referenceStep;  ///< Δ_ref of the opacity correction; default: step
  double earlyTermination = 0.999;      ///< accumulated alpha that ends a ray; 1 disables
  Rgbd background;                      ///< default black
  double iso = 0.95;                    ///< iso-surface threshold τ on O
  int tileSize = 16;
  /// DVR: shade each sample with the headlight below (iso-surfaces are always shaded).
  bool shading = false;
  double ambient = 0.15, diffuse = 0.75, specular = 0.25, shininess = 32;
  /// DVR adaptive refinement near steep opacity changes: a segment whose sample's O differs
  /// from a neighbouring sample's by more than this is integrated as refineFactor sub-segments.
  /// Unset: off. In (0, 1].
  std::optional<double> refineThreshold;
  int refineFactor = 8;  ///< sub-segments per refined segment, in [2, kMaxRefineFactor]
  ProjectionSpec projection;  ///< mode project
};

/// @brief The largest accepted RenderSpec::refineFactor.
inline constexpr int kMaxRefineFactor = 1024;

/// @brief One row of the render-mode registry: the name scenes and command lines write, and the
/// mode it selects.
struct RenderModeRow {
  std::string name;
  std::string synopsis;
  RenderSpec::Mode mode;
  /// Drawn object by object (the balls splatted onto the rays, render/project.cpp), not by
  /// marching each ray's sample lattice through an integrator (integrator_registry.cpp).
  bool objectOrder = false;
};

/// @brief The render modes, one row per RenderSpec::Mode in declaration order: dvr (direct
/// volume rendering, the default), iso (direct iso-surface rendering) and project (column
/// integrals of a point object's field, docs/sph.md).
const Registry<RenderModeRow>& renderModes();

/// @brief Every render mode's name, in declaration order ("dvr", "iso", "project").
const std::vector<std::string>& renderModeNames();
/// @brief The mode called `name`, or std::nullopt for an unknown name.
std::optional<RenderSpec::Mode> parseRenderMode(std::string_view name);
/// @brief The name of `mode` ("dvr", "iso" or "project").
std::string_view toString(RenderSpec::Mode mode);

}  // namespace pbvo
