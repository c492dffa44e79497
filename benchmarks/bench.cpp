// pbvo-bench: the measurements of the benchmark suite (benchmarks/run drives it and writes the
// report). Every number is measured in this run; nothing is asserted.
//
// Its sections (kSections at the end of this file, listed by --help) each write their rows under
// their name in one JSON file, bench.json, beside the workloads and the query set.
#include <openvdb/openvdb.h>
#include <openvdb/tools/ParticleAtlas.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <nanoflann.hpp>
#include <nlohmann/json.hpp>
#include <optional>

#include "cgal_peer.hpp"
#include "pbvo/pbvo.hpp"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using pbvo::Vec3d;
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Mode {
  std::string name;
  std::size_t queries;        // query set size
  int renderSize, bruteSize;  // render sizes (brute force at the smaller one when they differ)
  std::vector<std::size_t> scaling;
  bool table1;  // all of n = 10 .. 10^4
  std::vector<int> pmax;
  int errorSize;
};

Mode modeFor(const std::string& m) {
  if (m == "quick") return {"quick", 20000, 48, 24, {100000}, false, {1000, 100, 10}, 48};
  if (m == "full")
    return {"full",
            100000,
            256,
            256,
            {100000, 1000000, 10000000},
            true,
            {1000, 500, 100, 50, 40, 30, 20, 10},
            256};
  return {
      "standard", 100000, 128, 128, {100000, 1000000}, true, {1000, 500, 100, 50, 40, 30, 20, 10},
      128};
}

// Every registered structure, brute force first (the speedups divide by its time); not `auto`,
// which only stands for one of the others.
const std::vector<std::string> kStructures = [] {
  std::vector<std::string> names = {"brute"};
  for (const pbvo::IndexType& t : pbvo::indexTypes())
    if (t.name != "brute" && t.name != "auto") names.push_back(t.name);
  return names;
}();

struct Workload {
  std::string name, file, radiusYaml;  // file as a scene would load it
  std::shared_ptr<const pbvo::PointSet> points;
  std::string note;
};

std::shared_ptr<const pbvo::PointSet> withRadius(std::vector<Vec3d> p, double r) {
  const std::size_t n = p.size();
  return std::make_shared<const pbvo::PointSet>(std::move(p), std::vector<double>(n, r),
                                                std::vector<double>(n, 1.0));
}

Workload synthetic(const fs::path& dir, const std::string& name,
                   std::shared_ptr<const pbvo::PointSet> ps, const std::string& note) {
  const std::string file = (dir / (name + ".ply")).string();
  if (!fs::exists(file)) pbvo::writePointSetPly(file, *ps);
  return {name, file, "{from: radius}", std::move(ps), note};
}

// Orthographic view along -z of the workload's domain; a lattice sample every `step` on each ray.
struct View {
  Vec3d centre;
  double extent;
};
View viewOf(const pbvo::PointSet& ps) {
  const pbvo::Box3d& d = ps.domain();
  return {(d.lo + d.hi) * 0.5, std::max({d.hi.x - d.lo.x, d.hi.y - d.lo.y, d.hi.z - d.lo.z})};
}

std::vector<Vec3d> cameraSamples(const pbvo::PointSet& ps, std::size_t count) {
  const pbvo::Box3d& d = ps.domain();
  const double step = 0.5 * ps.minRadius();
  const int rays = 64;
  std::vector<Vec3d> all;
  for (int j = 0; j < rays; ++j)
    for (int i = 0; i < rays; ++i) {
      const double x = d.lo.x + (i + 0.5) / rays * (d.hi.x - d.lo.x),
                   y = d.lo.y + (j + 0.5) / rays * (d.hi.y - d.lo.y);
      for (double z = d.hi.z - 0.5 * step; z > d.lo.z; z -= step)
        all.push_back({x, y, z});
    }
  // A deterministic subsample of `count` samples, in ray order (coherent, as a renderer queries).
  std::vector<Vec3d> out;
  const double stride = std::max(1.0, static_cast<double>(all.size()) / static_cast<double>(count));
  for (double k = 0; k < static_cast<double>(all.size()) && out.size() < count; k += stride)
    out.push_back(all[static_cast<std::size_t>(k)]);
  return out;
}

std::string cameraYaml(const pbvo::PointSet& ps, int size) {
  const View v = viewOf(ps);
  std::ostringstream os;
  os.precision(17);
  os << "{type: perspective, eye: [" << v.centre.x << ", " << v.centre.y << ", "
     << v.centre.z + 2.2 * v.extent << "], at: [" << v.centre.x << ", " << v.centre.y << ", "
     << v.centre.z << "], up: [0, 1, 0], fov: 28, width: " << size << ", height: " << size << "}";
  return os.str();
}

// `index` empty: the object has no index key (field: delaunay in extraObject).
std::unique_ptr<pbvo::Scene> sceneFor(const fs::path& dir, const Workload& w,
                                      const std::string& index, const std::string& mode, int size,
                                      const std::string& extraObject = "",
                                      const std::string& extraRender = "") {
  const std::string body = "objects:\n  p: {type: points, file: \"" + w.file +
                           "\", radius: " + w.radiusYaml +
                           (index.empty() ? "" : ", index: \"" + index + "\"") +
                           ", opacity: [[0, 0], [1, 0.5]], color: [0.9, 0.8, 0.7]" + extraObject +
                           "}\nscene: p\ncamera: " + cameraYaml(*w.points, size) +
                           "\nrender: {mode: " + mode + ", iso: 0.5" + extraRender + "}\n";
  const fs::path path = dir / "bench-scene.yaml";
  std::ofstream(path) << body;
  return pbvo::Scene::load(path.string());
}

