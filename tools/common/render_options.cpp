#include "render_options.hpp"

#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "pbvo/core/format.hpp"
#include "stats_json.hpp"

namespace pbvo::tools {

namespace {

Vec3d vec3(const std::vector<double>& v) {
  return {v[0], v[1], v[2]};  // CLI11 took exactly three
}

std::string cameraSection(const CameraSpec& c) {
  std::string view = c.type == CameraSpec::Type::Perspective
                         ? "fov: " + formatDouble(c.fov)
                         : "type: orthographic, view_height: " + formatDouble(c.viewHeight);
  return "camera: {eye: " + formatPoint(c.eye) + ", at: " + formatPoint(c.at) +
         ", up: " + formatPoint(c.up) + ", " + view + "}";
}

}  // namespace

void RenderOverrides::applyTo(RenderSettings& s, const Scene& scene) const {
  if (width) s.camera.width = *width;
  if (height) s.camera.height = *height;
  if (spp) s.camera.spp = *spp;
  if (step) s.render.step = *step;
  if (referenceStep) s.render.referenceStep = *referenceStep;
  if (iso) s.render.iso = *iso;
  if (earlyTermination) s.render.earlyTermination = *earlyTermination;
  if (tile) s.render.tileSize = *tile;
  if (refineThreshold) s.render.refineThreshold = *refineThreshold;
  if (refineFactor) s.render.refineFactor = *refineFactor;
  if (!mode.empty()) s.render.mode = *parseRenderMode(mode);  // CLI11 checked the name
  if (noSkip) s.skipping = Skipping::None;
  if (!skip.empty()) s.skipping = *parseSkipping(skip);  // CLI11 checked the name
  s.sweep = sweep;
  if (!columnScale.empty())
    s.render.projection.scale =
        columnScale == "log" ? ProjectionSpec::Scale::Log : ProjectionSpec::Scale::Linear;
  if (!columnRange.empty()) {
    const bool log = s.render.projection.scale == ProjectionSpec::Scale::Log;
    if (!(columnRange[0] < columnRange[1] && (!log || columnRange[0] > 0)))
      throw Error("--column-range: LO,HI must have LO < HI (and LO > 0 for the log scale)");
    s.render.projection.range = std::pair{columnRange[0], columnRange[1]};
  }
  CameraOverrides c;
  c.frame = camera == "auto";
  c.fov = fov;
  if (!eye.empty()) c.eye = vec3(eye);
  if (!at.empty()) c.at = vec3(at);
  if (!up.empty()) c.up = vec3(up);
  s.overrideCamera(c, scene);
}

RenderJob RenderOverrides::job() const {
  return {width, height, spp, step, std::nullopt};
}

namespace {

// "a (its synopsis), b (its synopsis; the default)": a registry's rows for a help text.
template <class Row>
std::string rowsHelp(const Registry<Row>& registry, std::string_view byDefault = {}) {
  std::string rows;
  for (const Row& row : registry)
    rows += (rows.empty() ? "" : ", ") + row.name + " (" + row.synopsis +
            (row.name == byDefault ? "; the default)" : ")");
  return rows;
}

nlohmann::json point(const Vec3d& p) {
  return nlohmann::json::array({p.x, p.y, p.z});
}

// The camera of the render, as the scene's camera section writes it, and where it came from.
nlohmann::json cameraJson(const RenderStats& rs) {
  const CameraSpec& c = rs.camera;
  nlohmann::json j = {{"type", c.type == CameraSpec::Type::Perspective ? "perspective"
                                                                       : "orthographic"},
                      {"eye", point(c.eye)},
                      {"at", point(c.at)},
                      {"up", point(c.up)},
                      {"source", rs.cameraFramed ? "framed" : "scene or command line"}};
  if (c.type == CameraSpec::Type::Perspective)
    j["fov"] = c.fov;
  else
    j["view_height"] = c.viewHeight;
  return j;
}

}  // namespace

std::string modeHelp() {
  return "Render mode: " + rowsHelp(renderModes()) + "; the scene's render.mode if not given";
}

std::string skipHelp() {
  return "Skip up to this level: " +
         rowsHelp(skippingLevels(), skippingName(RenderSettings{}.skipping)) +
         "; the same image at every level";
}

SceneOptions sceneOptions(const RenderOptions& o) {
  SceneOptions load = o.load;
  load.job = o.render.job();
  return load;
}

RenderSettings renderSettings(const RenderOptions& o, const Scene& scene, bool report) {
  RenderSettings s = RenderSettings::from(scene);
  o.render.applyTo(s, scene);
  if (s.frameCamera && report && !o.quiet)
    std::cerr << "cvg-render: " << (scene.camera().given ? "--camera auto" : "no camera section")
              << ": framing the scene's bounds " << formatPoint(scene.bounds().lo) << " to "
              << formatPoint(scene.bounds().hi) << " with\n  " << cameraSection(s.camera)
              << "\n";
  if (report && !o.quiet && ::isatty(STDERR_FILENO))
    s.progress = [last = -1](double f) mutable {
      const int percent = static_cast<int>(100 * f);
      if (percent == last) return;
      last = percent;
      const int filled = percent / 4;
      std::fprintf(stderr, "\rrendering [%.*s%*s] %3d%%%s", filled,
                   "=========================", 25 - filled, "", percent,
                   percent == 100 ? "\n" : "");
      std::fflush(stderr);
    };
  return s;
}

void printSummary(const RenderOptions& o, const RenderSettings& s, const RenderStats& rs,
                  const std::string& featureOrigin) {
  if (o.quiet) return;
  if (rs.columnRange) {  // mode project: no lattice step
    std::cerr << "cvg-render: " << o.out << ": " << s.camera.width << "x" << s.camera.height
              << ", project, " << rs.samples << " kernel line integrals, column range ["
              << rs.columnRange->first << ", " << rs.columnRange->second << "], " << rs.seconds
              << " s\n";
  } else {
    std::cerr << "cvg-render: " << o.out << ": " << s.camera.width << "x" << s.camera.height << ", "
            << toString(s.render.mode) << ", step " << rs.step
            << (rs.stepFromScene ? "" : " (half the smallest feature, " +
                                            featureOrigin + ")")
            << ", " << rs.seconds << " s\n";
  }
  const std::string empty = emptyImageReason(rs, s.render);
  if (!empty.empty()) std::cerr << "cvg-render: warning: the image is empty: " << empty << "\n";
}

nlohmann::json renderStatsSections(const RenderOptions& o, const Scene& scene,
                                   const RenderSettings& s, const RenderStats& rs,
                                   double writeSeconds) {
  const SceneStats& ss = scene.stats();
  nlohmann::json timings = sceneTimings(ss);
  timings["render_seconds"] = rs.seconds;
  timings["ray_setup_seconds"] = rs.raySetupSeconds;
  // The sweeps' share of the worker threads' time (thread-seconds, summed over the threads);
  // the rest of threads x render_seconds is the graph, transfer functions and compositing.
  timings["sweep_traversal_thread_seconds"] = rs.counters.traversalNanos * 1e-9;
  timings["sweep_scatter_thread_seconds"] = rs.counters.scatterNanos * 1e-9;
  timings["write_seconds"] = writeSeconds;
  nlohmann::json work = sceneWork(rs.counters);
  work.update({{"rays", rs.rays},
               {"samples_evaluated", rs.samples},
               {"samples_skipped", rs.samplesSkipped},
               {"iso_refinement_evaluations", rs.refinements},
               {"refined_segments", rs.refinedSegments},
               {"refinement_samples", rs.refinementSamples},
               {"active_intervals", rs.intervals},
               {"rays_in_bounds", rs.raysInBounds},
               {"covered_rays", rs.coveredRays},
               {"samples_with_opacity", rs.opaqueSamples},
               {"max_opacity", rs.maxOpacity}});
  const std::string empty = emptyImageReason(rs, s.render);
  const nlohmann::json render = {
      {"width", s.camera.width},
      {"height", s.camera.height},
      {"spp", s.camera.spp},
      {"mode", toString(s.render.mode)},
      {"step", rs.step},
      {"step_source", rs.stepFromScene ? "scene or command line" : "0.5 x smallest feature"},
      {"smallest_feature", scene.smallestFeature()},
      {"smallest_feature_origin", scene.smallestFeatureOrigin()},
      {"reference_step", rs.referenceStep},
      {"early_termination", s.render.earlyTermination},
      {"iso", s.render.iso},
      {"refine_threshold", s.render.refineThreshold ? nlohmann::json(*s.render.refineThreshold)
                                                    : nlohmann::json(nullptr)},
      {"refine_factor", s.render.refineFactor},
      {"skip", s.skipping != Skipping::None},
      {"skipping", skippingName(s.skipping)},
      {"sweep", s.sweep},
      {"tiles", rs.tiles},
      {"tile_size", s.render.tileSize},
      {"camera", cameraJson(rs)},
      {"column_range", rs.columnRange ? nlohmann::json{rs.columnRange->first, rs.columnRange->second}
                                      : nlohmann::json(nullptr)},
      {"empty_image", empty.empty() ? nlohmann::json(nullptr) : nlohmann::json(empty)}};
  return {{"inputs", {{"scene", o.scene}}},
          {"outputs", {{"image", o.out}}},
          {"timings", timings},
          {"work", work},
          {"index", indexSection(ss.indexes)},
          {"scene", sceneSection(scene)},
          {"render", render}};
}

}  // namespace pbvo::tools
