// Section "stiff": a transfer function jumping from 0 to O at F = 0.5 is a stiff integrand for a
// fixed step (docs/numerics.md). Two cases, each rendered with uniform steps and with adaptive
// refinement at a coarse step, error against run time:
//  - the procedural sphere, F > 0.5 on the ball r = 1/4 about (½, ½, ½), O = 0.3, white,
//    orthographic rays along z: the exact pixel is (A, A, A, A) with A = 1 - 0.7^(L/Δref), L the
//    chord through the ball;
//  - a point cloud's field V (the default kernel), O = 0.5 above V = 0.5, against a uniform render
//    at 1/128 of the coarse step (standard and full modes).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>

#include "bench.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo::bench {

namespace {

std::unique_ptr<pbvo::Scene> loadScene(const fs::path& dir, const std::string& text) {
  const fs::path path = dir / "stiff-scene.yaml";
  std::ofstream(path) << text;
  return pbvo::Scene::load(path.string());
}

// The row of `scene` rendered at `step`, refined `factor` times where needed (1: uniform), and
// its error against `ref`.
json stiffRow(const pbvo::Scene& scene, const std::string& workload, double step, int factor,
              const pbvo::Image& ref) {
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
  return row;
}

// The closed-form image of the sphere scene (the file comment).
pbvo::Image exactSphere(const pbvo::Scene& sphere, int size, double refStep) {
  pbvo::Image exact(size, size, false);
  const pbvo::Camera camera(sphere.camera());
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const pbvo::Ray r = camera.ray(x + 0.5, y + 0.5);
      const double d2 = pbvo::sqr(r.origin.x - 0.5) + pbvo::sqr(r.origin.y - 0.5);
      const double chord = d2 < 1.0 / 16 ? 2 * std::sqrt(1.0 / 16 - d2) : 0;
      const float a = static_cast<float>(1 - std::pow(0.7, chord / refStep));
      std::fill_n(exact.pixel(x, y), 4, a);
    }
  return exact;
}

void sphereRows(const fs::path& dir, int size, json& rows) {
  std::cerr << "  stiff: sphere, " << size << "²\n";
  const double refStep = 0.01;
  const auto sphere = loadScene(
      dir,
      "objects:\n  s: {type: procedural, field: sphere, opacity: [[0, 0], [0.5, 0], "
      "[0.500000001, 0.3], [1, 0.3]], color: [1, 1, 1]}\nscene: s\ncamera: {type: "
      "orthographic, eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], up: [0, 1, 0], view_height: "
      "0.6, width: " +
          std::to_string(size) + ", height: " + std::to_string(size) +
          "}\nrender: {mode: dvr, reference_step: " + pbvo::formatDouble(refStep) +
          ", early_termination: 1}\n");
  const pbvo::Image exact = exactSphere(*sphere, size, refStep);
  for (const double step : {0.04, 0.02, 0.01, 0.005, 0.0025, 0.00125, 0.000625})
    rows.push_back(stiffRow(*sphere, "sphere", step, 1, exact));
  for (const double step : {0.02, 0.01})
    for (const int factor : {2, 4, 8, 16, 32, 64})
      rows.push_back(stiffRow(*sphere, "sphere", step, factor, exact));
}

void cloudRows(const Mode& m, const fs::path& dir, const Workload& cloud, json& rows) {
  const int cloudSize = m.name == "full" ? 128 : 64;
  std::cerr << "  stiff: " << cloud.name << ", " << cloudSize << "²\n";
  const double coarse = 0.02;
  const auto points = loadScene(
      dir, "objects:\n  p: {type: points, file: \"" + cloud.file +
               "\", radius: " + cloud.radiusYaml +
               ", index: octree, opacity: [[0, 0], [0.5, 0], [0.5001, 0.5], [1, 0.5]], color: "
               "[0.9, 0.8, 0.7]}\nscene: p\ncamera: " +
               cameraYaml(*cloud.points, cloudSize) + "\nrender: {mode: dvr, reference_step: " +
               pbvo::formatDouble(coarse) + ", early_termination: 1}\n");
  const Timed reference =
      renderScene(*points, [&](pbvo::RenderSettings& s) { s.render.step = coarse / 128; });
  for (const double f : {1, 2, 4, 8, 16})
    rows.push_back(stiffRow(*points, cloud.name, coarse / f, 1, reference.image));
  for (const double step : {coarse, coarse / 2, coarse / 4})
    for (const int factor : {2, 4, 8, 16})
      rows.push_back(stiffRow(*points, cloud.name, step, factor, reference.image));
}

}  // namespace

json stiffSection(const Run& r) {
  json rows = json::array();
  sphereRows(r.dir, r.mode.renderSize, rows);
  if (r.mode.name == "quick") return rows;
  const Workload& cloud = *std::find_if(r.w.table1.begin(), r.w.table1.end(),
                                        [](const Workload& w) { return w.name == "ball-1000"; });
  cloudRows(r.mode, r.dir, cloud, rows);
  return rows;
}

}  // namespace pbvo::bench
