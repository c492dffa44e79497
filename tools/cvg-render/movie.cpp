// renderFrames (movie.hpp).
#include "movie.hpp"

#include <unistd.h>

#include <algorithm>
#include <tuple>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <utility>
#include <vector>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "pbvo/core/image.hpp"
#include "pbvo/core/video.hpp"
#include "pbvo/render/render.hpp"
#include "stats_json.hpp"
#include "tool_main.hpp"

namespace pbvo::tools {

namespace {

// A file name with one frame number: the text before and after it and its zero-padded width.
struct FramePattern {
  std::string before, after;
  int width = 0;
  std::string operator()(int frame) const {
    std::string digits = std::to_string(frame);
    if (static_cast<int>(digits.size()) < width)
      digits.insert(0, static_cast<std::size_t>(width) - digits.size(), '0');
    return before + digits + after;
  }
};

// `out` as a pattern: "%%" is a percent sign, and exactly one "%d" or "%0Nd" (N from 1 to 9) the
// frame number; nullopt when it has none. Anything else after a '%' is an error.
std::optional<FramePattern> framePattern(const std::string& out) {
  FramePattern p;
  bool found = false;
  std::string text;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out[i] != '%') {
      text += out[i];
      continue;
    }
    if (i + 1 < out.size() && out[i + 1] == '%') {
      text += '%';
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    int width = 0;
    if (j < out.size() && out[j] == '0') ++j;
    if (j < out.size() && out[j] >= '1' && out[j] <= '9') width = out[j++] - '0';
    if (j >= out.size() || out[j] != 'd' || found)
      throw Error("-o " + out + ": a frame pattern takes one %d or %0Nd (N from 1 to 9) and %% for "
                  "a percent sign");
    found = true;
    p.before = std::exchange(text, "");
    p.width = width;
    i = j;
  }
  if (!found) return std::nullopt;
  p.after = text;
  return p;
}

// [first, last] of --frames FIRST:LAST or FRAME within the animation's frames.
std::pair<int, int> frameRange(const std::string& range, int frames) {
  if (range.empty()) return {0, frames - 1};
  const auto number = [&](const std::string& s) {
    std::size_t used = 0;
    int v = -1;
    try {
      v = std::stoi(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size() || s.empty() || v < 0 || v >= frames)
      throw Error("--frames " + range + ": expected FIRST:LAST or FRAME, frames from 0 to " +
                  std::to_string(frames - 1) + " (the animation has " + std::to_string(frames) +
                  ")");
    return v;
  };
  const std::size_t colon = range.find(':');
  const int first = number(range.substr(0, colon));
  const int last = colon == std::string::npos ? first : number(range.substr(colon + 1));
  if (last < first) throw Error("--frames " + range + ": LAST is before FIRST");
  return {first, last};
}


// One line per frame, or on a terminal one progress line with the frames left and an ETA.
struct FrameProgress {
  bool bar, quiet;
  int first, last;
  Clock::time_point start = Clock::now();
  void frame(int k, std::size_t done, std::size_t left, const std::string& name, double seconds) {
    const double eta = secondsSince(start) / static_cast<double>(done) * static_cast<double>(left);
    if (bar)
      std::fprintf(stderr, "\rframe %d of %d..%d, %zu left, ETA %.0f s   %s", k, first, last, left,
                   eta, left == 0 ? "\n" : "");
    else if (!quiet)
      std::cerr << "cvg-render: " << name << ": frame " << k << ", " << seconds << " s\n";
  }
};

}  // namespace

bool namesFrames(const std::string& out) {
  if (namesVideo(out)) return true;
  try {
    return framePattern(out).has_value();
  } catch (const Error&) {
    return false;  // not a pattern: a still image's name may hold a '%'
  }
}

bool movieRequested(const RenderOptions& o, const FrameOptions& f) {
  return namesFrames(o.out) || !f.range.empty() || f.resume;
}

int firstFrameOf(const FrameOptions& f) {
  try {
    return f.range.empty() ? 0 : std::max(0, std::stoi(f.range));
  } catch (const std::exception&) {
    return 0;
  }
}

nlohmann::json cameraJson(const CameraSpec& c) {
  const auto vec = [](const Vec3d& v) { return nlohmann::json::array({v.x, v.y, v.z}); };
  return {{"eye", vec(c.eye)}, {"at", vec(c.at)}, {"up", vec(c.up)}, {"fov", c.fov},
          {"view_height", c.viewHeight}};
}

FramePlan planFrames(const RenderOptions& o, const Scene& scene, const FrameOptions& f,
                     bool report) {
  FramePlan p;
  p.animation = scene.animation();
  if (!p.animation.given())
    throw Error("-o " + o.out + " names frames, but the scene has no animation section");
  std::tie(p.first, p.last) = frameRange(f.range, p.animation.frames);
  p.settings = renderSettings(o, scene, report);
  p.base = p.settings.cameraFor(scene);
  return p;
}

RenderSettings frameSettings(const RenderOptions& o, const FramePlan& plan, const Scene& scene,
                             int k) {
  RenderSettings s = scene.timeSeries() ? renderSettings(o, scene, false) : plan.settings;
  s.progress = nullptr;  // a line per frame instead
  s.frameCamera = false;
  s.camera = cameraOfFrame(plan.animation, plan.base, k);
  if (length(s.camera.at - s.camera.eye) == 0)
    throw Error("frame " + std::to_string(k) + ": the animation puts eye and at at the same " +
                "point " + formatPoint(s.camera.eye));
  return s;
}

struct FrameSink::Pattern : FramePattern {};

FrameSink::FrameSink(const RenderOptions& o, const FrameOptions& f, const FramePlan& plan,
                     bool encode)
    : out_(o.out) {
  if (const std::optional<FramePattern> p = framePattern(o.out)) {
    pattern_ = std::make_unique<Pattern>(Pattern{*p});
    return;
  }
  if (!namesVideo(o.out))
    throw Error("the scene's animation has " + std::to_string(plan.animation.frames) +
                " frames: -o needs a frame number, such as frames/f_%04d.png, or a video "
                "(.mp4, .mov, .mkv, .webm)");
  if (f.resume)
    throw Error("--resume skips the frames of an image sequence already written; a video (-o " +
                o.out + ") is written whole in one run");
  VideoSettings v = f.video;
  v.rate = f.rate.value_or(plan.animation.rate);
  if (encode) video_ = std::make_unique<VideoWriter>(o.out, plan.base.width, plan.base.height, v);
}

FrameSink::~FrameSink() = default;

std::string FrameSink::name(int k) const {
  return pattern_ ? (*pattern_)(k) : out_;
}

bool FrameSink::written(int k) const {
  std::error_code ec;
  return pattern_ && std::filesystem::exists((*pattern_)(k), ec);
}

double FrameSink::put(int k, const Image& image, const Rgbd& background) {
  const auto start = Clock::now();
  if (video_)
    video_->add(image, background);
  else
    writeImage((*pattern_)(k), image, background);  // whole or not at all (atomic_file.hpp)
  return secondsSince(start);
}

double FrameSink::finish() {
  const auto start = Clock::now();
  if (video_) video_->finish();
  return secondsSince(start);
}

nlohmann::json FrameSink::stats(double rate) const {
  if (!video_) return nullptr;
  return {{"file", out_}, {"codec", video_->codec()}, {"quality", video_->quality()},
          {"rate", rate}, {"frames", video_->framesWritten()}};
}

std::vector<int> framesToRender(const FramePlan& plan, bool resume, const FrameSink& sink,
                                nlohmann::json& skipped) {
  std::vector<int> todo;
  for (int k = plan.first; k <= plan.last; ++k)
    if (resume && sink.written(k))
      skipped.push_back(k);
    else
      todo.push_back(k);
  return todo;
}

const Scene& SceneSeries::at(int k) {
  if (!current_->timeSeries() || current_->frame() == k) return *current_;
  const auto start = Clock::now();
  current_ = next_.valid() && nextFrame_ == k ? next_.get() : current_->loadFrame(k);
  const SceneStats& st = current_->stats();
  loads_.push_back({{"frame", k},
                    {"load_seconds", st.parseSeconds + st.loadSeconds + st.indexSeconds},
                    {"waited_seconds", secondsSince(start)}});
  return *current_;
}

void SceneSeries::prefetch(int k) {
  if (!current_->timeSeries()) return;
  nextFrame_ = k;
  next_ = current_->loadFrameInBackground(k);
}

nlohmann::json SceneSeries::stats() const {
  if (!current_->timeSeries()) return nullptr;
  double load = 0, waited = 0;
  for (const nlohmann::json& l : loads_) {
    load += l["load_seconds"].get<double>();
    waited += l["waited_seconds"].get<double>();
  }
  return {{"loads", loads_}, {"load_seconds", load}, {"waited_seconds", waited}};
}

int renderFrames(const RenderOptions& o, std::unique_ptr<Scene> scene, const FrameOptions& f) {
  const FramePlan plan = planFrames(o, *scene, f, true);
  FrameSink sink(o, f, plan, true);
  nlohmann::json perFrame = nlohmann::json::array(), skipped = nlohmann::json::array();
  const std::vector<int> todo = framesToRender(plan, f.resume, sink, skipped);
  SceneSeries series(std::move(scene));
  FrameProgress progress{!o.quiet && ::isatty(STDERR_FILENO), o.quiet, plan.first, plan.last};
  std::optional<RenderStats> lastStats;
  RenderSettings s = plan.settings;
  double renderSeconds = 0, writeSeconds = 0;
  for (std::size_t i = 0; i < todo.size(); ++i) {
    const int k = todo[i];
    const Scene& frameScene = series.at(k);
    if (i + 1 < todo.size()) series.prefetch(todo[i + 1]);
    s = frameSettings(o, plan, frameScene, k);
    RenderStats rs;
    const Image image = render(frameScene, s, &rs);
    const double written = sink.put(k, image, s.render.background);
    renderSeconds += rs.seconds;
    writeSeconds += written;
    perFrame.push_back({{"frame", k}, {"file", sink.name(k)}, {"camera", cameraJson(s.camera)},
                        {"render_seconds", rs.seconds}, {"write_seconds", written}});
    lastStats = rs;
    progress.frame(k, i + 1, todo.size() - i - 1, sink.name(k), rs.seconds);
  }
  writeSeconds += sink.finish();
  if (!o.quiet)
    std::cerr << "cvg-render: frames " << plan.first << " to " << plan.last << ": "
              << todo.size() << " rendered"
              << (skipped.empty() ? "" : ", " + std::to_string(skipped.size()) + " already written")
              << ", " << secondsSince(progress.start) << " s\n";
  if (o.stats.empty()) return 0;
  nlohmann::json sections =
      lastStats ? renderStatsSections(o, series.at(todo.back()), s, *lastStats, writeSeconds)
                : nlohmann::json::object();
  sections["frames"] = {{"count", plan.animation.frames}, {"rate", plan.animation.rate},
                        {"first", plan.first}, {"last", plan.last}, {"rendered", perFrame},
                        {"skipped", skipped}, {"render_seconds", renderSeconds},
                        {"write_seconds", writeSeconds},
                        {"seconds", secondsSince(progress.start)},
                        {"video", sink.stats(f.rate.value_or(plan.animation.rate))},
                        {"series", series.stats()}};
  writeStats(o.stats, "cvg-render", sections);
  return 0;
}

}  // namespace pbvo::tools
