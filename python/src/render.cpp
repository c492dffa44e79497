// pbvo.render (wrapped by pbvo/__init__.py): a scene rendered with its camera and render
// settings, the keywords overriding them, in parallel without the GIL.
#include "pbvo/render/render.hpp"

#include <pybind11/stl.h>

#include <algorithm>
#include <memory>

#include "arrays.hpp"
#include "bindings.hpp"
#include "pbvo/core/format.hpp"
#include "pbvo/scene/animation.hpp"
#include "pbvo/scene/scene.hpp"

namespace pbvo::python {

namespace {

py::dict cameraDict(const CameraSpec& c) {
  py::dict d;
  d["type"] = c.type == CameraSpec::Type::Perspective ? "perspective" : "orthographic";
  d["eye"] = tupleOf(c.eye);
  d["at"] = tupleOf(c.at);
  d["up"] = tupleOf(c.up);
  if (c.type == CameraSpec::Type::Perspective)
    d["fov"] = c.fov;
  else
    d["view_height"] = c.viewHeight;
  return d;
}

// The keys of docs/stats.md (cvg-render's `timings`, `work` and `render` sections, flat).
py::dict renderStats(const RenderStats& r, const RenderSettings& s) {
  const SceneCounters& c = r.counters;
  py::dict d;
  d["render_seconds"] = r.seconds;
  d["ray_setup_seconds"] = r.raySetupSeconds;
  d["step"] = r.step;
  d["reference_step"] = r.referenceStep;
  d["step_source"] = r.stepFromScene ? "scene or command line" : "0.5 x smallest feature";
  d["tiles"] = r.tiles;
  d["threads"] = r.threads;
  d["rays"] = r.rays;
  d["samples_evaluated"] = r.samples;
  d["samples_skipped"] = r.samplesSkipped;
  d["iso_refinement_evaluations"] = r.refinements;
  d["refined_segments"] = r.refinedSegments;
  d["refinement_samples"] = r.refinementSamples;
  d["active_intervals"] = r.intervals;
  d["rays_in_bounds"] = r.raysInBounds;
  d["covered_rays"] = r.coveredRays;
  d["samples_with_opacity"] = r.opaqueSamples;
  d["max_opacity"] = r.maxOpacity;
  d["point_queries"] = c.pointQueries;
  d["influences"] = c.influences;
  d["terminal_evaluations"] = c.terminalEvaluations;
  d["mode"] = toString(s.render.mode);
  d["iso"] = s.render.iso;
  d["background"] = py::make_tuple(s.render.background.r, s.render.background.g,
                                   s.render.background.b);
  d["camera"] = cameraDict(r.camera);
  d["column_range"] = r.columnRange
                          ? py::object(py::make_tuple(r.columnRange->first, r.columnRange->second))
                          : py::object(py::none());
  d["camera_source"] = r.cameraFramed ? "framed" : "scene or keywords";
  const std::string empty = emptyImageReason(r, s.render);
  d["empty_image"] = empty.empty() ? py::object(py::none()) : py::object(py::str(empty));
  return d;
}

// The render settings a Python call can override, each None when not given (or "" for names).
struct RenderKeywords {
  std::optional<int> width, height, spp, refineFactor, tile;
  std::string mode, skip;
  std::optional<double> step, referenceStep, earlyTermination, iso, refineThreshold, fov;
  py::object camera, eye, at, up, background, shading, progress;
  bool sweep = false;
  std::optional<int> frame;  ///< a frame of the scene's animation: its camera
  py::object frameBase;      ///< the camera the animation moves (a camera dict), or None
};

// A camera dict's keys (eye, at, up, fov, type, view_height) into `o` and `c`.
void cameraDictInto(const py::dict& d, CameraOverrides& o, CameraSpec& c) {
  for (const auto& [key, value] : d) {
    const std::string name = key.cast<std::string>();
    if (name == "eye") o.eye = vec3(value, "camera['eye']");
    else if (name == "at") o.at = vec3(value, "camera['at']");
    else if (name == "up") o.up = vec3(value, "camera['up']");
    else if (name == "fov") o.fov = value.cast<double>();
    else if (name == "view_height") c.viewHeight = value.cast<double>();
    else if (name == "type") {
      const std::string t = value.cast<std::string>();
      if (t != "perspective" && t != "orthographic")
        throw py::value_error("camera['type'] must be perspective or orthographic, got '" + t +
                              "'");
      c.type = t == "perspective" ? CameraSpec::Type::Perspective
                                  : CameraSpec::Type::Orthographic;
    } else {
      throw py::value_error("camera: unknown key '" + name +
                            "' (expected eye, at, up, fov, type or view_height)");
    }
  }
}

// camera=: "auto" frames the scene's bounds, a dict sets the camera section's keys (eye, at, up
// and fov as the keywords of the same name, which win; type, view_height), None keeps the
// scene's (framed when it has none). Then RenderSettings::overrideCamera, as cvg-render's options.
void applyCamera(const RenderKeywords& k, RenderSettings& s, const Scene& scene) {
  CameraOverrides o;
  if (py::isinstance<py::str>(k.camera)) {
    if (k.camera.cast<std::string>() != "auto")
      throw py::value_error("camera must be 'auto', a dict or None, got '" +
                            k.camera.cast<std::string>() + "'");
    o.frame = true;
  } else if (py::isinstance<py::dict>(k.camera)) {
    cameraDictInto(k.camera.cast<py::dict>(), o, s.camera);
  } else if (!k.camera.is_none()) {
    throw py::type_error("camera must be 'auto', a dict or None, got " + typeName(k.camera));
  }
  if (k.fov) o.fov = *k.fov;
  if (!k.eye.is_none()) o.eye = vec3(k.eye, "eye");
  if (!k.at.is_none()) o.at = vec3(k.at, "at");
  if (!k.up.is_none()) o.up = vec3(k.up, "up");
  s.overrideCamera(o, scene);
  if (!(s.camera.fov > 0 && s.camera.fov < 180))
    throw py::value_error("fov must be in (0, 180) degrees, got " + formatDouble(s.camera.fov));
}

// frame=k: the camera of frame k of the scene's animation, moving frame_base (the camera of the
// movie's first scene, so that a time series keeps its view) or else the camera made so far.
// Returns the camera moved.
CameraSpec applyFrame(const RenderKeywords& k, RenderSettings& s, const Scene& scene) {
  if (!scene.animation().given()) throw py::value_error("the scene has no animation section");
  if (*k.frame < 0 || *k.frame >= scene.animation().frames)
    throw py::value_error("frame must be in [0, " + std::to_string(scene.animation().frames - 1) +
                          "], got " + std::to_string(*k.frame));
  CameraSpec base = s.cameraFor(scene);
  if (!k.frameBase.is_none()) {
    CameraOverrides o;
    cameraDictInto(k.frameBase.cast<py::dict>(), o, base);
    base.eye = o.eye.value_or(base.eye);
    base.at = o.at.value_or(base.at);
    base.up = o.up.value_or(base.up);
    base.fov = o.fov.value_or(base.fov);
  }
  s.frameCamera = false;
  s.camera = cameraOfFrame(scene.animation(), base, *k.frame);
  if (length(s.camera.at - s.camera.eye) == 0)
    throw py::value_error("frame " + std::to_string(*k.frame) +
                          ": the animation puts eye and at at the same point");
  return base;
}

// The scene's settings with the keywords given in their place.
RenderSettings settingsOf(const Scene& scene, const RenderKeywords& k) {
  RenderSettings s = RenderSettings::from(scene);
  s.sweep = k.sweep;
  if (k.width) s.camera.width = *k.width;
  if (k.height) s.camera.height = *k.height;
  if (k.spp) s.camera.spp = *k.spp;
  if (!k.mode.empty()) s.render.mode = modeOf(k.mode);
  if (k.step) s.render.step = *k.step;
  if (k.referenceStep) s.render.referenceStep = *k.referenceStep;
  if (k.earlyTermination) s.render.earlyTermination = *k.earlyTermination;
  if (k.iso) s.render.iso = *k.iso;
  if (k.refineThreshold) s.render.refineThreshold = *k.refineThreshold;
  if (k.refineFactor) s.render.refineFactor = *k.refineFactor;
  if (k.tile) s.render.tileSize = *k.tile;
  if (!k.shading.is_none()) s.render.shading = k.shading.cast<bool>();
  if (!k.background.is_none()) {
    const Vec3d b = vec3(k.background, "background");
    s.render.background = {b.x, b.y, b.z};
  }
  if (!k.skip.empty()) {
    const auto level = parseSkipping(k.skip);
    if (!level)
      throw py::value_error("skip must be " + oneOf(skippingNames()) + ", got '" + k.skip + "'");
    s.skipping = *level;
  }
  applyCamera(k, s, scene);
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

// The image's column integrals (mode project) as an (H, W) float32 array, or None.
py::object columnOf(const Image& image) {
  if (image.column.empty()) return py::none();
  py::array_t<float> c(std::vector<py::ssize_t>{image.height, image.width});
  std::copy(image.column.begin(), image.column.end(), c.mutable_data());
  return c;
}

py::tuple renderScene(const std::shared_ptr<Scene>& scene, const RenderKeywords& k,
                      std::optional<int> threads) {
  RenderSettings s = settingsOf(*scene, k);
  const std::optional<CameraSpec> base =
      k.frame ? std::optional<CameraSpec>(applyFrame(k, s, *scene)) : std::nullopt;
  // The callback runs on a worker thread, one call at a time: it takes the GIL for the call; an
  // exception it raises is kept and raised once the render is done.
  std::optional<py::error_already_set> callbackError;
  if (!k.progress.is_none()) {
    if (!PyCallable_Check(k.progress.ptr()))
      throw py::type_error("progress must be callable, got " + typeName(k.progress));
    s.progress = [&, callback = k.progress](double fraction) {
      py::gil_scoped_acquire gil;
      if (callbackError) return;
      try {
        callback(fraction);
      } catch (py::error_already_set& e) {
        callbackError = std::move(e);
      }
    };
  }
  Image image;
  RenderStats stats;
  parallel(threads,
           [&] { image = argument("render", [&] { return pbvo::render(*scene, s, &stats); }); });
  if (callbackError) throw std::move(*callbackError);
  py::dict d = renderStats(stats, s);
  if (base) {
    d["frame"] = *k.frame;
    d["frame_base"] = cameraDict(*base);
  }
  return py::make_tuple(rgbaOf(image), depthOf(image), d, columnOf(image));
}

// An (H, W) channel beside rgba (depth, column) as floats, or empty for None.
std::vector<float> channelOf(const py::handle& array, const char* name,
                             const py::array_t<float, py::array::c_style>& rgba) {
  if (array.is_none()) return {};
  const auto c = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(
      floatArray(array, name, 2));
  if (c.shape(0) != rgba.shape(0) || c.shape(1) != rgba.shape(1))
    throw py::value_error(std::string(name) + " must have the shape of rgba's first two axes, got " +
                          shapeOf(c));
  return {c.data(), c.data() + c.size()};
}

// Rendering.save: the arrays render() returned as an image file (writeImage).
void saveImage(const std::string& path, const py::handle& rgbaArray, const py::handle& depthArray,
               const py::handle& columnArray, const py::handle& background) {
  const auto rgba = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(
      floatArray(rgbaArray, "rgba", 3, 4));
  Image image(static_cast<int>(rgba.shape(1)), static_cast<int>(rgba.shape(0)), false);
  std::copy_n(rgba.data(), image.rgba.size(), image.rgba.begin());
  image.depth = channelOf(depthArray, "depth", rgba);
  image.column = channelOf(columnArray, "column", rgba);
  const Vec3d b = vec3(background, "background");
  py::gil_scoped_release release;
  writeImage(path, image, {b.x, b.y, b.z});  // pbvo.Error naming the file
}

}  // namespace

void bindRendering(py::module_& m) {
  m.def("_save_image", &saveImage, py::arg("path"), py::arg("rgba"), py::arg("depth"),
        py::arg("column"), py::arg("background"));
  m.def(
      "render",
      [](const std::shared_ptr<Scene>& scene, std::optional<int> width, std::optional<int> height,
         std::optional<int> spp, const std::string& mode, std::optional<double> step,
         std::optional<double> referenceStep, std::optional<double> earlyTermination,
         std::optional<double> iso, std::optional<double> refineThreshold,
         std::optional<int> refineFactor, std::optional<int> tile, const std::string& skip,
         bool sweep, py::object camera, py::object eye, py::object at, py::object up,
         std::optional<double> fov, py::object background, py::object shading,
         py::object progress, std::optional<int> threads, std::optional<int> frame,
         py::object frameBase) {
        RenderKeywords k{width, height, spp, refineFactor, tile, mode, skip,
                         step, referenceStep, earlyTermination, iso, refineThreshold, fov,
                         camera, eye, at, up, background, shading, progress, sweep,
                         frame, frameBase};
        return renderScene(scene, k, threads);
      },
      py::arg("scene"), py::kw_only(), py::arg("width") = py::none(),
      py::arg("height") = py::none(), py::arg("spp") = py::none(), py::arg("mode") = "",
      py::arg("step") = py::none(), py::arg("reference_step") = py::none(),
      py::arg("early_termination") = py::none(), py::arg("iso") = py::none(),
      py::arg("refine_threshold") = py::none(), py::arg("refine_factor") = py::none(),
      py::arg("tile") = py::none(), py::arg("skip") = "", py::arg("sweep") = false,
      py::arg("camera") = py::none(), py::arg("eye") = py::none(), py::arg("at") = py::none(),
      py::arg("up") = py::none(), py::arg("fov") = py::none(),
      py::arg("background") = py::none(), py::arg("shading") = py::none(),
      py::arg("progress") = py::none(), py::arg("threads") = py::none(),
      py::arg("frame") = py::none(), py::arg("frame_base") = py::none());
}

}  // namespace pbvo::python
