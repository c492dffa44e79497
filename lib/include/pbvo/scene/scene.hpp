/// @file scene.hpp
/// @brief CVG volume scene graphs (Chen 2005 section 4): terminal volume objects built from point
/// clouds, volume datasets and procedural fields, combined by CVG operators in a DAG.
///
/// A scene is loaded from a YAML (or JSON) file, see docs/scene-format.md, or built in code
/// (SceneBuilder, scene_builder.hpp, which the file loader uses too):
/// - `objects`: named objects of `type` points, volume, procedural or cvg (a CVG term over ids);
/// - `scene`: the CVG term of the root; `camera`, `render`: how to view it;
/// - `data_path`: folders searched for data files after the scene's own folder (then the
///   PBVO_DATA_PATH environment variable, colon-separated).
/// Only objects reachable from `scene` are loaded; each distinct file is loaded once and each
/// distinct (point set, index) built once however many nodes use it. Errors are collected and
/// thrown together as an ErrorList of "file:line:col: message" lines.
///
/// Evaluation: Scene::evaluate returns (O, R, G, B) at a world position. A node whose box does
/// not contain the position is not evaluated below it and counts as absent; an operator's box and
/// what it does with an absent operand are its row of kCvgOperators (cvg.hpp). Colour is only
/// computed when asked for (kEvalColor), the opacity gradient likewise (kEvalGradient).
///
/// Thread safety: a Scene is immutable after load; evaluate() may run on many threads at once,
/// each with its own SceneContext (makeContext()).
#pragma once

#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <span>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pbvo/core/color.hpp"
#include "pbvo/scene/animation.hpp"
#include "pbvo/scene/cvg.hpp"
#include "pbvo/index/influence.hpp"
#include "pbvo/core/math.hpp"
#include "pbvo/points/point_io.hpp"
#include "pbvo/core/transform.hpp"
#include "pbvo/scene/render_spec.hpp"

