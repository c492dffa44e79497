// The VDB influence grid: a sparse OpenVDB tree whose voxels list the points whose ball touches
// them, the OpenVDB counterpart of the octree.
//
// Built as a counting sort of the (voxel, point) pairs of every ball-voxel overlap, so that a pair
// is never stored but as its final 4-byte entry of one flat array (sorting 16-byte pairs, from
// thread-local vectors copied into one, cost ~800 bytes and ~5 us per point for ~20 pairs each).
// The points are visited in the order of the leaf holding their centre (spatialOrder), then:
//   1. the leaves that the balls' boxes reach are created (thread-local leaf masks, united);
//   2. each ball adds one to the count of every voxel it touches (atomic, in the shared leaves);
//   3. the touched voxels are numbered and their lists laid out in one array (prefix sums);
//   4. each ball writes its index into the list of every voxel it touches (atomic cursors);
//   5. each list is sorted, since threads write in no particular order and a query gathers in
//      index order.
// Passes 2 and 4 visit the same voxels through the same test (forEachVoxelTouched), so the counts
// and the writes agree exactly.
#include <openvdb/openvdb.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>

#include "core/build_timer.hpp"
#include "index/index_spec.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "core/openvdb.hpp"

namespace pbvo::detail {

namespace {

constexpr std::size_t kDefaultMemoryLimit = std::size_t{4} << 30;

// A voxel's value is, during the build, the number of balls touching it, then its ordinal (its
// list's position in offsets_). 32 bits hold both: a ball touches a voxel once, a PointSet has
// fewer than 2^32 points, and more than 2^32 voxels are refused.
using Tree = openvdb::UInt32Tree;
using Leaf = Tree::LeafNodeType;
// Memory of one leaf: the node and its dense value buffer (allocated whatever its occupancy).
constexpr std::size_t kLeafBytes = sizeof(Leaf) + Leaf::SIZE * sizeof(Tree::ValueType);

class VdbGridIndex final : public InfluenceIndex {
 public:
  VdbGridIndex(std::shared_ptr<const PointSet> points, double voxel, std::size_t memoryLimit)
      : InfluenceIndex(std::move(points), Gathered::inIndexOrder), h_(voxel), limit_(memoryLimit) {
    initializeOpenVdb();
    const BuildTimer timer;
    std::uint64_t pairs;
    {
      const std::vector<std::uint32_t> order = spatialOrder();
      touchLeaves(order);
      pairs = countPairs(order);
      numberVoxels(pairs);
      fillLists(order, pairs);
    }
    stats_.name = "vdb-grid";
    stats_.parameters = "vdb-grid:voxel=" + formatDouble(h_);
    stats_.bytes = structureBytes(offsets_.size() - 1, pairs);
    stats_.nodes = offsets_.size() - 1;
    stats_.terminalNodes = stats_.nonEmptyTerminalNodes = offsets_.size() - 1;
    stats_.storedIndices = pairs;
    stats_.minPointsPerLeaf = pairs;
    for (std::size_t c = 0; c + 1 < offsets_.size(); ++c) {
      const std::size_t n = offsets_[c + 1] - offsets_[c];
      stats_.minPointsPerLeaf = std::min(stats_.minPointsPerLeaf, n);
      stats_.maxPointsPerLeaf = std::max(stats_.maxPointsPerLeaf, n);
    }
    stats_.buildSeconds = timer.seconds();
  }

  IndexStats stats() const override { return stats_; }

 private:
  void gather(const Vec3d& q, QueryContext& ctx) const override {
    struct Acc final : QueryContext::Scratch {
      explicit Acc(const Tree& t) : acc(t) {}
      openvdb::tree::ValueAccessor<const Tree> acc;
    };
    auto& acc = scratch<Acc>(ctx, [&] { return std::make_unique<Acc>(tree_); }).acc;
    int c[3];
    for (int a = 0; a < 3; ++a) {
      const double f = std::floor(q[a] / h_);
      if (!(std::fabs(f) < 2e9)) return;  // far outside every ball
      c[a] = static_cast<int>(f);
      // The voxel's box, computed as at build time, must contain q (rounding of q / h).
      if (q[a] < c[a] * h_) --c[a];
      if (q[a] > (c[a] + 1) * h_) ++c[a];
    }
    Tree::ValueType id;
    if (!acc.probeValue(openvdb::Coord(c[0], c[1], c[2]), id)) return;
    const std::uint64_t b = offsets_[id], e = offsets_[id + 1];
    testEach(q, indices_.get() + b, e - b, ctx);
  }

