// Scene evaluation: the CVG operators over the node DAG, terminal objects and their sources.
#include <algorithm>
#include <chrono>
#include <functional>
#include <map>
#include <mutex>

#include <tbb/parallel_for.h>

#include "pbvo/core/error.hpp"
#include "pbvo/field/volume_sampler.hpp"
#include "index/occupancy.hpp"
#include "scene/scene_impl.hpp"
#include "volume/value_ranges.hpp"

namespace pbvo {

SceneCounters& SceneCounters::operator+=(const SceneCounters& o) {
  samples += o.samples;
  nodeVisits += o.nodeVisits;
  boxSkips += o.boxSkips;
  terminalEvaluations += o.terminalEvaluations;
  colorEvaluations += o.colorEvaluations;
  pointQueries += o.pointQueries;
  candidates += o.candidates;
  influences += o.influences;
  sweptQueries += o.sweptQueries;
  chords += o.chords;
  runInfluences += o.runInfluences;
  runs += o.runs;
  runBalls += o.runBalls;
  traversalNanos += o.traversalNanos;
  scatterNanos += o.scatterNanos;
  delaunaySamples += o.delaunaySamples;
  delaunayCells += o.delaunayCells;
  return *this;
}

namespace {

struct PointScratch final : SourceScratch {
  QueryContext query;
  ScatterScratch scatter;
  std::uint64_t influences = 0, sweptQueries = 0, scattered = 0, scatterNanos = 0;
};

// Nanoseconds since `start` (the sweeps' time split, SceneCounters).
std::uint64_t nanosSince(std::chrono::steady_clock::time_point start) {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - start)
          .count());
}

class PointSource final : public Source {
 public:
  PointSource(std::shared_ptr<const InfluenceIndex> index, const Kernel& kernel, const Blend& blend,
              std::shared_ptr<const OccupancyGrid> occupancy,
              std::shared_ptr<const detail::LazyRayGrid> rayGrid)
      : field_(std::move(index), kernel, blend),
        occupancy_(std::move(occupancy)),
        rayGrid_(std::move(rayGrid)) {}
  const Box3d& dataBox() const override { return field_.index().points().domain(); }
  Box3d defaultWorldBox() const override { return dataBox(); }
  Feature smallestFeature() const override {
    return {field_.index().points().minRadius(), "smallest point radius"};
  }
  std::unique_ptr<SourceScratch> makeScratch() const override {
    return std::make_unique<PointScratch>();
  }
  Value evaluate(const Vec3d& d, bool gradient, bool color, SourceScratch* scratch,
                 const RaySample* ray) const override {
    auto& ps = *static_cast<PointScratch*>(scratch);
    // A run made with this gradient flag (the value's bits may depend on it) and the colours.
    if (ray && ray->run->gradient == gradient && (ray->run->color || !color)) {
      scatterThrough(*ray->run, ray->j, ps);
      ++ps.query.queries;
      ++ps.sweptQueries;
      ps.query.candidates += ray->run->tested[ray->j];
      const PointSums& sums = ray->run->sums[ray->j];
      ps.influences += sums.influences;
      const PointField::Sample s =
          sums.finish(field_.blend(), gradient, color && points().hasColors());
      return {s.value, s.gradient, s.color};
    }
    const PointField::Sample s = field_.sample(d, ps.query, gradient, color);
    ps.influences += ps.query.result.size();
    return {s.value, s.gradient, s.color};
  }
  /// Makes `run` (its t, q and onRay placed) ready for its samples with the balls `sweep`
  /// collected over them.
  static void prepare(const detail::RaySweep& sweep, PointRun& run) {
    run.balls.assign(sweep.balls().begin(), sweep.balls().end());
    chordSamples(run.balls, run.t, run.chords);
    run.sums.assign(run.t.size(), PointSums{});
    run.tested.assign(run.t.size(), 0);
    run.scattered = 0;
    run.filled = true;
  }
  const OccupancyGrid* occupancy() const override { return occupancy_.get(); }
  const detail::LazyRayGrid* rayGrid() const override { return rayGrid_.get(); }
  const PointField* pointField() const override { return &field_; }
  const PointSet& points() const { return field_.index().points(); }