struct Timed {
  pbvo::Image image;
  pbvo::RenderStats stats;
  double loadSeconds = 0, indexSeconds = 0;
};

Timed renderScene(const pbvo::Scene& scene,
                  const std::function<void(pbvo::RenderSettings&)>& adjust = {}) {
  pbvo::RenderSettings s = pbvo::RenderSettings::from(scene);
  if (adjust) adjust(s);
  Timed t;
  t.image = pbvo::render(scene, s, &t.stats);
  t.loadSeconds = scene.stats().loadSeconds;
  t.indexSeconds = scene.stats().indexSeconds;
  return t;
}

// Brute-force renders dominate the run time, and the renders, Table 1 and Table 2 sections
// need the same (workload, mode, size): render each once.
const Timed& bruteRender(const fs::path& dir, const Workload& w, const std::string& mode,
                         int size) {
  static std::map<std::string, Timed> cache;
  const std::string key = w.name + "/" + mode + "/" + std::to_string(size);
  auto it = cache.find(key);
  if (it == cache.end())
    it = cache.emplace(key, renderScene(*sceneFor(dir, w, "brute", mode, size))).first;
  return it->second;
}

json imageError(const pbvo::Image& ref, const pbvo::Image& im) {
  double sum = 0, maxAbs = 0;
  for (std::size_t i = 0; i < ref.rgba.size(); ++i) {
    const double d = static_cast<double>(ref.rgba[i]) - im.rgba[i];
    sum += d * d;
    maxAbs = std::max(maxAbs, std::fabs(d));
  }
  const double rmse = std::sqrt(sum / static_cast<double>(ref.rgba.size()));
  return {
      {"rmse", rmse}, {"psnr", rmse > 0 ? 20 * std::log10(1 / rmse) : 999.0}, {"max_abs", maxAbs}};
}

// ------------------------------------------------------------------------ sections
json benchIndexes(const Mode& m, const std::vector<Workload>& workloads) {
  json rows = json::array();
  for (const Workload& w : workloads) {
    const auto queries = cameraSamples(*w.points, m.queries);
    std::cerr << "  indexes: " << w.name << " (" << w.points->size() << " points, "
              << queries.size() << " queries)\n";
    const std::size_t bruteCount =
        std::min(queries.size(),
                 std::max<std::size_t>(
                     200, static_cast<std::size_t>(2e9 / static_cast<double>(w.points->size()))));
    std::vector<Vec3d> bruteQueries;
    for (std::size_t k = 0; k < bruteCount; ++k)
      bruteQueries.push_back(queries[k * queries.size() / bruteCount]);
    double bruteSeconds = 0;
    for (const std::string& spec : kStructures) {
      const auto t0 = Clock::now();
      std::shared_ptr<const pbvo::InfluenceIndex> index;
      try {
        index = pbvo::makeIndex(w.points, spec);
      } catch (const pbvo::Error& e) {  // e.g. the memory cap: reported, not fatal
        rows.push_back({{"workload", w.name},
                        {"points", w.points->size()},
                        {"structure", spec},
                        {"error", e.what()}});
        continue;
      }
      const double build = since(t0);
      // Brute force on an evenly spaced subset when the cloud is large (the per-query time is
      // what compares).
      const std::vector<Vec3d>& qs = spec == "brute" ? bruteQueries : queries;
      const std::size_t nq = qs.size();
      pbvo::QueryContext ctx;
      std::uint64_t influences = 0;
      const auto t1 = Clock::now();
      for (std::size_t k = 0; k < nq; ++k) {
        index->query(qs[k], ctx);
        influences += ctx.result.size();
      }
      const double perQuery = since(t1) / static_cast<double>(nq);
      if (spec == "brute") bruteSeconds = perQuery;
      // 1 -> 2 threads: throughput of the same queries.
      double throughput[2] = {0, 0};
      for (int threads = 1; threads <= 2; ++threads) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        const auto t2 = Clock::now();
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nq, 512),
                          [&](const tbb::blocked_range<std::size_t>& r) {
                            pbvo::QueryContext c;
                            for (std::size_t k = r.begin(); k != r.end(); ++k)
                              index->query(qs[k], c);
                          });
        throughput[threads - 1] = static_cast<double>(nq) / since(t2);
      }
      const pbvo::IndexStats st = index->stats();
      rows.push_back(
          {{"workload", w.name},
           {"points", w.points->size()},
           {"structure", spec},
           {"parameters", st.parameters},
           {"build_seconds", build},
           {"bytes", st.bytes},
           {"queries", nq},
           {"seconds_per_query", perQuery},
           {"mean_candidates", static_cast<double>(ctx.candidates) / static_cast<double>(nq)},
           {"mean_influences", static_cast<double>(influences) / static_cast<double>(nq)},
           {"speedup_per_query", bruteSeconds / perQuery},
           {"queries_per_second_1_thread", throughput[0]},
           {"queries_per_second_2_threads", throughput[1]},
           {"thread_scaling", throughput[1] / throughput[0]}});
    }
  }
  return rows;
}

