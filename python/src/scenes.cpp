// pbvo.Scene: CVG scenes from files or text, evaluated at many positions in parallel without
// the GIL.
#include <pybind11/stl.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <memory>

#include "arrays.hpp"
#include "bindings.hpp"
#include "pbvo/scene/animation.hpp"
#include "pbvo/scene/scene.hpp"

namespace pbvo::python {

namespace {

std::shared_ptr<Scene> loadScene(const std::string& path,
                                 const std::vector<std::string>& dataPath) {
  py::gil_scoped_release release;
  return std::shared_ptr<Scene>(Scene::load(path, sceneOptionsOf(dataPath)));
}

std::shared_ptr<Scene> sceneFromYaml(const std::string& text, const std::string& name,
                                     const std::vector<std::string>& dataPath) {
  py::gil_scoped_release release;
  return std::shared_ptr<Scene>(Scene::fromYaml(text, name, sceneOptionsOf(dataPath)));
}

// s at every position of qs, on at most `threads` workers, each with its own context.
std::vector<VolumeSample> evaluateAll(const Scene& s, std::span<const Vec3d> qs, unsigned flags,
                                      std::optional<int> threads) {
  std::vector<VolumeSample> out(qs.size());
  parallel(threads, [&] {
    tbb::enumerable_thread_specific<std::unique_ptr<SceneContext>> contexts(
        [&] { return s.makeContext(); });
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, qs.size(), 256),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        SceneContext& ctx = *contexts.local();
                        for (std::size_t i = r.begin(); i != r.end(); ++i)
                          out[i] = s.evaluate(qs[i], flags, ctx);
                      });
  });
  return out;
}

// The samples as evaluate() returns them: (O, R, G, B), R, G and B None without colour, and
// dO/dq (N, 3) after them with the gradient.
py::tuple sampleArrays(const std::vector<VolumeSample>& out, bool color, bool gradient) {
  const auto n = static_cast<py::ssize_t>(out.size());
  py::array_t<double> o(n), r(n), g(n), b(n), grad(std::vector<py::ssize_t>{n, 3});
  for (std::size_t i = 0; i < out.size(); ++i) {
    o.mutable_data()[i] = out[i].opacity;
    r.mutable_data()[i] = out[i].color.r;
    g.mutable_data()[i] = out[i].color.g;
    b.mutable_data()[i] = out[i].color.b;
    double* d = grad.mutable_data() + 3 * i;
    d[0] = out[i].gradient.x, d[1] = out[i].gradient.y, d[2] = out[i].gradient.z;
  }
  const py::object none = py::none();
  py::tuple t = color ? py::make_tuple(o, r, g, b) : py::make_tuple(o, none, none, none);
  return gradient ? py::tuple(t + py::make_tuple(grad)) : t;
}

py::tuple evaluate(const Scene& s, const py::object& q, bool color, bool gradient,
                   std::optional<int> threads) {
  const py::array qa = floatArray(q, "q", 2, 3);
  std::vector<Vec3d> copy;
  const std::span<const Vec3d> qs = positions(qa, copy);
  const unsigned flags = (color ? kEvalColor : 0u) | (gradient ? kEvalGradient : 0u);
  return sampleArrays(evaluateAll(s, qs, flags, threads), color, gradient);
}

py::tuple sceneBounds(const Scene& s) {
  return tupleOf(s.bounds());
}

py::dict sceneStats(const Scene& s) {
  const SceneStats& st = s.stats();
  py::list files, indexes;
  for (const auto& f : st.files)
    files.append(py::dict(py::arg("path") = f.path, py::arg("kind") = f.kind,
                          py::arg("objects") = f.objects, py::arg("seconds") = f.seconds,
                          py::arg("bytes") = f.bytes, py::arg("elements") = f.elements,
                          py::arg("non_finite_voxels") = f.nonFiniteVoxels,
                          py::arg("metadata") = f.metadata));
  for (const auto& i : st.indexes)
    indexes.append(py::dict(py::arg("file") = i.file, py::arg("objects") = i.objects,
                            py::arg("structure") = i.stats.parameters,
                            py::arg("build_seconds") = i.stats.buildSeconds,
                            py::arg("bytes") = i.stats.bytes));
  return py::dict(
      py::arg("files") = files, py::arg("indexes") = indexes, py::arg("reachable") = st.reachable,
      py::arg("unreachable") = st.unreachable, py::arg("warnings") = st.warnings,
      py::arg("terminal_instances") = st.terminalInstances,
      py::arg("parse_seconds") = st.parseSeconds, py::arg("load_seconds") = st.loadSeconds,
      py::arg("index_seconds") = st.indexSeconds);
}

