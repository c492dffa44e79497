#include "cvg_render.hpp"

#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "pbvo/core/format.hpp"
#include "stats_json.hpp"

namespace pbvo::tools {

void RenderOverrides::applyTo(RenderSettings& s) const {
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
  o.render.applyTo(s);
  if (!s.camera.given && report && !o.quiet)
    std::cerr << "cvg-render: warning: the scene has no camera section; using the default camera\n";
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

void printSummary(const RenderOptions& o, const RenderSettings& s, const RenderStats& rs) {
  if (o.quiet) return;
  std::cerr << "cvg-render: " << o.out << ": " << s.camera.width << "x" << s.camera.height << ", "
            << toString(s.render.mode) << ", step " << formatDouble(rs.step)
            << (rs.stepFromScene ? "" : " (from the smallest feature)") << ", " << rs.seconds
            << " s\n";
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
               {"active_intervals", rs.intervals}});
  const nlohmann::json render = {
      {"width", s.camera.width},
      {"height", s.camera.height},
      {"spp", s.camera.spp},
      {"mode", toString(s.render.mode)},
      {"step", rs.step},
      {"step_source", rs.stepFromScene ? "scene or command line" : "0.5 x smallest feature"},
      {"smallest_feature", scene.smallestFeature()},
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
      {"tile_size", s.render.tileSize}};
  return {{"inputs", {{"scene", o.scene}}},
          {"outputs", {{"image", o.out}}},
          {"timings", timings},
          {"work", work},
          {"index", indexSection(ss.indexes)},
          {"scene", sceneSection(scene)},
          {"render", render}};
}

}  // namespace pbvo::tools
