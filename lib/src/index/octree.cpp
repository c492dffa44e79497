#include "pbvo/index/octree.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/build_timer.hpp"
#include "index/index_spec.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo {

int autoOctreeDepth(const PointSet& points) {
  constexpr int kPaperDepth = 7, kDeepest = 20;
  if (points.size() == 0) return kPaperDepth;
  const std::size_t stride = std::max<std::size_t>(1, points.size() / 65536);
  std::vector<double> radii;
  for (std::size_t i = 0; i < points.size(); i += stride)
    radii.push_back(points.radius(i));
  const auto mid = radii.begin() + static_cast<std::ptrdiff_t>(radii.size() / 2);
  std::nth_element(radii.begin(), mid, radii.end());
  const Box3d& d = points.domain();
  const double edge = std::max({d.hi.x - d.lo.x, d.hi.y - d.lo.y, d.hi.z - d.lo.z});
  const double levels = std::ceil(std::log2(edge / (2 * *mid)));
  return static_cast<int>(std::clamp(levels, double{kPaperDepth}, double{kDeepest}));
}

void OctreeParams::validate() const {
  if (maxDepth != kAutoDepth && (maxDepth < 0 || maxDepth > 20))
    throw Error("octree: hmax must be an integer in [0, 20] or auto, got " +
                std::to_string(maxDepth));
  if (maxPoints < 1) throw Error("octree: pmax must be an integer >= 1, got 0");
  if (memoryLimit < 1024) throw Error("octree: memory limit must be at least 1 KiB");
}

std::string OctreeParams::spec() const {
  return "octree:hmax=" + (maxDepth == kAutoDepth ? "auto" : std::to_string(maxDepth)) +
         ",pmax=" + std::to_string(maxPoints) +
         ",cache=" + (lastLeafCache ? "on" : "off") + ",prune=" + (prune ? "on" : "off") +
         ",memory=" + std::to_string(memoryLimit);
}

struct Octree::Builder {
  Octree& tree;
  const PointSet& points;
  int depth = 0;  // h_max, resolved
  // scratch[d][c]: the point list of child c of the node being split at depth d. Siblings are
  // built one after another, so one set of eight lists per depth suffices.
  std::vector<std::array<std::vector<std::uint32_t>, 8>> scratch;

  static constexpr std::size_t kBlockEntries = std::size_t{1} << 20;  // 4 MiB index blocks
  std::size_t allocated = 0;  // bytes of all index blocks and of the node array's capacity
  std::size_t stored = 0;     // indices stored in leaves

  void reserveOrFail(std::size_t extraBytes) {
    if (allocated + extraBytes > tree.params_.memoryLimit)
      throw Error("octree: construction would exceed the memory limit of " +
                  std::to_string(tree.params_.memoryLimit) + " bytes (" +
                  formatDouble(static_cast<double>(tree.params_.memoryLimit) / (1 << 20)) +
                  " MiB) after " + std::to_string(tree.nodes_.size()) + " nodes and " +
                  std::to_string(stored) +
                  " stored indices; raise it (octree:memory=...), lower hmax or raise pmax");
    allocated += extraBytes;
  }

  void makeLeaf(std::size_t node, std::span<const std::uint32_t> items) {
    Node& n = tree.nodes_[node];
    n.count = static_cast<std::uint32_t>(items.size());
    if (items.empty()) return;
    auto& blocks = tree.blocks_;
    if (blocks.empty() || blocks.back().capacity() - blocks.back().size() < items.size()) {
      const std::size_t entries = std::max(kBlockEntries, items.size());
      reserveOrFail(entries * sizeof(std::uint32_t));
      blocks.emplace_back().reserve(entries);
    }
    std::vector<std::uint32_t>& block = blocks.back();
    n.offset = (static_cast<std::uint64_t>(blocks.size() - 1) << 32) | block.size();
    block.insert(block.end(), items.begin(), items.end());
    stored += items.size();
  }

  void addChildren(std::size_t node) {
    auto& nodes = tree.nodes_;
    if (nodes.size() + 8 > std::numeric_limits<std::uint32_t>::max())
      throw Error("octree: more than 2^32 nodes; lower hmax or raise pmax");
    if (nodes.size() + 8 > nodes.capacity()) {
      const std::size_t capacity = 2 * nodes.capacity();
      reserveOrFail((capacity - nodes.capacity()) * sizeof(Node));
      nodes.reserve(capacity);
    }
    nodes[node].child = static_cast<std::uint32_t>(nodes.size());
    nodes.resize(nodes.size() + 8);
  }

