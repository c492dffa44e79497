// DelaunayField (delaunay.hpp): CGAL's parallel 3D Delaunay triangulation of the stored points,
// a visibility walk from the previous sample's cell, barycentric values, the support rule.
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Delaunay_triangulation_cell_base_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <vector>

#include "core/build_timer.hpp"
#include "pbvo/field/delaunay.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<std::uint32_t, K>;
using Cb = CGAL::Delaunay_triangulation_cell_base_3<K>;
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb, CGAL::Parallel_tag>;
using Triangulation = CGAL::Delaunay_triangulation_3<K, Tds>;
using Point = K::Point_3;
using Cell = Triangulation::Cell_handle;

// Cells per point of a 3D Delaunay triangulation: 6.77 for uniform random points (Dwyer); the
// estimate before building takes 8, for the surface samples and lattices of real clouds.
constexpr double kCellsPerPoint = 8;
// Start cells per axis of the grid a Walk's first sample starts from.
constexpr int kStartGrid = 32;

Point toPoint(const Vec3d& p) {
  return {p.x, p.y, p.z};
}
Vec3d toVec(const Point& p) {
  return {p.x(), p.y(), p.z()};
}

}  // namespace

struct DelaunayField::Impl {
  std::shared_ptr<const PointSet> points;
  DelaunayOptions options;
  std::unique_ptr<Triangulation::Lock_data_structure> lock;
  Triangulation t;
  std::vector<float> spacing;  ///< nearest-neighbour distance per stored point (merged: unused)
  std::vector<Cell> start;     ///< kStartGrid³ cells to start from, x fastest
  Box3d box;
  DelaunayStats stats;
  mutable std::atomic<std::uint64_t> batchSamples{0}, batchCells{0};

  Impl(std::shared_ptr<const PointSet> p, const DelaunayOptions& o, const Box3d& b)
      : points(std::move(p)),
        options(o),
        lock(std::make_unique<Triangulation::Lock_data_structure>(
            CGAL::Bbox_3(b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z), 50)),
        t(lock.get()),
        box(b) {}

  // The longest edge of finite cell c against the support's bound.
  bool inSupport(Cell c) const {
    double longest = 0, local = 0;
    for (int i = 0; i < 4; ++i) {
      const Point& a = c->vertex(i)->point();
      local = std::max(local, static_cast<double>(spacing[c->vertex(i)->info()]));
      for (int j = i + 1; j < 4; ++j)
        longest = std::max(longest, CGAL::squared_distance(a, c->vertex(j)->point()));
    }
    const double bound = options.maxEdge ? *options.maxEdge : options.spacingFactor * local;
    return longest <= bound * bound;
  }

  std::size_t startIndex(const Vec3d& q) const {
    const Vec3d e = box.extent();
    std::size_t s = 0, scale = 1;
    for (int a = 0; a < 3; ++a) {
      const double f = e[a] > 0 ? (q[a] - box.lo[a]) / e[a] : 0;
      const int k = std::clamp(static_cast<int>(f * kStartGrid), 0, kStartGrid - 1);
      s += static_cast<std::size_t>(k) * scale;
      scale *= kStartGrid;
    }
    return s;
  }

  // The finite cell containing q (on its boundary included), or null outside the convex hull:
  // a visibility walk from `from`, crossing a facet whenever q lies strictly beyond it. CGAL's
  // locate(q, hint) walks the same way but reports neither the cells it visits nor, outside the
  // hull, a finite cell to start the next sample from. On a
  // Delaunay triangulation this walk cannot cycle. Counts the cells it visits.
  // `last`: the last finite cell visited (on the hull when q is outside), where the next sample's
  // walk starts.
  Cell locate(const Point& q, Cell from, std::uint64_t& visited, Cell& last) const {
    // A start cell on the hull may be an infinite one: its finite neighbour is as good.
    Cell c = t.is_infinite(from) ? from->neighbor(from->index(t.infinite_vertex())) : from;
    int previous = -1;  // the facet we came through: q is not beyond it
    for (;;) {
      ++visited;
      if (t.is_infinite(c)) return Cell();
      last = c;
      int next = -1;
      for (int k = 0; k < 4 && next < 0; ++k) {
        // Start at a different facet each step (Devillers' stochastic walk keeps the walk short
        // on degenerate configurations).
        const int i = (k + static_cast<int>(visited)) & 3;
        if (i == previous) continue;
        std::array<const Point*, 4> p;
        for (int j = 0; j < 4; ++j)
          p[j] = &c->vertex(j)->point();
        p[i] = &q;
        if (CGAL::orientation(*p[0], *p[1], *p[2], *p[3]) == CGAL::NEGATIVE) next = i;
      }
      if (next < 0) return c;
      const Cell n = c->neighbor(next);
      previous = n->index(c);
      c = n;
    }
  }
};

