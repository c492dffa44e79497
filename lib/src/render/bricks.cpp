// The k-d partition of distributed rendering: splits by work share, point location, and the
// front-to-back order of the bricks.
#include "pbvo/render/bricks.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "pbvo/core/error.hpp"

namespace pbvo {

namespace {

// The fraction of [c0, c1] inside [lo, hi].
double overlap(double c0, double c1, double lo, double hi) {
  const double w = c1 - c0;
  if (!(w > 0)) return lo <= c0 && c0 <= hi ? 1.0 : 0.0;
  return std::max(0.0, std::min(c1, hi) - std::max(c0, lo)) / w;
}

}  // namespace

WorkGrid::WorkGrid(const Box3d& box, int resolution) : box_(box), res_(resolution) {
  if (box.empty() || !isFinite(box.lo) || !isFinite(box.hi))
    throw Error("work grid: the box must be finite and not empty");
  if (resolution < 1 || resolution > 1024)
    throw Error("work grid: the resolution must be in [1, 1024], got " +
                std::to_string(resolution));
  cells_.assign(static_cast<std::size_t>(res_) * res_ * res_, 0.0);
}

std::array<int, 3> WorkGrid::cellOf(const Vec3d& p) const {
  std::array<int, 3> c{};
  const Vec3d e = box_.extent();
  for (int a = 0; a < 3; ++a) {
    const double f = e[a] > 0 ? (p[a] - box_.lo[a]) / e[a] * res_ : 0.0;
    c[a] = std::clamp(static_cast<int>(std::floor(std::isfinite(f) ? f : 0.0)), 0, res_ - 1);
  }
  return c;
}

void WorkGrid::add(const Vec3d& p, double w) {
  const std::array<int, 3> c = cellOf(p);
  cells_[static_cast<std::size_t>(c[0] + res_ * (c[1] + res_ * c[2]))] += w;
}

void WorkGrid::addBox(const Box3d& b, double w) {
  if (b.empty()) return;
  const std::array<int, 3> c0 = cellOf(b.lo), c1 = cellOf(b.hi);
  const Vec3d e = box_.extent();
  std::array<std::vector<double>, 3> f;
  double sum = 0;
  for (int a = 0; a < 3; ++a)
    for (int i = c0[a]; i <= c1[a]; ++i) {
      const double h = e[a] / res_;
      f[a].push_back(b.hi[a] > b.lo[a]
                         ? overlap(box_.lo[a] + i * h, box_.lo[a] + (i + 1) * h, b.lo[a], b.hi[a])
                         : 1.0 / (c1[a] - c0[a] + 1));
    }
  for (const double x : f[0])
    for (const double y : f[1])
      for (const double z : f[2])
        sum += x * y * z;
  if (!(sum > 0)) return add(b.lo, w);
  for (int k = c0[2]; k <= c1[2]; ++k)
    for (int j = c0[1]; j <= c1[1]; ++j)
      for (int i = c0[0]; i <= c1[0]; ++i)
        cells_[static_cast<std::size_t>(i + res_ * (j + res_ * k))] +=
            w * f[0][i - c0[0]] * f[1][j - c0[1]] * f[2][k - c0[2]] / sum;
}

double WorkGrid::total() const {
  return std::accumulate(cells_.begin(), cells_.end(), 0.0);
}

KdBricks::KdBricks(const Box3d& bounds, int n, const WorkGrid& work) {
  if (!(work.box() == bounds)) throw Error("k-d bricks: the work grid covers other bounds");
  if (n < 1) throw Error("k-d bricks: the brick count must be >= 1, got " + std::to_string(n));
  if (bounds.empty()) throw Error("k-d bricks: the bounds are empty");
  boxes_.resize(static_cast<std::size_t>(n));
  build(bounds, 0, n, work.total() > 0 ? &work : nullptr);
}

KdBricks::KdBricks(const Box3d& bounds, int n) {
  if (n < 1) throw Error("k-d bricks: the brick count must be >= 1, got " + std::to_string(n));
  if (bounds.empty()) throw Error("k-d bricks: the bounds are empty");
  boxes_.resize(static_cast<std::size_t>(n));
  build(bounds, 0, n, nullptr);
}

int KdBricks::build(const Box3d& box, int first, int n, const WorkGrid* work) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  if (n == 1) {
    nodes_[id].left = first;
    boxes_[static_cast<std::size_t>(first)] = box;
    return id;
  }
  const Vec3d e = box.extent();
  const int axis = e.x >= e.y && e.x >= e.z ? 0 : e.y >= e.z ? 1 : 2;
  const int nLeft = n / 2;
  const double share = static_cast<double>(nLeft) / n;
  double split = box.lo[axis] + share * e[axis];
  if (work) {
    // The work of each slab of cells across the axis, within this node's box (uniform within a
    // cell), then the plane where the running sum reaches the left's share.
    const int r = work->resolution();
    const Box3d& g = work->box();
    const Vec3d h = g.extent() * (1.0 / r);
    std::array<std::vector<double>, 3> f;
    for (int a = 0; a < 3; ++a)
      for (int i = 0; i < r; ++i)
        f[a].push_back(overlap(g.lo[a] + i * h[a], g.lo[a] + (i + 1) * h[a], box.lo[a], box.hi[a]));
    std::vector<double> slab(static_cast<std::size_t>(r), 0.0);
    const std::vector<double>& c = work->cells();
    for (int k = 0; k < r; ++k)
      for (int j = 0; j < r; ++j)
        for (int i = 0; i < r; ++i) {
          const double w = c[static_cast<std::size_t>(i + r * (j + r * k))];
          if (w == 0) continue;
          const double v = w * f[0][i] * f[1][j] * f[2][k];
          slab[static_cast<std::size_t>(axis == 0 ? i : axis == 1 ? j : k)] += v;
        }
    const double total = std::accumulate(slab.begin(), slab.end(), 0.0);
    if (total > 0) {
      const double target = share * total;
      double sum = 0;
      for (int i = 0; i < r; ++i) {
        const double s = slab[static_cast<std::size_t>(i)];
        if (sum + s >= target && s > 0) {
          // The slab's work lies in its overlap with the box.
          const double c0 = std::max(g.lo[axis] + i * h[axis], box.lo[axis]);
          const double c1 = std::min(g.lo[axis] + (i + 1) * h[axis], box.hi[axis]);
          split = c0 + (target - sum) / s * (c1 - c0);
          break;
        }
        sum += s;
      }
    }
  }
  // Keep both children of positive width (a plane on a face would leave a brick empty).
  const double margin = 1e-6 * e[axis];
  split = std::clamp(split, box.lo[axis] + margin, box.hi[axis] - margin);
  Box3d left = box, right = box;
  left.hi[axis] = split;
  right.lo[axis] = split;
  const int l = build(left, first, nLeft, work);
  const int rr = build(right, first + nLeft, n - nLeft, work);
  nodes_[id].axis = axis;
  nodes_[id].split = split;
  nodes_[id].left = l;
  nodes_[id].right = rr;
  return id;
}