 private:
  // Scatters the run's balls over its samples through j: the samples after the last scattered,
  // at least as many as were done before (4 first), so a ray ending early in a run leaves most of
  // the rest unweighted while a run taken whole is scattered in a few batches.
  void scatterThrough(PointRun& run, std::size_t j, PointScratch& ps) const {
    if (j < run.scattered) return;
    const auto start = std::chrono::steady_clock::now();
    constexpr std::size_t kFirstChunk = 4;
    const std::size_t a = run.scattered,
                      n = std::min(run.t.size(), std::max(j + 1, a + std::max(a, kFirstChunk))) - a;
    ps.scattered += scatterBalls(
        field_, run.balls, run.chords, a,
        {std::span(run.t).subspan(a, n), std::span(run.q).subspan(a, n),
         std::span(run.onRay).subspan(a, n)},
        run.gradient, run.color, std::span(run.sums).subspan(a, n),
        std::span(run.tested).subspan(a, n), ps.scatter);
    run.scattered = a + n;
    ps.scatterNanos += nanosSince(start);
  }

  PointField field_;
  std::shared_ptr<const OccupancyGrid> occupancy_;
  std::shared_ptr<const detail::LazyRayGrid> rayGrid_;
};

struct DelaunayScratch final : SourceScratch {
  DelaunayField::Walk walk;
};

// A Delaunay field's source: each thread walks on from its previous sample (delaunay.hpp).
class DelaunaySource final : public Source {
 public:
  explicit DelaunaySource(std::shared_ptr<const DelaunayField> f) : field_(std::move(f)) {}
  const Box3d& dataBox() const override { return field_->points().domain(); }
  Box3d defaultWorldBox() const override { return dataBox(); }
  // The points' radii do not enter a Delaunay field: its feature is the points' spacing.
  Feature smallestFeature() const override {
    return {field_->stats().medianSpacing, "median point spacing of the Delaunay field"};
  }
  std::unique_ptr<SourceScratch> makeScratch() const override {
    return std::make_unique<DelaunayScratch>();
  }
  Value evaluate(const Vec3d& d, bool, bool color, SourceScratch* scratch,
                 const RaySample*) const override {
    const DelaunayField::Sample s =
        field_->sample(d, static_cast<DelaunayScratch*>(scratch)->walk, color);
    return {s.value, s.gradient, s.color, !s.inside};
  }

 private:
  std::shared_ptr<const DelaunayField> field_;
};

struct VolumeScratch final : SourceScratch {
  explicit VolumeScratch(const VolumeData& v) : sampler(v) {}
  VolumeSampler sampler;
};

// A volume's source. Its data coordinates are voxel index coordinates, or, with the file's frame,
// the file's world coordinates (mapped to index coordinates per sample).
class VolumeSource final : public Source {
 public:
  VolumeSource(std::shared_ptr<const VolumeData> v, const std::optional<Affine3>& frame)
      : volume_(std::move(v)) {
    const Box3d& d = volume_->indexDomain();
    if (frame) {
      toIndex_ = frame->inverse();
      box_ = frame->applyToBox(d);
      // The shortest voxel edge in world units: the shortest image of a unit index vector.
      feature_ = INFINITY;
      for (int c = 0; c < 3; ++c)
        feature_ = std::min(
            feature_, length(Vec3d{frame->linear(0, c), frame->linear(1, c), frame->linear(2, c)}));
      frame_ = *frame;
    } else {
      box_ = d;
    }
  }
  const ValueRanges* valueRanges() const override {
    std::call_once(rangesOnce_, [&] {
      // The occupancy grid's resolution, over the data box rounded outwards.
      ranges_.resolution = OccupancyGrid::kResolution;
      for (int a = 0; a < 3; ++a) {
        ranges_.box.lo[a] = std::nextafter(box_.lo[a], -INFINITY);
        ranges_.box.hi[a] = std::nextafter(box_.hi[a], INFINITY);
      }
      ranges_.cells =
          interpolantRanges(*volume_, ranges_.box, ranges_.resolution, frame_ ? &*frame_ : nullptr);
    });
    return &ranges_;
  }
  const Affine3* indexToData() const override { return frame_ ? &*frame_ : nullptr; }
  const Box3d& dataBox() const override { return box_; }
  Box3d defaultWorldBox() const override {
    if (frame_) return box_;
    const Box3d& d = volume_->indexDomain();
    const Vec3d vs = volume_->voxelSize();
    return Box3d{{d.lo.x * vs.x, d.lo.y * vs.y, d.lo.z * vs.z},
                 {d.hi.x * vs.x, d.hi.y * vs.y, d.hi.z * vs.z}};
  }
  Feature smallestFeature() const override { return {feature_, "voxel size"}; }
  std::unique_ptr<SourceScratch> makeScratch() const override {
    return std::make_unique<VolumeScratch>(*volume_);
  }
  Value evaluate(const Vec3d& d, bool gradient, bool, SourceScratch* scratch,
                 const RaySample*) const override {
    VolumeSampler& s = static_cast<VolumeScratch*>(scratch)->sampler;
    const Vec3d index = frame_ ? toIndex_.apply(d) : d;
    if (!gradient) return {s.sample(index), {}, {}};
    const ValueGradient vg = s.sampleGradient(index);
    // ∇_d = (∂index/∂d)ᵀ ∇_index
    return {vg.value, frame_ ? toIndex_.applyLinearTransposed(vg.gradient) : vg.gradient, {}};
  }

