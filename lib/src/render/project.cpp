// Render mode project: the column integral ∫ V dl of a point object's field along every ray,
// drawn object by object as SPLASH and yt draw theirs, but exact per ray: each ball adds its line
// integral (line_integral.hpp) to every ray that crosses it, so a pixel is the mean of its
// strata's ray integrals, never an average over the pixel's area.
//
// The rays are taken in the field's data coordinates, where the balls are spheres: the camera's
// rays (camera.cpp) mapped by the scene's world → data map. Ray (X, Y) of the fine grid of
// width·n × height·n rays (n strata per axis, ray at pixel position ((X + ½) / n, (Y + ½) / n))
// leaves origin(X, Y) along direction(X, Y), both affine in (X, Y). A ball of radius H at
// distance b from a ray adds c_i v_i H F(b / H) · |w| / |D|, where c_i v_i is the blend's weight
// of its value (σ m/(ρH³) v for sph, v for sum), D the ray's data direction and |w| / |D| turns
// the data ray parameter into world length (w the world direction). Where the ray covers only
// part of the chord (perspective rays start at the eye; a periodic box's rays end at its faces)
// the chord's covered part is integrated (KernelLineTable::partial).
//
// Order and threads: the fine grid is cut into tiles; each ball is listed in the tiles its
// footprint touches, in ascending index order, and a tile adds its balls in that order, so the
// image does not depend on the thread count.
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <numeric>

#include "pbvo/core/error.hpp"
#include "pbvo/field/line_integral.hpp"
#include "pbvo/field/point_field.hpp"
#include "render/ball_rows.hpp"
#include "render/project.hpp"

namespace pbvo {

namespace {

constexpr int kTile = 64;                 // fine rays per tile side
constexpr std::size_t kChunk = 1 << 14;   // balls per binning task
// The most ball-tile entries a batch lists (16 GiB of ids would be beyond reason).
constexpr std::uint64_t kMaxEntries = std::uint64_t{1} << 31;

using detail::addBallRows;
using detail::BallForm;
using detail::RayRect;

// The render's rays in data coordinates (see the file comment).
struct DataRays {
  bool perspective = true;
  int width = 0, height = 0;  // of the fine grid
  Vec3d o0, oX, oY;           // origin(X, Y) = o0 + X oX + Y oY
  Vec3d d0, dX, dY;           // direction(X, Y) = d0 + X dX + Y dY
  double sx0 = 0, sxX = 0, sy0 = 0, syY = 0;  // the camera's sx, sy of ray (X, Y), for |w|
  std::optional<Box3d> period;  // a periodic set's box: rays cover only their stretch inside