namespace pbvo {

/// @brief The job a scene is loaded for, where the caller overrides the scene file: a render's
/// size and step (cvg-render --width, --height, --spp, --step), or a query count (pbvo-probe).
/// `index: auto` weighs each structure's build time against the queries of the job.
struct RenderJob {
  std::optional<int> width, height, spp;
  std::optional<double> step;
  std::optional<double> queries;  ///< queries per point object; else estimated from the render
};

/// @brief Options for Scene::load.
struct SceneOptions {
  std::vector<std::string> dataPaths;  ///< searched after the scene file's own data_path
  std::size_t indexMemoryLimit = std::size_t{4} << 30;
  std::uint64_t maxVoxels = std::uint64_t{1} << 31;
  /// Longest chain of CVG operators and cvg objects from any object to a terminal; deeper scenes
  /// are refused at load (evaluation recurses once per level). At most kMaxNestingLimit.
  std::size_t maxNesting = 256;
  RenderJob job;
  /// When not empty, every data file must lie under one of these folders (symbolic links
  /// resolved): another is refused at its `file` key before anything is read. For scenes from an
  /// untrusted source (cvg-view's PUT /api/scene may name only the first scene's data).
  std::vector<std::string> allowedFolders;
  /// Loads the point files in place of loadPointSet (distributed rendering: each process keeps
  /// the points of its brick, see PointSetFrame). Called once per distinct (file, attributes),
  /// in the scene's order of objects, the same on every process that loads the same scene.
  std::function<std::shared_ptr<const PointSet>(const std::string& file,
                                                const PointLoadOptions& options)>
      pointLoader;
  /// The part of each volume file to keep, in its index coordinates (VolumeLoadOptions::clip;
  /// distributed rendering), or none for all of it.
  std::function<std::optional<Box3d>(const std::string& file)> volumeClip;
  /// The frame of a time series to load: an object whose file names a series (`{frame}` in it, or
  /// a list) loads frame k's file. Scene::loadFrame loads the others.
  int frame = 0;
};

/// @brief The largest accepted SceneOptions::maxNesting (bounds the recursion's stack use).
inline constexpr std::size_t kMaxNestingLimit = 4096;

/// @brief What loading a scene did, for --stats.
struct SceneStats {
  struct File {
    std::string path, kind;            ///< kind: "points" or "volume"
    std::vector<std::string> objects;  ///< object ids using it
    double seconds = 0;
    std::size_t bytes = 0;
    std::size_t elements = 0;  ///< points or active voxels
    std::size_t nonFiniteVoxels = 0;  ///< volumes: NaN and inf voxels made background
    PointMetadata metadata;           ///< points: what the file states (PointSet::metadata)
  };
  struct Index {
    std::string file;
    std::vector<std::string> objects;
    IndexStats stats;
    /// `index: auto`: the queries the rule expected of the job (else 0).
    double autoExpectedQueries = 0;
  };
  std::vector<File> files;               ///< each distinct loaded file once
  std::vector<Index> indexes;            ///< each built index once
  std::vector<std::string> reachable;    ///< object ids reachable from `scene`
  std::vector<std::string> unreachable;  ///< object ids not reachable (not loaded)
  std::vector<std::string> warnings;
  /// The folders searched for relative data files, in order: the scene file's, its data_path
  /// entries, SceneOptions::dataPaths, PBVO_DATA_PATH.
  std::vector<std::string> dataFolders;
  std::size_t terminalInstances = 0;  ///< terminal objects counted once per path from the root
  double parseSeconds = 0, loadSeconds = 0, indexSeconds = 0;
};

/// @brief Evaluation counters of one SceneContext.
struct SceneCounters {
  std::uint64_t samples = 0;              ///< evaluate() calls
  std::uint64_t nodeVisits = 0;           ///< nodes whose box contained the position
  std::uint64_t boxSkips = 0;             ///< nodes skipped because their box did not
  std::uint64_t terminalEvaluations = 0;  ///< field evaluations of terminal objects
  std::uint64_t colorEvaluations = 0;     ///< of which also evaluated colour
  std::uint64_t pointQueries = 0, candidates = 0, influences = 0;
  std::uint64_t sweptQueries = 0;  ///< of the point queries, those a ray sweep answered
  std::uint64_t chords = 0;        ///< balls whose chord along a ray a sweep computed
  /// Kernel weights the sweeps' runs added, also at samples past a ray's early exit (the
  /// samples taken count theirs in `influences` too)
  std::uint64_t runInfluences = 0;
  std::uint64_t runs = 0;      ///< runs of samples a point terminal instance's sweep answered
  std::uint64_t runBalls = 0;  ///< balls those sweeps handed to them (summed over the runs)
  /// Thread time of the sweeps: collecting the balls of runs and placing their samples
  /// (traversal), and adding their kernel weights (scatter), in nanoseconds
  std::uint64_t traversalNanos = 0, scatterNanos = 0;
  std::uint64_t delaunaySamples = 0;  ///< samples of Delaunay fields
  std::uint64_t delaunayCells = 0;    ///< tetrahedra their walks visited
  SceneCounters& operator+=(const SceneCounters& o);
};

/// Flags for Scene::evaluate (combine with |).
enum EvalFlags : unsigned { kEvalOpacity = 0u, kEvalColor = 1u, kEvalGradient = 2u };

class Scene;
class SceneLoad;

/// @brief Per-thread scratch (index query contexts, volume accessors) and counters.
class SceneContext {
 public:
  ~SceneContext();
  SceneCounters counters() const;

  struct Impl;

