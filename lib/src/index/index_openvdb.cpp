// Influence indexes on OpenVDB: an influence grid (voxel -> points whose ball touches it),
// tools::ParticleAtlas and tools::PointIndexGrid (both with an exact filter).
#include <openvdb/openvdb.h>
#include <openvdb/tools/ParticleAtlas.h>
#include <openvdb/tools/PointIndexGrid.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "index/index_factories.hpp"
#include "pbvo/error.hpp"
#include "pbvo/format.hpp"
#include "core/spec.hpp"
#include "volume/volume_impl.hpp"

namespace pbvo::detail {

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The particle/point array interface of OpenVDB's tools over a PointSet, scaled by a power of two
// (exactly) so that the largest radius is about 1: OpenVDB refuses transforms with voxels below
// ~1e-5, which tiny radii would otherwise need.
class Particles {
 public:
  using PosType = openvdb::Vec3R;
  using ScalarType = double;
  using value_type = openvdb::Vec3R;
  explicit Particles(const PointSet& ps)
      : ps_(ps), scale_(std::exp2(std::round(-std::log2(ps.maxRadius())))) {}
  std::size_t size() const { return ps_.size(); }
  void getPos(std::size_t n, openvdb::Vec3R& xyz) const { xyz = scaled(ps_.positions()[n]); }
  void getRadius(std::size_t n, double& r) const { r = ps_.radii()[n] * scale_; }
  openvdb::Vec3d scaled(const Vec3d& p) const {
    return openvdb::Vec3d(p.x * scale_, p.y * scale_, p.z * scale_);
  }
  double scale() const { return scale_; }