  // Calls f(ijk) for every voxel that point i's ball touches: the one ball-voxel test of the
  // build, shared by the counting and the filling pass.
  template <class F>
  void forEachVoxelTouched(std::size_t i, F&& f) const {
    const Vec3d p = set_->position(i);
    const double rad = set_->radius(i);
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = cell(p[a] - rad);
      hi[a] = cell(p[a] + rad);
    }
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x)
          if (boxDistance2(p, voxelBox(x, y, z)) < rad * rad) f(openvdb::Coord(x, y, z));
  }

  // The points by the leaf holding their centre, (x, y, z) order: consecutive points then touch
  // the same few leaves and voxel lists, so the passes' look-ups and list writes stay in cache
  // (in a random input order nearly every write to the lists was a cache miss).
  std::vector<std::uint32_t> spatialOrder() const {
    struct Item {
      openvdb::Coord leaf;
      std::uint32_t point;
    };
    const std::size_t n = points_->size();
    std::vector<Item> items(n);
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
          for (std::size_t i = r.begin(); i != r.end(); ++i) {
            const Vec3d p = set_->position(i);
            items[i] = {openvdb::Coord(cell(p.x), cell(p.y), cell(p.z)) >> Leaf::LOG2DIM,
                        static_cast<std::uint32_t>(i)};
          }
        });
    tbb::parallel_sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
      return a.leaf < b.leaf || (a.leaf == b.leaf && a.point < b.point);
    });
    std::vector<std::uint32_t> order(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t k = r.begin(); k != r.end(); ++k)
                          order[k] = items[k].point;
                      });
    return order;
  }

  // Pass 1: creates every leaf that a ball's box reaches, so that pass 2 can count into a tree
  // whose shape no longer changes. Each thread marks leaves in its own mask, one bit per leaf
  // (coordinates >> LOG2DIM), tiny next to the leaves themselves.
  void touchLeaves(const std::vector<std::uint32_t>& order) {
    tbb::enumerable_thread_specific<openvdb::MaskTree> marks;
    tbb::enumerable_thread_specific<std::size_t> marked(0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points_->size(), 1024),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        openvdb::tree::ValueAccessor<openvdb::MaskTree> acc(marks.local());
                        std::size_t& count = marked.local();
                        for (std::size_t k = r.begin(); k != r.end(); ++k) {
                          const std::size_t i = order[k];
                          int lo[3], hi[3];
                          double box = 1;
                          for (int a = 0; a < 3; ++a) {
                            lo[a] = cell(set_->position(i)[a] - set_->radius(i)) >> Leaf::LOG2DIM;
                            hi[a] = cell(set_->position(i)[a] + set_->radius(i)) >> Leaf::LOG2DIM;
                            box *= hi[a] - lo[a] + 1.0;
                          }
                          // One huge ball over tiny voxels: refused before its loop starts.
                          if (box * kLeafBytes > static_cast<double>(limit_)) refuse();
                          for (int z = lo[2]; z <= hi[2]; ++z)
                            for (int y = lo[1]; y <= hi[1]; ++y)
                              for (int x = lo[0]; x <= hi[0]; ++x)
                                if (const openvdb::Coord c(x, y, z); !acc.isValueOn(c)) {
                                  acc.setValueOn(c);
                                  ++count;
                                }
                          // A thread's leaves are a subset of all: over the limit alone, all are.
                          if (count * kLeafBytes > limit_) refuse();
                        }
                      });
    openvdb::MaskTree all;
    for (openvdb::MaskTree& m : marks)
      all.topologyUnion(m);
    if (all.activeVoxelCount() * kLeafBytes > limit_) refuse();
    for (auto leaf = all.cbeginLeaf(); leaf; ++leaf)
      for (auto on = leaf->cbeginValueOn(); on; ++on)
        tree_.touchLeaf(on.getCoord() << Leaf::LOG2DIM);
  }

  // Pass 2: the number of balls touching each voxel, counted into the leaves' value buffers
  // (atomic: threads share the leaves); the counted voxels are made active and leaves left
  // without any are pruned. Returns the number of (voxel, point) pairs.
  std::uint64_t countPairs(const std::vector<std::uint32_t>& order) {
    std::atomic<std::uint64_t> total{0};
    const std::uint64_t maxPairs = limit_ / sizeof(std::uint32_t);
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, points_->size(), 1024),
        [&](const tbb::blocked_range<std::size_t>& r) {
          openvdb::tree::ValueAccessor<Tree> acc(tree_);
          std::uint64_t added = 0;
          for (std::size_t k = r.begin(); k != r.end(); ++k)
            forEachVoxelTouched(order[k], [&](const openvdb::Coord& c) {
              Leaf* leaf = acc.probeLeaf(c);  // created by touchLeaves
              std::atomic_ref<Tree::ValueType>(leaf->buffer().data()[Leaf::coordToOffset(c)])
                  .fetch_add(1, std::memory_order_relaxed);
              ++added;
            });
          // Bounds the work of many overlapping balls (the lists alone too big).
          if ((total += added) > maxPairs) refuse();
        });
    forEachLeaf(openvdb::tree::LeafManager<Tree>(tree_), [](Leaf& leaf, std::size_t) {
      for (openvdb::Index n = 0; n < Leaf::SIZE; ++n)
        leaf.setActiveState(n, leaf.getValue(n) != 0);
    });
    openvdb::tools::pruneInactive(tree_);
    return total;
  }

  // Numbers the active voxels in the tree's leaf order and lays out their lists: offsets_[v] is
  // where voxel v's list starts in indices_, offsets_[voxels] = pairs. The counts in the tree
  // become the ordinals. 64-bit offsets: the lists of a large cloud may exceed 2^32 entries.
  void numberVoxels(std::uint64_t pairs) {
    openvdb::tree::LeafManager<Tree> leaves(tree_);
    const std::size_t n = leaves.leafCount();
    std::vector<std::uint64_t> leafVoxels(n + 1, 0), leafPairs(n + 1, 0);
    forEachLeaf(leaves, [&](const Leaf& leaf, std::size_t k) {
      leafVoxels[k] = leaf.onVoxelCount();
      for (auto on = leaf.cbeginValueOn(); on; ++on)
        leafPairs[k] += *on;
    });
    std::exclusive_scan(leafVoxels.begin(), leafVoxels.end(), leafVoxels.begin(), std::uint64_t{0});
    std::exclusive_scan(leafPairs.begin(), leafPairs.end(), leafPairs.begin(), std::uint64_t{0});
    const std::uint64_t voxels = leafVoxels[n];
    if (voxels > std::numeric_limits<Tree::ValueType>::max())
      throw Error("vdb-grid: more than 2^32 occupied voxels; use a larger voxel");
    if (structureBytes(voxels, pairs) > limit_) refuse();
    offsets_.resize(voxels + 1);
    offsets_[voxels] = pairs;
    forEachLeaf(leaves, [&](Leaf& leaf, std::size_t k) {
      std::uint64_t v = leafVoxels[k], start = leafPairs[k];
      for (auto on = leaf.beginValueOn(); on; ++on, ++v) {
        offsets_[v] = start;
        start += *on;
        on.setValue(static_cast<Tree::ValueType>(v));
      }
    });
  }

  // Passes 4 and 5: every ball's index into the lists of the voxels it touches, then each list
  // in ascending index order.
  void fillLists(const std::vector<std::uint32_t>& order, std::uint64_t pairs) {
    // Every entry is written below: no zero-filling pass over the largest array.
    indices_ = std::make_unique_for_overwrite<std::uint32_t[]>(pairs);
    // offsets_[v] serves as voxel v's write cursor: afterwards it holds the list's end, which is
    // the next list's start, so shifting by one restores the starts.
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, points_->size(), 1024),
        [&](const tbb::blocked_range<std::size_t>& r) {
          openvdb::tree::ValueAccessor<const Tree> acc(tree_);
          // A ball's slots first, then its writes: a locked add waits for the stores before it,
          // so interleaved, each list write's cache miss stalled the next cursor; batched, the
          // misses overlap.
          std::vector<std::uint64_t> slots;
          for (std::size_t k = r.begin(); k != r.end(); ++k) {
            slots.clear();
            forEachVoxelTouched(order[k], [&](const openvdb::Coord& c) {
              slots.push_back(std::atomic_ref<std::uint64_t>(offsets_[acc.getValue(c)])
                                  .fetch_add(1, std::memory_order_relaxed));
            });
            for (const std::uint64_t slot : slots)
              indices_[slot] = order[k];
          }
        });
    std::copy_backward(offsets_.begin(), offsets_.end() - 2, offsets_.end() - 1);
    offsets_[0] = 0;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, offsets_.size() - 1, 4096),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t v = r.begin(); v != r.end(); ++v)
                          std::sort(indices_.get() + offsets_[v], indices_.get() + offsets_[v + 1]);
                      });
  }

  // f(leaf, k) for every leaf k of `leaves`, in parallel.
  template <class F>
  static void forEachLeaf(const openvdb::tree::LeafManager<Tree>& leaves, F&& f) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.leafCount(), 16),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t k = r.begin(); k != r.end(); ++k)
                          f(leaves.leaf(k), k);
                      });
  }
  std::size_t structureBytes(std::uint64_t voxels, std::uint64_t pairs) const {
    return tree_.memUsage() + (voxels + 1) * sizeof(std::uint64_t) + pairs * sizeof(std::uint32_t);
  }
  [[noreturn]] void refuse() const {
    throw Error("vdb-grid: construction would exceed the memory limit of " +
                std::to_string(limit_) +
                " bytes; raise it (vdb-grid:memory=...) or use a larger voxel");
  }
  int cell(double x) const {
    const double f = std::floor(x / h_);
    if (!(std::fabs(f) < 2e9))
      throw Error("vdb-grid: coordinates too far from the origin for voxel " + formatDouble(h_));
    return static_cast<int>(f);
  }
  Box3d voxelBox(int x, int y, int z) const {
    return Box3d{{x * h_, y * h_, z * h_}, {(x + 1) * h_, (y + 1) * h_, (z + 1) * h_}};
  }

  double h_;
  std::size_t limit_;
  Tree tree_;
  std::vector<std::uint64_t> offsets_;
  std::unique_ptr<std::uint32_t[]> indices_;
  IndexStats stats_;
};

}  // namespace

IndexType vdbGridIndexType() {
  return {
      "vdb-grid",
      "a sparse OpenVDB tree whose voxels list the points whose ball touches them (the "
      "OpenVDB counterpart of the octree); a query tests the list of its voxel",
      {{"voxel", "r_mean", "voxel edge in data units; default r_mean, the mean radius", "> 0"},
       {"memory", std::to_string(kDefaultMemoryLimit >> 30) + "G",
        "bytes for the structure: the tree and its voxels' point lists, 4 bytes per (voxel, "
        "point) pair",
        "> 0, suffix K, M or G"}},
      [](std::shared_ptr<const PointSet> points, RowSpec& spec) -> std::unique_ptr<InfluenceIndex> {
        double sum = 0;
        for (std::size_t i = 0; i < points->size(); ++i)
          sum += points->radius(i);
        const double mean = sum / static_cast<double>(points->size());
        const double voxel = spec.positiveNumber("voxel", mean);
        const auto memory = static_cast<std::size_t>(
            spec.bytes("memory", static_cast<double>(kDefaultMemoryLimit)));
        spec.finish();
        return std::make_unique<VdbGridIndex>(std::move(points), voxel, memory);
      }};
}

}  // namespace pbvo::detail
