/// @file render.hpp
/// @brief Ray casting of CVG scenes (Chen 2005 section 5.1): direct volume rendering and direct
/// iso-surface rendering, TBB-parallel over image tiles, with Embree traversal of the scene's
/// terminal boxes.
///
/// Structure (lib/src/render/, one file per phase): the tile loop (render.cpp) runs over image
/// tiles in parallel, over each pixel's strata, and hands each stratum's ray (camera.cpp) to the
/// integrator of the render mode (integrator.hpp). An integrator marches the ray's sample
/// lattice (sample_lattice.hpp), taking only the samples inside the ray's active intervals from
/// the box traversal (box_traversal.cpp), and may end the ray early. DVR (dvr.cpp, with adaptive
/// refinement) and iso (iso.cpp) are the integrators; one table (integrator_registry.cpp) gives
/// each mode of the render-mode registry (renderModes(), pbvo/scene/render_spec.hpp) its
/// integrator.
///
/// Rays and samples. One ray per pixel centre (or per stratum centre of an s × s grid with
/// spp = s²). Along each ray the samples lie on the lattice t_k = t_in + (k + ½)Δ, t_in the ray's
/// entry into the scene's bounding box, up to its exit t_out; each sample stands for the segment
/// [t_in + kΔ, t_in + (k+1)Δ] (the last one clipped at t_out). A render whose rays could take
/// more than RenderSettings::maxSamplesPerRay evaluations is refused.
///
/// Skipping. An Embree scene holds one user-geometry box per terminal instance (oriented boxes,
/// tested exactly in the instance's frame); per ray every box interval is collected, and inside a
/// point object only the stretches through cells of its occupancy grid (cells about 2 r_max wide,
/// 64³ to 256³ over its domain, marked where a ball's box reaches) are kept. Only lattice samples
/// inside the union of these intervals (each padded by Δ) are evaluated: elsewhere every terminal
/// is absent or has O = 0, hence so has the scene (every CVG operator keeps O = 0 outside all its
/// operands' terminals, CvgOperatorRule::preservesZeroOutside in cvg.hpp, which scene.cpp
/// static_asserts for every row), and a sample with O = 0 changes nothing. Skipping therefore never
/// moves a sample and the image is bit-identical with it switched off (RenderSettings::skipping =
/// Skipping::None). A volume object drops, besides, the 64³ cells of its box where its opacity
/// transfer function is 0 over the whole range its trilinear interpolant takes there
/// (value_ranges.hpp).
///
/// DVR: α = 1 - (1 - O)^(ℓ/Δ_ref) for a segment of length ℓ (α = 1 where O = 1), composited front
/// to back with premultiplied colour, C += (1 - A) α c, A += (1 - A) α; the ray stops once
/// A >= early_termination.
///
/// Adaptive refinement (DVR, render.refine_threshold ε set). A fixed step locates a jump of O
/// only to within a step, an error of first order in Δ (docs/numerics.md). A segment is refined
/// when its sample's O differs by more than ε from the sample before or after it (a skipped
/// sample counts as O = 0, which it is, so skipping still never changes the image); a jump
/// between two samples thus refines both segments around it, each integrated as
/// n = refine_factor sub-segments of length ℓ/n sampled at their midpoints, and the jump is
/// located to within Δ/n. Other segments are composited exactly as without refinement (with ε
/// = 1 nothing is refined and the image is bit-identical). A feature thinner than Δ that no
/// sample hits is not detected. Iso mode ignores refinement: it already bisects the crossing.
///
/// Iso: the first lattice sample with O >= τ brackets the crossing with its predecessor (or
/// t_in), refined by bisection to |Δt| <= Δ·2⁻¹⁶. Depth = the hit's distance along the ray.
///
/// Shading (iso-surfaces, and DVR samples with render.shading): c (ambient + diffuse |N·L|) +
/// specular |N·H|^shininess with a headlight (L = H = towards the eye) and N = -∇O normalised
/// (analytic; at an iso hit where it vanishes, central differences; an unshaded DVR sample
/// where it vanishes).
///
/// Determinism: every pixel depends only on its own rays, so images are bit-identical for any
/// thread count and tile size.
///
/// Partial renders (distributed rendering, cvg-render over MPI). With RenderSettings::part a
/// render takes only the lattice samples inside one brick of a k-d partition of the scene's
/// bounds (bricks.hpp), still on the whole ray's lattice, so no sample moves; renderRays keeps
/// each ray's result, and compositeRays joins the bricks' results front to back. A ray meets a
/// brick in one stretch, so its brick's samples are consecutive and
/// - DVR: the whole ray is its bricks' premultiplied results composited with "over" (associative;
///   the same up to rounding). Refinement looks at one sample beyond the brick on either side
///   (evaluated, not composited), so it refines exactly the segments the whole ray refines.
///   With early_termination τ_e < 1 a brick stops where its own alpha reaches τ_e, never before
///   the whole ray would have: the composite D is the whole ray's S followed by samples the
///   whole ray left out, D = S + (1 - A_S) X with X in [0, 1] per channel (colours are in
///   [0, 1]), so 0 <= D - S <= 1 - τ_e per channel and D = S where the whole ray did not stop.
/// - Iso: each brick reports its first crossing; the nearest over the bricks is the whole ray's.
/// The process holding a brick needs the scene's data within two steps of it (the margin of
/// refinement's neighbours, the bisection below a crossing and the central differences).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pbvo/core/error.hpp"
#include "pbvo/core/image.hpp"
#include "pbvo/core/registry.hpp"
#include "pbvo/render/bricks.hpp"
#include "pbvo/scene/scene.hpp"

