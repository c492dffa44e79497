// renderFrames (movie.hpp).
#include "movie.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <future>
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

nlohmann::json cameraOf(const CameraSpec& c) {
  const auto vec = [](const Vec3d& v) { return nlohmann::json::array({v.x, v.y, v.z}); };
  return {{"eye", vec(c.eye)}, {"at", vec(c.at)}, {"up", vec(c.up)}, {"fov", c.fov},
          {"view_height", c.viewHeight}};
}

// Where the frames go: the files of a pattern, or one video (made before the first frame renders,
// so that a size or codec it refuses stops the run before any work).
class FrameSink {
 public:
  FrameSink(const RenderOptions& o, const FrameOptions& f, const AnimationSpec& a,
            const CameraSpec& camera)
      : out_(o.out), pattern_(framePattern(o.out)) {
    if (pattern_) return;
    if (!namesVideo(o.out))
      throw Error("the scene's animation has " + std::to_string(a.frames) +
                  " frames: -o needs a frame number, such as frames/f_%04d.png, or a video "
                  "(.mp4, .mov, .mkv, .webm)");
    if (f.resume)
      throw Error("--resume skips the frames of an image sequence already written; a video (-o " +
                  o.out + ") is written whole in one run");
    VideoSettings v = f.video;
    v.rate = f.rate.value_or(a.rate);
    video_ = std::make_unique<VideoWriter>(o.out, camera.width, camera.height, v);
  }
  std::string name(int k) const { return pattern_ ? (*pattern_)(k) : out_; }
  bool written(int k) const {
    std::error_code ec;
    return pattern_ && std::filesystem::exists((*pattern_)(k), ec);
  }
  // Seconds it took to write (or encode) the frame.
  double put(int k, const Image& image, const Rgbd& background) {
    const auto start = Clock::now();
    if (video_)
      video_->add(image, background);
    else
      writeImage((*pattern_)(k), image, background);  // whole or not at all (atomic_file.hpp)
    return secondsSince(start);
  }
  double finish() {
    const auto start = Clock::now();
    if (video_) video_->finish();
    return secondsSince(start);
  }
  nlohmann::json stats(double rate) const {
    if (!video_) return nullptr;
    return {{"file", out_}, {"codec", video_->codec()}, {"quality", video_->quality()},
            {"rate", rate}, {"frames", video_->framesWritten()}};
  }

 private:
  std::string out_;
  std::optional<FramePattern> pattern_;
  std::unique_ptr<VideoWriter> video_;
};

// The scene of each frame: for a still scene the one loaded; for a time series the frame's own,
// the next one loading on another thread (prefetch) while the current one renders, so at most
// two are in memory. A load's error reaches the frame that needs it (at), after the frames
// before it were written.
class SceneSeries {
 public:
  explicit SceneSeries(std::unique_ptr<Scene> first) : current_(std::move(first)) {}
  const Scene& at(int k) {
    if (!current_->timeSeries() || current_->frame() == k) return *current_;
    if (next_.valid() && nextFrame_ == k) {
      const auto start = Clock::now();
      Loaded loaded = next_.get();
      loads_.push_back({{"frame", k}, {"load_seconds", loaded.seconds},
                        {"waited_seconds", secondsSince(start)}});
      current_ = std::move(loaded.scene);
      return *current_;
    }
    const auto start = Clock::now();
    current_ = current_->loadFrame(k);
    loads_.push_back({{"frame", k}, {"load_seconds", secondsSince(start)},
                      {"waited_seconds", secondsSince(start)}});
    return *current_;
  }
  void prefetch(int k) {
    if (!current_->timeSeries()) return;
    nextFrame_ = k;
    next_ = std::async(std::launch::async, [scene = current_.get(), k] {
      const auto start = Clock::now();
      std::unique_ptr<Scene> s = scene->loadFrame(k);
      return Loaded{std::move(s), secondsSince(start)};
    });
  }
  // Each frame's load after the first, and how much of the loading the renders hid.
  nlohmann::json stats() const {
    if (!current_->timeSeries()) return nullptr;
    double load = 0, waited = 0;
    for (const nlohmann::json& l : loads_) {
      load += l["load_seconds"].get<double>();
      waited += l["waited_seconds"].get<double>();
    }
    return {{"loads", loads_}, {"load_seconds", load}, {"waited_seconds", waited},
            {"hidden_fraction", load > 0 ? 1 - waited / load : 0.0}};
  }

