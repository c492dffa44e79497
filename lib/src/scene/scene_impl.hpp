// The internals of Scene: data sources, graph nodes and per-thread scratch. Private.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pbvo/coordinates.hpp"
#include "pbvo/cvg.hpp"
#include "pbvo/point_field.hpp"
#include "pbvo/procedural.hpp"
#include "pbvo/scene.hpp"
#include "pbvo/transfer.hpp"
#include "pbvo/volume.hpp"

namespace pbvo {

class OccupancyGrid;

/// Per-thread state a source needs (an index query context, a volume accessor).
struct SourceScratch {
  virtual ~SourceScratch() = default;
};

/// The scalar field of a terminal object, in its data coordinates.
class Source {
 public:
  struct Value {
    double value = 0;
    Vec3d gradient;  ///< with respect to data coordinates
    Rgbd color;      ///< per-point colour, when asked for and available
  };
  virtual ~Source() = default;
  virtual const Box3d& dataBox() const = 0;
  /// Where the normalised cube goes when the object has no bbox.
  virtual Box3d defaultWorldBox() const = 0;
  /// The smallest feature in data units (point radius, one voxel, a lattice cell).
  virtual double smallestFeature() const = 0;
  virtual std::unique_ptr<SourceScratch> makeScratch() const { return nullptr; }
  virtual Value evaluate(const Vec3d& d, bool gradient, bool color,
                         SourceScratch* scratch) const = 0;
  /// Where a point source's balls lie (for skipping empty ray segments), else null.
  virtual const OccupancyGrid* occupancy() const { return nullptr; }
  std::size_t slot = 0;  ///< index of this source's scratch in a SceneContext
};

/// How a terminal object is coloured.
struct ColorSpec {
  enum class Kind { Constant, Transfer, PerPoint };
  Kind kind = Kind::Constant;
  Rgbd constant{1, 1, 1};
  std::optional<ColorTransferFunction> transfer;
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
};

struct SceneContext::Impl {
  std::vector<std::unique_ptr<SourceScratch>> scratch;
  std::vector<const SourceScratch*> pointScratch;  ///< of the point sources, for counters
  SceneCounters counters;
};

struct Scene::Impl {
  std::string path;
  std::vector<std::unique_ptr<Source>> sources;
  std::vector<std::unique_ptr<SceneNode>> nodes;
  const SceneNode* root = nullptr;
  CameraSpec camera;
  RenderSpec render;
  SceneStats stats;
  double smallestFeature = 0;
};

// Sources (scene.cpp).
/// `occupancy`: the grid of the index's point set (built once per point set by the loader).
std::unique_ptr<Source> makePointSource(std::shared_ptr<const InfluenceIndex> index,
                                        const Kernel& kernel, const Blend& blend,
                                        std::shared_ptr<const OccupancyGrid> occupancy);
std::unique_ptr<Source> makeVolumeSource(std::shared_ptr<const VolumeData> volume);
std::unique_ptr<Source> makeProceduralSource(const ProceduralField& field);
/// A point field pre-sampled on a grid (rasterize()): vertex (i, j, k) at origin + (i, j, k)·voxel.
std::unique_ptr<Source> makeRasterSource(std::shared_ptr<const VolumeData> raster,
                                         const Vec3d& origin, double voxel);

}  // namespace pbvo