namespace pbvo {

/// @brief A ray o + t d with |d| = 1.
struct Ray {
  Vec3d origin, direction;
};

/// @brief Pinhole (perspective) or parallel (orthographic) camera from a CameraSpec.
class Camera {
 public:
  /// @throws Error for a degenerate view (up parallel to the view direction).
  explicit Camera(const CameraSpec& spec);
  /// The ray through image position (px, py) in pixels from the top-left corner (pixel centres
  /// at x + ½, y + ½).
  Ray ray(double px, double py) const;

  /// @brief The camera's frame: ray(px, py) leaves eye (perspective) or eye + right·sx + up·sy
  /// (orthographic) along forward + right·sx + up·sy (perspective, then normalised) or forward,
  /// with sx = (2 px / width − 1) halfWidth and sy = (1 − 2 py / height) halfHeight.
  struct Frame {
    Vec3d eye, forward, right, up;
    double halfWidth, halfHeight;
    bool perspective;
  };
  Frame frame() const {
    return {spec_.eye, forward_, right_, up_, halfWidth_, halfHeight_,
            spec_.type == CameraSpec::Type::Perspective};
  }

 private:
  CameraSpec spec_;
  Vec3d forward_, right_, up_;
  double halfHeight_ = 1, halfWidth_ = 1;
};

/// @brief `camera` with eye, at (and, orthographic, view height) set so that the sphere around
/// `box` fills the field of view: a three-quarter view from 45° about camera.up and 30° above
/// the box's centre, the front (+z of up's frame) to the right. Size, spp, fov, type and up are
/// camera's. Returns camera unchanged for an empty or non-finite box.
CameraSpec framedCamera(const Box3d& box, const CameraSpec& camera);

/// @brief What the renderer leaves out; each level includes the ones before it, and every level
/// gives the same image bit for bit (they differ in the samples they evaluate). A new level is
/// its value here, its row in skippingLevels() (render.cpp) and what the tile loop leaves out
/// for it there.
enum class Skipping {
  None,         ///< every lattice sample in the scene's bounds
  Boxes,        ///< samples outside every terminal's box (Embree)
  Occupancy,    ///< and, in a point object's box, cells no ball reaches
  ValueRanges,  ///< and, in a volume's box, cells where its opacity is 0 for every value there
};

/// @brief One row of the skipping registry: a level's name (cvg-render --skip, Python, the stats
/// JSON) and, as help texts say it, what it leaves out.
struct SkippingRow {
  std::string name;
  std::string synopsis;
  Skipping level;
};

/// @brief The skipping levels, one row per Skipping in declaration order: none, boxes,
/// occupancy, value-ranges.
const Registry<SkippingRow>& skippingLevels();
/// @brief The name of level `s`: "none", "boxes", "occupancy" or "value-ranges".
std::string_view skippingName(Skipping s);
/// @brief Every level's name, in order: skippingLevels().names().
const std::vector<std::string>& skippingNames();
/// @brief The level named `name`, or nothing.
std::optional<Skipping> parseSkipping(std::string_view name);

/// @brief The brick of a k-d partition whose samples a partial render takes (see the file
/// comment).
struct BrickPart {
  std::shared_ptr<const KdBricks> bricks;
  int brick = 0;
};

/// @brief Camera values given on top of a scene's camera (cvg-render's --camera auto, --eye,
/// --at, --up, --fov; Python's camera keywords): each one set replaces the camera's own.
struct CameraOverrides {
  bool frame = false;  ///< frame the scene's bounds even when it has a camera section
  std::optional<Vec3d> eye, at, up;
  std::optional<double> fov;
};

/// @brief How to render; the scene's camera and render sections are the defaults.
struct RenderSettings {
  CameraSpec camera;
  RenderSpec render;
  Skipping skipping = Skipping::ValueRanges;  ///< see the file comment
  /// Point objects answer the lattice samples of a ray from the balls gathered along it once
  /// (Scene::beginRay) instead of one index query per sample (the reference path). The image is
  /// the same bit for bit. Off by default: on this project's machine it renders the Color Plates
  /// as fast as the index queries and scenes whose rays end soon after they enter (opaque or
  /// iso-surfaces) 1.25–1.7× slower (benchmarks/per_sample.py; docs/performance.md, "Ray sweeps").
  bool sweep = false;
  /// With sweep: the most consecutive active samples of a ray evaluated as one run
  /// (Scene::evaluateRun), in [1, 256]; each stretch of active samples starts with a run of 4 and
  /// doubles up to this. The image does not depend on it.
  std::uint32_t runSamples = 32;
  /// Called with the fraction of tiles done, from worker threads (one call at a time, the
  /// fractions increasing).
  std::function<void(double)> progress;
  /// Set to true, from any thread, to end the render early: the tiles not begun are not
  /// rendered (the TBB group is cancelled) and render() throws RenderCancelled. Checked before
  /// each tile, so a render ends within one tile's time per thread (cvg-view drops a frame that
  /// a newer view made stale).
  const std::atomic<bool>* cancel = nullptr;
  /// Refuse a render whose rays would take more lattice samples than this (a step far below
  /// the scene's size).
  std::uint64_t maxSamplesPerRay = std::uint64_t{1} << 24;
  /// Take only this brick's samples (a partial render, see the file comment).
  std::optional<BrickPart> part;