DelaunayField::DelaunayField(std::shared_ptr<const PointSet> points,
                             const DelaunayOptions& options) {
  if (!points) throw Error("delaunay: no points given");
  if (options.maxEdge && !(std::isfinite(*options.maxEdge) && *options.maxEdge > 0))
    throw Error("delaunay: max_edge must be finite and > 0, got " + formatDouble(*options.maxEdge));
  if (!(std::isfinite(options.spacingFactor) && options.spacingFactor > 0))
    throw Error("delaunay: the spacing factor must be finite and > 0, got " +
                formatDouble(options.spacingFactor));
  const detail::BuildTimer timer;
  const PointSet& ps = *points;
  const std::size_t n = ps.size();
  const double estimate =
      static_cast<double>(n) *
      (sizeof(Tds::Vertex) + kCellsPerPoint * sizeof(Tds::Cell) + sizeof(float) + 16);
  if (estimate > static_cast<double>(options.memoryLimit))
    throw Error("delaunay: about " + std::to_string(static_cast<std::size_t>(estimate)) +
                " bytes for " + std::to_string(n) + " points would exceed the memory limit of " +
                std::to_string(options.memoryLimit) + " bytes");
  // Distinct positions, each the first in input order (CGAL keeps one vertex per position but
  // would leave the info of whichever duplicate it inserted last, which in parallel varies).
  std::vector<std::uint32_t> order(n);
  for (std::uint32_t i = 0; i < n; ++i)
    order[i] = i;
  std::vector<Vec3d> pos(n);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) { pos[i] = ps.position(i); });
  const auto key = [&](std::uint32_t i) {
    return std::tuple(pos[i].x, pos[i].y, pos[i].z, ps.inputIndex(i));
  };
  tbb::parallel_sort(order.begin(), order.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return key(a) < key(b); });
  std::vector<std::pair<Point, std::uint32_t>> distinct;
  distinct.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = order[k];
    if (k > 0 && pos[i] == pos[order[k - 1]]) continue;
    distinct.emplace_back(toPoint(pos[i]), i);
  }
  std::vector<std::uint32_t>().swap(order);
  if (distinct.size() < 4)
    throw Error("delaunay: " + std::to_string(distinct.size()) +
                " distinct point position(s); a tetrahedralisation needs at least 4");

  impl_ = std::make_unique<Impl>(points, options, ps.domain());
  Impl& m = *impl_;
  m.t.insert(distinct.begin(), distinct.end());
  if (m.t.dimension() < 3)
    throw Error("delaunay: all " + std::to_string(distinct.size()) + " points are " +
                (m.t.dimension() == 2 ? "coplanar" : "collinear") + ": no tetrahedra");
  m.stats.points = distinct.size();
  m.stats.mergedDuplicates = n - distinct.size();
  std::vector<std::pair<Point, std::uint32_t>>().swap(distinct);

  // Local spacing: the shortest finite edge at each vertex, from the cells' six edges each
  // (CGAL's edge iterator circulates around every edge, several times slower).
  m.spacing.assign(n, std::numeric_limits<float>::infinity());
  for (auto c = m.t.finite_cells_begin(); c != m.t.finite_cells_end(); ++c)
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        const auto a = c->vertex(i), b = c->vertex(j);
        const auto d2 = static_cast<float>(CGAL::squared_distance(a->point(), b->point()));
        float& sa = m.spacing[a->info()];
        float& sb = m.spacing[b->info()];
        sa = std::min(sa, d2);
        sb = std::min(sb, d2);
      }
  for (float& s : m.spacing)
    s = std::sqrt(s);
  std::vector<float> finite;
  finite.reserve(m.spacing.size());
  for (const float s : m.spacing)
    if (std::isfinite(s)) finite.push_back(s);  // merged duplicates keep infinity
  std::nth_element(finite.begin(), finite.begin() + finite.size() / 2, finite.end());
  m.stats.medianSpacing = finite.empty() ? 0.0 : finite[finite.size() / 2];
  for (auto c = m.t.finite_cells_begin(); c != m.t.finite_cells_end(); ++c) {
    ++m.stats.tetrahedra;
    m.stats.supportTetrahedra += m.inSupport(c);
  }
  // Start cells: for each grid cell, the cell of a vertex in it (else of the nearest earlier).
  m.start.assign(static_cast<std::size_t>(kStartGrid) * kStartGrid * kStartGrid, Cell());
  for (auto v = m.t.finite_vertices_begin(); v != m.t.finite_vertices_end(); ++v) {
    Cell& s = m.start[m.startIndex(toVec(v->point()))];
    if (s == Cell()) s = v->cell();
  }
  Cell last = m.t.infinite_vertex()->cell()->neighbor(
      m.t.infinite_vertex()->cell()->index(m.t.infinite_vertex()));
  for (Cell& s : m.start)
    s = s == Cell() ? last : (last = s);
  m.stats.bytes = m.t.number_of_vertices() * sizeof(Tds::Vertex) +
                  m.t.number_of_cells() * sizeof(Tds::Cell) + m.spacing.size() * sizeof(float) +
                  m.start.size() * sizeof(Cell);
  m.stats.buildSeconds = timer.seconds();
}