 private:
  std::shared_ptr<const VolumeData> volume_;
  std::optional<Affine3> frame_;  ///< index -> data coordinates, when the file's frame is used
  Affine3 toIndex_;
  Box3d box_;
  double feature_ = 1.0;
  mutable std::once_flag rangesOnce_;
  mutable ValueRanges ranges_;
};

class RasterSource final : public Source {
 public:
  RasterSource(std::shared_ptr<const VolumeData> v, const Vec3d& origin, double voxel)
      : volume_(std::move(v)), origin_(origin), voxel_(voxel) {
    const Box3d& d = volume_->indexDomain();
    box_ = Box3d{origin + d.lo * voxel, origin + d.hi * voxel};
  }
  const Box3d& dataBox() const override { return box_; }
  Box3d defaultWorldBox() const override { return box_; }
  Feature smallestFeature() const override { return {voxel_, "voxel size"}; }
  std::unique_ptr<SourceScratch> makeScratch() const override {
    return std::make_unique<VolumeScratch>(*volume_);
  }
  Value evaluate(const Vec3d& d, bool gradient, bool, SourceScratch* scratch,
                 const RaySample*) const override {
    VolumeSampler& s = static_cast<VolumeScratch*>(scratch)->sampler;
    const Vec3d index = (d - origin_) * (1.0 / voxel_);
    if (!gradient) return {s.sample(index), {}, {}};
    const ValueGradient vg = s.sampleGradient(index);
    return {vg.value, vg.gradient * (1.0 / voxel_), {}};
  }

 private:
  std::shared_ptr<const VolumeData> volume_;
  Vec3d origin_;
  double voxel_;
  Box3d box_;
};

// A procedural field's smallest feature in its normalised coordinates: none for a constant (a
// clipping box must not set the step), the finest octave's lattice cell for random, 1/256 of
// the box for the shapes (each a single smooth feature of the box's size).
Feature proceduralFeature(const ProceduralField& f) {
  switch (f.kind()) {
    case ProceduralField::Kind::Constant:
      return {};
    case ProceduralField::Kind::Random: {
      const RandomFieldParams& p = f.randomParams();
      return {1.0 / ((p.resolution - 1) * std::pow(p.lacunarity, p.octaves - 1)),
              "finest lattice cell of the random field"};
    }
    default:
      return {1.0 / 256.0, "1/256 of the " + f.name() + " field's box"};
  }
}

class ProceduralSource final : public Source {
 public:
  explicit ProceduralSource(const ProceduralField& f) : field_(f) {}
  const Box3d& dataBox() const override { return unit_; }
  Box3d defaultWorldBox() const override { return unit_; }
  Feature smallestFeature() const override { return proceduralFeature(field_); }
  Value evaluate(const Vec3d& d, bool gradient, bool, SourceScratch*,
                 const RaySample*) const override {
    if (!gradient) return {field_.value(d), {}, {}};
    const ValueGradient vg = field_.valueGradient(d);
    return {vg.value, vg.gradient, {}};
  }

 private:
  ProceduralField field_;
  Box3d unit_ = unitBox();
};

// The points' colours, their own or a property's, blend with the value's kernel weights.
bool blendsPointColours(const SceneNode& n) {
  return n.color.kind == ColorSpec::Kind::PerPoint || n.color.kind == ColorSpec::Kind::Property;
}

// The ray's point at t in the instance's data frame, mapped as evaluateNode and
// evaluateTerminal map a sample.
Vec3d placeSample(const SweptTerminal& s, double t, const SceneContext::Impl& c) {
  Vec3d p = c.rayOrigin + c.rayDirection * t;
  for (const Affine3* m : s.path)
    p = m->apply(p);
  return s.node->worldToData.apply(p);
}

