/// @file influence.hpp
/// @brief "Which points influence this sample": the one query every acceleration structure answers.
///
/// An influence query takes a position q in the point set's data coordinates and reports every
/// point i with |q - p_i| < r_i, together with u_i = |q - p_i| / r_i, in ascending index order.
/// The predicate is evaluated as distance2(q, p_i) < r_i * r_i (see math.hpp) by every structure,
/// so all structures report exactly the same set with bit-identical u_i, and field values summed
/// in index order are bit-identical whichever structure found the points.
///
/// Thread safety: an index is immutable after construction and query() is const; any number of
/// threads may query concurrently, each with its own QueryContext.
///
/// Lifetime: an index keeps its PointSet alive (shared_ptr).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "pbvo/math.hpp"
#include "pbvo/point_set.hpp"

namespace pbvo {

/// @brief One influencing point: its index and normalised distance u in [0, 1].
struct Influence {
  std::uint32_t index;
  double u;
  bool operator==(const Influence&) const = default;
};

/// @brief Per-thread scratch and coherence state for influence queries.
///
/// Reuse one context per thread across queries: it keeps the result buffer's capacity and the
/// octree's "last octant" (Chen 2005 section 5.2) between consecutive, usually nearby, queries.
struct QueryContext {
  std::vector<Influence> result;  ///< filled by InfluenceIndex::query
  /// Index-private coherence state (the octree stores its last terminal node and box here).
  struct Cursor {
    const void* owner = nullptr;  ///< the index that wrote the cursor
    std::uint64_t node = 0;
    Box3d box;
  } cursor;
  /// Index-private per-thread objects (accessors, iterators) of the index `scratchOwner`.
  struct Scratch {
    virtual ~Scratch() = default;
  };
  std::unique_ptr<Scratch> scratch;
  const void* scratchOwner = nullptr;
  /// Counters for statistics; structures add to them, callers may reset them.
  std::uint64_t queries = 0;
  std::uint64_t candidates = 0;  ///< points tested against the predicate
  std::uint64_t cacheHits = 0;   ///< queries answered from the cursor without a descent
};

/// @brief Build statistics of an index: the rows of the paper's Table 2 and a few more.
struct IndexStats {
  std::string name;        ///< e.g. "octree" or "brute"
  std::string parameters;  ///< the canonical spec, e.g. "octree:hmax=7,pmax=10,..."
  double buildSeconds = 0;
  std::size_t bytes = 0;          ///< memory of the structure (not of the point set)
  int height = 0;                 ///< deepest terminal node (root = 0)
  std::size_t nodes = 0;          ///< all nodes
  std::size_t terminalNodes = 0;  ///< leaves, empty ones included
  std::size_t nonEmptyTerminalNodes = 0;
  std::size_t minPointsPerLeaf = 0;  ///< over non-empty terminal nodes
  std::size_t maxPointsPerLeaf = 0;
  std::size_t storedIndices = 0;  ///< point indices over all terminal nodes
};

/// @brief The interface of every acceleration structure (see the file comment).
class InfluenceIndex {
 public:
  virtual ~InfluenceIndex() = default;

  /// Replaces ctx.result with the points influencing q, in ascending index order.
  virtual void query(const Vec3d& q, QueryContext& ctx) const = 0;
  virtual IndexStats stats() const = 0;

  const PointSet& points() const { return *points_; }
  const std::shared_ptr<const PointSet>& pointsPtr() const { return points_; }

 protected:
  explicit InfluenceIndex(std::shared_ptr<const PointSet> points);

  /// Appends i to ctx.result if it influences q: the one predicate all structures share.
  void test(const Vec3d& q, std::uint32_t i, QueryContext& ctx) const {
    const double r = radii_[i];
    const double d2 = distance2(q, positions_[i]);
    if (d2 < r * r) ctx.result.push_back(Influence{i, std::sqrt(d2) / r});
  }
  /// Puts ctx.result in ascending index order (for structures that find points out of order).
  static void sortResult(QueryContext& ctx);
  /// The context's scratch for this index, created by `make` on first use in this context.
  template <class T, class Make>
  T& scratch(QueryContext& ctx, const Make& make) const {
    if (ctx.scratchOwner != this) {
      ctx.scratch = make();
      ctx.scratchOwner = this;
    }
    return static_cast<T&>(*ctx.scratch);
  }

  std::shared_ptr<const PointSet> points_;
  const Vec3d* positions_;
  const double* radii_;
};

/// @brief Tests every point: O(n) per query, no memory, the reference for all other structures.
class BruteForceIndex final : public InfluenceIndex {
 public:
  explicit BruteForceIndex(std::shared_ptr<const PointSet> points);
  void query(const Vec3d& q, QueryContext& ctx) const override;
  IndexStats stats() const override;
};

/// @brief Limits of the `auto` rule's choice of the VDB influence grid (see makeIndex).
inline constexpr std::size_t kAutoGridMinPoints = 4096;
inline constexpr std::size_t kAutoGridMaxPoints = 500000;
inline constexpr double kAutoGridMaxRadiusRatio = 16;

/// @brief The structure `auto` stands for with this point set: `vdb-grid` for kAutoGridMinPoints
/// to kAutoGridMaxPoints points whose radii span at most a factor kAutoGridMaxRadiusRatio, else
/// `octree`. The one rule: makeIndex, the scene loader and pbvo-probe all resolve `auto` here.
std::string_view autoIndexName(const PointSet& points);

/// @brief Builds an index from a spec string:
/// - `auto`: `vdb-grid` for kAutoGridMinPoints to kAutoGridMaxPoints points whose radii span at
///   most a factor kAutoGridMaxRadiusRatio, else `octree` (the rule the benchmark suite
///   justifies: the cheaper of the two for a build plus 10^6 queries on its workloads);
/// - `brute`;
/// - `octree[:hmax=7,pmax=10,cache=on,prune=on,memory=4G]` (octree.hpp);
/// - `vdb-grid[:voxel=V,memory=4G]`: a sparse OpenVDB tree whose voxels (edge V, default the
///   mean radius) list the points whose ball touches them — the OpenVDB counterpart of the octree;
/// - `particle-atlas[:mode=levels|iterator,search=0]`: OpenVDB's tools::ParticleAtlas; `levels`
///   searches each level's PointIndexGrid within the level's largest radius, `iterator` uses the
///   atlas iterator (which adds each particle's radius) with query radius search × the largest
///   radius; both then filter exactly;
/// - `point-index-grid[:voxel=V]`: OpenVDB's tools::PointIndexGrid (voxel default: the largest
///   radius), searched within the largest radius, then filtered exactly;
/// - `embree-bvh`: an Embree BVH over the balls' boxes queried with rtcPointQuery;
/// - `kdtree[:ratio=2]`: nanoflann k-d trees, one per class of radii within a factor `ratio`,
///   each searched within its class's largest radius, then filtered exactly.
/// Every structure returns exactly the brute-force result (the shared predicate, ascending
/// indices).
/// @throws Error on an unknown name or parameter, or when construction exceeds a resource limit.
std::unique_ptr<InfluenceIndex> makeIndex(std::shared_ptr<const PointSet> points,
                                          std::string_view spec);

}  // namespace pbvo