 private:
  const PointSet& ps_;
  double scale_;
};

// Search radii are inflated by this relative margin so that OpenVDB's own distance arithmetic
// never drops a point that the shared predicate keeps; the exact filter removes the extras.
constexpr double kSearchMargin = 1e-9;

// ------------------------------------------------------------------------ influence grid
class VdbGridIndex final : public InfluenceIndex {
 public:
  VdbGridIndex(std::shared_ptr<const PointSet> points, double voxel, std::size_t memoryLimit)
      : InfluenceIndex(std::move(points)), h_(voxel) {
    initializeOpenVdb();
    const auto start = Clock::now();
    const PointSet& ps = *points_;
    // (voxel, point) pairs of every ball-voxel overlap, from all threads, then sorted.
    struct Pair {
      openvdb::Coord ijk;
      std::uint32_t point;
    };
    tbb::enumerable_thread_specific<std::vector<Pair>> local;
    std::atomic<std::size_t> total{0};
    const std::size_t maxPairs = memoryLimit / (sizeof(Pair) + sizeof(std::uint32_t));
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, ps.size(), 1024),
        [&](const tbb::blocked_range<std::size_t>& r) {
          auto& out = local.local();
          std::size_t added = 0;
          for (std::size_t i = r.begin(); i != r.end(); ++i) {
            const Vec3d& p = ps.positions()[i];
            const double rad = ps.radii()[i];
            int lo[3], hi[3];
            for (int a = 0; a < 3; ++a) {
              lo[a] = cell(p[a] - rad);
              hi[a] = cell(p[a] + rad);
            }
            for (int z = lo[2]; z <= hi[2]; ++z)
              for (int y = lo[1]; y <= hi[1]; ++y)
                for (int x = lo[0]; x <= hi[0]; ++x)
                  if (boxDistance2(p, voxelBox(x, y, z)) < rad * rad) {
                    out.push_back({openvdb::Coord(x, y, z), static_cast<std::uint32_t>(i)});
                    ++added;
                  }
          }
          if (total += added; total > maxPairs)
            throw Error("vdb-grid: construction would exceed the memory limit of " +
                        std::to_string(memoryLimit) +
                        " bytes; raise it (vdb-grid:memory=...) or use a larger voxel");
        });
    std::vector<Pair> pairs;
    pairs.reserve(total);
    for (auto& v : local)
      pairs.insert(pairs.end(), v.begin(), v.end());
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
      return a.ijk < b.ijk || (a.ijk == b.ijk && a.point < b.point);
    });
    grid_ = openvdb::Int32Grid::create(-1);
    auto acc = grid_->getAccessor();
    indices_.reserve(pairs.size());
    for (std::size_t k = 0; k < pairs.size();) {
      std::size_t e = k;
      while (e < pairs.size() && pairs[e].ijk == pairs[k].ijk)
        ++e;
      if (offsets_.size() >= static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
        throw Error("vdb-grid: more than 2^31 occupied voxels; use a larger voxel");
      acc.setValue(pairs[k].ijk, static_cast<std::int32_t>(offsets_.size()));
      offsets_.push_back(indices_.size());
      for (std::size_t j = k; j < e; ++j)
        indices_.push_back(pairs[j].point);
      k = e;
    }
    offsets_.push_back(indices_.size());
    stats_.name = "vdb-grid";
    stats_.parameters = "vdb-grid:voxel=" + formatDouble(h_);
    stats_.bytes = grid_->memUsage() + offsets_.capacity() * sizeof(std::uint64_t) +
                   indices_.capacity() * sizeof(std::uint32_t);
    stats_.nodes = offsets_.size() - 1;
    stats_.terminalNodes = stats_.nonEmptyTerminalNodes = offsets_.size() - 1;
    stats_.storedIndices = indices_.size();
    stats_.minPointsPerLeaf = indices_.size();
    for (std::size_t c = 0; c + 1 < offsets_.size(); ++c) {
      const std::size_t n = offsets_[c + 1] - offsets_[c];
      stats_.minPointsPerLeaf = std::min(stats_.minPointsPerLeaf, n);
      stats_.maxPointsPerLeaf = std::max(stats_.maxPointsPerLeaf, n);
    }
    stats_.buildSeconds = secondsSince(start);
  }

  void query(const Vec3d& q, QueryContext& ctx) const override {
    ctx.result.clear();
    ++ctx.queries;
    if (!isFinite(q)) return;
    struct Acc final : QueryContext::Scratch {
      explicit Acc(const openvdb::Int32Grid& g) : acc(g.getConstAccessor()) {}
      openvdb::Int32Grid::ConstAccessor acc;
    };
    auto& acc = scratch<Acc>(ctx, [&] { return std::make_unique<Acc>(*grid_); }).acc;
    int c[3];
    for (int a = 0; a < 3; ++a) {
      const double f = std::floor(q[a] / h_);
      if (!(std::fabs(f) < 2e9)) return;  // far outside every ball
      c[a] = static_cast<int>(f);
      // The voxel's box, computed as at build time, must contain q (rounding of q / h).
      if (q[a] < c[a] * h_) --c[a];
      if (q[a] > (c[a] + 1) * h_) ++c[a];
    }
    std::int32_t id;
    if (!acc.probeValue(openvdb::Coord(c[0], c[1], c[2]), id)) return;
    const std::uint64_t b = offsets_[static_cast<std::size_t>(id)],
                        e = offsets_[static_cast<std::size_t>(id) + 1];
    ctx.candidates += e - b;
    for (std::uint64_t k = b; k < e; ++k)
      test(q, indices_[k], ctx);
  }
  IndexStats stats() const override { return stats_; }

 private:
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
  openvdb::Int32Grid::Ptr grid_;
  std::vector<std::uint64_t> offsets_;
  std::vector<std::uint32_t> indices_;
  IndexStats stats_;
};

