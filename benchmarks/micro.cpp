// pbvo-micro: Google Benchmark micro-benchmarks: the cost of one kernel evaluation per kernel, and
// of one influence query per structure on the bunny (camera-ray-like coherent queries).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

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

// ωC's batch as PointField sums it: n influences of one sample (the renderer's typical n is 7-9,
// kernel evaluations per point query in benchmarks/per_sample.py), items = kernel evaluations.
void chenBatch(benchmark::State& state) {
  const pbvo::ChenKernel k(1.2, 3.0);
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  std::vector<double> u(4096 + n);
  for (std::size_t i = 0; i < u.size(); ++i)
    u[i] = std::fmod(0.137 * static_cast<double>(i), 1.0);
  std::vector<pbvo::KernelSample> out(n);
  std::size_t offset = 0;
  for (auto _ : state) {
    k.sample(u.data() + offset, n, out.data());
    benchmark::DoNotOptimize(out.data());
    offset = (offset + 1) & 4095;
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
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
BENCHMARK(chenBatch)->Arg(8)->Arg(64);

// One indexQuery per registered structure (not `auto`, which stands for one of them), named as
// the structure with '_' for '-', and the octree without its last-octant cache.
int main(int argc, char** argv) {
  std::vector<std::pair<std::string, std::string>> queries;
  for (const pbvo::IndexType& t : pbvo::indexTypes()) {
    if (t.name == "auto") continue;
    std::string name = t.name;
    std::replace(name.begin(), name.end(), '-', '_');
    queries.emplace_back(name, t.name);
    if (t.name == "octree") queries.emplace_back("octree_nocache", "octree:cache=off");
  }
  for (const auto& [name, spec] : queries)
    benchmark::RegisterBenchmark(("indexQuery/" + name).c_str(), indexQuery, spec.c_str());
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
