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
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pbvo/core/math.hpp"
#include "pbvo/core/registry.hpp"
#include "pbvo/points/point_set.hpp"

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
///
/// query() is the one frame around every structure's search: it clears the result, counts the
/// query, answers non-finite positions (which no ball holds) with nothing, lets the structure
/// gather the candidates that pass test(), and puts the result in ascending index order when the
/// structure declared that it gathers out of order.
class InfluenceIndex {
 public:
  virtual ~InfluenceIndex() = default;

  /// @brief Replaces ctx.result with the points influencing q, in ascending index order.
  void query(const Vec3d& q, QueryContext& ctx) const {
    ctx.result.clear();
    ++ctx.queries;
    if (!isFinite(q)) return;
    gather(q, ctx);
    if (gathered_ != Gathered::inIndexOrder) putInIndexOrder(ctx);
  }
  /// @brief Build statistics (name, parameters, time, memory, shape).
  virtual IndexStats stats() const = 0;

  /// @brief The indexed point set.
  const PointSet& points() const { return *points_; }
  /// @brief The indexed point set, shared.
  const std::shared_ptr<const PointSet>& pointsPtr() const { return points_; }

 protected:
  /// How a structure's gather leaves ctx.result: query() sorts (and removes repeats) only when
  /// needed.
  enum class Gathered { inIndexOrder, outOfOrder, outOfOrderWithRepeats };

  InfluenceIndex(std::shared_ptr<const PointSet> points, Gathered gathered);

  /// Appends i to ctx.result if it influences q: the one predicate all structures share.
  void test(const Vec3d& q, std::uint32_t i, QueryContext& ctx) const {
    testAt(q, i, set_->position(i), ctx);
  }
  /// test() with point i's stored position `p` already decoded.
  void testAt(const Vec3d& q, std::uint32_t i, const Vec3d& p, QueryContext& ctx) const {
    testDistance2(i, distance2(q, p), ctx);
  }
  /// test() with d2 = distance2(q, position(i)) already computed.
  void testDistance2(std::uint32_t i, double d2, QueryContext& ctx) const {
    const double r = set_->radius(i);
    if (d2 < r * r) ctx.result.push_back(Influence{i, std::sqrt(d2) / r});
  }
  /// Counts and tests every point index an iterator yields (OpenVDB's protocol:
  /// `for (; it; ++it) *it`).
  template <class Iterator>
  void testEach(const Vec3d& q, Iterator& it, QueryContext& ctx) const {
    for (; it; ++it) {
      ++ctx.candidates;
      test(q, static_cast<std::uint32_t>(*it), ctx);
    }
  }
  /// Counts and tests `count` point indices stored at `items`.
  void testEach(const Vec3d& q, const std::uint32_t* items, std::uint64_t count,
                QueryContext& ctx) const {
    ctx.candidates += count;
    for (std::uint64_t k = 0; k < count; ++k)
      test(q, items[k], ctx);
  }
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
  const PointSet* set_;  ///< points_.get(), one indirection less in test()

 private:
  /// The structure's search: appends to ctx.result (empty; q finite) every point influencing q,
  /// each through test(), in the order the constructor declared.
  virtual void gather(const Vec3d& q, QueryContext& ctx) const = 0;
  void putInIndexOrder(QueryContext& ctx) const;

  Gathered gathered_;
};

/// @brief Tests every point: O(n) per query, the reference for all other structures. It keeps the
/// stored positions once more in double, by coordinate (24 bytes per point), so that the n tests
/// of a query decode nothing and vectorise.
class BruteForceIndex final : public InfluenceIndex {
 public:
  explicit BruteForceIndex(std::shared_ptr<const PointSet> points);
  IndexStats stats() const override;

 private:
  void gather(const Vec3d& q, QueryContext& ctx) const override;
  std::vector<double> x_, y_, z_;
};

/// @brief One measurement behind `auto`: a structure's index build (wall time per point) and its
/// render cost per sample along camera rays (core time) at one cloud size, on the reference
/// machine (benchmarks/run --full, section "Scaling"; docs/scene-format.md lists the table).
struct AutoCost {
  std::string_view structure;
  double points;           ///< cloud size of the measurement
  double buildNsPerPoint;  ///< index build, wall time over n
  double sampleNs;         ///< render time x threads over the samples evaluated
};
/// @brief The measurements of the `auto` rule, grouped by structure, ascending in points.
std::span<const AutoCost> autoCosts();
/// @brief Threads of the reference machine: a sample's wall time is sampleNs / kAutoCostThreads.
inline constexpr double kAutoCostThreads = 2;
/// @brief The queries `auto` assumes when the job does not say: about one 128² DVR.
inline constexpr double kAutoDefaultQueries = 1e6;
/// @brief `vdb-grid` is left out when the radii span more than this factor (its voxels follow
/// the mean radius, so large balls fill (2 r_max / r_mean)^3 voxels each).
inline constexpr double kAutoGridMaxRadiusRatio = 16;

/// @brief The modelled seconds of building `structure` over n points and answering `queries`
/// queries, on the reference machine: autoCosts() interpolated log-log between sizes, constant per
/// point below the smallest size and above the largest; brute force exactly n tests per sample.
/// nullopt when the structure is not in the table or was not measured up to n (it failed or was
/// not run at a larger size).
std::optional<double> autoCostSeconds(std::string_view structure, double n, double queries);

/// @brief The structure `auto` stands for: the least autoCostSeconds for this point set and
/// job, vdb-grid excluded for radii spread beyond kAutoGridMaxRadiusRatio. The one rule: makeIndex
/// ("auto:queries=N"), the scene loader (queries estimated from its camera, step and the
/// cloud's occupied volume) and pbvo-probe (its query count) all resolve `auto` here.
std::string_view autoIndexName(const PointSet& points,
                               double expectedQueries = kAutoDefaultQueries);

namespace detail {
class RowSpec;
}

/// @brief A parameter of a registered structure's spec (`name:key=value,...`): the core type.
using IndexParameter = Parameter;

/// @brief One row of the index registry: what makeIndex, the tools' help, the docs, the tests
/// and the benchmarks know about a structure.
struct IndexType {
  std::string name;
  std::string synopsis;
  std::vector<Parameter> parameters;
  /// Builds the structure from its parsed spec, of which it reads only the declared parameters;
  /// called by makeIndex (the parser is private).
  std::unique_ptr<InfluenceIndex> (*factory)(std::shared_ptr<const PointSet> points,
                                             detail::RowSpec& spec);

  /// @brief The spec with every parameter at its default, e.g. `kdtree[:ratio=2]`.
  std::string usage() const { return pbvo::usage(name, parameters); }
};

/// @brief The registry: every structure makeIndex builds, `auto` first, then brute force (the
/// reference), then the accelerated structures. Adding one: its .cpp defines its row function
/// (`IndexType xxxIndexType()` in pbvo::detail), and index_registry.cpp declares and lists it.
const Registry<IndexType>& indexTypes();

/// @brief Builds the registered structure a spec `name[:key=value,...]` names (see indexTypes()
/// for the names, parameters and defaults; octree.hpp for the octree). Every structure returns
/// exactly the brute-force result (the shared predicate, ascending indices).
/// @throws Error on an unknown name (listing the registry's names) or parameter, or when
/// construction exceeds a resource limit.
std::unique_ptr<InfluenceIndex> makeIndex(std::shared_ptr<const PointSet> points,
                                          std::string_view spec);

}  // namespace pbvo
