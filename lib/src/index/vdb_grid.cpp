// The VDB influence grid: a sparse OpenVDB tree whose voxels list the points whose ball touches
// them, the OpenVDB counterpart of the octree.
#include <openvdb/openvdb.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>

#include "index/build_timer.hpp"
#include "index/index_spec.hpp"
#include "index/index_types.hpp"
#include "pbvo/error.hpp"
#include "pbvo/format.hpp"
#include "volume/volume_impl.hpp"

namespace pbvo::detail {

namespace {

constexpr std::size_t kDefaultMemoryLimit = std::size_t{4} << 30;

class VdbGridIndex final : public InfluenceIndex {
 public:
  VdbGridIndex(std::shared_ptr<const PointSet> points, double voxel, std::size_t memoryLimit)
      : InfluenceIndex(std::move(points), Gathered::inIndexOrder), h_(voxel) {
    initializeOpenVdb();
    const BuildTimer timer;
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
            const Vec3d p = ps.position(i);
            const double rad = ps.radius(i);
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
    stats_.buildSeconds = timer.seconds();
  }

  IndexStats stats() const override { return stats_; }

 private:
  void gather(const Vec3d& q, QueryContext& ctx) const override {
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
    testEach(q, indices_.data() + b, e - b, ctx);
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
  openvdb::Int32Grid::Ptr grid_;
  std::vector<std::uint64_t> offsets_;
  std::vector<std::uint32_t> indices_;
  IndexStats stats_;
};

}  // namespace

IndexType vdbGridIndexType() {
  return {"vdb-grid",
          "a sparse OpenVDB tree whose voxels list the points whose ball touches them (the "
          "OpenVDB counterpart of the octree); a query tests the list of its voxel",
          {{"voxel", "r_mean", "voxel edge in data units, > 0; default r_mean, the mean radius"},
           {"memory", std::to_string(kDefaultMemoryLimit >> 30) + "G",
            "bytes for the build's (voxel, point) pairs (suffix K, M or G)"}},
          [](std::shared_ptr<const PointSet> points,
             IndexSpec& spec) -> std::unique_ptr<InfluenceIndex> {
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