 private:
  struct Loaded {
    std::unique_ptr<Scene> scene;
    double seconds = 0;
  };
  std::unique_ptr<Scene> current_;
  std::future<Loaded> next_;  // after current_: destroyed first, waiting for a load under way
  int nextFrame_ = -1;
  nlohmann::json loads_ = nlohmann::json::array();
};

// The frames of [first, last] to render: all, or with --resume those not written yet.
std::vector<int> framesToRender(int first, int last, bool resume, const FrameSink& sink,
                                nlohmann::json& skipped) {
  std::vector<int> todo;
  for (int k = first; k <= last; ++k)
    if (resume && sink.written(k))
      skipped.push_back(k);
    else
      todo.push_back(k);
  return todo;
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

int firstFrameOf(const FrameOptions& f) {
  try {
    return f.range.empty() ? 0 : std::max(0, std::stoi(f.range));
  } catch (const std::exception&) {
    return 0;
  }
}

int renderFrames(const RenderOptions& o, std::unique_ptr<Scene> scene, const FrameOptions& f) {
  const AnimationSpec animation = scene->animation();
  if (!animation.given())
    throw Error("-o " + o.out + " names frames, but the scene has no animation section");
  const auto [first, last] = frameRange(f.range, animation.frames);
  RenderSettings s = renderSettings(o, *scene, true);
  const CameraSpec base = s.cameraFor(*scene);
  FrameSink sink(o, f, animation, base);
  nlohmann::json perFrame = nlohmann::json::array(), skipped = nlohmann::json::array();
  const std::vector<int> todo = framesToRender(first, last, f.resume, sink, skipped);
  SceneSeries series(std::move(scene));
  FrameProgress progress{!o.quiet && ::isatty(STDERR_FILENO), o.quiet, first, last};
  std::optional<RenderStats> lastStats;
  double renderSeconds = 0, writeSeconds = 0;
  for (std::size_t i = 0; i < todo.size(); ++i) {
    const int k = todo[i];
    const Scene& frameScene = series.at(k);
    if (i + 1 < todo.size()) series.prefetch(todo[i + 1]);
    if (frameScene.timeSeries()) s = renderSettings(o, frameScene, false);  // its own step
    s.progress = nullptr;  // a line per frame instead
    s.frameCamera = false;
    s.camera = cameraOfFrame(animation, base, k);
    if (length(s.camera.at - s.camera.eye) == 0)
      throw Error("frame " + std::to_string(k) + ": the animation puts eye and at at the same " +
                  "point " + formatPoint(s.camera.eye));
    RenderStats rs;
    const Image image = render(frameScene, s, &rs);
    const double written = sink.put(k, image, s.render.background);
    renderSeconds += rs.seconds;
    writeSeconds += written;
    perFrame.push_back({{"frame", k}, {"file", sink.name(k)}, {"camera", cameraOf(s.camera)},
                        {"render_seconds", rs.seconds}, {"write_seconds", written}});
    lastStats = rs;
    progress.frame(k, i + 1, todo.size() - i - 1, sink.name(k), rs.seconds);
  }
  writeSeconds += sink.finish();
  if (!o.quiet)
    std::cerr << "cvg-render: frames " << first << " to " << last << ": " << todo.size()
              << " rendered"
              << (skipped.empty() ? "" : ", " + std::to_string(skipped.size()) + " already written")
              << ", " << secondsSince(progress.start) << " s\n";
  if (!o.stats.empty()) {
    nlohmann::json sections =
        lastStats ? renderStatsSections(o, series.at(todo.back()), s, *lastStats, writeSeconds)
                  : nlohmann::json::object();
    sections["frames"] = {{"count", animation.frames}, {"rate", animation.rate},
                          {"first", first}, {"last", last}, {"rendered", perFrame},
                          {"skipped", skipped}, {"render_seconds", renderSeconds},
                          {"write_seconds", writeSeconds},
                          {"video", sink.stats(f.rate.value_or(animation.rate))},
                          {"series", series.stats()}};
    writeStats(o.stats, "cvg-render", sections);
  }
  return 0;
}

}  // namespace pbvo::tools