  Vec3d origin(int x, int y) const { return o0 + oX * x + oY * y; }
  Vec3d direction(int x, int y) const { return d0 + dX * x + dY * y; }
  /// |w| of ray (X, Y) with the world direction w = forward + right sx + up sy (perspective),
  /// or forward (orthographic).
  double worldLength(int x, int y) const {
    if (!perspective) return 1.0;
    const double sx = sx0 + sxX * x, sy = sy0 + syY * y;
    return std::sqrt(1.0 + sx * sx + sy * sy);
  }
};

DataRays dataRays(const Camera& camera, const CameraSpec& spec, int strata,
                  const Affine3& toData, const std::optional<Box3d>& period) {
  const Camera::Frame f = camera.frame();
  DataRays r;
  r.perspective = f.perspective;
  r.width = spec.width * strata;
  r.height = spec.height * strata;
  r.period = period;
  // sx = (2 (X + ½) / (n width) − 1) hw, sy = (1 − 2 (Y + ½) / (n height)) hh.
  r.sxX = 2.0 * f.halfWidth / r.width;
  r.sx0 = (1.0 / r.width - 1.0) * f.halfWidth;
  r.syY = -2.0 * f.halfHeight / r.height;
  r.sy0 = (1.0 - 1.0 / r.height) * f.halfHeight;
  if (f.perspective) {
    r.o0 = toData.apply(f.eye);
    r.d0 = toData.applyLinear(f.forward + f.right * r.sx0 + f.up * r.sy0);
    r.dX = toData.applyLinear(f.right * r.sxX);
    r.dY = toData.applyLinear(f.up * r.syY);
  } else {
    r.o0 = toData.apply(f.eye + f.right * r.sx0 + f.up * r.sy0);
    r.oX = toData.applyLinear(f.right * r.sxX);
    r.oY = toData.applyLinear(f.up * r.syY);
    r.d0 = toData.applyLinear(f.forward);
  }
  return r;
}

// The inclusive range [lo, hi] of integers x where a x² + b x + c <= 0 may hold, within
// [0, n - 1]; empty (lo > hi) when it holds nowhere; the whole range when a <= 0.
std::pair<int, int> quadraticRange(double a, double b, double c, int n) {
  if (!(a > 0)) return {0, n - 1};
  const double disc = b * b - 4 * a * c;
  if (!(disc >= 0)) return {1, 0};
  const double root = std::sqrt(disc);
  // One margin ray either way against rounding: the per-ray test decides.
  const double lo = std::floor((-b - root) / (2 * a)) - 1, hi = std::ceil((-b + root) / (2 * a)) + 1;
  return {static_cast<int>(std::clamp(lo, -1.0, static_cast<double>(n))),
          static_cast<int>(std::clamp(hi, -1.0, static_cast<double>(n)))};
}

// The rays a ball (centre p, radius h) may cross: [x0, x1] × [y0, y1], empty when x0 > x1.
struct Footprint {
  int x0 = 1, x1 = 0, y0 = 1, y1 = 0;
  bool empty() const { return x0 > x1 || y0 > y1; }
};

// The rays of one column X span the plane through the eye containing dY and direction(X, 0); a
// ball reaches a ray of the column only if it reaches the plane: (n·e)² <= h² |n|² with the
// plane's normal n = dY × direction(X, 0), affine in X. Likewise for rows. A ball straddling the
// plane through the eye parallel to the image gets every column and row (the per-ray test and
// the chord's covered part decide), one wholly behind it none.
Footprint perspectiveFootprint(const DataRays& r, const Vec3d& p, double h) {
  const Vec3d e = p - r.o0;
  const Vec3d normal = cross(r.dX, r.dY);
  const double side = dot(e, normal) * (dot(r.d0, normal) > 0 ? 1.0 : -1.0);
  if (side <= -h * length(normal)) return {};
  const auto range = [&](const Vec3d& a, const Vec3d& b, int n) {
    const double ae = dot(a, e), be = dot(b, e), h2 = h * h;
    return quadraticRange(be * be - h2 * dot(b, b), 2 * (ae * be - h2 * dot(a, b)),
                          ae * ae - h2 * dot(a, a), n);
  };
  const auto [x0, x1] = range(cross(r.dY, r.d0), cross(r.dY, r.dX), r.width);
  const auto [y0, y1] = range(cross(r.d0, r.dX), cross(r.dY, r.dX), r.height);
  return {std::max(x0, 0), std::min(x1, r.width - 1), std::max(y0, 0), std::min(y1, r.height - 1)};
}

// Orthographic rays are parallel: the ray through the ball's centre is at (xc, yc), and ray
// (X, Y) passes at distance² (X − xc, Y − yc) G (X − xc, Y − yc)ᵀ from it, G the Gram matrix of
// oX and oY projected across the direction; the ellipse G <= h² has half-widths
// h √(G⁻¹)₀₀ and h √(G⁻¹)₁₁.
struct OrthoPlane {
  Vec3d a, b;         // oX, oY across the direction
  double g00, g01, g11;  // G
  double inverse[3];  // G⁻¹: [0][0], [0][1], [1][1]
};

OrthoPlane orthoPlane(const DataRays& r) {
  const Vec3d d = r.d0;
  const auto across = [&](const Vec3d& v) { return v - d * (dot(v, d) / dot(d, d)); };
  OrthoPlane o{across(r.oX), across(r.oY), 0, 0, 0, {}};
  o.g00 = dot(o.a, o.a);
  o.g01 = dot(o.a, o.b);
  o.g11 = dot(o.b, o.b);
  const double det = o.g00 * o.g11 - o.g01 * o.g01;
  if (!(det > 0)) throw Error("project: the camera's image plane is degenerate in data space");
  o.inverse[0] = o.g11 / det;
  o.inverse[1] = -o.g01 / det;
  o.inverse[2] = o.g00 / det;
  return o;
}


// One ray of a tile, ready for its balls.
struct TileRay {
  Vec3d origin, direction;
  double invDD = 0;      // 1 / |D|²
  double invLength = 0;  // 1 / |D|
  double worldPerT = 0;  // |w| / |D|: a data length along the ray in world length
  double tlo = 0, thi = INFINITY;  // the stretch of the ray integrated
};

// [tlo, thi] of ray o + t d within the box (t >= 0); empty (tlo > thi) when it misses.
void clipToBox(const Box3d& box, const Vec3d& o, const Vec3d& d, double& tlo, double& thi) {
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (o[a] < box.lo[a] || o[a] > box.hi[a]) thi = -1;
      continue;
    }
    double t0 = (box.lo[a] - o[a]) / d[a], t1 = (box.hi[a] - o[a]) / d[a];
    if (t0 > t1) std::swap(t0, t1);
    tlo = std::max(tlo, t0);
    thi = std::min(thi, t1);
  }
}

TileRay tileRay(const DataRays& r, int x, int y) {
  TileRay t;
  t.origin = r.origin(x, y);
  t.direction = r.direction(x, y);
  const double dd = dot(t.direction, t.direction);
  t.invDD = 1.0 / dd;
  t.invLength = 1.0 / std::sqrt(dd);
  t.worldPerT = r.worldLength(x, y) * t.invLength;
  if (r.period) clipToBox(*r.period, t.origin, t.direction, t.tlo, t.thi);
  return t;
}

// What one ball needs per ray: its centre, radius and weight c_i v_i H.
struct Ball {
  Vec3d p;
  double h, weight;
};

// Adds the ball's integral along the ray's stretch [tlo, thi] to acc; returns whether it
// crossed the ray there. In the chord's own arc length s (units of the radius, 0 at the closest
// point) the stretch is [(tlo − tc), (thi − tc)] |D| / h.
inline bool addBall(const Ball& ball, const TileRay& ray, const KernelLineTable& table,
                    double& acc) {
  const Vec3d e = ball.p - ray.origin;
  const Vec3d c = cross(e, ray.direction);
  const double b2 = dot(c, c) * ray.invDD;
  if (!(b2 < ball.h * ball.h)) return false;
  const double u = std::sqrt(b2) / ball.h, end = std::sqrt(std::max(0.0, 1.0 - u * u));
  const double tc = dot(e, ray.direction) * ray.invDD, scale = 1.0 / (ray.invLength * ball.h);
  const double s0 = std::max((ray.tlo - tc) * scale, -end), s1 = std::min((ray.thi - tc) * scale, end);
  if (!(s1 > s0)) return false;
  const double integral = s0 <= -end && s1 >= end ? table.full(u) : table.partial(u, s0, s1);
  acc += ball.weight * integral * ray.worldPerT;
  return true;
}

// The balls of the field in data coordinates with their weights.
class Balls {
 public:
  explicit Balls(const PointField& field) : points_(field.index().points()) {
    if (field.blend().rule() == Blend::Rule::Sph) sigma_ = field.kernel().sph()->sigma;
  }
  std::size_t size() const { return points_.size(); }
  Ball operator[](std::size_t i) const {
    const double h = points_.radius(i);
    const double c = sigma_ == 0 ? 1.0 : sigma_ * points_.weight(i);
    return {points_.position(i), h, c * points_.value(i) * h};
  }

