// pbvo.render (wrapped by pbvo/__init__.py): a scene rendered with its camera and render
// settings, the keywords overriding them, in parallel without the GIL.
#include "pbvo/render/render.hpp"

#include <pybind11/stl.h>

#include <algorithm>
#include <memory>

#include "arrays.hpp"
#include "bindings.hpp"
#include "pbvo/core/format.hpp"
#include "pbvo/scene/scene.hpp"

namespace pbvo::python {

namespace {

py::dict renderStats(const RenderStats& r) {
  const SceneCounters& c = r.counters;
  return py::dict(
      py::arg("seconds") = r.seconds, py::arg("step") = r.step,
      py::arg("reference_step") = r.referenceStep, py::arg("step_from_scene") = r.stepFromScene,
      py::arg("tiles") = r.tiles, py::arg("threads") = r.threads, py::arg("rays") = r.rays,
      py::arg("samples") = r.samples, py::arg("samples_skipped") = r.samplesSkipped,
      py::arg("refinements") = r.refinements, py::arg("refined_segments") = r.refinedSegments,
      py::arg("intervals") = r.intervals, py::arg("ray_setup_seconds") = r.raySetupSeconds,
      py::arg("point_queries") = c.pointQueries, py::arg("influences") = c.influences,
      py::arg("terminal_evaluations") = c.terminalEvaluations);
}

// The scene's settings with the keywords given ("" or None: the scene's) in their place.
RenderSettings settingsOf(const Scene& scene, std::optional<int> width, std::optional<int> height,
                          std::optional<int> spp, const std::string& mode,
                          std::optional<double> step, std::optional<double> earlyTermination,
                          const std::string& skip, bool sweep) {
  RenderSettings s = RenderSettings::from(scene);
  s.sweep = sweep;
  if (width) s.camera.width = *width;
  if (height) s.camera.height = *height;
  if (spp) s.camera.spp = *spp;
  if (!mode.empty()) s.render.mode = modeOf(mode);
  if (step) s.render.step = *step;
  if (earlyTermination) s.render.earlyTermination = *earlyTermination;
  if (!skip.empty()) {
    const auto k = parseSkipping(skip);
    if (!k)
      throw py::value_error("skip must be " + oneOf(skippingNames()) + ", got '" + skip + "'");
    s.skipping = *k;
  }
  return s;
}

// The image's premultiplied RGBA as an (H, W, 4) float32 array.
py::array_t<float> rgbaOf(const Image& image) {
  py::array_t<float> rgba(std::vector<py::ssize_t>{image.height, image.width, 4});
  std::copy(image.rgba.begin(), image.rgba.end(), rgba.mutable_data());
  return rgba;
}

// The image's ray distances as an (H, W) float32 array, or None when it has none.
py::object depthOf(const Image& image) {
  if (image.depth.empty()) return py::none();
  py::array_t<float> d(std::vector<py::ssize_t>{image.height, image.width});
  std::copy(image.depth.begin(), image.depth.end(), d.mutable_data());
  return d;
}

py::tuple renderScene(const std::shared_ptr<Scene>& scene, std::optional<int> width,
                      std::optional<int> height, std::optional<int> spp, const std::string& mode,
                      std::optional<double> step, std::optional<double> earlyTermination,
                      const std::string& skip, bool sweep, std::optional<int> threads) {
  const RenderSettings s =
      settingsOf(*scene, width, height, spp, mode, step, earlyTermination, skip, sweep);
  Image image;
  RenderStats stats;
  parallel(threads,
           [&] { image = argument("render", [&] { return pbvo::render(*scene, s, &stats); }); });
  return py::make_tuple(rgbaOf(image), depthOf(image), renderStats(stats));
}

}  // namespace

void bindRendering(py::module_& m) {
  m.def("render", &renderScene, py::arg("scene"), py::kw_only(), py::arg("width") = py::none(),
        py::arg("height") = py::none(), py::arg("spp") = py::none(), py::arg("mode") = "",
        py::arg("step") = py::none(), py::arg("early_termination") = py::none(),
        py::arg("skip") = "", py::arg("sweep") = false, py::arg("threads") = py::none());
}

}  // namespace pbvo::python