// The run's positions in the instance's data frame, and whether each is on the instance's ray.
void placeRun(const SweptTerminal& s, const detail::RaySweep& sweep, std::span<const double> t,
              const SceneContext::Impl& c, PointRun& run) {
  run.t.assign(t.begin(), t.end());
  run.q.resize(t.size());
  run.onRay.resize(t.size());
  for (std::size_t j = 0; j < t.size(); ++j) {
    run.q[j] = placeSample(s, t[j], c);
    run.onRay[j] = sweep.passes(t[j], run.q[j]);
  }
}

// Prepares run i of `set`: its sweep collects the balls over the run (unless its last collect
// covers it; a sweep that cannot, having gone past, leaves the run to index queries) and the
// samples are placed in the instance's frame.
void prepareRun(std::size_t i, SceneContext::Impl::RunSet& set, SceneContext::Impl& c) {
  const auto start = std::chrono::steady_clock::now();
  PointRun& run = set.runs[i];
  run.pending = false;
  const std::span<const double> t = set.t;
  detail::RaySweep& sweep = c.sweeps[i];
  if (sweep.covers(t.front(), t.back()) || sweep.collect(t.front(), t.back())) {
    const SweptTerminal& s = (*c.swept)[i];
    placeRun(s, sweep, t, c, run);
    run.gradient = set.flags & kEvalGradient;
    run.color = (set.flags & kEvalColor) && blendsPointColours(*s.node);
    PointSource::prepare(sweep, run);
    ++c.counters.runs;
    c.counters.runBalls += run.balls.size();
  }
  c.counters.traversalNanos += nanosSince(start);
}

VolumeSample evaluateTerminal(const SceneNode& n, const Vec3d& p, unsigned flags,
                              SceneContext::Impl& ctx) {
  const bool wantColor = flags & kEvalColor, wantGradient = flags & kEvalGradient;
  const bool perPoint = wantColor && blendsPointColours(n);
  ++ctx.counters.terminalEvaluations;
  if (wantColor) ++ctx.counters.colorEvaluations;
  const Vec3d d = n.worldToData.apply(p);
  // The run of the instance this evaluation is in: the one whose ray passes through d, at the
  // position the run holds for this sample.
  RaySample ray{nullptr, ctx.runSample};
  if (ctx.runSample != SceneContext::Impl::kNoRun)
    for (std::size_t i = n.sweepBegin; i < n.sweepBegin + n.sweepCount && !ray.run; ++i) {
      PointRun& r = ctx.runSet->runs[i];
      // An instance's run is prepared when a sample of it is first evaluated in that instance.
      if (r.pending && placeSample((*ctx.swept)[i], ctx.runSet->t[ray.j], ctx) == d)
        prepareRun(i, *ctx.runSet, ctx);
      if (r.filled && r.onRay[ray.j] && r.q[ray.j] == d) ray.run = &r;
    }
  const Source::Value f = n.source->evaluate(
      d, wantGradient, perPoint, ctx.scratch[n.source->slot].get(), ray.run ? &ray : nullptr);
  VolumeSample s;
  if (f.outside) return s;
  double dOdF;
  if (n.opacity) {
    s.opacity = (*n.opacity)(f.value);
    dOdF = wantGradient ? n.opacity->slope(f.value) : 0.0;
  } else {
    s.opacity = clamp01(f.value);
    dOdF = f.value > 0.0 && f.value < 1.0 ? 1.0 : 0.0;
  }
  if (wantGradient) {
    const Vec3d& k = n.worldToData.scale();  // ∂d/∂p per axis
    s.gradient = Vec3d{f.gradient.x * k.x, f.gradient.y * k.y, f.gradient.z * k.z} * dOdF;
  }
  if (wantColor) {
    switch (n.color.kind) {
      case ColorSpec::Kind::Constant:
        s.color = n.color.constant;
        break;
      case ColorSpec::Kind::Transfer:
        s.color = (*n.color.transfer)(f.value);
        break;
      case ColorSpec::Kind::PerPoint:
      case ColorSpec::Kind::Property:
        s.color = f.color;
        break;
    }
  }
  return s;
}