 private:
  friend class Scene;
  explicit SceneContext(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// @brief A terminal object as reached along one path from the root: its box in its own frame and
/// the affine map from that frame to world coordinates.
struct TerminalInstance {
  std::string object;
  Box3d localBox;
  Affine3 toWorld;
  /// The object's data coordinates (point positions, voxel indices) that localBox maps onto,
  /// per axis linearly.
  Box3d dataBox;
  /// Set for point objects whose opacity is 0 wherever no point influences (opacity(0) = 0),
  /// and for volumes (the cells of a 64³ grid where the opacity transfer function is 0 over the
  /// bounds of the trilinear interpolant, value_ranges.hpp):
  /// emit(t0, t1) for the stretches of the ray o + t d (in the instance's own frame) within
  /// [tmin, tmax] where the object may have O > 0. Outside them it contributes O = 0.
  std::function<void(const Vec3d& o, const Vec3d& d, double tmin, double tmax,
                     const std::function<void(double, double)>& emit)>
      occupied;
  /// Volumes: voxel index -> data coordinates, the file's frame under `frame: file` (whose data
  /// coordinates are the file's world coordinates), else the identity.
  Affine3 indexToData;
};

class PointField;

/// @brief What a column-density projection (render mode `project`) integrates: the scene's one
/// point object, its field, and the affine map from world to the field's data coordinates.
struct ProjectionSource {
  std::string object;
  const PointField* field = nullptr;
  Affine3 worldToData;
};

/// @brief A scene loading in the background (Scene::loadFrameInBackground).
class SceneLoad {
 public:
  SceneLoad();
  ~SceneLoad();  ///< waits for a load under way
  SceneLoad(SceneLoad&&) noexcept;
  SceneLoad& operator=(SceneLoad&&) noexcept;
  bool valid() const;  ///< a load started and not taken yet
  /// @brief The scene, waiting for it at normal priority (the load is then the work that
  /// matters, also against other processes). @throws ErrorList or Error, as Scene::loadFrame.
  std::unique_ptr<Scene> get();

  struct State;

 private:
  friend class Scene;
  std::shared_ptr<State> state_;
};

/// @brief A loaded CVG scene (see the file comment).
class Scene {
 public:
  /// @throws ErrorList (file:line:col lines) or Error.
  static std::unique_ptr<Scene> load(const std::string& path, const SceneOptions& options = {});
  /// A scene file's text; `name` stands for the file in messages, and relative data files are
  /// found from the current folder (and options.dataPaths, PBVO_DATA_PATH).
  /// @throws ErrorList or Error, as load.
  static std::unique_ptr<Scene> fromYaml(const std::string& text,
                                         const std::string& name = "<string>",
                                         const SceneOptions& options = {});
  ~Scene();

  VolumeSample evaluate(const Vec3d& world, unsigned flags, SceneContext& ctx) const;
  std::unique_ptr<SceneContext> makeContext() const;

  /// @brief Starts the ray o + t d, t in [tmin, tmax], for evaluateRun: each point object that
  /// one path from the root reaches gathers the balls the ray passes as its runs of samples
  /// advance, once per ray, instead of one index query per sample (the renderer's ray-coherent
  /// path). Builds the point objects' ray grids on first use (see prepareRays).
  void beginRay(const Vec3d& origin, const Vec3d& direction, double tmin, double tmax,
                SceneContext& ctx) const;
  /// @brief Starts a run of samples o + t[j] d on the ray of ctx's last beginRay, for
  /// evaluateRunSample: each point object adds the kernel weights of the balls crossing the run
  /// to the samples along their chords, in index order, so each sample sums exactly the
  /// influences an index query finds, in its order. Runs advance along the ray (t ascending,
  /// t[0] at least the t[0] of the run before, or within the run before: a bisection there); the
  /// samples a sweep cannot serve (a run further back, coordinates beyond its bound, no ray
  /// begun) query the indexes. @throws Error for more than 256 samples.
  void startRun(std::span<const double> t, unsigned flags, SceneContext& ctx) const;
  /// @brief evaluate(o + t[j] d) for sample j of the run started last, bit for bit (the graph
  /// runs for this sample only, so a ray that ends early evaluates no more of it).
  /// `flags` as given to startRun.
  VolumeSample evaluateRunSample(std::size_t j, unsigned flags, SceneContext& ctx) const;
  /// @brief startRun, then out[j] = evaluateRunSample(j) for every sample.
  /// @throws Error as startRun, or for out.size() != t.size().
  void evaluateRun(std::span<const double> t, unsigned flags, SceneContext& ctx,
                   std::span<VolumeSample> out) const;
  /// @brief evaluateRun of the one sample t.
  VolumeSample evaluateOnRay(double t, unsigned flags, SceneContext& ctx) const;
  /// @brief Builds the ray grids of the point objects that rays sweep (once, in parallel);
  /// returns the seconds it took (0 once built).
  double prepareRays() const;

  /// World bounding box of the root (empty if nothing can be visible).
  Box3d bounds() const;
  /// The smallest feature in world units over reachable terminals: the smallest point radius,
  /// voxel size or, for a random field, its finest lattice cell; the other procedural shapes
  /// count 1/256 of their box and a constant field none. When no terminal has one (constants
  /// only), 1/256 of the bounds' largest extent.
  double smallestFeature() const;
  /// Which object and feature gave smallestFeature(), e.g. "object 'bunny': smallest point
  /// radius" (for the render summary and stats).
  const std::string& smallestFeatureOrigin() const;
  /// Every terminal instance, once per path from the root; with `occupancy` a point object's
  /// instance keeps only the segments through its occupied cells, with `valueRanges` a volume's
  /// only those through cells where its opacity can be > 0.
  std::vector<TerminalInstance> terminalInstances(bool occupancy = true,
                                                  bool valueRanges = true) const;

  /// The field values V of the reachable terminal object `id` (what its transfer functions map)
  /// at the cell centres of an n × n × n lattice over its data box, where it has a field (not
  /// outside a Delaunay support): a histogram of them shows where the values lie (cvg-view).
  /// @throws Error for an unknown, unreachable or non-terminal object, or n outside [1, 256].
  std::vector<double> sampleField(const std::string& id, int n) const;

  /// @brief The point object a projection integrates: the root must be one point object, under
  /// groups and transforms only, whose blend is linear in the point values (Eq. (1) `sum` or
  /// `sph`), so that the line integral of the field is the sum of its balls' line integrals.
  /// @throws Error naming what stands in the way: a CVG operator (they combine opacities O,
  /// not field values, and clamp or select pointwise), a volume, procedural or Delaunay object
  /// (their line integrals would be quadratures, not exact), or a normalised blend (eq2,
  /// sph-normalised: a quotient of sums pointwise).
  ProjectionSource projectionSource() const;

  const CameraSpec& camera() const;
  const RenderSpec& render() const;
  /// The `animation` section (not given: frames 0).
  const AnimationSpec& animation() const;
  const SceneStats& stats() const;
  const std::string& path() const;

  /// @brief Whether a reachable object's file names a time series (`{frame}` in it, or a list).
  bool timeSeries() const;
  /// @brief The frame of the series files loaded (SceneOptions::frame).
  int frame() const;
  /// @brief The same scene, its series files those of `frame`: the scene file (or the builder's
  /// objects) and the options loaded anew, as load does; the files that are no series are read
  /// again too. For movies of a time series, one frame ahead on another thread.
  /// @throws ErrorList or Error, as load (a missing snapshot at the object's `file:`), or Error
  /// when the scene is no time series.
  std::unique_ptr<Scene> loadFrame(int frame) const;
  /// @brief loadFrame on a thread of its own that takes only the cores the caller leaves idle:
  /// the thread scheduled SCHED_IDLE (else at nice 19) and its parallel work in a TBB arena of
  /// low priority, whose tasks the workers take only when no other arena has any. A render
  /// running meanwhile keeps its cores; the load fills their idle moments, and SceneLoad::get
  /// raises it to normal priority while the caller waits for it. This scene must outlive the
  /// SceneLoad.
  SceneLoad loadFrameInBackground(int frame) const;

  struct Impl;

 private:
  friend class SceneBuilder;  // builds every Scene (scene_builder.hpp)
  explicit Scene(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbvo
