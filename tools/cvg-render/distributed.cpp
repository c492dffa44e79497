// cvg-render over MPI: sort-last, data-parallel rendering of one scene by N ranks.
//
// 1. Plan. Every rank reads its slice of each point file (readPointSlice: a binary PLY only
//    there) and loads the scene with each point file standing as one point that carries the
//    whole cloud's frame (PointSetFrame, from every slice by MPI_Allreduce), so that the scene's
//    bounds, lattice step and terminal instances are those of the whole scene.
// 2. Bricks. The scene's bounds are split into N k-d bricks (KdBricks) balanced by a 64³ work
//    grid: each slice point at every instance's world position, and each volume's voxels spread
//    over its instances' boxes, summed over the ranks.
// 3. Exchange. Every slice point goes to each rank whose brick, grown by the ghost margin 2Δ, the
//    world box of its ball reaches under some instance (MPI_Alltoallv, in rounds). Points arrive
//    in rank order, which is the file's order, so each rank stores its points in the whole
//    cloud's Morton order and sums a sample's influences in the single process's order.
// 4. The scene again, each point file now the rank's points (volumes and procedural fields whole).
// 5. The rank renders its brick's lattice samples of every ray (RenderSettings::part).
// 6. Direct-send compositing: rank j receives rows [jH/N, (j+1)H/N) of every rank's rays
//    (MPI_Alltoallv), composites them front to back (compositeRays), resolves its pixels and
//    sends them to rank 0 (MPI_Gatherv), which writes the image and the stats.
//
// The files: this one runs the steps (runDistributed); ranks.hpp holds how the ranks agree on
// errors (every step ends in an agreement) and the MPI calls they share, distributed_points.hpp
// the point files' slices and their exchange (1, 3, 4), scene_bricks.hpp what the plan scene
// gives for the bricks (2, 4), compositing.hpp the direct send (6).
#include "distributed.hpp"
#include "movie.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "compositing.hpp"
#include "distributed_points.hpp"
#include "ranks.hpp"
#include "scene_bricks.hpp"
#include "stats_json.hpp"
#include "tool_main.hpp"

namespace pbvo::tools {

bool launchedByMpirun() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMI_SIZE") != nullptr;
}