json benchRenders(const Mode& m, const fs::path& dir, const std::vector<Workload>& workloads) {
  json rows = json::array();
  for (const Workload& w : workloads) {
    for (const std::string mode : {"dvr", "iso"}) {
      std::cerr << "  renders: " << w.name << " " << mode << "\n";
      const Timed& brute = bruteRender(dir, w, mode, m.bruteSize);
      for (const std::string& spec : kStructures) {
        const Timed small =
            spec == "brute" ? brute : renderScene(*sceneFor(dir, w, spec, mode, m.bruteSize));
        json row = {
            {"workload", w.name},
            {"mode", mode},
            {"structure", spec},
            {"index_build_seconds", small.indexSeconds},
            {"size_small", m.bruteSize},
            {"render_seconds_small", small.stats.seconds},
            {"speedup_render", brute.stats.seconds / small.stats.seconds},
            {"speedup_total", brute.stats.seconds / (small.stats.seconds + small.indexSeconds)},
            {"identical_to_brute", small.image.rgba == brute.image.rgba}};
        const Timed big = m.renderSize == m.bruteSize || spec == "brute"
                              ? small
                              : renderScene(*sceneFor(dir, w, spec, mode, m.renderSize));
        row["size"] = m.renderSize;
        row["render_seconds"] = big.stats.seconds;
        row["samples"] = big.stats.samples;
        row["samples_skipped"] = big.stats.samplesSkipped;
        row["kernel_evaluations"] = big.stats.counters.influences;
        row["candidates_tested"] = big.stats.counters.candidates;
        rows.push_back(row);
      }
    }
  }
  return rows;
}

json benchTable2(const Mode& m, const fs::path& dir, const std::vector<Workload>& workloads) {
  json rows = json::array();
  for (const Workload& w : workloads) {
    // The paper: DVR for the random clouds, direct surface rendering for the bunny.
    const std::string mode = w.name == "bunny" ? "iso" : "dvr";
    std::cerr << "  table2: " << w.name << " (" << mode << ")\n";
    const Timed& brute = bruteRender(dir, w, mode, m.bruteSize);
    for (const int p : m.pmax) {
      const std::string spec = "octree:hmax=7,pmax=" + std::to_string(p) + ",prune=off";
      const auto scene = sceneFor(dir, w, spec, mode, m.bruteSize);
      const Timed t = renderScene(*scene);
      const pbvo::IndexStats st = scene->stats().indexes.at(0).stats;
      rows.push_back({{"workload", w.name},
                      {"mode", mode},
                      {"pmax", p},
                      {"size", m.bruteSize},
                      {"preprocessing_seconds", st.buildSeconds},
                      {"render_seconds", t.stats.seconds},
                      {"brute_render_seconds", brute.stats.seconds},
                      {"speedup", brute.stats.seconds / (st.buildSeconds + t.stats.seconds)},
                      {"height", st.height},
                      {"megabytes", static_cast<double>(st.bytes) / 1e6},
                      {"min_points_per_leaf", st.minPointsPerLeaf},
                      {"max_points_per_leaf", st.maxPointsPerLeaf}});
    }
  }
  return rows;
}

// Chen 2005 Table 1: brute force against the octree (h_max = 7, p_max = 10) on the random clouds.
json benchTable1(const Mode& m, const fs::path& dir, const std::vector<Workload>& clouds) {
  json rows = json::array();
  for (const Workload& w : clouds) {
    std::cerr << "  table1: " << w.name << "\n";
    const Timed& brute = bruteRender(dir, w, "dvr", m.bruteSize);
    const auto scene = sceneFor(dir, w, "octree:hmax=7,pmax=10,prune=off", "dvr", m.bruteSize);
    const Timed tree = renderScene(*scene);
    const double build = scene->stats().indexes.at(0).stats.buildSeconds;
    rows.push_back({{"workload", w.name},
                    {"points", w.points->size()},
                    {"size", m.bruteSize},
                    {"brute_render_seconds", brute.stats.seconds},
                    {"octree_build_seconds", build},
                    {"octree_render_seconds", tree.stats.seconds},
                    {"speedup", brute.stats.seconds / (build + tree.stats.seconds)},
                    {"identical", brute.image.rgba == tree.image.rgba}});
  }
  return rows;
}

json benchError(const Mode& m, const fs::path& dir, const Workload& bunny) {
  json rows = json::array();
  const double r = bunny.points->minRadius();
  const double step0 = 0.5 * r;
  auto run = [&](const std::string& option, const std::string& value,
                 const std::string& extraObject, double step, double early,
                 const pbvo::Image* ref) {
    const auto scene =
        sceneFor(dir, bunny, "octree", "dvr", m.errorSize, extraObject,
                 ", step: " + std::to_string(step) + ", reference_step: " + std::to_string(step0) +
                     ", early_termination: " + std::to_string(early));
    const Timed t = renderScene(*scene);
    json row = {{"option", option},
                {"value", value},
                {"build_seconds", t.indexSeconds},
                {"render_seconds", t.stats.seconds},
                {"seconds", t.indexSeconds + t.stats.seconds},
                {"samples", t.stats.samples}};
    if (ref) row.update(imageError(*ref, t.image));
    return std::make_pair(row, t.image);
  };
  // The step sweep is measured against a render at 1/8 of the step; every other option against
  // the exact render at the default step r/2, so that each row shows that option's own error.
  std::cerr << "  error: references\n";
  const auto [fineRow, fine] = run("reference", "step r/16, exact", "", step0 / 8, 1.0, nullptr);
  rows.push_back(fineRow);
  const auto [exactRow, ref] = run("reference", "step r/2, exact", "", step0, 1.0, &fine);
  rows.push_back(exactRow);
  for (const double f : {4.0, 2.0, 0.5, 0.25})
    rows.push_back(run("step", pbvo::formatDouble(f) + " x r/2", "", step0 * f, 1.0, &fine).first);
  for (const double f : {1.0, 0.5, 0.25})
    rows.push_back(run("raster", "voxel " + pbvo::formatDouble(f) + " r",
                       ", raster: " + pbvo::formatDouble(f * r), step0, 1.0, &ref)
                       .first);
  const std::vector<int> lut = m.name == "quick" ? std::vector<int>{256, 4096, 65536}
                                                 : std::vector<int>{256, 1024, 4096, 16384, 65536};
  for (const int n : lut) {
    const pbvo::Kernel k =
        pbvo::Kernel::parse("chen:alpha1=1.2,alpha2=3,table=" + std::to_string(n));
    json row = run("kernel table", std::to_string(n) + " entries",
                   ", kernel: \"chen:alpha1=1.2,alpha2=3,table=" + std::to_string(n) + "\"", step0,
                   1.0, &ref)
                   .first;
    row["kernel_max_error"] = k.visit([](const auto& x) {
      if constexpr (std::is_same_v<std::decay_t<decltype(x)>, pbvo::TabulatedKernel>)
        return x.maxError();
      else
        return 0.0;
    });
    rows.push_back(row);
  }
  for (const double e : {0.9, 0.95, 0.99, 0.999})
    rows.push_back(run("early termination", pbvo::formatDouble(e), "", step0, e, &ref).first);
  return rows;
}