  void build(std::size_t node, const Box3d& box, int depth, std::span<const std::uint32_t> items) {
    const OctreeParams& p = tree.params_;
    if (depth >= this->depth || items.size() < p.maxPoints) return makeLeaf(node, items);
    auto& lists = scratch[depth];
    for (auto& list : lists)
      list.clear();
    // boxDistance2 to each child box, factored: per axis the squared clamp distance to the lower
    // and the upper half (the same operations as boxDistance2 on octreeChildBox, so the same
    // bits), then each child sums its three halves in x, y, z order.
    const Box3d lower = octreeChildBox(box, 0), upper = octreeChildBox(box, 7);
    for (const std::uint32_t i : items) {
      const Vec3d q = points.position(i);
      double t[3][2];
      for (int a = 0; a < 3; ++a) {
        const double dl = std::clamp(q[a], lower.lo[a], lower.hi[a]) - q[a];
        const double du = std::clamp(q[a], upper.lo[a], upper.hi[a]) - q[a];
        t[a][0] = dl * dl;
        t[a][1] = du * du;
      }
      const double r2 = points.radius(i) * points.radius(i);
      for (int c = 0; c < 8; ++c)
        if (t[0][c & 1] + t[1][(c >> 1) & 1] + t[2][c >> 2] < r2) lists[c].push_back(i);
    }
    bool separates = false;
    for (const auto& list : lists)
      separates |= list.size() < items.size();
    if (p.prune && !separates) return makeLeaf(node, items);
    addChildren(node);
    const std::uint32_t first = tree.nodes_[node].child;
    for (int c = 0; c < 8; ++c)
      build(first + c, octreeChildBox(box, c), depth + 1, lists[c]);
  }
};

Octree::Octree(std::shared_ptr<const PointSet> points, const OctreeParams& params)
    : InfluenceIndex(std::move(points), Gathered::inIndexOrder), params_(params) {
  params_.validate();
  const int depth =
      params_.maxDepth == OctreeParams::kAutoDepth ? autoOctreeDepth(*points_) : params_.maxDepth;
  const detail::BuildTimer timer;
  const Box3d& d = points_->domain();
  constexpr double inf = std::numeric_limits<double>::infinity();
  // With hmax=auto the root is a cube on the domain's centre: the depth rule then means the same
  // on every axis (the domain's own box halves a thin axis as often as a long one, and a ball
  // spanning a thin axis is copied into every node across it).
  const Vec3d e = d.extent();
  const double half = params_.maxDepth == OctreeParams::kAutoDepth
                          ? 0.5 * std::max({e.x, e.y, e.z})
                          : 0.0;
  for (int a = 0; a < 3; ++a) {
    const double centre = d.lo[a] + 0.5 * e[a];
    root_.lo[a] = std::nextafter(std::min(d.lo[a], centre - half), -inf);
    root_.hi[a] = std::nextafter(std::max(d.hi[a], centre + half), inf);
  }

  Builder builder{*this, *points_, depth, {}};
  builder.scratch.resize(static_cast<std::size_t>(depth) + 1);
  std::vector<std::uint32_t> all(points_->size());
  for (std::size_t i = 0; i < all.size(); ++i)
    all[i] = static_cast<std::uint32_t>(i);
  builder.reserveOrFail(1024 * sizeof(Node));
  nodes_.reserve(1024);
  nodes_.resize(1);
  builder.build(0, root_, 0, all);
  nodes_.shrink_to_fit();
  if (!blocks_.empty()) blocks_.back().shrink_to_fit();

  stats_.name = "octree";
  OctreeParams resolved = params_;  // as other structures do, report the value used
  resolved.maxDepth = depth;
  stats_.parameters = resolved.spec();
  stats_.bytes = nodes_.capacity() * sizeof(Node);
  for (const auto& b : blocks_)
    stats_.bytes += b.capacity() * sizeof(std::uint32_t);
  stats_.nodes = nodes_.size();
  stats_.storedIndices = builder.stored;
  stats_.minPointsPerLeaf = std::numeric_limits<std::size_t>::max();
  forEachLeaf([&](const Box3d&, int depth, std::span<const std::uint32_t> items) {
    ++stats_.terminalNodes;
    stats_.height = std::max(stats_.height, depth);
    if (items.empty()) return;
    ++stats_.nonEmptyTerminalNodes;
    stats_.minPointsPerLeaf = std::min(stats_.minPointsPerLeaf, items.size());
    stats_.maxPointsPerLeaf = std::max(stats_.maxPointsPerLeaf, items.size());
  });
  if (stats_.nonEmptyTerminalNodes == 0) stats_.minPointsPerLeaf = 0;
  stats_.buildSeconds = timer.seconds();
}