 private:
  const PointSet& points_;
  double sigma_ = 0;
};

// The rays [x0, x1] × [y0, y1] of one tile and their column integrals; the tile's TileRays,
// made when a ball first needs them (balls drawn whole do not).
class TileView {
 public:
  TileView(const DataRays& r, const RayRect& rect, double* values, std::vector<TileRay>& rays)
      : r_(r), rect_(rect), values_(values), rays_(rays) {}
  const RayRect& rect() const { return rect_; }
  double* values() const { return values_; }
  int width() const { return r_.width; }
  double& value(int x, int y) const { return values_[static_cast<std::size_t>(y) * r_.width + x]; }
  const TileRay& ray(int x, int y) const {
    if (rays_.empty()) {
      rays_.reserve(kTile * kTile);
      for (int ry = rect_.y0; ry <= rect_.y1; ++ry)
        for (int rx = rect_.x0; rx <= rect_.x1; ++rx) rays_.push_back(tileRay(r_, rx, ry));
    }
    return rays_[static_cast<std::size_t>(y - rect_.y0) * (rect_.x1 - rect_.x0 + 1) + (x - rect_.x0)];
  }

 private:
  const DataRays& r_;
  RayRect rect_;
  double* values_;  // the fine grid's
  std::vector<TileRay>& rays_;
};

// The footprint's rays within the tile.
RayRect within(const Footprint& fp, const RayRect& tile) {
  return {std::max(fp.x0, tile.x0), std::min(fp.x1, tile.x1), std::max(fp.y0, tile.y0),
          std::min(fp.y1, tile.y1)};
}

// Adds a ball to the rays of a tile one by one (addBall); returns the crossings.
std::uint64_t drawEachRay(const Ball& b, const Footprint& fp, const TileView& t,
                          const KernelLineTable& table) {
  const RayRect rect = within(fp, t.rect());
  std::uint64_t crossed = 0;
  for (int y = rect.y0; y <= rect.y1; ++y)
    for (int x = rect.x0; x <= rect.x1; ++x) crossed += addBall(b, t.ray(x, y), table, t.value(x, y));
  return crossed;
}

// Perspective rays: the footprint above, then every ray of it (addBall). A batch's balls are
// kept with their footprints.
class PerspectiveDrawer {
 public:
  // Balls per batch: each ray of a tile is made again for each batch that draws there, and a
  // ball here costs a ray-by-ray integral per ray: few large batches (59 MB of records).
  static constexpr std::size_t kBatch = std::size_t{1} << 20;
  PerspectiveDrawer(const DataRays& rays, const Balls& balls) : r_(rays), balls_(balls) {}
  std::size_t size() const { return balls_.size(); }
  void prepare(std::size_t first, std::size_t count) {
    batch_.resize(count);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        for (std::size_t k = range.begin(); k != range.end(); ++k) {
                          Prepared& p = batch_[k];  // in place (OrthoDrawer::flatten says why)
                          p.ball = balls_[first + k];
                          p.footprint = perspectiveFootprint(r_, p.ball.p, p.ball.h);
                        }
                      });
  }
  Footprint footprint(std::size_t k) const { return batch_[k].footprint; }
  std::uint64_t draw(std::size_t k, const TileView& t, const KernelLineTable& table) const {
    return drawEachRay(batch_[k].ball, batch_[k].footprint, t, table);
  }

 private:
  struct Prepared {
    Ball ball;
    Footprint footprint;
  };
  const DataRays& r_;
  const Balls& balls_;
  std::vector<Prepared> batch_;
};

// Orthographic rays. A ball every ray crosses whole (in front of the eye's plane, and inside a
// periodic box with its radius to spare) is drawn over its footprint row by row: the distance²
// of ray (X, Y) from its centre is the quadratic form G in (X − xc, Y − yc), and each ray takes
// one lookup of F in u² (addBallRows, four rays at a time). Other balls go ray by ray (addBall,
// which cuts their chords).
class OrthoDrawer {
 public:
  // Balls per batch: a batch's records (7 MB) stay in cache while its tiles draw them.
  static constexpr std::size_t kBatch = std::size_t{1} << 17;
  OrthoDrawer(const DataRays& rays, const Balls& balls, const KernelLineTable& table)
      : r_(rays),
        balls_(balls),
        packed_(table.fullValues(), table.fullSteps(), KernelLineTable::kFullIntervals),
        plane_(orthoPlane(rays)) {
    invLength_ = 1.0 / length(rays.d0);
    halfX_ = std::sqrt(plane_.inverse[0]);
    halfY_ = std::sqrt(plane_.inverse[2]);
    originAlong_[0] = dot(rays.o0, rays.d0);
    originAlong_[1] = dot(rays.oX, rays.d0);
    originAlong_[2] = dot(rays.oY, rays.d0);
  }
  std::size_t size() const { return balls_.size(); }
  void prepare(std::size_t first, std::size_t count) {
    batch_.resize(count);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        for (std::size_t k = range.begin(); k != range.end(); ++k)
                          flatten(first + k, batch_[k]);
                      });
  }
  Footprint footprint(std::size_t k) const { return batch_[k].footprint; }

  std::uint64_t draw(std::size_t k, const TileView& t, const KernelLineTable& table) const {
    const Flat& f = batch_[k];
    if (!f.whole) return drawEachRay(balls_[f.index], f.footprint, t, table);
    const double h2 = static_cast<double>(f.h) * f.h;
    const BallForm form{f.xc, f.yc, plane_.g00, 2 * plane_.g01, plane_.g11, h2, 1.0 / h2, f.weight};
    return addBallRows(t.values(), static_cast<std::size_t>(t.width()), within(f.footprint, t.rect()),
                       form, packed_);
  }

 private:
  // A ball as the tiles take it, made once per batch (a tile's balls are spread over the store:
  // reading their positions, radii, weights and values there cost a cache miss each): the ray
  // through its centre, its footprint, its radius (the store's float) and weight, and whether
  // every ray of its footprint covers its whole chord.
  struct Flat {
    double xc, yc, weight;
    Footprint footprint;
    float h;
    bool whole;
    std::uint32_t index;  // in the set, for balls drawn ray by ray
  };

  // Writes ball i's record into f field by field: a record made on the stack and copied would
  // be read back with wide loads from its narrow stores, which cannot be forwarded (perf: 59%
  // of the preparation stalled on that copy).
  void flatten(std::size_t i, Flat& f) const {
    const Ball b = balls_[i];
    const Vec3d e = b.p - r_.o0;
    const double ea = dot(e, plane_.a), eb = dot(e, plane_.b);
    f.xc = plane_.inverse[0] * ea + plane_.inverse[1] * eb;
    f.yc = plane_.inverse[1] * ea + plane_.inverse[2] * eb;
    f.weight = b.weight * invLength_;
    f.h = static_cast<float>(b.h);
    f.index = static_cast<std::uint32_t>(i);
    f.footprint = footprintOf(f);
    f.whole = whole(b, f.footprint);
  }

  // The ellipse G <= h² around the centre's ray, bounded (one ray to spare against rounding).
  Footprint footprintOf(const Flat& f) const {
    const double hx = f.h * halfX_, hy = f.h * halfY_;
    const std::pair<int, int> x = raySpan(f.xc - hx, f.xc + hx, r_.width),
                              y = raySpan(f.yc - hy, f.yc + hy, r_.height);
    return {x.first, x.second, y.first, y.second};
  }

  // The rays [lo − 1, hi + 1] within [0, n − 1], floor and ceiling taken by conversion (this
  // file is built for baseline x86-64, where std::floor is a call): exact for the clamped bounds.
  static std::pair<int, int> raySpan(double lo, double hi, int n) {
    lo = std::clamp(lo - 1, -1.0, static_cast<double>(n));
    hi = std::clamp(hi + 1, -1.0, static_cast<double>(n));
    const int a = static_cast<int>(lo), b = static_cast<int>(hi);  // toward zero
    return {std::max(a - (a > lo), 0), std::min(b + (b < hi), n - 1)};
  }

  // Whether every ray of the footprint covers the ball's whole chord: inside a periodic box with
  // its radius to spare, and in front of every ray's origin, (p − o(X, Y))·D >= h |D|, which is
  // smallest at a corner of the footprint.
  bool whole(const Ball& b, const Footprint& fp) const {
    if (fp.empty()) return true;
    if (r_.period)
      for (int a = 0; a < 3; ++a)
        if (b.p[a] - b.h < r_.period->lo[a] || b.p[a] + b.h > r_.period->hi[a]) return false;
    // (p − o(X, Y))·D = p·D − o0·D − X oX·D − Y oY·D, least at the corner that maximises the
    // last two terms.
    const double reach = dot(b.p, r_.d0) - originAlong_[0] -
                         std::max(originAlong_[1] * fp.x0, originAlong_[1] * fp.x1) -
                         std::max(originAlong_[2] * fp.y0, originAlong_[2] * fp.y1);
    return reach >= b.h / invLength_;
  }

  const DataRays& r_;
  const Balls& balls_;
  detail::PackedLineTable packed_;  // F for addBallRows
  OrthoPlane plane_;
  double invLength_ = 0;  // 1 / |D|: world length per unit of the data ray parameter
  double halfX_ = 0, halfY_ = 0;  // √(G⁻¹)₀₀, √(G⁻¹)₁₁: the footprint's half-widths per radius
  double originAlong_[3] = {0, 0, 0};  // o0·D, oX·D, oY·D
  std::vector<Flat> batch_;
};