// A transfer function jumping from 0 to O at F = 0.5 is a stiff integrand for a fixed step
// (docs/numerics.md). Two cases, each rendered with uniform steps and with adaptive refinement
// at a coarse step, error against run time:
//  - the procedural sphere, F > 0.5 on the ball r = 1/4 about (½, ½, ½), O = 0.3, white,
//    orthographic rays along z: the exact pixel is (A, A, A, A) with A = 1 - 0.7^(L/Δref), L the
//    chord through the ball;
//  - a point cloud's field V (the default kernel), O = 0.5 above V = 0.5, against a uniform render
//    at 1/128 of the coarse step (standard and full modes).
json benchStiff(const Mode& m, const fs::path& dir, const Workload& cloud) {
  json rows = json::array();
  const auto load = [&](const std::string& text) {
    const fs::path path = dir / "stiff-scene.yaml";
    std::ofstream(path) << text;
    return pbvo::Scene::load(path.string());
  };
  const auto run = [&](const pbvo::Scene& scene, const std::string& workload, double step,
                       int factor, const pbvo::Image& ref) {
    const auto adjust = [&](pbvo::RenderSettings& s) {
      s.render.step = step;
      if (factor > 1) {
        s.render.refineThreshold = 0.1;
        s.render.refineFactor = factor;
      }
    };
    // These renders take tens of milliseconds: the fastest of three runs.
    const Timed t = renderScene(scene, adjust);
    double seconds = t.stats.seconds;
    for (int repeat = 0; repeat < 2; ++repeat)
      seconds = std::min(seconds, renderScene(scene, adjust).stats.seconds);
    json row = {{"workload", workload},
                {"step", step},
                {"refine_factor", factor > 1 ? json(factor) : json(nullptr)},
                {"refine_threshold", factor > 1 ? json(0.1) : json(nullptr)},
                {"render_seconds", seconds},
                {"samples", t.stats.samples},
                {"refined_segments", t.stats.refinedSegments},
                {"refinement_samples", t.stats.refinementSamples}};
    row.update(imageError(ref, t.image));
    rows.push_back(row);
  };
  const int size = m.renderSize;
  std::cerr << "  stiff: sphere, " << size << "²\n";
  const double refStep = 0.01;
  const auto sphere = load(
      "objects:\n  s: {type: procedural, field: sphere, opacity: [[0, 0], [0.5, 0], "
      "[0.500000001, 0.3], [1, 0.3]], color: [1, 1, 1]}\nscene: s\ncamera: {type: "
      "orthographic, eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], up: [0, 1, 0], view_height: "
      "0.6, width: " +
      std::to_string(size) + ", height: " + std::to_string(size) +
      "}\nrender: {mode: dvr, reference_step: " + pbvo::formatDouble(refStep) +
      ", early_termination: 1}\n");
  pbvo::Image exact(size, size, false);
  const pbvo::Camera camera(sphere->camera());
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const pbvo::Ray r = camera.ray(x + 0.5, y + 0.5);
      const double d2 = pbvo::sqr(r.origin.x - 0.5) + pbvo::sqr(r.origin.y - 0.5);
      const double chord = d2 < 1.0 / 16 ? 2 * std::sqrt(1.0 / 16 - d2) : 0;
      const float a = static_cast<float>(1 - std::pow(0.7, chord / refStep));
      std::fill_n(exact.pixel(x, y), 4, a);
    }
  for (const double step : {0.04, 0.02, 0.01, 0.005, 0.0025, 0.00125, 0.000625})
    run(*sphere, "sphere", step, 1, exact);
  for (const double step : {0.02, 0.01})
    for (const int factor : {2, 4, 8, 16, 32, 64})
      run(*sphere, "sphere", step, factor, exact);
  if (m.name == "quick") return rows;

  const int cloudSize = m.name == "full" ? 128 : 64;
  std::cerr << "  stiff: " << cloud.name << ", " << cloudSize << "²\n";
  const double coarse = 0.02;
  const auto points = load(
      "objects:\n  p: {type: points, file: \"" + cloud.file + "\", radius: " + cloud.radiusYaml +
      ", index: octree, opacity: [[0, 0], [0.5, 0], [0.5001, 0.5], [1, 0.5]], color: [0.9, "
      "0.8, 0.7]}\nscene: p\ncamera: " +
      cameraYaml(*cloud.points, cloudSize) + "\nrender: {mode: dvr, reference_step: " +
      pbvo::formatDouble(coarse) + ", early_termination: 1}\n");
  const Timed reference =
      renderScene(*points, [&](pbvo::RenderSettings& s) { s.render.step = coarse / 128; });
  for (const double f : {1, 2, 4, 8, 16})
    run(*points, cloud.name, coarse / f, 1, reference.image);
  for (const double step : {coarse, coarse / 2, coarse / 4})
    for (const int factor : {2, 4, 8, 16})
      run(*points, cloud.name, step, factor, reference.image);
  return rows;
}