// The animation section as a dict (the file's keys), or None.
py::object animationOf(const Scene& s) {
  const AnimationSpec& a = s.animation();
  if (!a.given()) return py::none();
  py::list keys;
  for (const CameraKey& k : a.keys) {
    py::dict key(py::arg("time") = k.time, py::arg("eye") = tupleOf(k.eye),
                 py::arg("at") = tupleOf(k.at));
    if (k.up) key["up"] = tupleOf(*k.up);
    if (k.fov) key["fov"] = *k.fov;
    if (k.viewHeight) key["view_height"] = *k.viewHeight;
    keys.append(key);
  }
  py::dict d(py::arg("frames") = a.frames, py::arg("rate") = a.rate);
  if (!a.keys.empty()) d["keys"] = keys;
  if (a.orbit) {
    py::dict o(py::arg("axis") = tupleOf(a.orbit->axis), py::arg("degrees") = a.orbit->degrees);
    if (a.orbit->center) o["center"] = tupleOf(*a.orbit->center);
    d["orbit"] = o;
  }
  return d;
}

// Scene::loadFrameInBackground's load, and the scene it reads (kept until the load ends: members
// go in reverse order).
struct PendingScene {
  std::shared_ptr<const Scene> from;
  SceneLoad load;
  std::shared_ptr<Scene> result() {
    if (!load.valid()) throw py::value_error("the scene was taken already");
    py::gil_scoped_release release;
    return std::shared_ptr<Scene>(load.get());
  }
  ~PendingScene() {
    py::gil_scoped_release release;  // a load under way ends first (~SceneLoad waits)
    load = SceneLoad();
  }
};

std::unique_ptr<PendingScene> loadFrameInBackground(const std::shared_ptr<Scene>& s, int frame) {
  auto p = std::make_unique<PendingScene>();
  p->from = s;
  p->load = s->loadFrameInBackground(frame);
  return p;
}

std::shared_ptr<Scene> loadFrame(const Scene& s, int frame) {
  py::gil_scoped_release release;  // pbvo.render_frames loads the next frame on another thread
  return std::shared_ptr<Scene>(s.loadFrame(frame));
}

}  // namespace

void bindScene(py::module_& m) {
  py::class_<PendingScene>(m, "_PendingScene")
      .def("result", &PendingScene::result, "The scene, once loaded (without the GIL).");
  py::class_<Scene, std::shared_ptr<Scene>>(m, "Scene", R"doc(
A loaded CVG scene: terminal objects (points, volumes, procedural fields) combined by CVG
operators (docs/scene-format.md). Scene.load(path), Scene.from_yaml(text), Scene.from_dict(d),
or SceneBuilder(...).build().)doc")
      .def_static("load", &loadScene, py::arg("path"), py::kw_only(),
                  py::arg("data_path") = std::vector<std::string>{})
      .def_static("from_yaml", &sceneFromYaml, py::arg("text"), py::kw_only(),
                  py::arg("name") = "<string>", py::arg("data_path") = std::vector<std::string>{},
                  "A scene file's text; `name` stands for the file in errors; relative data files "
                  "are found from the current folder and data_path.")
      .def("evaluate", &evaluate, py::arg("q"), py::kw_only(), py::arg("color") = true,
           py::arg("gradient") = false, py::arg("threads") = py::none(),
           "(O, R, G, B) at the (N, 3) world positions q: four (N,) float64 arrays (R, G, B None "
           "with color=False), and with gradient=True a fifth, dO/dq (N, 3); without the GIL.")
      .def_property_readonly("bounds", &sceneBounds)
      .def_property_readonly("stats", &sceneStats)
      .def_property_readonly("path", &Scene::path)
      .def_property_readonly("animation", &animationOf,
                             "The animation section as a dict (frames, rate, keys or orbit), or "
                             "None")
      .def_property_readonly("time_series", &Scene::timeSeries,
                             "Whether an object's file names a time series ({frame}, or a list)")
      .def_property_readonly("frame", &Scene::frame, "The frame of the series files loaded")
      .def("load_frame", &loadFrame, py::arg("frame"),
           "The same scene with the series files of `frame`, loaded anew (without the GIL).")
      .def("_load_frame_in_background", &loadFrameInBackground, py::arg("frame"));
}

}  // namespace pbvo::python