// Each ball of a batch listed in the tiles its footprint touches, the lists in ascending ball
// order. The vectors keep their storage from batch to batch.
struct TileLists {
  int tilesX = 0, tilesY = 0;
  std::vector<std::uint64_t> start;   // tiles + 1
  std::vector<std::uint32_t> ids;     // in the batch
  std::vector<std::uint64_t> counts;  // per binning task and tile
};

template <class Drawer>
void binBalls(std::size_t count, const Drawer& drawer, TileLists& lists) {
  const std::size_t tiles = static_cast<std::size_t>(lists.tilesX) * lists.tilesY;
  const std::size_t chunks = (count + kChunk - 1) / kChunk;
  lists.counts.assign(chunks * tiles, 0);
  const auto forEachTile = [&](std::size_t k, const auto& f) {
    const Footprint fp = drawer.footprint(k);
    if (fp.empty()) return;
    for (int ty = fp.y0 / kTile; ty <= fp.y1 / kTile; ++ty)
      for (int tx = fp.x0 / kTile; tx <= fp.x1 / kTile; ++tx)
        f(static_cast<std::size_t>(ty) * lists.tilesX + tx);
  };
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
    std::uint64_t* counted = lists.counts.data() + c * tiles;
    for (std::size_t k = c * kChunk; k < std::min(count, (c + 1) * kChunk); ++k)
      forEachTile(k, [&](std::size_t t) { ++counted[t]; });
  });
  // Offsets tile-major, chunks in order within a tile: each tile's list is in ball order.
  lists.start.assign(tiles + 1, 0);
  std::uint64_t total = 0;
  for (std::size_t t = 0; t < tiles; ++t) {
    lists.start[t] = total;
    for (std::size_t c = 0; c < chunks; ++c) {
      const std::uint64_t n = lists.counts[c * tiles + t];
      lists.counts[c * tiles + t] = total;
      total += n;
    }
  }
  lists.start[tiles] = total;
  if (total > kMaxEntries)
    throw Error("project: the balls cover " + std::to_string(total) +
                " tile entries (at most 2^31): the image is too large for balls this size");
  lists.ids.resize(total);
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
    std::uint64_t* next = lists.counts.data() + c * tiles;
    for (std::size_t k = c * kChunk; k < std::min(count, (c + 1) * kChunk); ++k)
      forEachTile(k, [&](std::size_t t) { lists.ids[next[t]++] = static_cast<std::uint32_t>(k); });
  });
}

