/// @file octree.hpp
/// @brief The octree of Chen 2005 section 5.2 for influence queries.
///
/// The root is the point set's data domain. A point is stored in every node whose box its ball of
/// influence intersects (exact sphere-box test, so a point may belong to many terminal nodes).
/// A node becomes terminal when its depth reaches h_max or it holds fewer than p_max points.
/// By default h_max follows the radii (OctreeParams::kAutoDepth, `hmax=auto`, autoOctreeDepth):
/// a fixed h_max = 7 leaves terminal nodes many radii wide on 10^7-point clouds. With hmax=auto the
/// root is the cube on the domain's centre whose edge is the domain's longest, so that nodes are
/// cubes. The paper's tables pass hmax=7 explicitly (the root is then the domain itself).
/// Terminal nodes store 32-bit point indices only, in ascending order. A query descends to the
/// terminal node containing q and tests its points; with the last-octant cache on, it first tries
/// the terminal node of the thread's previous query (the paper's coherence between consecutive
/// samples along a ray).
///
/// Exactness: the sphere-box test uses boxDistance2 and the point test distance2 (math.hpp),
/// whose roundings are monotone in the same operations, so every point that passes the point test
/// for some q in a closed node box passed the node's box test. The root box is the domain rounded
/// outwards by one ulp (with hmax=auto a cube containing it), so no query outside it can be
/// influenced. Queries exactly on node faces
/// are answered from either neighbour, with the same result.
///
/// Extension (on by default, `prune=off` restores the paper's rule exactly): a node whose eight
/// children would each receive all of its points stays terminal, since splitting it would only
/// copy its list eight times. This is what keeps 10^5 coincident points from building h_max
/// levels of identical lists.
///
/// Construction is bounded by OctreeParams::memoryLimit (nodes plus stored indices); exceeding it
/// throws pbvo::Error before the memory is allocated.
///
/// Thread safety and lifetime: as for every InfluenceIndex (influence.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pbvo/index/influence.hpp"

namespace pbvo {

/// @brief Construction parameters of the paper's octree.
struct OctreeParams {
  static constexpr int kAutoDepth = -1;
  int maxDepth = kAutoDepth;   ///< h_max in [0, 20], or kAutoDepth: autoOctreeDepth(points)
  std::size_t maxPoints = 10;  ///< p_max >= 1: nodes with fewer points are terminal
  bool lastLeafCache = true;   ///< start from the previous query's terminal node
  bool prune = true;           ///< keep a node terminal if splitting cannot separate points
  std::size_t memoryLimit = std::size_t{4} << 30;  ///< bytes for nodes + indices (default 4 GiB)

  /// @throws Error naming the parameter and its range.
  void validate() const;
  /// "octree:hmax=7,pmax=10,cache=on,prune=on,memory=4G" (hmax=auto for kAutoDepth)
  std::string spec() const;
};

/// @brief h_max following the radii: the shallowest depth whose nodes are at most 2 r_median wide
/// along the domain's longest axis, and never shallower than the paper's 7 (nor deeper than 20).
///
/// Why 2 r: a terminal node of edge e holds every point within r of it, so a query tests about
/// ((e + 2r) / 2r)^k times its influencers (k = 2 on a surface, 3 in a volume), while each point
/// is stored in about ((e + 2r) / e)^k nodes. At e = 2r both factors are 2^k; halving e further
/// saves under a third of the tests for 2.25^k (surface) to 3.4^k (volume) times the memory.
/// The median (of at most 65536 evenly spaced radii) keeps a few huge balls from setting it.
int autoOctreeDepth(const PointSet& points);

/// @brief The paper's octree (see the file comment).
class Octree final : public InfluenceIndex {
 public:
  /// Builds the tree. @throws Error on invalid parameters or when memoryLimit would be exceeded.
  Octree(std::shared_ptr<const PointSet> points, const OctreeParams& params = {});

  IndexStats stats() const override;
  const OctreeParams& params() const { return params_; }
  /// The root box: the data domain (hmax=auto: the cube on its centre) rounded outwards by one ulp.
  const Box3d& rootBox() const { return root_; }

  /// Calls f(box, depth, indices) for every terminal node, depth first (for tests and tools).
  void forEachLeaf(
      const std::function<void(const Box3d&, int, std::span<const std::uint32_t>)>& f) const;

 private:
  void gather(const Vec3d& q, QueryContext& ctx) const override;

  struct Node {
    std::uint64_t offset = 0;  ///< leaf: (block << 32) | position of its first index in the block
    std::uint32_t count = 0;   ///< leaf: number of indices
    std::uint32_t child = 0;   ///< internal: first of 8 consecutive children; 0 = leaf
  };
  struct Builder;

  const std::uint32_t* leafItems(const Node& n) const {
    return blocks_[n.offset >> 32].data() + (n.offset & 0xffffffffu);
  }

  OctreeParams params_;
  Box3d root_;
  std::vector<Node> nodes_;
  /// Leaf index lists, packed into blocks that are allocated once and never regrown, so that the
  /// memory limit bounds the memory actually allocated (a growing vector would double it).
  std::vector<std::vector<std::uint32_t>> blocks_;
  IndexStats stats_;
};

/// @brief The box of child `octant` (bit 0: x upper, bit 1: y upper, bit 2: z upper) of `box`.
/// Build and query both use this, so their split planes agree bit for bit.
inline Box3d octreeChildBox(const Box3d& box, int octant) {
  Box3d c = box;
  for (int a = 0; a < 3; ++a) {
    const double mid = 0.5 * (box.lo[a] + box.hi[a]);
    if (octant & (1 << a))
      c.lo[a] = mid;
    else
      c.hi[a] = mid;
  }
  return c;
}

}  // namespace pbvo