DelaunayField::~DelaunayField() = default;

namespace {

// The finite cell of q from the walk's last cell (or the start grid), or null outside the hull.
Cell walkTo(const DelaunayField::Impl& m, const Vec3d& q, DelaunayField::Walk& walk) {
  ++walk.samples;
  Cell from = walk.cell ? Cell(static_cast<Tds::Cell*>(const_cast<void*>(walk.cell)))
                        : m.start[m.startIndex(q)];
  Cell last;
  const Cell c = m.locate(toPoint(q), from, walk.cellsVisited, last);
  walk.cell = &*last;  // outside the hull: the hull cell the walk left by
  return c;
}

}  // namespace

std::optional<std::array<std::uint32_t, 4>> DelaunayField::tetrahedron(const Vec3d& q,
                                                                       Walk& walk) const {
  const Cell c = walkTo(*impl_, q, walk);
  if (c == Cell()) return std::nullopt;
  return std::array<std::uint32_t, 4>{c->vertex(0)->info(), c->vertex(1)->info(),
                                      c->vertex(2)->info(), c->vertex(3)->info()};
}

DelaunayField::Sample DelaunayField::sample(const Vec3d& q, Walk& walk, bool color) const {
  const Impl& m = *impl_;
  const Cell c = walkTo(m, q, walk);
  Sample s;
  if (c == Cell() || !m.inSupport(c)) return s;
  // V = v0 + g·(q − p0), g solving (p_i − p0)·g = v_i − v0 (Cramer's rule), with the vertices in
  // the order of their stored indices: CGAL orders a cell's vertices as its (parallel) build
  // went, and the rounding of this solve must not depend on that.
  std::array<std::uint32_t, 4> id{c->vertex(0)->info(), c->vertex(1)->info(), c->vertex(2)->info(),
                                  c->vertex(3)->info()};
  std::array<const Point*, 4> at{&c->vertex(0)->point(), &c->vertex(1)->point(),
                                 &c->vertex(2)->point(), &c->vertex(3)->point()};
  double orientation = 1;  // CGAL's finite cells are positively oriented; each swap flips it
  for (int i = 1; i < 4; ++i)
    for (int j = i; j > 0 && id[j] < id[j - 1]; --j) {
      std::swap(id[j], id[j - 1]);
      std::swap(at[j], at[j - 1]);
      orientation = -orientation;
    }
  const Vec3d p0 = toVec(*at[0]);
  const std::uint32_t i0 = id[0];
  Vec3d e[3];
  double dv[3];
  const PointSet& ps = *m.points;
  for (int k = 0; k < 3; ++k) {
    e[k] = toVec(*at[k + 1]) - p0;
    dv[k] = ps.value(id[k + 1]) - ps.value(i0);
  }
  const Vec3d c12 = cross(e[1], e[2]), c20 = cross(e[2], e[0]), c01 = cross(e[0], e[1]);
  const double det = dot(e[0], c12);
  s.inside = true;
  // Inside the tetrahedron V is a convex combination of the four values: clamping to their range
  // changes nothing exactly and bounds the rounding of slivers. A sliver flat to rounding (det
  // without the sign of the exact orientation, or a gradient beyond double's range) has no
  // usable plane: the mean of its values, no gradient.
  double lo = ps.value(i0), hi = lo, mean = lo;
  for (int k = 1; k < 4; ++k) {
    const double v = ps.value(id[k]);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    mean += v;
  }
  double w[4] = {0.25, 0.25, 0.25, 0.25};  // the colours' weights
  const Vec3d d = q - p0;
  const Vec3d g = (c12 * dv[0] + c20 * dv[1] + c01 * dv[2]) * (1 / det);
  if (det * orientation > 0 && std::isfinite(g.x) && std::isfinite(g.y) && std::isfinite(g.z)) {
    s.gradient = g;
    s.value = std::clamp(ps.value(i0) + dot(g, d), lo, hi);
    // Barycentric weights λ1..λ3 of q (λ0 = 1 − Σ), the same solve as for the values.
    const double l1 = dot(d, c12) / det, l2 = dot(d, c20) / det, l3 = dot(d, c01) / det;
    w[0] = 1 - l1 - l2 - l3;
    w[1] = l1;
    w[2] = l2;
    w[3] = l3;
  } else {
    s.value = mean / 4;
  }
  if (color && ps.hasColors()) {
    for (int k = 0; k < 4; ++k) {
      const Rgb& col = ps.color(id[k]);
      s.color = s.color + Rgbd{col.r * w[k], col.g * w[k], col.b * w[k]};
    }
    s.color = {std::clamp(s.color.r, 0.0, 1.0), std::clamp(s.color.g, 0.0, 1.0),
               std::clamp(s.color.b, 0.0, 1.0)};
  }
  return s;
}