// OpenVDB's ParticleAtlas needs a particle list with positions and radii.
struct AtlasParticles {
  using PosType [[maybe_unused]] = openvdb::Vec3R;
  using ScalarType [[maybe_unused]] = double;
  const pbvo::PointSet* ps;
  std::size_t size() const { return ps->size(); }
  void getPos(std::size_t n, openvdb::Vec3R& x) const {
    const Vec3d& p = ps->position(n);
    x = openvdb::Vec3R(p.x, p.y, p.z);
  }
  void getRadius(std::size_t n, double& r) const { r = ps->radius(n); }
};

// OpenVDB's own ParticleAtlas iterator, raw (no pbvo code between): for a search radius R its
// result should hold every particle whose ball meets the sphere (q, R), so every ball containing
// q. Counted against brute force: queries missing an influencer, influencers missed, particles
// reported twice. The atlas is built as pbvo builds it (finest voxel max(r_min, 1e-3 r_max)).
json benchAtlas(const Mode& m, const std::vector<Workload>& workloads) {
  openvdb::initialize();
  json rows = json::array();
  for (const Workload& w : workloads) {
    const pbvo::PointSet& ps = *w.points;
    std::cerr << "  atlas: " << w.name << "\n";
    // Camera-ray samples (what a render asks), then queries inside the balls and at the points.
    const std::size_t count = std::min<std::size_t>(m.queries, 20000);
    std::vector<Vec3d> queries = cameraSamples(ps, count / 2);
    pbvo::UniformRandom rnd(5);
    while (queries.size() < count) {
      const std::size_t i = static_cast<std::size_t>(rnd.next() * static_cast<double>(ps.size()));
      const double r = ps.radius(i);
      queries.push_back(queries.size() % 4 == 0
                            ? ps.position(i)
                            : ps.position(i) +
                                  Vec3d{rnd.next() - 0.5, rnd.next() - 0.5, rnd.next() - 0.5} * r);
    }
    const pbvo::BruteForceIndex brute(w.points);
    std::vector<std::vector<pbvo::Influence>> expected(queries.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, queries.size(), 256),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        pbvo::QueryContext c;
                        for (std::size_t k = r.begin(); k != r.end(); ++k) {
                          brute.query(queries[k], c);
                          expected[k] = c.result;
                        }
                      });
    const AtlasParticles particles{&ps};
    const double rmax = ps.maxRadius();
    const auto atlas = openvdb::tools::ParticleIndexAtlas::create(
        particles, std::max(ps.minRadius(), 1e-3 * rmax));
    openvdb::tools::ParticleIndexAtlas::Iterator it(*atlas);
    // Radii spanning three decades: search radii beyond 0.1 r_max make the fine levels enumerate
    // millions of voxels per query (20000 queries at 0.1 take seconds, at 1 hours).
    const bool wide = rmax > 16 * ps.minRadius();
    const std::vector<double> factors = wide ? std::vector<double>{0, 1e-6, 1e-3, 1e-2, 0.03, 0.1}
                                             : std::vector<double>{0, 1e-6, 0.25, 0.5, 1, 2, 4};
    for (const double s : factors) {
      std::size_t wrong = 0, missed = 0, duplicates = 0, reported = 0;
      std::vector<std::uint32_t> got;
      const auto t = Clock::now();
      for (std::size_t k = 0; k < queries.size(); ++k) {
        const Vec3d& q = queries[k];
        it.worldSpaceSearchAndUpdate(openvdb::Vec3d(q.x, q.y, q.z), s * rmax, particles);
        got.clear();
        for (; it; ++it)
          got.push_back(static_cast<std::uint32_t>(*it));
        reported += got.size();
        std::sort(got.begin(), got.end());
        const auto last = std::unique(got.begin(), got.end());
        duplicates += static_cast<std::size_t>(got.end() - last);
        got.erase(last, got.end());
        std::size_t miss = 0;
        for (const pbvo::Influence& e : expected[k])
          miss += !std::binary_search(got.begin(), got.end(), e.index);
        missed += miss;
        wrong += miss > 0;
      }
      std::cerr << "    search factor " << s << ": " << since(t) << " s\n";
      rows.push_back(
          {{"workload", w.name},
           {"levels", atlas->levels()},
           {"search_factor", s},
           {"search_radius", s * rmax},
           {"queries", queries.size()},
           {"queries_missing_an_influencer", wrong},
           {"influences_missed", missed},
           {"duplicates_reported", duplicates},
           {"seconds_per_query", since(t) / static_cast<double>(queries.size())},
           {"mean_reported", static_cast<double>(reported) / static_cast<double>(queries.size())}});
    }
  }
  return rows;
}