// ------------------------------------------------------------------------ ParticleAtlas
// The atlas partitions the particles into levels of similar radii, each a PointIndexGrid. Its
// iterator reports the particles whose ball meets the query sphere; with query radius 0 (the
// default of `mode=iterator`) that is every ball containing q. Measured by `pbvo-bench
// --sections atlas` (OpenVDB 10.0, bunny and radii over three decades, 240000 queries, query
// radii 0 to 4 r_max): no influencer missed, but particles reported several times at small
// radii, hence the unique below. The default `mode=levels` queries every level's grid within
// that level's largest radius instead. Both filter exactly.
class ParticleAtlasIndex final : public InfluenceIndex {
 public:
  ParticleAtlasIndex(std::shared_ptr<const PointSet> points, bool iteratorMode, double searchFactor)
      : InfluenceIndex(std::move(points)), particles_(*points_), iteratorMode_(iteratorMode) {
    initializeOpenVdb();
    const auto start = Clock::now();
    search_ = searchFactor * points_->maxRadius() * particles_.scale();
    // Level 0's voxels are at least 1e-3 of the largest radius (OpenVDB's smallest voxel ~1e-5).
    atlas_ = openvdb::tools::ParticleIndexAtlas::create(
        particles_,
        std::max(points_->minRadius(), 1e-3 * points_->maxRadius()) * particles_.scale());
    stats_.name = "particle-atlas";
    stats_.parameters = iteratorMode
                            ? "particle-atlas:mode=iterator,search=" + formatDouble(searchFactor)
                            : "particle-atlas:mode=levels";
    for (std::size_t l = 0; l < atlas_->levels(); ++l)
      stats_.bytes += atlas_->pointIndexGrid(l).memUsage();
    stats_.nodes = atlas_->levels();
    stats_.buildSeconds = secondsSince(start);
  }
  void query(const Vec3d& q, QueryContext& ctx) const override {
    ctx.result.clear();
    ++ctx.queries;
    if (!isFinite(q)) return;
    const openvdb::Vec3d sq = particles_.scaled(q);
    if (iteratorMode_) {
      struct It final : QueryContext::Scratch {
        explicit It(const openvdb::tools::ParticleIndexAtlas& a) : it(a) {}
        openvdb::tools::ParticleIndexAtlas::Iterator it;
      };
      auto& it = scratch<It>(ctx, [&] { return std::make_unique<It>(*atlas_); }).it;
      it.worldSpaceSearchAndUpdate(sq, search_ * (1 + kSearchMargin), particles_);
      for (; it; ++it) {
        ++ctx.candidates;
        test(q, static_cast<std::uint32_t>(*it), ctx);
      }
      // With a small query radius the iterator reports some particles several times.
      sortResult(ctx);
      ctx.result.erase(std::unique(ctx.result.begin(), ctx.result.end()), ctx.result.end());
      return;
    } else {
      using Iterator = openvdb::tools::PointIndexIterator<openvdb::tools::PointIndexTree>;
      struct Levels final : QueryContext::Scratch {
        std::vector<std::unique_ptr<Iterator::ConstAccessor>> acc;
        Iterator it;
      };
      auto& s = scratch<Levels>(ctx, [&] {
        auto l = std::make_unique<Levels>();
        for (std::size_t n = 0; n < atlas_->levels(); ++n)
          l->acc.push_back(
              std::make_unique<Iterator::ConstAccessor>(atlas_->pointIndexGrid(n).tree()));
        return l;
      });
      for (std::size_t n = 0; n < atlas_->levels(); ++n) {
        const auto& grid = atlas_->pointIndexGrid(n);
        s.it.worldSpaceSearchAndUpdate(sq, atlas_->maxRadius(n) * (1 + kSearchMargin), *s.acc[n],
                                       particles_, grid.transform());
        for (; s.it; ++s.it) {
          ++ctx.candidates;
          test(q, static_cast<std::uint32_t>(*s.it), ctx);
        }
      }
    }
    sortResult(ctx);
  }
  IndexStats stats() const override { return stats_; }

 private:
  Particles particles_;
  bool iteratorMode_;
  double search_;
  openvdb::tools::ParticleIndexAtlas::Ptr atlas_;
  IndexStats stats_;
};