int KdBricks::brickOf(const Vec3d& p) const {
  int node = 0;
  while (nodes_[node].axis >= 0) {
    const Node& n = nodes_[node];
    node = p[n.axis] < n.split ? n.left : n.right;
  }
  return nodes_[node].left;
}

void KdBricks::overlapping(const Box3d& b, std::vector<int>& out) const {
  if (b.empty()) return;
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (n.axis < 0) {
      out.push_back(n.left);
      continue;
    }
    // The tree is balanced (depth at most 32 for any int count): the stack holds depth + 1.
    if (b.hi[n.axis] >= n.split) stack[top++] = n.right;
    if (b.lo[n.axis] <= n.split) stack[top++] = n.left;
  }
}

template <class NearLeft>
void KdBricks::order(int node, const NearLeft& nearLeft, std::vector<int>& out) const {
  const Node& n = nodes_[node];
  if (n.axis < 0) {
    out.push_back(n.left);
    return;
  }
  const bool left = nearLeft(n);
  order(left ? n.left : n.right, nearLeft, out);
  order(left ? n.right : n.left, nearLeft, out);
}

std::vector<int> KdBricks::frontToBack(const Vec3d& eye) const {
  std::vector<int> out;
  order(
      0, [&](const Node& n) { return eye[n.axis] < n.split; }, out);
  return out;
}

std::vector<int> KdBricks::frontToBackAlong(const Vec3d& direction) const {
  std::vector<int> out;
  order(
      0, [&](const Node& n) { return direction[n.axis] >= 0; }, out);
  return out;
}

}  // namespace pbvo
