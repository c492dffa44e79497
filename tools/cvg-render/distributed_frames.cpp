// cvg-render over MPI, a movie's frames shared out (--distribute frames): every rank loads the
// whole scene and renders frames round-robin, rank j the j-th of each round of N frames (a time
// series' rank loads its next snapshot while it renders, SceneSeries). An image sequence's frames
// are written by the ranks that render them; a video's are sent to rank 0, which encodes them in
// order. Every round ends in an agreement (ranks.hpp): a rank that fails (a missing snapshot)
// stops every rank after the same round, the frames of the rounds before it kept.
#include "distributed.hpp"

#include <unistd.h>

#include <algorithm>
#include <iostream>
#include <memory>
#include <vector>

#include "movie.hpp"
#include "ranks.hpp"
#include "stats_json.hpp"
#include "tool_main.hpp"

namespace pbvo::tools {

namespace {

// The round's frames on rank 0, in order (its own first): plain sends and receives, after the
// round's agreement, so that no rank waits on one that failed.
std::vector<Image> collectRound(const Ranks& ranks, std::size_t round, std::size_t frames,
                                Image own) {
  const std::size_t first = round * static_cast<std::size_t>(ranks.size);
  const int count = static_cast<int>(std::min<std::size_t>(ranks.size, frames - first));
  std::vector<Image> images;
  if (ranks.rank != 0) {
    if (ranks.rank < count)
      MPI_Send(own.rgba.data(), toInt(own.rgba.size(), "a frame"), MPI_FLOAT, 0, 0,
               MPI_COMM_WORLD);
    return images;
  }
  images.push_back(std::move(own));
  for (int j = 1; j < count; ++j) {
    Image image(images[0].width, images[0].height, false);
    MPI_Recv(image.rgba.data(), toInt(image.rgba.size(), "a frame"), MPI_FLOAT, j, 0,
             MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    images.push_back(std::move(image));
  }
  return images;
}

// Every rank's frame of the round (frame, render seconds, write seconds), on rank 0.
void gatherFrameStats(const Ranks& ranks, const double mine[3], nlohmann::json& perFrame) {
  std::vector<double> all(ranks.rank == 0 ? 3 * static_cast<std::size_t>(ranks.size) : 0);
  MPI_Gather(mine, 3, MPI_DOUBLE, all.data(), 3, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  for (int j = 0; j < ranks.size && ranks.rank == 0; ++j)
    if (all[3 * j] >= 0)
      perFrame.push_back({{"frame", static_cast<int>(all[3 * j])}, {"rank", j},
                          {"render_seconds", all[3 * j + 1]}, {"write_seconds", all[3 * j + 2]}});
}

}  // namespace

int runDistributedFrames(const RenderOptions& o, const FrameOptions& f, Ranks& ranks) {
  const ThreadLimit threads(o.threads);
  const auto start = Clock::now();
  std::unique_ptr<Scene> scene;
  FramePlan plan;
  std::unique_ptr<FrameSink> sink;
  nlohmann::json skipped = nlohmann::json::array(), perFrame = nlohmann::json::array();
  std::vector<int> todo;
  ranks.step([&] {
    SceneOptions load = sceneOptions(o);
    load.frame = firstFrameOf(f);
    scene = Scene::load(o.scene, load);
    if (!scene->animation().given())
      throw Error("--distribute frames: the scene has no animation section to share out");
    plan = planFrames(o, *scene, f, ranks.rank == 0);
    sink = std::make_unique<FrameSink>(o, f, plan, ranks.rank == 0);
    if (ranks.rank == 0) todo = framesToRender(plan, f.resume, *sink, skipped);
  });
  todo = ranks.broadcast(std::move(todo));
  SceneSeries series(std::move(scene));
  const std::size_t n = todo.size(), size = static_cast<std::size_t>(ranks.size);
  RenderSettings s = plan.settings;
  double writeSeconds = 0;
  for (std::size_t round = 0; round * size < n; ++round) {
    const std::size_t i = round * size + static_cast<std::size_t>(ranks.rank);
    Image image;
    double mine[3] = {-1, 0, 0};
    ranks.step([&] {
      if (i >= n) return;
      const Scene& frameScene = series.at(todo[i]);
      if (i + size < n) series.prefetch(todo[i + size]);
      s = frameSettings(o, plan, frameScene, todo[i]);
      RenderStats rs;
      image = render(frameScene, s, &rs);
      mine[0] = todo[i];
      mine[1] = rs.seconds;
      if (!sink->video()) mine[2] = sink->put(todo[i], image, s.render.background);
    });
    gatherFrameStats(ranks, mine, perFrame);
    if (!sink->video()) continue;
    std::vector<Image> images = collectRound(ranks, round, n, std::move(image));
    ranks.step([&] {
      for (std::size_t j = 0; j < images.size(); ++j)
        writeSeconds += sink->put(todo[round * size + j], images[j], s.render.background);
    });
  }
  ranks.step([&] {
    if (ranks.rank != 0) return;
    writeSeconds += sink->finish();
    if (!o.quiet)
      std::cerr << "cvg-render: frames " << plan.first << " to " << plan.last << ": " << n
                << " rendered by " << ranks.size << " ranks, " << secondsSince(start) << " s\n";
    if (o.stats.empty()) return;
    nlohmann::json sections = nlohmann::json::object();
    sections["frames"] = {{"count", plan.animation.frames}, {"rate", plan.animation.rate},
                          {"first", plan.first}, {"last", plan.last}, {"rendered", perFrame},
                          {"skipped", skipped}, {"write_seconds", writeSeconds},
                          {"seconds", secondsSince(start)},
                          {"distribute", "frames"}, {"ranks", ranks.size},
                          {"video", sink->stats(f.rate.value_or(plan.animation.rate))}};
    writeStats(o.stats, "cvg-render", sections);
  });
  return 0;
}

}  // namespace pbvo::tools
