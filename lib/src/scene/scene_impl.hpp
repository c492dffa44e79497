// The internals of Scene: data sources, graph nodes and per-thread scratch. Private.
#pragma once

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "field/point_sums.hpp"
#include "index/ray_grid.hpp"
#include "pbvo/core/coordinates.hpp"
#include "pbvo/scene/cvg.hpp"
#include "pbvo/field/delaunay.hpp"
#include "pbvo/field/point_field.hpp"
#include "pbvo/field/procedural.hpp"
#include "pbvo/scene/scene.hpp"
#include "pbvo/scene/scene_builder.hpp"
#include "pbvo/core/transfer.hpp"
#include "pbvo/volume/volume.hpp"

namespace pbvo {

class OccupancyGrid;

/// Per-thread state a source needs (an index query context, a volume accessor).
struct SourceScratch {
  virtual ~SourceScratch() = default;
};

/// One point terminal instance's share of a run of samples along the ray (Scene::startRun): the
/// samples' positions in its data frame, as the graph's evaluation computes them, whether each
/// is on its sweep's ray, the balls crossing the run, and the samples' sums for the flags the
/// run was made with. The balls are scattered over the samples in growing chunks as the graph
/// asks for them (samples [0, scattered) are done), so a ray ending early in a run adds few
/// kernel weights past its end; `tested` counts each sample's ball tests, added to the counters
/// only for the samples the graph takes.
struct PointRun {
  std::vector<double> t;
  std::vector<Vec3d> q;
  std::vector<unsigned char> onRay;
  std::vector<detail::RaySweep::Ball> balls;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> chords;  ///< per ball (chordSamples)
  std::vector<PointSums> sums;
  std::vector<std::uint32_t> tested;
  std::size_t scattered = 0;
  /// pending: made for a new run and not yet prepared (prepared when the graph first reaches the
  /// instance in this run); filled: prepared, with balls.
  bool pending = false, filled = false, gradient = false, color = false;
};

/// A sample of a run: the run of the terminal instance whose ray passes through it, and its index.
struct RaySample {
  PointRun* run;
  std::size_t j;
};

/// Bounds on a source's field per cell of a grid over `box` (data coordinates; resolution³
/// cells, x fastest): every value the field takes in a cell lies in its [first, second].
struct ValueRanges {
  Box3d box;
  int resolution = 0;
  std::vector<std::pair<double, double>> cells;
};

/// The smallest feature of a source, in data units, and what it is ("smallest point radius",
/// "voxel size", ...); size ∞ (what empty) for a field without one.
struct Feature {
  double size = INFINITY;
  std::string what;
};

/// The scalar field of a terminal object, in its data coordinates.
class Source {
 public:
  struct Value {
    double value = 0;
    Vec3d gradient;  ///< with respect to data coordinates
    Rgbd color;      ///< per-point colour, when asked for and available
    bool outside = false;  ///< no field here (outside a Delaunay support): O = 0 whatever the TF
  };
  virtual ~Source() = default;
  virtual const Box3d& dataBox() const = 0;
  /// Where the normalised cube goes when the object has no bbox.
  virtual Box3d defaultWorldBox() const = 0;
  /// The smallest feature in data units (point radius, one voxel, a lattice cell).
  virtual Feature smallestFeature() const = 0;
  virtual std::unique_ptr<SourceScratch> makeScratch() const { return nullptr; }
  /// `ray`: set when d is a sample of a run of a swept ray (only point sources use it); the value
  /// is the same either way.
  virtual Value evaluate(const Vec3d& d, bool gradient, bool color, SourceScratch* scratch,
                         const RaySample* ray) const = 0;
  /// Where a point source's balls lie (for skipping empty ray segments), else null.
  virtual const OccupancyGrid* occupancy() const { return nullptr; }
  /// A volume source's value bounds (computed on first use, thread-safe), else null.
  virtual const ValueRanges* valueRanges() const { return nullptr; }
  /// Volumes: voxel index -> data coordinates when they differ (TerminalInstance::indexToData).
  virtual const Affine3* indexToData() const { return nullptr; }
  /// A point source's balls for ray sweeps, else null.
  virtual const detail::LazyRayGrid* rayGrid() const { return nullptr; }
  /// A point source's kernel field (what a projection integrates), else null.
  virtual const PointField* pointField() const { return nullptr; }
  std::size_t slot = 0;  ///< index of this source's scratch in a SceneContext
};

struct SceneNode {
  /// Terminal: an object with a source; Group: a cvg object (its term, one child, and a
  /// transform); Operator: an operator of a term, evaluated as its row of kCvgOperators says.
  enum class Kind { Terminal, Group, Operator };
  Kind kind = Kind::Group;
  std::string name;  ///< object id, or the operator for anonymous term nodes
  std::vector<const SceneNode*> children;
  const CvgOperatorRule* rule = nullptr;  ///< Operator nodes only
  bool transformed = false;
  Affine3 toParent, fromParent;
  Box3d localBox;   ///< in the node's own frame: a position outside is not evaluated below
  Box3d parentBox;  ///< the same box in the parent's frame (enclosing box of its image)
  // Terminal objects only:
  const Source* source = nullptr;
  BoxMap worldToData;  ///< own frame (world box) -> data coordinates
  std::optional<TransferFunction> opacity;
  ColorSpec color;
  /// Point terminals: their instances' RaySweeps in a SceneContext are sweeps[sweepBegin, +
  /// sweepCount) (Scene::Impl::sweeps has the instances in that order); none for other nodes.
  std::size_t sweepBegin = 0, sweepCount = 0;
};

/// A point terminal instance that rays sweep: the node and the map from world to its own frame
/// along one path from the root.
struct SweptTerminal {
  const SceneNode* node;
  Affine3 worldToLocal;
  /// The fromParent maps of the transformed nodes on the path, root first: the positions of a
  /// run are mapped one by one as evaluateNode maps them (the same bits, not a composed map).
  std::vector<const Affine3*> path;
};

struct SceneContext::Impl {
  std::vector<std::unique_ptr<SourceScratch>> scratch;
  std::vector<const SourceScratch*> pointScratch;  ///< of the point sources, for counters
  std::vector<const SourceScratch*> delaunayScratch;  ///< of the Delaunay sources, likewise
  SceneCounters counters;
  std::vector<detail::RaySweep> sweeps;  ///< per Scene::Impl::sweeps entry
  const std::vector<SweptTerminal>* swept = nullptr;  ///< Scene::Impl::sweeps
  /// The runs of one set of samples, per Scene::Impl::sweeps entry, and their ray parameters.
  struct RunSet {
    std::vector<PointRun> runs;
    std::vector<double> t;
    unsigned flags = 0;
  };
  RunSet lattice;  ///< the run of startRun
  RunSet side;     ///< evaluateOnRay's sample (a bisection's point within the lattice run)
  Vec3d rayOrigin, rayDirection;  ///< of the last beginRay
  static constexpr std::size_t kNoRun = ~std::size_t{0};
  RunSet* runSet = nullptr;  ///< the set whose sample runSample an evaluation takes
  std::size_t runSample = kNoRun;  ///< else kNoRun
};

struct Scene::Impl {
  std::string path;
  std::vector<std::unique_ptr<Source>> sources;
  std::vector<std::unique_ptr<SceneNode>> nodes;
  const SceneNode* root = nullptr;
  CameraSpec camera;
  RenderSpec render;
  AnimationSpec animation;
  SceneStats stats;
  double smallestFeature = 0;
  std::string smallestFeatureOrigin;  ///< Scene::smallestFeatureOrigin
  std::vector<SweptTerminal> sweeps;  ///< set by the Scene constructor
  bool timeSeries = false;
  int frame = 0;
  /// A time series: the builder state it was built from (Scene::loadFrame builds it again).
  std::shared_ptr<const SceneBuilder::Impl> source;
};

// Sources (scene.cpp).
/// `occupancy`: the grid of the index's point set (built once per point set by the loader).
/// `rayGrid`: the point set's balls for ray sweeps (shared like the occupancy grid).
std::unique_ptr<Source> makePointSource(std::shared_ptr<const InfluenceIndex> index,
                                        const Kernel& kernel, const Blend& blend,
                                        std::shared_ptr<const OccupancyGrid> occupancy,
                                        std::shared_ptr<const detail::LazyRayGrid> rayGrid);
/// `frame`: the file's placement (index -> data coordinates), or none: data = index coordinates.
std::unique_ptr<Source> makeVolumeSource(std::shared_ptr<const VolumeData> volume,
                                         const std::optional<Affine3>& frame);
std::unique_ptr<Source> makeDelaunaySource(std::shared_ptr<const DelaunayField> field);
std::unique_ptr<Source> makeProceduralSource(const ProceduralField& field);
/// A point field pre-sampled on a grid (rasterize()): vertex (i, j, k) at origin + (i, j, k)·voxel.
std::unique_ptr<Source> makeRasterSource(std::shared_ptr<const VolumeData> raster,
                                         const Vec3d& origin, double voxel);

}  // namespace pbvo