// Evaluates node n at p (in n's parent frame). `present` is false when p lies outside n's box.
VolumeSample evaluateNode(const SceneNode& n, const Vec3d& parentP, unsigned flags,
                          SceneContext::Impl& ctx, bool& present) {
  const Vec3d p = n.transformed ? n.fromParent.apply(parentP) : parentP;
  if (!n.localBox.contains(p)) {
    ++ctx.counters.boxSkips;
    present = false;
    return {};
  }
  ++ctx.counters.nodeVisits;
  present = true;
  VolumeSample s;
  bool childPresent = false;
  switch (n.kind) {
    case SceneNode::Kind::Terminal:
      s = evaluateTerminal(n, p, flags, ctx);
      break;
    case SceneNode::Kind::Group:
      s = evaluateNode(*n.children[0], p, flags, ctx, present);
      break;
    case SceneNode::Kind::Operator: {
      const CvgOperatorRule& rule = *n.rule;
      present = false;
      for (std::size_t i = 0; i < n.children.size(); ++i) {
        const unsigned operandFlags = i == 0 || rule.laterColoursUsed ? flags : flags & ~kEvalColor;
        const VolumeSample v = evaluateNode(*n.children[i], p, operandFlags, ctx, childPresent);
        if (!childPresent) {
          if (rule.absent == CvgAbsentRule::Empties ||
              (rule.absent == CvgAbsentRule::FirstDecides && i == 0)) {
            present = false;
            return {};
          }
          continue;  // left out
        }
        s = present ? rule.combine(s, v) : v;
        present = true;
        if (rule.stopsAtZero && s.opacity == 0.0) break;
      }
      break;
    }
  }
  if (!present) return {};
  if (n.transformed && (flags & kEvalGradient))
    s.gradient = n.fromParent.applyLinearTransposed(s.gradient);
  return s;
}

}  // namespace

std::unique_ptr<Source> makePointSource(std::shared_ptr<const InfluenceIndex> index,
                                        const Kernel& kernel, const Blend& blend,
                                        std::shared_ptr<const OccupancyGrid> occupancy,
                                        std::shared_ptr<const detail::LazyRayGrid> rayGrid) {
  return std::make_unique<PointSource>(std::move(index), kernel, blend, std::move(occupancy),
                                       std::move(rayGrid));
}
std::unique_ptr<Source> makeVolumeSource(std::shared_ptr<const VolumeData> volume,
                                         const std::optional<Affine3>& frame) {
  return std::make_unique<VolumeSource>(std::move(volume), frame);
}
std::unique_ptr<Source> makeDelaunaySource(std::shared_ptr<const DelaunayField> field) {
  return std::make_unique<DelaunaySource>(std::move(field));
}

std::unique_ptr<Source> makeRasterSource(std::shared_ptr<const VolumeData> raster,
                                         const Vec3d& origin, double voxel) {
  return std::make_unique<RasterSource>(std::move(raster), origin, voxel);
}
std::unique_ptr<Source> makeProceduralSource(const ProceduralField& field) {
  return std::make_unique<ProceduralSource>(field);
}

namespace {

// The scene at a world position: the root's evaluation, counted as a sample.
VolumeSample evaluateRoot(const SceneNode* root, const Vec3d& world, unsigned flags,
                          SceneContext::Impl& c) {
  ++c.counters.samples;
  if (!root) return {};
  bool present = false;
  VolumeSample s = evaluateNode(*root, world, flags, c, present);
  // Where the scene has O = 0 nothing is there: colour (0, 0, 0), whatever an object's colour or
  // an operator gives there; the one empty-space colour, as outside every box and as a point
  // field's blend where no point reaches (pbvo-probe --points).
  if (!(s.opacity > 0)) s.color = {};
  return s;
}

}  // namespace