// nanoflann's dataset adaptor over a point set.
struct NanoflannCloud {
  const pbvo::PointSet* ps;
  std::size_t kdtree_get_point_count() const { return ps->size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const {
    return ps->position(i)[static_cast<int>(d)];
  }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};

// Raw candidate searches (no exact filter, no kernel) and our full evaluation, on the peer
// workload; also writes the queries and our values for benchmarks/vtk_peer.py.
json benchPeers(const Mode& m, const fs::path& dir, const Workload& w, double radius, double beta) {
  const auto queries = cameraSamples(*w.points, m.queries);
  {
    std::ofstream os(dir / "peer-queries.csv");
    os.precision(17);
    for (const Vec3d& q : queries)
      os << q.x << "," << q.y << "," << q.z << "\n";
    std::ofstream ps(dir / "peer-points.csv");
    ps.precision(17);
    for (std::size_t i = 0; i < w.points->size(); ++i) {
      const Vec3d& p = w.points->position(i);
      ps << p.x << "," << p.y << "," << p.z << "," << w.points->value(i) << "\n";
    }
  }
  json rows = json::array();
  for (const std::string& spec : kStructures) {
    std::shared_ptr<const pbvo::InfluenceIndex> index = pbvo::makeIndex(w.points, spec);
    // Ours, as VTK computes it: Blinn exp(-beta u^2) with beta = sharpness^2, weights normalised
    // (Eq. 2 with eta = 0), one radius for every point.
    const pbvo::PointField field(index, pbvo::BlinnKernel(beta), pbvo::Blend::normalized(0.0));
    std::vector<double> v(queries.size());
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    const auto t = Clock::now();
    pbvo::QueryContext c;
    for (std::size_t k = 0; k < queries.size(); ++k)
      v[k] = field.value(queries[k], c);
    const double s = since(t);
    rows.push_back({{"implementation", "pbvo " + spec},
                    {"what", "field value (Blinn, normalised)"},
                    {"queries_per_second", static_cast<double>(queries.size()) / s}});
    if (spec == "octree") {
      std::ofstream os(dir / "peer-pbvo-values.csv");
      os.precision(17);
      for (const double x : v)
        os << x << "\n";
    }
  }
  // Raw candidate searches of the peer libraries themselves, within R (no exact filter, no kernel).
  const pbvo::PointSet& ps = *w.points;
  const double R = radius;
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  {
    const NanoflannCloud cloud{&ps};
    using Tree =
        nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, NanoflannCloud>,
                                            NanoflannCloud, 3, std::uint32_t>;
    const auto t0 = Clock::now();
    Tree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    tree.buildIndex();
    const double build = since(t0);
    std::vector<std::pair<std::uint32_t, double>> matches;
    std::size_t found = 0;
    const auto t = Clock::now();
    for (const Vec3d& q : queries) {
      const double qp[3] = {q.x, q.y, q.z};
      found += tree.radiusSearch(qp, R * R, matches, nanoflann::SearchParams(32, 0, false));
    }
    rows.push_back(
        {{"implementation", "nanoflann 1.4 radiusSearch"},
         {"what", "raw: points within R"},
         {"build_seconds", build},
         {"queries_per_second", static_cast<double>(queries.size()) / since(t)},
         {"mean_found", static_cast<double>(found) / static_cast<double>(queries.size())}});
  }
  {
    openvdb::initialize();
    const AtlasParticles particles{&ps};
    const auto t0 = Clock::now();
    const auto atlas = openvdb::tools::ParticleIndexAtlas::create(particles, R);
    const double build = since(t0);
    openvdb::tools::ParticleIndexAtlas::Iterator it(*atlas);
    std::size_t found = 0;
    const auto t = Clock::now();
    for (const Vec3d& q : queries) {
      it.worldSpaceSearchAndUpdate(openvdb::Vec3d(q.x, q.y, q.z), 0.0, particles);
      found += it.size();
    }
    rows.push_back(
        {{"implementation", "OpenVDB 10 ParticleAtlas iterator"},
         {"what", "raw: particles whose ball (radius R) holds q, duplicates included"},
         {"build_seconds", build},
         {"queries_per_second", static_cast<double>(queries.size()) / since(t)},
         {"mean_found", static_cast<double>(found) / static_cast<double>(queries.size())}});
  }
  {
    std::size_t found = 0;
    const std::vector<Vec3d> positions = ps.copyPositions();
    const auto t = Clock::now();
    for (const Vec3d& q : queries)
      for (const Vec3d& p : positions)
        found += pbvo::distance2(q, p) < R * R;
    rows.push_back(
        {{"implementation", "brute force"},
         {"what", "raw: points within R"},
         {"queries_per_second", static_cast<double>(queries.size()) / since(t)},
         {"mean_found", static_cast<double>(found) / static_cast<double>(queries.size())}});
  }
  return rows;
}

// ------------------------------------------------------------------------ workloads
// The peers' workload: one radius of influence for every point, and VTK's Gaussian kernel of
// sharpness s, which equals Blinn's with beta = s^2 (benchmarks/vtk_peer.py).
constexpr double kPeerRadius = 0.004, kPeerSharpness = 2.0,
                 kPeerBeta = kPeerSharpness * kPeerSharpness;

struct Workloads {
  std::vector<Workload> table1;   // Table 1's clouds, sphere and ball per n
  std::vector<Workload> scaling;  // balls of constant density, n = Mode::scaling
  Workload bunny, skull, wild, peer;
  const Workload& sphere() const { return table1[table1.size() - 2]; }  // the largest of each
  const Workload& ball() const { return table1.back(); }
};

Workloads prepareWorkloads(const Mode& m, const std::string& data, const fs::path& work) {
  Workloads w;
  // Table 1's generators (seeded), r = 0.1 in the unit sphere as for Table 2.
  for (const std::size_t n : m.table1 ? std::vector<std::size_t>{10, 100, 1000, 10000}
                                      : std::vector<std::size_t>{1000, 10000}) {
    w.table1.push_back(synthetic(work, "sphere-" + std::to_string(n),
                                 withRadius(pbvo::randomPointsOnSphere(n, 1), 0.1),
                                 "uniform on the unit sphere, r = 0.1"));
    w.table1.push_back(synthetic(work, "ball-" + std::to_string(n),
                                 withRadius(pbvo::randomPointsInBall(n, 2), 0.1),
                                 "uniform in the unit ball, r = 0.1"));
  }
  pbvo::PointLoadOptions bo;
  bo.radius =
      pbvo::AttributeSource::property("confidence", pbvo::LinearMap::make(0, 1, 0.002, 0.006));
  const std::string bunnyFile = (fs::path(data) / "stanford-bunny" / "bun_zipper.ply").string();
  w.bunny = {"bunny", bunnyFile, "{from: confidence, map: [0, 1, 0.002, 0.006]}",
             std::make_shared<const pbvo::PointSet>(pbvo::loadPointSet(bunnyFile, bo)),
             "Stanford bunny, 35947 points, r from confidence in [0.002, 0.006]"};
  const auto skullVolume =
      pbvo::VolumeData::load((fs::path(data) / "cgal" / "images" / "skull_2.9.inr").string());
  pbvo::ExtractOptions eo;
  eo.iso = 40;
  eo.isoPercent = true;
  eo.epsilonPercent = 10;
  eo.radius = 4;
  const std::string skullFile = (work / "skull-extracted.vdb").string();
  const pbvo::ExtractResult ex = pbvo::extractPoints(*skullVolume, eo);
  pbvo::writePointSetVdb(skullFile, ex.points);
  w.skull = {"skull-extracted", skullFile, "{from: pscale}",
             std::make_shared<const pbvo::PointSet>(ex.points),
             "skull_2.9.inr voxels in [40%, 50%] of the range, r = 4 voxels"};
  pbvo::UniformRandom wr(12);
  std::vector<Vec3d> wp(20000);
  std::vector<double> wrad(wp.size());
  for (std::size_t i = 0; i < wp.size(); ++i) {
    wp[i] = {wr.next(), wr.next(), wr.next()};
    wrad[i] = std::pow(10.0, -4 + 3 * wr.next());
  }
  w.wild = synthetic(
      work, "wild-radii",
      std::make_shared<const pbvo::PointSet>(wp, wrad, std::vector<double>(wp.size(), 1.0)),
      "20000 points in the unit cube, radii log-uniform in [1e-4, 1e-1]");
  for (const std::size_t n : m.scaling) {
    // Constant density: the ball's radius grows as n^(1/3) (10^4 points per unit ball).
    const double R = std::cbrt(static_cast<double>(n) / 1e4);
    w.scaling.push_back(synthetic(work, "ball-scaled-" + std::to_string(n),
                                  withRadius(pbvo::randomPointsInBall(n, 3, R), 0.1),
                                  "uniform in a ball of radius (n/10^4)^(1/3), r = 0.1"));
  }
  // The peers' workload: a constant radius so that VTK's Gaussian kernel (one radius) computes
  // the same field, and values varying over the bunny (v = 0.5 + 0.25 (sin 50x + cos 50y)) so
  // that agreement means something.
  std::vector<Vec3d> p = w.bunny.points->copyPositions();
  std::vector<double> v(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    v[i] = 0.5 + 0.25 * (std::sin(50 * p[i].x) + std::cos(50 * p[i].y));
  w.peer = synthetic(
      work, "bunny-r0.004",
      std::make_shared<const pbvo::PointSet>(p, std::vector<double>(p.size(), kPeerRadius), v),
      "bunny points, r = 0.004, v = 0.5 + 0.25 (sin 50x + cos 50y)");
  return w;
}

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

// Rows of two parts: "build" (random points in a ball by size), "samples" (bunny, skull).
json benchDelaunay(const Mode& m, const fs::path& dir, const Workloads& w) {
  json rows = json::array();
  const std::vector<std::size_t> sizes = m.name == "quick"
                                             ? std::vector<std::size_t>{10000, 100000}
                                             : std::vector<std::size_t>{10000, 100000, 1000000};
  for (const std::size_t n : sizes) {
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
    const double cgal = pbvo::bench::cgalSequentialDelaunaySeconds(p, cgalCells);
    rows.push_back({{"part", "build"},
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
                    {"peak_rss_growth_bytes", peak}});
  }
  for (const Workload* x : {&w.bunny, &w.skull}) {
    std::cerr << "  delaunay: samples, " << x->name << "\n";
    const pbvo::DelaunayField f(x->points);
    const auto queries = wholeRaySamples(*x->points, m.queries);
    pbvo::DelaunayField::Walk walk;
    std::size_t inside = 0;
    const auto t0 = Clock::now();
    for (const Vec3d& q : queries)
      inside += f.sample(q, walk).inside;
    const double perQuery = since(t0) / static_cast<double>(queries.size());
    const Timed dt = renderScene(*sceneFor(dir, *x, "", "dvr", m.renderSize, ", field: delaunay"));
    const Timed rbf = renderScene(*sceneFor(dir, *x, "auto", "dvr", m.renderSize));
    const auto& c = dt.stats.counters;
    rows.push_back({{"part", "samples"},
                    {"workload", x->name},
                    {"points", x->points->size()},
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
                    {"render_ns_per_sample_and_thread", 1e9 * dt.stats.seconds * dt.stats.threads /
                                                            static_cast<double>(c.delaunaySamples)},
                    {"rbf_auto_render_seconds", rbf.stats.seconds},
                    {"rbf_auto_index_seconds", rbf.indexSeconds}});
  }
  return rows;
}

// ------------------------------------------------------------------------ the section table
struct Run {
  const Mode& mode;
  fs::path dir;  // the output folder
  const Workloads& w;
};

struct Section {
  const char* name;      // the key of its rows in bench.json
  const char* measures;  // for --help
  std::function<json(const Run&)> run;
};

const std::vector<Section> kSections = {
    {"indexes",
     "build time, memory, single-thread time per query on camera-ray samples, candidates vs true "
     "influencers, speedup over brute force, 1 -> 2 thread scaling",
     [](const Run& r) {
       std::vector<Workload> all = r.w.table1;
       all.insert(all.end(), {r.w.bunny, r.w.skull, r.w.wild});
       all.insert(all.end(), r.w.scaling.begin(), r.w.scaling.end());
       return benchIndexes(r.mode, all);
     }},
    {"renders", "DVR and iso render times per structure, speedup over brute force at equal work",
     [](const Run& r) {
       return benchRenders(r.mode, r.dir,
                           r.mode.name == "quick" ? std::vector<Workload>{r.w.bunny}
                                                  : std::vector<Workload>{r.w.bunny, r.w.sphere(),
                                                                          r.w.ball(), r.w.skull});
     }},
    {"table1",
     "the rows of Chen 2005 Table 1 (brute force against the octree on the random clouds)",
     [](const Run& r) { return benchTable1(r.mode, r.dir, r.w.table1); }},
    {"table2", "the rows of Chen 2005 Table 2 (octree, h_max = 7, the paper's rule)",
     [](const Run& r) {
       return benchTable2(r.mode, r.dir,
                          r.mode.name == "quick"
                              ? std::vector<Workload>{r.w.bunny}
                              : std::vector<Workload>{r.w.sphere(), r.w.ball(), r.w.bunny});
     }},
    {"error", "error against run time of the approximate options on the bunny",
     [](const Run& r) { return benchError(r.mode, r.dir, r.w.bunny); }},
    {"stiff",
     "a jump in the transfer function (a stiff integrand): uniform steps against adaptive "
     "refinement, error against run time (closed-form and fine-step references)",
     [](const Run& r) {
       return benchStiff(r.mode, r.dir,
                         *std::find_if(r.w.table1.begin(), r.w.table1.end(),
                                       [](const Workload& w) { return w.name == "ball-1000"; }));
     }},
    {"atlas", "ParticleAtlas iterator results against brute force per search radius",
     [](const Run& r) {
       return benchAtlas(r.mode, {r.w.bunny, r.w.wild});
     }},
    {"peers",
     "field-value throughput of every structure and raw search throughput of nanoflann, the "
     "ParticleAtlas and brute force, plus the query set and our values for the VTK comparison "
     "(benchmarks/vtk_peer.py)",
     [](const Run& r) { return benchPeers(r.mode, r.dir, r.w.peer, kPeerRadius, kPeerBeta); }},
    {"delaunay",
     "field: delaunay: build time (2 and 1 threads, CGAL's bare sequential triangulation beside "
     "it), memory per point and the peak during the build for 10^4 .. 10^6 points; ns per "
     "sample and cells visited along whole rays and in a DVR render of the bunny and the skull",
     [](const Run& r) { return benchDelaunay(r.mode, r.dir, r.w); }},
};

}  // namespace

int main(int argc, char** argv) {
  std::string modeName = "standard", out = "results/bench", data = "data";
  std::vector<std::string> sections, names;
  std::string help = "Sections (all by default; each writes its rows under its name):\n";
  for (const Section& s : kSections) {
    sections.push_back(s.name);
    names.push_back(s.name);
    help += "  " + std::string(s.name) + ": " + s.measures + "\n";
  }
  CLI::App app{"pbvo-bench: the measurements of benchmarks/run (JSON)"};
  app.add_option("--mode", modeName, "quick | standard | full")
      ->check(CLI::IsMember({"quick", "standard", "full"}));
  app.add_option("--out", out, "Output folder");
  app.add_option("--data", data, "The project's data folder");
  app.add_option("--sections", sections, "Sections to run (below)")->check(CLI::IsMember(names));
  bool listStructures = false;
  app.add_flag("--list-structures", listStructures,
               "Print the structures every section compares, one per line, and exit");
  app.footer(help);
  CLI11_PARSE(app, argc, argv);
  if (listStructures) {
    for (const std::string& s : kStructures)
      std::cout << s << "\n";
    return 0;
  }
  try {
    const Mode m = modeFor(modeName);
    data =
        fs::absolute(data).string();  // scenes written into `out` refer to files by absolute path
    const fs::path dir = fs::absolute(out), work = dir / "workloads";
    fs::create_directories(work);
    json result = {{"mode", m.name}};
    const auto start = Clock::now();
    std::cerr << "pbvo-bench: preparing workloads\n";
    const Workloads w = prepareWorkloads(m, data, work);
    json workloadsJson = json::array();
    for (const auto* list : {&w.table1, &w.scaling})
      for (const Workload& x : *list)
        workloadsJson.push_back({{"name", x.name}, {"points", x.points->size()}, {"note", x.note}});
    for (const Workload* x : {&w.bunny, &w.skull, &w.wild})
      workloadsJson.push_back(
          {{"name", x->name}, {"points", x->points->size()}, {"note", x->note}});
    result["workloads"] = workloadsJson;
    result["query_set"] =
        "lattice samples (step r_min / 2) of 64 x 64 orthographic rays along -z through the "
        "domain, "
        "subsampled evenly in ray order";
    result["peer_workload"] = {{"file", w.peer.file},
                               {"radius", kPeerRadius},
                               {"sharpness", kPeerSharpness},
                               {"beta", kPeerBeta}};
    const Run run{m, dir, w};
    for (const Section& s : kSections)
      if (std::find(sections.begin(), sections.end(), s.name) != sections.end())
        result[s.name] = s.run(run);
    result["seconds"] = since(start);
    std::ofstream(dir / "bench.json") << result.dump(2) << "\n";
    std::cerr << "pbvo-bench: done in " << since(start) << " s -> " << (dir / "bench.json").string()
              << "\n";
  } catch (const std::exception& e) {
    std::cerr << "pbvo-bench: error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
