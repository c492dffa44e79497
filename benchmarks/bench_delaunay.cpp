// Section "delaunay": field: delaunay. Its build (2 and 1 threads, CGAL's bare sequential
// triangulation beside it), memory per point and the peak during the build for 10^4 .. 10^6
// random points; ns per sample and cells visited along whole rays and in a DVR render of the
// bunny and the skull.
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <fstream>
#include <iostream>
#include <optional>

#include "bench.hpp"
#include "cgal_peer.hpp"
#include "pbvo/core/generators.hpp"
#include "pbvo/field/delaunay.hpp"

namespace pbvo::bench {

namespace {

// Bytes of a /proc/self/status line ("VmRSS", "VmHWM"), or nullopt off Linux.
std::optional<std::size_t> statusBytes(const std::string& key) {
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind(key + ":", 0) == 0) return std::stoull(line.substr(key.size() + 1)) * 1024;
  return std::nullopt;
}

// How far the peak resident set rose above the resident set while `f` ran (Linux resets the
// peak on "5" to /proc/self/clear_refs), or null where that reset is unavailable: what `f`
// needed at its peak beyond what was already resident.
json peakGrowth(const std::function<void()>& f) {
  const auto before = statusBytes("VmRSS");
  std::ofstream reset("/proc/self/clear_refs");
  reset << "5" << std::flush;
  const bool wasReset = reset.good();
  f();
  const auto peak = statusBytes("VmHWM");
  if (!wasReset || !before || !peak) return nullptr;
  return *peak > *before ? *peak - *before : 0;
}

// Samples of whole rays, as a ray caster asks a field: 256 evenly spaced along each of 64 x 64
// orthographic rays along -z through the domain, every k-th ray for about `count` samples.
std::vector<Vec3d> wholeRaySamples(const pbvo::PointSet& ps, std::size_t count) {
  const pbvo::Box3d& d = ps.domain();
  const int rays = 64, steps = 256;
  const std::size_t every =
      std::max<std::size_t>(1, static_cast<std::size_t>(rays * rays * steps) / count);
  std::vector<Vec3d> out;
  for (std::size_t r = 0; r < static_cast<std::size_t>(rays * rays); r += every) {
    const double x = d.lo.x + (static_cast<double>(r % rays) + 0.5) / rays * (d.hi.x - d.lo.x),
                 y = d.lo.y + (static_cast<double>(r / rays) + 0.5) / rays * (d.hi.y - d.lo.y);
    for (int k = 0; k < steps; ++k)
      out.push_back({x, y, d.hi.z - (k + 0.5) / steps * (d.hi.z - d.lo.z)});
  }
  return out;
}

// Part "build": n random points in the unit ball, v = x.
json buildRow(std::size_t n) {
  std::cerr << "  delaunay: build, " << n << " points\n";
  std::vector<Vec3d> p = pbvo::randomPointsInBall(n, 21);
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i)
    v[i] = p[i].x;
  const auto ps = std::make_shared<const pbvo::PointSet>(p, std::vector<double>(n, 0.01), v);
  std::unique_ptr<pbvo::DelaunayField> f;
  const json peak = peakGrowth([&] { f = std::make_unique<pbvo::DelaunayField>(ps); });
  const pbvo::DelaunayStats st = f->stats();
  f.reset();
  double oneThread = 0;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    oneThread = pbvo::DelaunayField(ps).stats().buildSeconds;
  }
  std::size_t cgalCells = 0;
  const double cgal = cgalSequentialDelaunaySeconds(p, cgalCells);
  return {{"part", "build"},
          {"workload", "uniform in the unit ball"},
          {"points", n},
          {"threads", tbb::this_task_arena::max_concurrency()},
          {"build_seconds", st.buildSeconds},
          {"build_seconds_1_thread", oneThread},
          {"cgal_sequential_seconds", cgal},
          {"cgal_cells", cgalCells},
          {"tetrahedra", st.tetrahedra},
          {"support_tetrahedra", st.supportTetrahedra},
          {"bytes", st.bytes},
          {"bytes_per_point", static_cast<double>(st.bytes) / static_cast<double>(n)},
          {"peak_rss_growth_bytes", peak}};
}

// Part "samples": the field of `x` sampled along whole rays, and rendered (DVR) beside the RBF
// field with index: auto.
json samplesRow(const Mode& m, const fs::path& dir, const Workload& x) {
  std::cerr << "  delaunay: samples, " << x.name << "\n";
  const pbvo::DelaunayField f(x.points);
  const auto queries = wholeRaySamples(*x.points, m.queries);
  pbvo::DelaunayField::Walk walk;
  std::size_t inside = 0;
  const auto t0 = Clock::now();
  for (const Vec3d& q : queries)
    inside += f.sample(q, walk).inside;
  const double perQuery = since(t0) / static_cast<double>(queries.size());
  const Timed dt = renderScene(*sceneFor(dir, x, "", "dvr", m.renderSize, ", field: delaunay"));
  const Timed rbf = renderScene(*sceneFor(dir, x, "auto", "dvr", m.renderSize));
  const auto& c = dt.stats.counters;
  return {{"part", "samples"},
          {"workload", x.name},
          {"points", x.points->size()},
          {"tetrahedra", f.stats().tetrahedra},
          {"support_tetrahedra", f.stats().supportTetrahedra},
          {"build_seconds", f.stats().buildSeconds},
          {"queries", queries.size()},
          {"ns_per_query_1_thread", 1e9 * perQuery},
          {"cells_per_query",
           static_cast<double>(walk.cellsVisited) / static_cast<double>(queries.size())},
          {"queries_inside", inside},
          {"size", m.renderSize},
          {"render_seconds", dt.stats.seconds},
          {"render_threads", dt.stats.threads},
          {"render_samples", c.delaunaySamples},
          {"render_cells_per_sample",
           static_cast<double>(c.delaunayCells) / static_cast<double>(c.delaunaySamples)},
          {"render_ns_per_sample_and_thread",
           1e9 * dt.stats.seconds * dt.stats.threads / static_cast<double>(c.delaunaySamples)},
          {"rbf_auto_render_seconds", rbf.stats.seconds},
          {"rbf_auto_index_seconds", rbf.indexSeconds}};
}

}  // namespace

json delaunaySection(const Run& r) {
  json rows = json::array();
  const std::vector<std::size_t> sizes = r.mode.name == "quick"
                                             ? std::vector<std::size_t>{10000, 100000}
                                             : std::vector<std::size_t>{10000, 100000, 1000000};
  for (const std::size_t n : sizes)
    rows.push_back(buildRow(n));
  for (const Workload* x : {&r.w.bunny, &r.w.skull})
    rows.push_back(samplesRow(r.mode, r.dir, *x));
  return rows;
}

}  // namespace pbvo::bench