void Octree::gather(const Vec3d& q, QueryContext& ctx) const {
  if (!root_.contains(q)) return;  // outside the domain: nothing can influence q
  QueryContext::Cursor& cur = ctx.cursor;
  const bool cached = params_.lastLeafCache && cur.owner == this && cur.box.contains(q);
  if (cached) {
    ++ctx.cacheHits;
  } else {
    std::uint64_t node = 0;
    Box3d box = root_;
    while (nodes_[node].child != 0) {
      int octant = 0;
      for (int a = 0; a < 3; ++a)
        if (q[a] >= 0.5 * (box.lo[a] + box.hi[a])) octant |= 1 << a;
      box = octreeChildBox(box, octant);
      node = nodes_[node].child + static_cast<std::uint64_t>(octant);
    }
    cur.owner = this;
    cur.node = node;
    cur.box = box;
  }
  const Node& leaf = nodes_[cur.node];
  testEach(q, leafItems(leaf), leaf.count, ctx);
}

IndexStats Octree::stats() const {
  return stats_;
}

void Octree::forEachLeaf(
    const std::function<void(const Box3d&, int, std::span<const std::uint32_t>)>& f) const {
  struct Item {
    std::uint64_t node;
    Box3d box;
    int depth;
  };
  std::vector<Item> stack{{0, root_, 0}};
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    const Node& n = nodes_[it.node];
    if (n.child == 0) {
      f(it.box, it.depth,
        std::span<const std::uint32_t>(n.count ? leafItems(n) : nullptr, n.count));
      continue;
    }
    for (int c = 7; c >= 0; --c)
      stack.push_back(
          {n.child + static_cast<std::uint64_t>(c), octreeChildBox(it.box, c), it.depth + 1});
  }
}

namespace detail {

IndexType octreeIndexType() {
  const OctreeParams d;
  return {
      "octree",
      "the octree of Chen 2005 section 5.2 (octree.hpp): a query tests the points of the "
      "terminal node holding it",
      {{"hmax", "auto",
        "h_max, the deepest level; auto: nodes down to 2 r_median wide, at least 7 levels "
        "(autoOctreeDepth in octree.hpp)",
        "an integer in [0, 20], or auto"},
       {"pmax", std::to_string(d.maxPoints), "p_max: nodes with fewer points are terminal",
        "an integer >= 1"},
       {"cache", d.lastLeafCache ? "on" : "off",
        "start from the previous query's terminal node (the last-octant cache)", "on|off"},
       {"prune", d.prune ? "on" : "off",
        "keep a node terminal when splitting cannot separate its points (off: the paper's rule)",
        "on|off"},
       {"memory", std::to_string(d.memoryLimit >> 30) + "G", "bytes for nodes and stored indices",
        "> 0, suffix K, M or G"}},
      [](std::shared_ptr<const PointSet> points, RowSpec& spec) -> std::unique_ptr<InfluenceIndex> {
        OctreeParams p;
        const std::string hmaxText = spec.word("hmax", "auto");
        const double pmax = spec.number("pmax", static_cast<double>(p.maxPoints));
        if (hmaxText != "auto") {
          double hmax = 0;
          if (!parseDouble(hmaxText, hmax) || hmax != std::floor(hmax) || hmax < 0 || hmax > 20)
            throw Error("index '" + spec.text() + "': hmax must be an integer in [0, 20] or auto");
          p.maxDepth = static_cast<int>(hmax);
        }
        if (pmax != std::floor(pmax) || pmax < 1 || pmax > 4e9)
          throw Error("index '" + spec.text() + "': pmax must be an integer >= 1");
        p.maxPoints = static_cast<std::size_t>(pmax);
        p.lastLeafCache = spec.flag("cache", p.lastLeafCache);
        p.prune = spec.flag("prune", p.prune);
        p.memoryLimit =
            static_cast<std::size_t>(spec.bytes("memory", static_cast<double>(p.memoryLimit)));
        spec.finish();
        return std::make_unique<Octree>(std::move(points), p);
      }};
}

}  // namespace detail

}  // namespace pbvo