namespace {

// What each rank reports for the stats, gathered on rank 0.
enum RankField {
  kPointsOwn,
  kPointsGhost,
  kStandIns,
  kVoxels,
  kPeakRss,
  kPlanSeconds,
  kExchangeSeconds,
  kLoadSeconds,
  kRenderSeconds,
  kCompositeSeconds,
  kExchangeBytes,
  kCompositeBytes,
  kSamples,
  kRaysInBounds,
  kCoveredRays,
  kOpaqueSamples,
  kMaxOpacity,
  kRankFields
};
constexpr const char* kRankFieldNames[kRankFields] = {
    "points_own",        "points_ghost",      "stand_in_points",     "voxels",
    "peak_memory_bytes", "plan_seconds",      "exchange_seconds",    "load_seconds",
    "render_seconds",    "composite_seconds", "exchange_bytes_sent", "composite_bytes_sent",
    "samples_evaluated", "rays_in_bounds",    "covered_rays",        "samples_with_opacity",
    "max_opacity"};

// The bricks of the scene, and what the rank needs beyond its own brick.
struct Split {
  std::shared_ptr<const KdBricks> bricks;
  double margin = 0;                   ///< the ghost margin
  Box3d sceneBounds;                   ///< the plan's, which every rank's scene must have
  std::map<std::string, Box3d> clips;  ///< volumeClips of the rank's brick
};

// 1. The plan: the scene with every point file standing as one point in the whole cloud's frame.
std::unique_ptr<Scene> loadPlan(const RenderOptions& o, int firstFrame, const Ranks& ranks,
                                DistributedPoints& points) {
  SceneOptions load = sceneOptions(o);
  load.pointLoader = [&](const std::string& f, const PointLoadOptions& p) {
    return points.plan(f, p);
  };
  load.frame = firstFrame;
  std::unique_ptr<Scene> plan;
  ranks.step([&] {
    plan = Scene::load(o.scene, load);
    // The bricks hold one snapshot's points; every rank refuses a series alike.
    if (plan->timeSeries())
      throw Error("distributed render: a time series is shared out by frames (--distribute "
                  "frames), not split into bricks");
  });
  return plan;
}

// The whole scene's Δ (renderStep), of which the ghost margin is made.
double planStep(const Ranks& ranks, const Scene& plan, const RenderSpec& render) {
  double step = 0;
  ranks.step([&] {
    step = renderStep(plan, render);
    if (!(std::isfinite(step) && step > 0) || plan.bounds().empty())
      throw Error("distributed render: the scene has no finite bounds and step to split");
  });
  return step;
}

// 2. The bricks of the plan's bounds, balanced by the work grid summed over the ranks.
std::shared_ptr<const KdBricks> splitIntoBricks(
    const Ranks& ranks, const Scene& plan, const DistributedPoints& points,
    const std::vector<std::vector<Affine3>>& instances) {
  WorkGrid work(plan.bounds(), 64);
  ranks.step([&] { points.addWork(instances, work); });
  if (ranks.rank == 0) addVolumeWork(plan, work);  // the same on every rank: counted once
  ranks.allSum(work.cells(), "the work grid");
  return std::make_shared<const KdBricks>(plan.bounds(), ranks.size, work);
}

// 2 and 3: the bricks, then every slice point to the ranks that need it. Frees the plan before
// the exchange.
Split splitAndExchange(const Ranks& ranks, std::unique_ptr<Scene> plan, double step,
                       DistributedPoints& points) {
  const std::vector<std::vector<Affine3>> instances = fileInstances(*plan, "points");
  Split split;
  split.bricks = splitIntoBricks(ranks, *plan, points, instances);
  // Samples of a brick's rays, their refinement neighbours, bisections and central differences
  // lie within 1.5 Δ of the brick (render.hpp); 2 Δ leaves room for rounding.
  split.margin = 2 * step;
  split.sceneBounds = plan->bounds();
  split.clips = volumeClips(*plan, split.bricks->box(ranks.rank), split.margin);
  plan.reset();
  ranks.step([&] { points.exchange(instances, *split.bricks, split.margin); });
  return split;
}

// 4. The rank's scene: its points of each file, and of each volume the part its brick needs.
std::unique_ptr<Scene> loadBrick(const RenderOptions& o, const Ranks& ranks,
                                 DistributedPoints& points, const Split& split) {
  SceneOptions load = sceneOptions(o);
  load.pointLoader = [&](const std::string& f, const PointLoadOptions& p) {
    return points.final(f, p);
  };
  load.volumeClip = [&](const std::string& f) -> std::optional<Box3d> {
    const auto it = split.clips.find(f);
    return it == split.clips.end() ? std::nullopt : std::optional<Box3d>(it->second);
  };
  std::unique_ptr<Scene> scene;
  ranks.step([&] {
    scene = Scene::load(o.scene, load);
    if (!(scene->bounds() == split.sceneBounds))
      throw Error("distributed render: the rank's scene bounds differ from the plan's");
  });
  return scene;
}

// The bricks front to back as the camera sees them.
std::vector<int> frontToBack(const KdBricks& bricks, const CameraSpec& camera) {
  return camera.type == CameraSpec::Type::Perspective
             ? bricks.frontToBack(camera.eye)
             : bricks.frontToBackAlong(camera.at - camera.eye);
}

// The rank's counts of what it held and did, beside its timings in `me`; every rank's `me` on
// rank 0 (empty elsewhere), rank by rank.
std::vector<double> gatherReports(const Ranks& ranks, std::vector<double> me,
                                  const DistributedPoints::Held& held, const Scene& scene,
                                  const RenderStats& rs) {
  me[kPointsOwn] = static_cast<double>(held.own);
  me[kPointsGhost] = static_cast<double>(held.ghost);
  me[kStandIns] = static_cast<double>(held.standIns);
  me[kVoxels] = static_cast<double>(volumeVoxels(scene));
  me[kExchangeBytes] = static_cast<double>(ranks.exchangeBytes);
  me[kCompositeBytes] = static_cast<double>(ranks.compositeBytes);
  me[kSamples] = static_cast<double>(rs.samples);
  me[kRaysInBounds] = static_cast<double>(rs.raysInBounds);
  me[kCoveredRays] = static_cast<double>(rs.coveredRays);
  me[kOpaqueSamples] = static_cast<double>(rs.opaqueSamples);
  me[kMaxOpacity] = rs.maxOpacity;
  me[kPeakRss] = static_cast<double>(peakMemoryBytes());
  std::vector<double> all(ranks.rank == 0 ? me.size() * static_cast<std::size_t>(ranks.size) : 0);
  MPI_Gather(me.data(), kRankFields, MPI_DOUBLE, all.data(), kRankFields, MPI_DOUBLE, 0,
             MPI_COMM_WORLD);
  return all;
}

// The stats' `distributed` section from every rank's report.
nlohmann::json distributedSection(const Ranks& ranks, const Split& split,
                                  const std::vector<double>& all) {
  nlohmann::json perRank = nlohmann::json::array();
  double maxRender = 0, sumRender = 0;
  for (int r = 0; r < ranks.size; ++r) {
    nlohmann::json j;
    j["rank"] = r;
    const Box3d& b = split.bricks->box(r);
    j["brick"] = {{b.lo.x, b.lo.y, b.lo.z}, {b.hi.x, b.hi.y, b.hi.z}};
    for (int k = 0; k < kRankFields; ++k)
      j[kRankFieldNames[k]] = all[static_cast<std::size_t>(r) * kRankFields + k];
    const double render = all[static_cast<std::size_t>(r) * kRankFields + kRenderSeconds];
    maxRender = std::max(maxRender, render);
    sumRender += render;
    perRank.push_back(j);
  }
  return {{"ranks", ranks.size},
          {"compositing", "direct-send"},
          {"ghost_margin", split.margin},
          {"render_imbalance", sumRender > 0 ? maxRender / (sumRender / ranks.size) : 1.0},
          {"per_rank", perRank}};
}

// Rank 0's stats with the coverage of the whole image: every ray visits every brick's stretch,
// so a ray is in the bounds if it is on any rank, covered and sampled summed over the ranks.
RenderStats wholeImageCoverage(const Ranks& ranks, RenderStats rs, const std::vector<double>& all) {
  rs.raysInBounds = rs.coveredRays = rs.opaqueSamples = rs.samples = 0;
  rs.maxOpacity = 0;
  for (int r = 0; r < ranks.size; ++r) {
    const double* f = all.data() + static_cast<std::size_t>(r) * kRankFields;
    rs.raysInBounds = std::max(rs.raysInBounds, static_cast<std::uint64_t>(f[kRaysInBounds]));
    rs.coveredRays += static_cast<std::uint64_t>(f[kCoveredRays]);
    rs.opaqueSamples += static_cast<std::uint64_t>(f[kOpaqueSamples]);
    rs.samples += static_cast<std::uint64_t>(f[kSamples]);
    rs.maxOpacity = std::max(rs.maxOpacity, f[kMaxOpacity]);
  }
  return rs;
}

// Rank 0's output: the image, the summary and the stats. The scene goes first: the image codec's
// libraries (about 0.4 s and 50 MB) would otherwise add to the rank's peak.
void writeOutputs(const RenderOptions& o, const Ranks& ranks, std::unique_ptr<Scene>& scene,
                  const RenderSettings& s, const RenderStats& rankStats, const Image& image,
                  const Split& split, const std::vector<double>& all) {
  const RenderStats rs = wholeImageCoverage(ranks, rankStats, all);
  nlohmann::json sections;
  if (!o.stats.empty()) sections = renderStatsSections(o, *scene, s, rs, 0.0);
  const std::string featureOrigin = scene->smallestFeatureOrigin();
  scene.reset();
  const auto writeStart = Clock::now();
  writeImage(o.out, image, s.render.background);
  const double writeSeconds = secondsSince(writeStart);
  printSummary(o, s, rs, featureOrigin);
  if (o.stats.empty()) return;
  sections["timings"]["write_seconds"] = writeSeconds;
  sections["distributed"] = distributedSection(ranks, split, all);
  writeStats(o.stats, "cvg-render", sections);
}

// 5 and 6 for every frame of a movie (--distribute image): rank 0 writes each frame (or adds it to
// the video) as soon as it is composited.
void renderFramesOnBricks(const RenderOptions& o, const FrameOptions& f, Ranks& ranks,
                          const Scene& scene, const Split& split) {
  FramePlan plan;
  std::unique_ptr<FrameSink> sink;
  std::vector<int> todo;
  nlohmann::json skipped = nlohmann::json::array(), perFrame = nlohmann::json::array();
  ranks.step([&] {
    plan = planFrames(o, scene, f, ranks.rank == 0);
    sink = std::make_unique<FrameSink>(o, f, plan, ranks.rank == 0);
    if (ranks.rank == 0) todo = framesToRender(plan, f.resume, *sink, skipped);
  });
  todo = ranks.broadcast(std::move(todo));
  const auto start = Clock::now();
  for (const int k : todo) {
    RenderSettings s;
    RenderStats rs;
    RayImage rays;
    ranks.step([&] {
      s = frameSettings(o, plan, scene, k);
      s.part = BrickPart{split.bricks, ranks.rank};
      rays = renderRays(scene, s, &rs);
    });
    Image image;
    ranks.step([&] { image = compositeOnRanks(ranks, rays, frontToBack(*split.bricks, s.camera)); });
    ranks.step([&] {
      if (ranks.rank != 0) return;
      const double written = sink->put(k, image, s.render.background);
      perFrame.push_back({{"frame", k}, {"file", sink->name(k)}, {"camera", cameraJson(s.camera)},
                          {"render_seconds", rs.seconds}, {"write_seconds", written}});
      if (!o.quiet) std::cerr << "cvg-render: " << sink->name(k) << ": frame " << k << "\n";
    });
  }
  ranks.step([&] {
    if (ranks.rank != 0) return;
    sink->finish();
    if (o.stats.empty()) return;
    nlohmann::json sections = nlohmann::json::object();
    sections["frames"] = {{"count", plan.animation.frames}, {"rate", plan.animation.rate},
                          {"first", plan.first}, {"last", plan.last}, {"rendered", perFrame},
                          {"skipped", skipped}, {"seconds", secondsSince(start)},
                          {"distribute", "image"}, {"ranks", ranks.size},
                          {"video", sink->stats(f.rate.value_or(plan.animation.rate))}};
    writeStats(o.stats, "cvg-render", sections);
  });
}

int runDistributed(const RenderOptions& o, const FrameOptions& f, Ranks& ranks) {
  const ThreadLimit threads(o.threads);
  const auto start = Clock::now();
  DistributedPoints points(ranks);
  std::vector<double> me(kRankFields, 0.0);

  // 1. The plan.
  std::unique_ptr<Scene> plan = loadPlan(o, firstFrameOf(f), ranks, points);
  const bool movie = plan->animation().given() || namesFrames(o.out);
  RenderSettings s = renderSettings(o, *plan, ranks.rank == 0);
  const double step = planStep(ranks, *plan, s.render);
  me[kPlanSeconds] = secondsSince(start);

  // 2. Bricks, 3. exchange.
  const auto exchangeStart = Clock::now();
  const Split split = splitAndExchange(ranks, std::move(plan), step, points);
  me[kExchangeSeconds] = secondsSince(exchangeStart);

  // 4. The rank's scene.
  const auto loadStart = Clock::now();
  std::unique_ptr<Scene> scene = loadBrick(o, ranks, points, split);
  me[kLoadSeconds] = secondsSince(loadStart);
  if (ranks.rank == 0) printWarnings("cvg-render", scene->stats().warnings, o.quiet);
  if (movie) {
    renderFramesOnBricks(o, f, ranks, *scene, split);
    return 0;
  }

  // 5. The brick's rays.
  s = renderSettings(o, *scene, ranks.rank == 0);
  s.part = BrickPart{split.bricks, ranks.rank};
  RenderStats rs;
  RayImage rays;
  ranks.step([&] { rays = renderRays(*scene, s, &rs); });
  me[kRenderSeconds] = rs.seconds;

  // 6. Compositing.
  const auto compositeStart = Clock::now();
  const std::vector<int> order = frontToBack(*split.bricks, s.camera);
  Image image;
  ranks.step([&] { image = compositeOnRanks(ranks, rays, order); });
  me[kCompositeSeconds] = secondsSince(compositeStart);
  RayImage().rgba.swap(rays.rgba);

  const std::vector<double> all = gatherReports(ranks, std::move(me), points.held(), *scene, rs);
  // Rank 0 writes; every rank learns whether it could.
  ranks.step([&] {
    if (ranks.rank == 0) writeOutputs(o, ranks, scene, s, rs, image, split, all);
  });
  return 0;
}

}  // namespace

