// pbvo-micro: Google Benchmark micro-benchmarks: the cost of one kernel evaluation per kernel, and
// of one influence query per structure on the bunny (camera-ray-like coherent queries).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

#include "pbvo/pbvo.hpp"

namespace {

void kernelValue(benchmark::State& state, const char* spec) {
  const pbvo::Kernel k = pbvo::Kernel::parse(spec);
  double u = 0.0, sum = 0.0;
  for (auto _ : state) {
    sum += k.value(u);
    u += 0.000123;
    if (u >= 1.0) u -= 1.0;
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations());
}

void kernelSample(benchmark::State& state, const char* spec) {
  const pbvo::Kernel k = pbvo::Kernel::parse(spec);
  double u = 0.0, sum = 0.0;
  for (auto _ : state) {
    sum += k.sample(u).derivative;
    u += 0.000123;
    if (u >= 1.0) u -= 1.0;
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations());
}

std::shared_ptr<const pbvo::PointSet> bunny() {
  static std::shared_ptr<const pbvo::PointSet> ps = [] {
    const char* dir = std::getenv("PBVO_DATA");
    const std::string path = std::string(dir ? dir : "data") + "/stanford-bunny/bun_zipper.ply";
    pbvo::PointLoadOptions o;
    o.radius =
        pbvo::AttributeSource::property("confidence", pbvo::LinearMap::make(0, 1, 0.002, 0.006));
    return std::make_shared<const pbvo::PointSet>(pbvo::loadPointSet(path, o));
  }();
  return ps;
}

void indexQuery(benchmark::State& state, const char* spec) {
  const auto ps = bunny();
  const auto index = pbvo::makeIndex(ps, spec);
  // A ray through the bunny's middle, sampled every r_min / 2: coherent like a renderer's.
  const pbvo::Box3d& d = ps->domain();
  const pbvo::Vec3d a{d.lo.x, 0.5 * (d.lo.y + d.hi.y), 0.5 * (d.lo.z + d.hi.z)};
  const double step = 0.001;
  pbvo::QueryContext ctx;
  double t = 0;
  for (auto _ : state) {
    index->query(a + pbvo::Vec3d{t, 0, 0}, ctx);
    benchmark::DoNotOptimize(ctx.result.data());
    t += step;
    if (t > d.hi.x - d.lo.x) t = 0;
  }
  state.SetItemsProcessed(state.iterations());
}

}  // namespace

BENCHMARK_CAPTURE(kernelValue, blinn, "blinn:beta=2");
BENCHMARK_CAPTURE(kernelValue, nishimura, "nishimura");
BENCHMARK_CAPTURE(kernelValue, wyvill, "wyvill");
BENCHMARK_CAPTURE(kernelValue, sk97, "sk97");
BENCHMARK_CAPTURE(kernelValue, chen_1_2_3, "chen:alpha1=1.2,alpha2=3");
BENCHMARK_CAPTURE(kernelValue, chen_1_20, "chen:alpha1=1,alpha2=20");
BENCHMARK_CAPTURE(kernelValue, wendland, "wendland");
BENCHMARK_CAPTURE(kernelValue, chen_table_4096, "chen:alpha1=1.2,alpha2=3,table=4096");
BENCHMARK_CAPTURE(kernelSample, chen_1_2_3, "chen:alpha1=1.2,alpha2=3");
BENCHMARK_CAPTURE(kernelSample, wyvill, "wyvill");
BENCHMARK_CAPTURE(indexQuery, brute, "brute");
BENCHMARK_CAPTURE(indexQuery, octree, "octree");
BENCHMARK_CAPTURE(indexQuery, octree_nocache, "octree:cache=off");
BENCHMARK_CAPTURE(indexQuery, vdb_grid, "vdb-grid");
BENCHMARK_CAPTURE(indexQuery, particle_atlas, "particle-atlas");
BENCHMARK_CAPTURE(indexQuery, point_index_grid, "point-index-grid");
BENCHMARK_CAPTURE(indexQuery, embree_bvh, "embree-bvh");
BENCHMARK_CAPTURE(indexQuery, kdtree, "kdtree");

BENCHMARK_MAIN();