SceneContext::SceneContext(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SceneContext::~SceneContext() = default;

SceneCounters SceneContext::counters() const {
  SceneCounters c = impl_->counters;
  for (const SourceScratch* s : impl_->pointScratch) {
    const auto& p = *static_cast<const PointScratch*>(s);
    c.pointQueries += p.query.queries;
    c.candidates += p.query.candidates;
    c.influences += p.influences;
    c.sweptQueries += p.sweptQueries;
    c.runInfluences += p.scattered;
    c.scatterNanos += p.scatterNanos;
  }
  for (const detail::RaySweep& s : impl_->sweeps)
    c.chords += s.chords();
  for (const SourceScratch* s : impl_->delaunayScratch) {
    const DelaunayField::Walk& w = static_cast<const DelaunayScratch*>(s)->walk;
    c.delaunaySamples += w.samples;
    c.delaunayCells += w.cellsVisited;
  }
  return c;
}

Scene::Scene(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {
  // Every instance of a point terminal gets a sweep (it follows the ray in that instance's
  // frame), up to kMaxSweptInstances per scene; the instances beyond query their indexes.
  constexpr std::size_t kMaxSweptInstances = 64;
  std::map<SceneNode*, std::vector<SweptTerminal>> instances;
  std::size_t count = 0;
  std::vector<const Affine3*> path;
  std::function<void(SceneNode&, const Affine3&)> walk = [&](SceneNode& n, const Affine3& toLocal) {
    const Affine3 worldToLocal = n.transformed ? n.fromParent * toLocal : toLocal;
    if (n.transformed) path.push_back(&n.fromParent);
    if (n.kind == SceneNode::Kind::Terminal) {
      if (n.source->rayGrid() && count < kMaxSweptInstances) {
        instances[&n].push_back({&n, worldToLocal, path});
        ++count;
      }
    } else {
      for (const SceneNode* c : n.children)
        walk(const_cast<SceneNode&>(*c), worldToLocal);
    }
    if (n.transformed) path.pop_back();
  };
  if (impl_->root) walk(const_cast<SceneNode&>(*impl_->root), Affine3{});
  for (auto& [node, swept] : instances) {
    node->sweepBegin = impl_->sweeps.size();
    node->sweepCount = swept.size();
    for (SweptTerminal& t : swept)
      impl_->sweeps.push_back(std::move(t));
  }
}
Scene::~Scene() = default;

VolumeSample Scene::evaluate(const Vec3d& world, unsigned flags, SceneContext& ctx) const {
  return evaluateRoot(impl_->root, world, flags, *ctx.impl_);
}

double Scene::prepareRays() const {
  const auto start = std::chrono::steady_clock::now();
  for (const SweptTerminal& s : impl_->sweeps)
    s.node->source->rayGrid()->get();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Scene::beginRay(const Vec3d& origin, const Vec3d& direction, double tmin, double tmax,
                     SceneContext& ctx) const {
  SceneContext::Impl& c = *ctx.impl_;
  c.rayOrigin = origin;
  c.rayDirection = direction;
  for (std::size_t i = 0; i < impl_->sweeps.size(); ++i) {
    const SweptTerminal& s = impl_->sweeps[i];
    const BoxMap& toData = s.node->worldToData;
    const Vec3d o = toData.apply(s.worldToLocal.apply(origin));
    const Vec3d d = s.worldToLocal.applyLinear(direction), k = toData.scale();
    const auto& source = static_cast<const PointSource&>(*s.node->source);
    c.sweeps[i].begin(source.rayGrid()->get(), source.points(), o,
                      {d.x * k.x, d.y * k.y, d.z * k.z}, tmin, tmax);
  }
}

namespace {

// Makes the point runs of `set` the runs of the samples t, each prepared when the graph first
// reaches its instance (prepareRun).
void fillRuns(std::span<const double> t, unsigned flags, SceneContext::Impl::RunSet& set) {
  if (t.size() > kMaxRunSamples)
    throw Error("Scene::startRun: a run of " + std::to_string(t.size()) + " samples (at most " +
                std::to_string(kMaxRunSamples) + ")");
  set.t.assign(t.begin(), t.end());
  set.flags = flags;
  for (PointRun& run : set.runs) {
    run.pending = !t.empty();
    run.filled = false;
  }
}

// Sample j of `set`, through the graph as Scene::evaluate takes it.
VolumeSample evaluateInRun(const SceneNode* root, SceneContext::Impl::RunSet& set,
                           std::size_t j, unsigned flags, SceneContext::Impl& c) {
  if (j >= set.t.size())
    throw Error("Scene::evaluateRunSample: sample " + std::to_string(j) + " of a run of " +
                std::to_string(set.t.size()));
  c.runSet = &set;
  c.runSample = j;
  const VolumeSample s = evaluateRoot(root, c.rayOrigin + c.rayDirection * set.t[j], flags, c);
  c.runSet = nullptr;
  c.runSample = SceneContext::Impl::kNoRun;
  return s;
}

}  // namespace

void Scene::startRun(std::span<const double> t, unsigned flags, SceneContext& ctx) const {
  fillRuns(t, flags, ctx.impl_->lattice);
}

VolumeSample Scene::evaluateRunSample(std::size_t j, unsigned flags, SceneContext& ctx) const {
  return evaluateInRun(impl_->root, ctx.impl_->lattice, j, flags, *ctx.impl_);
}

void Scene::evaluateRun(std::span<const double> t, unsigned flags, SceneContext& ctx,
                        std::span<VolumeSample> out) const {
  if (out.size() != t.size())
    throw Error("Scene::evaluateRun: " + std::to_string(t.size()) + " samples for " +
                std::to_string(out.size()) + " results");
  startRun(t, flags, ctx);
  for (std::size_t j = 0; j < t.size(); ++j)
    out[j] = evaluateRunSample(j, flags, ctx);
}

VolumeSample Scene::evaluateOnRay(double t, unsigned flags, SceneContext& ctx) const {
  SceneContext::Impl& c = *ctx.impl_;
  fillRuns({&t, 1}, flags, c.side);
  return evaluateInRun(impl_->root, c.side, 0, flags, c);
}

std::unique_ptr<SceneContext> Scene::makeContext() const {
  auto impl = std::make_unique<SceneContext::Impl>();
  impl->scratch.resize(impl_->sources.size());
  impl->sweeps.resize(impl_->sweeps.size());
  impl->swept = &impl_->sweeps;
  impl->lattice.runs.resize(impl_->sweeps.size());
  impl->side.runs.resize(impl_->sweeps.size());
  for (const auto& s : impl_->sources) {
    impl->scratch[s->slot] = s->makeScratch();
    if (dynamic_cast<PointScratch*>(impl->scratch[s->slot].get()))
      impl->pointScratch.push_back(impl->scratch[s->slot].get());
    if (dynamic_cast<DelaunayScratch*>(impl->scratch[s->slot].get()))
      impl->delaunayScratch.push_back(impl->scratch[s->slot].get());
  }
  return std::unique_ptr<SceneContext>(new SceneContext(std::move(impl)));
}

Box3d Scene::bounds() const {
  return impl_->root ? impl_->root->parentBox : Box3d{};
}
double Scene::smallestFeature() const {
  return impl_->smallestFeature;
}
const std::string& Scene::smallestFeatureOrigin() const {
  return impl_->smallestFeatureOrigin;
}
ProjectionSource Scene::projectionSource() const {
  const std::string why = (impl_->path.empty() ? "" : impl_->path + ": ") +
                          "render mode project integrates one point object's field along rays: ";
  Affine3 worldToLocal;
  const SceneNode* node = impl_->root;
  while (node && node->kind == SceneNode::Kind::Group) {
    if (node->transformed) worldToLocal = node->fromParent * worldToLocal;
    node = node->children.empty() ? nullptr : node->children.front();
  }
  if (!node) throw Error(why + "the scene has no object");
  if (node->kind == SceneNode::Kind::Operator)
    throw Error(why + "the scene's root is the CVG operator " + node->name +
                ", which combines opacities pointwise (max, min, clamped sums), not field values");
  const PointField* field = node->source->pointField();
  if (!field)
    throw Error(why + "object '" + node->name +
                "' is not a point object with a kernel field (a volume, procedural or Delaunay "
                "field has no exact line integral here)");
  const Blend::Rule rule = field->blend().rule();
  if (rule != Blend::Rule::Sum && rule != Blend::Rule::Sph)
    throw Error(why + "points '" + node->name + "' have blend " +
                std::string(field->blend().name()) +
                ", a pointwise quotient of sums; project needs a blend linear in the values: "
                "sum (Eq. 1) or sph");
  const BoxMap& m = node->worldToData;
  const Affine3 toData = Affine3::translation(m.to().lo) * Affine3::scaling(m.scale()) *
                         Affine3::translation(m.from().lo * -1.0);
  return {node->name, field, toData * worldToLocal};
}

std::vector<double> Scene::sampleField(const std::string& id, int n) const {
  if (n < 1 || n > 256) throw Error("sampleField: n must be in [1, 256], got " + std::to_string(n));
  const auto node = std::ranges::find_if(impl_->nodes, [&](const auto& m) {
    return m->kind == SceneNode::Kind::Terminal && m->name == id;
  });
  if (node == impl_->nodes.end())
    throw Error("no reachable terminal object '" + id + "' in the scene");
  const Source& source = *(*node)->source;
  const Box3d& box = source.dataBox();
  const auto count = static_cast<std::size_t>(n);
  std::vector<double> values(count * count * count);
  std::vector<char> inside(values.size(), 0);
  tbb::parallel_for(std::size_t{0}, count, [&](std::size_t k) {
    const std::unique_ptr<SourceScratch> scratch = source.makeScratch();
    for (std::size_t j = 0; j < count; ++j)
      for (std::size_t i = 0; i < count; ++i) {
        const auto at = [&](int a, std::size_t c) {
          return box.lo[a] + (static_cast<double>(c) + 0.5) / count * (box.hi[a] - box.lo[a]);
        };
        const Source::Value v =
            source.evaluate({at(0, i), at(1, j), at(2, k)}, false, false, scratch.get(), nullptr);
        const std::size_t slot = (k * count + j) * count + i;
        values[slot] = v.value;
        inside[slot] = !v.outside;
      }
  });
  std::vector<double> out;
  for (std::size_t s = 0; s < values.size(); ++s)
    if (inside[s]) out.push_back(values[s]);
  return out;
}

const CameraSpec& Scene::camera() const {
  return impl_->camera;
}
const RenderSpec& Scene::render() const {
  return impl_->render;
}
bool Scene::timeSeries() const {
  return impl_->timeSeries;
}

int Scene::frame() const {
  return impl_->frame;
}

const AnimationSpec& Scene::animation() const {
  return impl_->animation;
}
const SceneStats& Scene::stats() const {
  return impl_->stats;
}
const std::string& Scene::path() const {
  return impl_->path;
}

// The renderer evaluates only samples inside these instances (render.hpp) and takes O = 0
// elsewhere: exact only while every operator preserves "O = 0 outside every terminal" (cvg.hpp).
static_assert(std::ranges::all_of(kCvgOperators, &CvgOperatorRule::preservesZeroOutside),
              "an operator without preservesZeroOutside needs the renderer to stop skipping");

std::vector<TerminalInstance> Scene::terminalInstances(bool occupancy, bool valueRanges) const {
  std::vector<TerminalInstance> out;
  constexpr std::size_t kMaxInstances = 1000000;
  std::function<void(const SceneNode&, const Affine3&)> walk = [&](const SceneNode& n,
                                                                   const Affine3& parentToWorld) {
    const Affine3 toWorld = n.transformed ? parentToWorld * n.toParent : parentToWorld;
    if (n.kind == SceneNode::Kind::Terminal) {
      if (out.size() >= kMaxInstances)
        throw Error("scene: more than " + std::to_string(kMaxInstances) + " terminal instances");
      TerminalInstance inst{n.name, n.localBox, toWorld, n.source->dataBox(), {}, {}};
      if (const Affine3* f = n.source->indexToData()) inst.indexToData = *f;
      const double emptyOpacity = n.opacity ? (*n.opacity)(0.0) : 0.0;
      const BoxMap map = n.worldToData;
      const auto walkGrid = [map](const OccupancyGrid& grid, const Vec3d& o, const Vec3d& d,
                                  double tmin, double tmax,
                                  const std::function<void(double, double)>& emit) {
        const Vec3d& k = map.scale();
        grid.forEachOccupiedSegment(map.apply(o), {d.x * k.x, d.y * k.y, d.z * k.z}, tmin, tmax,
                                    emit);
      };
      const OccupancyGrid* grid = occupancy ? n.source->occupancy() : nullptr;
      const ValueRanges* ranges = valueRanges ? n.source->valueRanges() : nullptr;
      if (grid && emptyOpacity == 0.0) {
        inst.occupied = [grid, walkGrid](const Vec3d& o, const Vec3d& d, double tmin, double tmax,
                                         const std::function<void(double, double)>& emit) {
          walkGrid(*grid, o, d, tmin, tmax, emit);
        };
      } else if (ranges) {
        // Exact value-range skipping: the cells where the opacity is 0 for every value the
        // bounds allow (O = clamp(V) without a transfer function).
        std::vector<std::uint8_t> marks(ranges->cells.size());
        for (std::size_t c = 0; c < marks.size(); ++c) {
          const auto [lo, hi] = ranges->cells[c];
          marks[c] = (n.opacity ? n.opacity->maxOver(lo, hi) : hi) > 0.0;
        }
        auto grid = std::make_shared<const OccupancyGrid>(ranges->box, ranges->resolution,
                                                          std::move(marks));
        inst.occupied = [grid, walkGrid](const Vec3d& o, const Vec3d& d, double tmin, double tmax,
                                         const std::function<void(double, double)>& emit) {
          walkGrid(*grid, o, d, tmin, tmax, emit);
        };
      }
      out.push_back(std::move(inst));
      return;
    }
    for (const SceneNode* c : n.children)
      walk(*c, toWorld);
  };
  if (impl_->root) walk(*impl_->root, Affine3{});
  return out;
}

}  // namespace pbvo