int distributedMain(CLI::App& app, int argc, char** argv, RenderOptions& o, FrameOptions& f) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  Ranks ranks;
  int status = 0;
  {
    // Every rank parses the command line; only rank 0 reports.
    std::ostringstream quiet;
    std::streambuf* cerr = ranks.rank == 0 ? nullptr : std::cerr.rdbuf(quiet.rdbuf());
    try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
      status = ranks.rank == 0 ? app.exit(e) : 0;
      status = status == 0 ? -1 : status;
    } catch (const CLI::ParseError& e) {
      std::cerr << "cvg-render: error: " << e.what() << " (see --help)\n";
      status = 2;
    }
    if (cerr) std::cerr.rdbuf(cerr);
  }
  if (status == 0) {
    try {
      // A movie's frames are shared out whole unless --distribute image asks for bricks.
      const bool frames = f.distribute == "frames" ||
                          (f.distribute.empty() && movieRequested(o, f));
      status = frames ? runDistributedFrames(o, f, ranks) : runDistributed(o, f, ranks);
    } catch (const AgreedFailure& e) {
      if (ranks.rank == 0) {
        std::istringstream lines(e.what());
        std::string line;
        while (std::getline(lines, line))
          std::cerr << "cvg-render: error: " << line << "\n";
      }
      status = 2;
    }
  }
  MPI_Finalize();
  return status < 0 ? 0 : status;
}

}  // namespace pbvo::tools