// The column integrals of the fine grid's rays, and the ray-ball pairs that crossed.
struct FineColumns {
  std::vector<double> values;  // width × height of the fine grid
  std::uint64_t crossings = 0;
  int tiles = 0;
};

// The balls a batch at a time: the drawer prepares the batch's balls, they are listed in their
// tiles, and the tiles add them in parallel. Each ray sums its balls in ascending order whatever
// the thread count; a batch's records stay in cache while its tiles draw them, and the memory of
// one batch serves them all.
template <class Drawer>
FineColumns integrate(const DataRays& r, const KernelLineTable& table, Drawer& drawer,
                      const RenderSettings& s) {
  TileLists lists;
  lists.tilesX = (r.width + kTile - 1) / kTile;
  lists.tilesY = (r.height + kTile - 1) / kTile;
  FineColumns out;
  out.values.assign(static_cast<std::size_t>(r.width) * r.height, 0.0);
  out.tiles = lists.tilesX * lists.tilesY;
  constexpr std::size_t kBatch = Drawer::kBatch;
  const std::size_t batches = std::max<std::size_t>(1, (drawer.size() + kBatch - 1) / kBatch);
  std::atomic<std::uint64_t> crossings{0};
  std::atomic<std::size_t> done{0};
  std::mutex progressMutex;
  for (std::size_t batch = 0; batch < batches; ++batch) {
    const std::size_t first = batch * kBatch, count = std::min(kBatch, drawer.size() - first);
    drawer.prepare(first, count);
    binBalls(count, drawer, lists);
    // The longest lists first, so that the batch does not end waiting on one long tile.
    std::vector<int> order(out.tiles);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return lists.start[a + 1] - lists.start[a] > lists.start[b + 1] - lists.start[b];
    });
    tbb::task_group_context group;
    tbb::parallel_for(
        0, out.tiles,
        [&](int i) {
          const int t = order[i];
          if (s.cancel && s.cancel->load(std::memory_order_relaxed)) {
            group.cancel_group_execution();
            return;
          }
          const int x0 = (t % lists.tilesX) * kTile, y0 = (t / lists.tilesX) * kTile;
          std::vector<TileRay> rays;
          const TileView view(
              r, {x0, std::min(x0 + kTile, r.width) - 1, y0, std::min(y0 + kTile, r.height) - 1},
              out.values.data(), rays);
          std::uint64_t crossed = 0;
          for (std::uint64_t k = lists.start[t]; k < lists.start[t + 1]; ++k)
            crossed += drawer.draw(lists.ids[k], view, table);
          crossings += crossed;
          if (s.progress) {
            std::lock_guard<std::mutex> lock(progressMutex);
            s.progress(static_cast<double>(++done) / (batches * out.tiles));
          }
        },
        tbb::simple_partitioner(), group);
    if (s.cancel && s.cancel->load()) throw RenderCancelled();
  }
  out.crossings = crossings;
  return out;
}

// viridis (matplotlib's), sampled at 0, 0.1, ..., 1.
ColorTransferFunction viridis() {
  return ColorTransferFunction({{0.0, {0.267004, 0.004874, 0.329415}},
                                {0.1, {0.282623, 0.140926, 0.457517}},
                                {0.2, {0.253935, 0.265254, 0.529983}},
                                {0.3, {0.206756, 0.371758, 0.553117}},
                                {0.4, {0.163625, 0.471133, 0.558148}},
                                {0.5, {0.127568, 0.566949, 0.550556}},
                                {0.6, {0.134692, 0.658636, 0.517649}},
                                {0.7, {0.266941, 0.748751, 0.440573}},
                                {0.8, {0.477504, 0.821444, 0.318195}},
                                {0.9, {0.741388, 0.873449, 0.149561}},
                                {1.0, {0.993248, 0.906157, 0.143936}}});
}

