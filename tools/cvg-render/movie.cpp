// renderFrames (movie.hpp).
#include "movie.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <utility>
#include <vector>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "pbvo/core/image.hpp"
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

}  // namespace

bool namesFrames(const std::string& out) {
  try {
    return framePattern(out).has_value();
  } catch (const Error&) {
    return false;  // not a pattern: a still image's name may hold a '%'
  }
}

int renderFrames(const RenderOptions& o, const Scene& scene, const FrameOptions& f) {
  const AnimationSpec& animation = scene.animation();
  const std::optional<FramePattern> pattern = framePattern(o.out);
  if (!animation.given())
    throw Error("-o " + o.out + " names frames, but the scene has no animation section");
  if (!pattern)
    throw Error("the scene's animation has " + std::to_string(animation.frames) +
                " frames: -o needs a frame number, such as frames/f_%04d.png");
  const auto [first, last] = frameRange(f.range, animation.frames);
  RenderSettings s = renderSettings(o, scene, true);
  s.progress = nullptr;  // a line per frame instead
  const CameraSpec base = s.cameraFor(scene);
  s.frameCamera = false;
  const bool bar = !o.quiet && ::isatty(STDERR_FILENO);
  nlohmann::json perFrame = nlohmann::json::array(), skipped = nlohmann::json::array();
  std::optional<RenderStats> lastStats;
  double renderSeconds = 0, writeSeconds = 0;
  const auto start = Clock::now();
  int done = 0;
  for (int k = first; k <= last; ++k) {
    const std::string path = (*pattern)(k);
    std::error_code ec;
    if (f.resume && std::filesystem::exists(path, ec)) {
      skipped.push_back(k);
      continue;
    }
    s.camera = cameraOfFrame(animation, base, k);
    if (length(s.camera.at - s.camera.eye) == 0)
      throw Error("frame " + std::to_string(k) + ": the animation puts eye and at at the same " +
                  "point " + formatPoint(s.camera.eye));
    RenderStats rs;
    const Image image = render(scene, s, &rs);
    const auto writeStart = Clock::now();
    writeImage(path, image, s.render.background);  // whole or not at all (atomic_file.hpp)
    const double written = secondsSince(writeStart);
    renderSeconds += rs.seconds;
    writeSeconds += written;
    ++done;
    perFrame.push_back({{"frame", k}, {"file", path}, {"camera", cameraOf(s.camera)},
                        {"render_seconds", rs.seconds}, {"write_seconds", written}});
    lastStats = rs;
    const int left = last - k;
    const double eta = secondsSince(start) / done * left;
    if (bar)
      std::fprintf(stderr, "\rframe %d of %d..%d, %d left, ETA %.0f s   %s", k, first, last, left,
                   eta, k == last ? "\n" : "");
    else if (!o.quiet)
      std::cerr << "cvg-render: " << path << ": frame " << k << ", " << rs.seconds << " s\n";
  }
  if (bar && done > 0 && !skipped.empty() && skipped.back() == last)
    std::fputc('\n', stderr);  // the progress line is left open when the last frame was skipped
  if (!o.quiet)
    std::cerr << "cvg-render: frames " << first << " to " << last << ": " << done << " rendered"
              << (skipped.empty() ? "" : ", " + std::to_string(skipped.size()) + " already written")
              << ", " << secondsSince(start) << " s\n";
  if (!o.stats.empty()) {
    nlohmann::json sections = lastStats ? renderStatsSections(o, scene, s, *lastStats, writeSeconds)
                                        : nlohmann::json::object();
    sections["frames"] = {{"count", animation.frames}, {"rate", animation.rate},
                          {"first", first}, {"last", last}, {"rendered", perFrame},
                          {"skipped", skipped}, {"render_seconds", renderSeconds},
                          {"write_seconds", writeSeconds}};
    writeStats(o.stats, "cvg-render", sections);
  }
  return 0;
}

}  // namespace pbvo::tools
