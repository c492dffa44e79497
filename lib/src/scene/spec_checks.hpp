// The ranges and rules of a scene's values, in one place: the parse phase reads a file's values
// against them (with their line and column) and SceneBuilder checks the values it is given
// against the same ones, with the same messages. Private.
#pragma once

#include <cmath>
#include <string>

#include "pbvo/scene/scene.hpp"
#include "pbvo/scene/scene_builder.hpp"
#include "scene/diagnostics.hpp"

namespace pbvo::detail {

/// A closed or open interval of accepted values; `integer` ones must also be whole.
struct Range {
  double lo, hi;
  bool loOpen = false, hiOpen = false;
  bool integer = false;
};

/// "WHAT must be in (lo, hi], got V" (or "an integer in [lo, hi]"), or "" when v is accepted.
std::string rangeError(const std::string& what, const Range& range, double v);

namespace ranges {
inline constexpr Range kFov{0, 180, true, true};
inline constexpr Range kViewHeight{0, INFINITY, true};
inline constexpr Range kImageSize{1, 32768, false, false, true};
inline constexpr Range kSpp{1, 1024, false, false, true};
inline constexpr Range kPositive{0, INFINITY, true};  ///< steps, radii, raster, voxel sizes
inline constexpr Range kUnitOpenLo{0, 1, true};       ///< early_termination, iso, refine_threshold
inline constexpr Range kUnit{0, 1};                   ///< eta, ambient, diffuse, specular
inline constexpr Range kShininess{0, 1e4};
inline constexpr Range kTile{1, 4096, false, false, true};
inline constexpr Range kRefineFactor{2, kMaxRefineFactor, false, false, true};
inline constexpr Range kFrames{1, 1048576, false, false, true};  // 2^20: 9.7 h at 30 per second
}  // namespace ranges

// Each records an error at `at` for every value outside its rule; `what` names the object
// ("object 'a'") where there is one.
void checkCamera(const CameraSpec& c, const FileLoc& at, Diagnostics& d);
void checkRender(const RenderSpec& s, const FileLoc& at, Diagnostics& d);
void checkAnimation(const AnimationSpec& a, const FileLoc& at, Diagnostics& d);
void checkCommon(const ObjectCommon& c, const std::string& what, bool points, const FileLoc& at,
                 Diagnostics& d);
void checkPoints(const PointObject& p, const ObjectCommon& c, const std::string& what,
                 const FileLoc& at, Diagnostics& d);
void checkVolume(const VolumeObject& v, const std::string& what, const FileLoc& at, Diagnostics& d);

}  // namespace pbvo::detail