  /// Frame the scene's bounds (framedCamera) at the final image size instead of using
  /// camera's eye, at and view height: set by from() for a scene without a camera section.
  bool frameCamera = false;

  /// The scene's own camera and render settings.
  static RenderSettings from(const Scene& scene);
  /// The camera the render uses: camera, or the framed one with frameCamera.
  CameraSpec cameraFor(const Scene& scene) const;
  /// Applies `o` and makes the camera concrete for the image size set so far: up and fov first,
  /// then the framed camera (with o.frame or frameCamera), then eye and at, which replace the
  /// framed ones and end the framing.
  void overrideCamera(const CameraOverrides& o, const Scene& scene);
};

/// @brief The lattice step Δ of a render: render.step when the scene or the command line sets
/// it, else half the scene's smallest feature. Not checked: a scene without a finite smallest
/// feature has no finite default, which render() refuses (and cvg-render's distributed plan).
double renderStep(const Scene& scene, const RenderSpec& render);

/// @brief What a render did.
struct RenderStats {
  double seconds = 0;
  double step = 0, referenceStep = 0;
  bool stepFromScene = false;  ///< false: derived from the smallest feature
  int tiles = 0, threads = 0;
  std::uint64_t rays = 0;
  std::uint64_t samples = 0;            ///< lattice samples evaluated
  std::uint64_t samplesSkipped = 0;     ///< lattice samples not evaluated thanks to skipping
  std::uint64_t refinements = 0;        ///< extra evaluations of iso bisection and shading
  std::uint64_t refinedSegments = 0;    ///< DVR segments integrated as sub-segments
  std::uint64_t refinementSamples = 0;  ///< evaluations at sub-segment midpoints
  std::uint64_t intervals = 0;          ///< active intervals after merging
  double raySetupSeconds = 0;           ///< building the ray grids of the sweeps (first render)
  CameraSpec camera;                    ///< the camera used (RenderSettings::cameraFor)
  bool cameraFramed = false;            ///< it framed the scene (RenderSettings::frameCamera)
  /// Coverage, for saying why an image is empty (emptyImageReason).
  Box3d bounds;                         ///< the scene's bounds the rays were tested against
  std::uint64_t raysInBounds = 0;       ///< rays that entered the scene's bounds
  std::uint64_t coveredRays = 0;        ///< rays that brought alpha > 0
  std::uint64_t opaqueSamples = 0;      ///< lattice samples with O > 0
  double maxOpacity = 0;                ///< the largest O of the lattice samples
  SceneCounters counters;
  /// Mode project: samples counts the ray-ball crossings (kernel line integrals), and this is
  /// the colour map's range of column integrals.
  std::optional<std::pair<double, double>> columnRange;
};

/// @brief Why no ray of the render brought anything (a sentence for a warning), or "" when
/// some did: no ray met the scene's bounds, none reached an object's box or occupied cell,
/// every sample had O = 0, or (iso) the threshold is above the largest O met.
std::string emptyImageReason(const RenderStats& stats, const RenderSpec& render);

/// @brief What render() throws when RenderSettings::cancel was set.
class RenderCancelled : public Error {
 public:
  RenderCancelled() : Error("the render was cancelled") {}
};

/// @brief Renders `scene`. @throws Error for invalid settings, RenderCancelled.
Image render(const Scene& scene, const RenderSettings& settings, RenderStats* stats = nullptr);

/// @brief Every ray's own result of rows [y0, y0 + height) of an image `width` wide: premultiplied
/// RGBA and, from an iso render, the hit's distance (∞: none), float; rays in pixel order, each
/// pixel's strata in order (the partial images that distributed rendering composites).
struct RayImage {
  int width = 0, height = 0, spp = 1, y0 = 0;
  bool hasDepth = false;
  std::vector<float> rgba;   ///< 4 per ray
  std::vector<float> depth;  ///< 1 per ray when hasDepth
  std::size_t rays() const { return static_cast<std::size_t>(width) * height * spp; }
  /// Rows [y, y + n) of the image (within this one's) as their own RayImage.
  RayImage rows(int y, int n) const;
};

/// @brief Renders `scene` as render() does, keeping each ray's result (usually with
/// settings.part). @throws Error for invalid settings.
RayImage renderRays(const Scene& scene, const RenderSettings& settings,
                    RenderStats* stats = nullptr);

/// @brief Joins the partial ray images of the bricks of one k-d partition, listed front to back
/// (KdBricks::frontToBack), all of the same rows: "over" without depth (DVR), the nearest hit
/// with depth (iso). @throws Error for images of different shapes.
RayImage compositeRays(std::span<const RayImage> frontToBack);

/// @brief The image of the rays: each pixel the mean of its strata, its depth the nearest.
Image resolvePixels(const RayImage& rays);

}  // namespace pbvo