// The colour map's range for `column` (the projection's own, or the image's).
std::pair<double, double> columnRange(const std::vector<float>& column, const ProjectionSpec& p) {
  if (p.range) return *p.range;
  double lo = INFINITY, hi = 0;
  for (const float c : column)
    if (c > 0) {
      lo = std::min(lo, static_cast<double>(c));
      hi = std::max(hi, static_cast<double>(c));
    }
  if (!(hi > 0)) return {0, 1};
  if (p.scale == ProjectionSpec::Scale::Linear) return {0, hi};
  return {lo, lo < hi ? hi : lo * 10};
}

// rgba from the column integrals: the colour map over `range`, transparent where 0.
void colorColumns(Image& image, const ProjectionSpec& p, std::pair<double, double> range) {
  const ColorTransferFunction map = p.colormap.value_or(viridis());
  const bool log = p.scale == ProjectionSpec::Scale::Log;
  const double lo = log ? std::log10(range.first) : range.first,
               hi = log ? std::log10(range.second) : range.second;
  for (std::size_t i = 0; i < image.column.size(); ++i) {
    const double c = image.column[i];
    float* px = image.rgba.data() + 4 * i;
    if (!(c > 0)) {
      std::fill_n(px, 4, 0.0f);
      continue;
    }
    const double s = std::clamp(((log ? std::log10(c) : c) - lo) / (hi - lo), 0.0, 1.0);
    const Rgbd rgb = map(s);
    px[0] = static_cast<float>(rgb.r);
    px[1] = static_cast<float>(rgb.g);
    px[2] = static_cast<float>(rgb.b);
    px[3] = 1.0f;
  }
}

}  // namespace

Image renderProjection(const Scene& scene, const RenderSettings& s, int strata,
                       RenderStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  const CameraSpec cam = s.cameraFor(scene);
  const ProjectionSource source = scene.projectionSource();
  const PointField& field = *source.field;
  const std::shared_ptr<const KernelLineTable> table = KernelLineTable::of(field.kernel());
  const Camera camera(cam);
  const DataRays r =
      dataRays(camera, cam, strata, source.worldToData, field.index().points().period());
  const Balls balls(field);
  FineColumns fine;
  if (r.perspective) {
    PerspectiveDrawer drawer(r, balls);
    fine = integrate(r, *table, drawer, s);
  } else {
    OrthoDrawer drawer(r, balls, *table);
    fine = integrate(r, *table, drawer, s);
  }
  Image image(cam.width, cam.height, false);
  image.column.assign(static_cast<std::size_t>(cam.width) * cam.height, 0.0f);
  std::uint64_t covered = 0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      double sum = 0;
      for (int j = 0; j < strata; ++j)
        for (int i = 0; i < strata; ++i) {
          const double v =
              fine.values[static_cast<std::size_t>(y * strata + j) * r.width + x * strata + i];
          sum += v;
          covered += v != 0;
        }
      image.column[static_cast<std::size_t>(y) * cam.width + x] =
          static_cast<float>(sum / (strata * strata));
    }
  const std::pair<double, double> range = columnRange(image.column, s.render.projection);
  colorColumns(image, s.render.projection, range);
  if (stats) {
    *stats = RenderStats{};
    stats->tiles = fine.tiles;
    stats->threads = tbb::this_task_arena::max_concurrency();
    stats->rays = static_cast<std::uint64_t>(r.width) * r.height;
    stats->raysInBounds = stats->coveredRays = covered;
    stats->samples = fine.crossings;
    stats->columnRange = range;
    stats->camera = cam;
    stats->cameraFramed = s.frameCamera;
    stats->bounds = scene.bounds();
    stats->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return image;
}

}  // namespace pbvo