namespace {

// f(i, sample) for every query, in parallel, each thread walking from its previous query; adds
// the walks' counters to the field's batch totals.
template <class Put>
void forEachSample(const DelaunayField& f, std::span<const Vec3d> q, std::size_t outSize,
                   std::atomic<std::uint64_t>& samples, std::atomic<std::uint64_t>& cells,
                   const Put& put, bool color = false) {
  if (outSize != q.size()) throw Error("delaunay: output size differs from query count");
  tbb::enumerable_thread_specific<DelaunayField::Walk> walks;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, q.size(), 256),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      DelaunayField::Walk& w = walks.local();
                      for (std::size_t i = r.begin(); i != r.end(); ++i)
                        put(i, f.sample(q[i], w, color));
                    });
  for (const DelaunayField::Walk& w : walks) {
    samples += w.samples;
    cells += w.cellsVisited;
  }
}

}  // namespace

void DelaunayField::values(std::span<const Vec3d> q, std::span<double> out) const {
  forEachSample(*this, q, out.size(), impl_->batchSamples, impl_->batchCells,
                [&](std::size_t i, const Sample& s) { out[i] = s.value; });
}

void DelaunayField::valueGradients(std::span<const Vec3d> q, std::span<ValueGradient> out) const {
  forEachSample(*this, q, out.size(), impl_->batchSamples, impl_->batchCells,
                [&](std::size_t i, const Sample& s) {
                  out[i] = {s.value, s.gradient};
                });
}

void DelaunayField::samples(std::span<const Vec3d> q, std::span<Sample> out, bool color) const {
  forEachSample(
      *this, q, out.size(), impl_->batchSamples, impl_->batchCells,
      [&](std::size_t i, const Sample& s) { out[i] = s; }, color);
}

std::uint64_t DelaunayField::batchSamples() const {
  return impl_->batchSamples;
}
std::uint64_t DelaunayField::batchCellsVisited() const {
  return impl_->batchCells;
}

const PointSet& DelaunayField::points() const {
  return *impl_->points;
}
const DelaunayStats& DelaunayField::stats() const {
  return impl_->stats;
}
double DelaunayField::maxEdge() const {
  return impl_->options.maxEdge.value_or(0);
}

}  // namespace pbvo