// ------------------------------------------------------------------------ PointIndexGrid
class PointIndexGridIndex final : public InfluenceIndex {
 public:
  PointIndexGridIndex(std::shared_ptr<const PointSet> points, double voxel)
      : InfluenceIndex(std::move(points)), particles_(*points_) {
    initializeOpenVdb();
    const auto start = Clock::now();
    xform_ = openvdb::math::Transform::createLinearTransform(voxel * particles_.scale());
    grid_ =
        openvdb::tools::createPointIndexGrid<openvdb::tools::PointIndexGrid>(particles_, *xform_);
    stats_.name = "point-index-grid";
    stats_.parameters = "point-index-grid:voxel=" + formatDouble(voxel);
    stats_.bytes = grid_->memUsage();
    stats_.buildSeconds = secondsSince(start);
  }
  void query(const Vec3d& q, QueryContext& ctx) const override {
    ctx.result.clear();
    ++ctx.queries;
    if (!isFinite(q)) return;
    using Iterator = openvdb::tools::PointIndexIterator<openvdb::tools::PointIndexTree>;
    struct It final : QueryContext::Scratch {
      explicit It(const openvdb::tools::PointIndexGrid& g) : acc(g.tree()) {}
      Iterator::ConstAccessor acc;
      Iterator it;
    };
    auto& s = scratch<It>(ctx, [&] { return std::make_unique<It>(*grid_); });
    s.it.worldSpaceSearchAndUpdate(particles_.scaled(q),
                                   points_->maxRadius() * particles_.scale() * (1 + kSearchMargin),
                                   s.acc, particles_, *xform_);
    for (; s.it; ++s.it) {
      ++ctx.candidates;
      test(q, static_cast<std::uint32_t>(*s.it), ctx);
    }
    sortResult(ctx);
  }
  IndexStats stats() const override { return stats_; }

 private:
  Particles particles_;
  openvdb::math::Transform::Ptr xform_;
  openvdb::tools::PointIndexGrid::Ptr grid_;
  IndexStats stats_;
};

double positive(Spec& spec, const char* key, double fallback) {
  const double v = spec.number(key, fallback);
  if (!(v > 0)) throw Error(std::string("index: ") + key + " must be > 0, got " + formatDouble(v));
  return v;
}

}  // namespace

std::unique_ptr<InfluenceIndex> makeVdbGridIndex(std::shared_ptr<const PointSet> points,
                                                 Spec& spec) {
  const double mean =
      std::accumulate(points->radii().begin(), points->radii().end(), 0.0) / points->size();
  const double voxel = positive(spec, "voxel", mean);
  const auto memory =
      static_cast<std::size_t>(spec.bytes("memory", static_cast<double>(std::size_t{4} << 30)));
  spec.finish("voxel, memory");
  return std::make_unique<VdbGridIndex>(std::move(points), voxel, memory);
}

std::unique_ptr<InfluenceIndex> makeParticleAtlasIndex(std::shared_ptr<const PointSet> points,
                                                       Spec& spec) {
  const std::string mode = spec.text("mode", "levels");
  if (mode != "levels" && mode != "iterator")
    throw Error("index particle-atlas: mode must be levels or iterator, got '" + mode + "'");
  const double search = spec.number("search", 0.0);
  if (!(search >= 0))
    throw Error("index particle-atlas: search must be >= 0, got " + formatDouble(search));
  spec.finish("mode, search");
  return std::make_unique<ParticleAtlasIndex>(std::move(points), mode == "iterator", search);
}

std::unique_ptr<InfluenceIndex> makePointIndexGridIndex(std::shared_ptr<const PointSet> points,
                                                        Spec& spec) {
  const double voxel = positive(spec, "voxel", points->maxRadius());
  spec.finish("voxel");
  return std::make_unique<PointIndexGridIndex>(std::move(points), voxel);
}

}  // namespace pbvo::detail
