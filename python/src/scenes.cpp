// pbvo.Scene, pbvo.SceneBuilder and pbvo.render: CVG scenes from files, text or calls, evaluated
// and rendered in parallel without the GIL.
#include <pybind11/stl.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include "arrays.hpp"
#include "bindings.hpp"
#include "pbvo/core/format.hpp"
#include "pbvo/render/render.hpp"
#include "pbvo/scene/scene.hpp"
#include "pbvo/scene/scene_builder.hpp"
#include "volume_object.hpp"

namespace pbvo::python {

namespace {

// A 4x4 (last row 0 0 0 1) or 3x4 matrix as an affine map.
std::optional<Affine3> transformOf(const py::handle& t) {
  if (t.is_none()) return std::nullopt;
  if (py::isinstance<py::str>(t)) throw py::type_error("transform must be a 4x4 or 3x4 matrix");
  const py::array a = floatArray(py::array_t<double>::ensure(t), "transform", 2);
  if (!((a.shape(0) == 4 || a.shape(0) == 3) && a.shape(1) == 4))
    throw py::value_error("transform must have shape (4, 4) or (3, 4), got " + shapeOf(a));
  const auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  double m[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (int j = 0; j < 4; ++j)
      m[i][j] = d.at(i, j);
  return argument("transform", [&] { return Affine3::fromMatrix(m); });
}

std::optional<Box3d> boxOf(const py::handle& b) {
  if (b.is_none()) return std::nullopt;
  const auto rows = b.cast<std::vector<py::object>>();
  if (rows.size() != 2) throw py::value_error("bbox must be ((x0, y0, z0), (x1, y1, z1))");
  return Box3d{vec3(rows[0], "bbox"), vec3(rows[1], "bbox")};
}

// [(s, r, g, b), ...] as a colour transfer function.
ColorTransferFunction colorTransferOf(const py::handle& rows, const char* what) {
  std::vector<std::pair<double, Rgbd>> pts;
  for (const py::handle r : rows) {
    const auto v = r.cast<std::vector<double>>();
    if (v.size() != 4) throw py::value_error(std::string(what) + " rows must be (s, r, g, b)");
    pts.push_back({v[0], Rgbd{v[1], v[2], v[3]}});
  }
  return argument(what, [&] { return ColorTransferFunction(pts); });
}

// The keys every terminal takes, as keyword arguments.
ObjectCommon commonOf(const py::handle& bbox, const py::handle& transform,
                      const py::handle& opacity, const py::handle& color) {
  ObjectCommon c;
  c.bbox = boxOf(bbox);
  c.transform = transformOf(transform);
  if (!opacity.is_none()) {
    const auto pts = opacity.cast<std::vector<std::pair<double, double>>>();
    c.opacity = argument("opacity", [&] { return TransferFunction(pts); });
  }
  if (py::isinstance<py::str>(color)) {
    if (color.cast<std::string>() != "per-point")
      throw py::value_error(
          "color must be (r, g, b), [(s, r, g, b), ...], 'per-point' or {'from': property, "
          "'map': ..., 'colormap': ...}");
    c.color.kind = ColorSpec::Kind::PerPoint;
  } else if (py::isinstance<py::dict>(color)) {  // {"from": NAME, "map": ..., "colormap": ...}
    const py::dict d = color.cast<py::dict>();
    for (const auto& [k, v] : d) {
      const std::string key = py::str(k);
      if (key != "from" && key != "map" && key != "colormap")
        throw py::value_error("color: unknown key '" + key + "' (expected from, map, colormap)");
    }
    if (!d.contains("from")) throw py::value_error("color: a property colour needs 'from'");
    const std::string from = d["from"].cast<std::string>();
    AttributeSource a = AttributeSource::property(from);
    if (d.contains("map")) {
      const auto m = d["map"].cast<std::vector<double>>();
      if (m.size() != 4) throw py::value_error("color: map must be (in_lo, in_hi, out_lo, out_hi)");
      a = argument("color", [&] {
        return AttributeSource::property(from, LinearMap::make(m[0], m[1], m[2], m[3]));
      });
    }
    std::optional<ColorTransferFunction> colormap;
    if (d.contains("colormap")) colormap = colorTransferOf(d["colormap"], "color: colormap");
    c.color.kind = ColorSpec::Kind::Property;
    c.color.property = ColorSource::fromProperty(std::move(a), std::move(colormap));
  } else if (!color.is_none()) {
    const auto rows = color.cast<std::vector<py::object>>();
    if (rows.size() == 3 && !py::isinstance<py::sequence>(rows[0])) {
      const Vec3d k = vec3(color, "color");
      c.color.constant = {k.x, k.y, k.z};
    } else {
      c.color.transfer = colorTransferOf(color, "color");
      c.color.kind = ColorSpec::Kind::Transfer;
    }
  }
  return c;
}

// kwargs applied to a struct's fields by name; unknown names are a TypeError listing the known.
template <class T>
struct Fields {
  using Setter = std::function<void(T&, const py::handle&)>;
  std::vector<std::pair<std::string, Setter>> setters;
  void apply(T& t, const py::kwargs& kw, const char* what) const {
    for (const auto& [k, v] : kw) {
      const std::string key = py::str(k);
      const auto it = std::find_if(setters.begin(), setters.end(),
                                   [&](const auto& s) { return s.first == key; });
      if (it == setters.end()) {
        std::string known;
        for (const auto& s : setters)
          known += (known.empty() ? "" : ", ") + s.first;
        throw py::type_error(std::string(what) + "() got an unexpected keyword '" + key +
                             "' (expected " + known + ")");
      }
      it->second(t, v);
    }
  }
};

const Fields<CameraSpec>& cameraFields() {
  static const Fields<CameraSpec> f{{
      {"type",
       [](CameraSpec& c, const py::handle& v) {
         const auto s = v.cast<std::string>();
         if (s != "perspective" && s != "orthographic")
           throw py::value_error("type must be 'perspective' or 'orthographic', got '" + s + "'");
         c.type =
             s == "perspective" ? CameraSpec::Type::Perspective : CameraSpec::Type::Orthographic;
       }},
      {"eye", [](CameraSpec& c, const py::handle& v) { c.eye = vec3(v, "eye"); }},
      {"at", [](CameraSpec& c, const py::handle& v) { c.at = vec3(v, "at"); }},
      {"up", [](CameraSpec& c, const py::handle& v) { c.up = vec3(v, "up"); }},
      {"fov", [](CameraSpec& c, const py::handle& v) { c.fov = v.cast<double>(); }},
      {"view_height", [](CameraSpec& c, const py::handle& v) { c.viewHeight = v.cast<double>(); }},
      {"width", [](CameraSpec& c, const py::handle& v) { c.width = v.cast<int>(); }},
      {"height", [](CameraSpec& c, const py::handle& v) { c.height = v.cast<int>(); }},
      {"spp", [](CameraSpec& c, const py::handle& v) { c.spp = v.cast<int>(); }},
  }};
  return f;
}

const Fields<RenderSpec>& renderFields() {
  using R = RenderSpec;
  const auto num = [](double R::*field) {
    return [field](R& r, const py::handle& v) { r.*field = v.cast<double>(); };
  };
  static const Fields<RenderSpec> f{{
      {"mode", [](R& r, const py::handle& v) { r.mode = modeOf(v.cast<std::string>()); }},
      {"step", [](R& r, const py::handle& v) { r.step = v.cast<double>(); }},
      {"reference_step", [](R& r, const py::handle& v) { r.referenceStep = v.cast<double>(); }},
      {"early_termination", num(&R::earlyTermination)},
      {"background",
       [](R& r, const py::handle& v) {
         const Vec3d b = vec3(v, "background");
         r.background = {b.x, b.y, b.z};
       }},
      {"iso", num(&R::iso)},
      {"tile", [](R& r, const py::handle& v) { r.tileSize = v.cast<int>(); }},
      {"shading", [](R& r, const py::handle& v) { r.shading = v.cast<bool>(); }},
      {"ambient", num(&R::ambient)},
      {"diffuse", num(&R::diffuse)},
      {"specular", num(&R::specular)},
      {"shininess", num(&R::shininess)},
      {"refine_threshold", [](R& r, const py::handle& v) { r.refineThreshold = v.cast<double>(); }},
      {"refine_factor", [](R& r, const py::handle& v) { r.refineFactor = v.cast<int>(); }},
  }};
  return f;
}

py::dict sceneStats(const Scene& s) {
  const SceneStats& st = s.stats();
  py::list files, indexes;
  for (const auto& f : st.files)
    files.append(py::dict(py::arg("path") = f.path, py::arg("kind") = f.kind,
                          py::arg("objects") = f.objects, py::arg("seconds") = f.seconds,
                          py::arg("bytes") = f.bytes, py::arg("elements") = f.elements,
                          py::arg("non_finite_voxels") = f.nonFiniteVoxels));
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

}  // namespace

void bindScenes(py::module_& m) {
  py::class_<Scene, std::shared_ptr<Scene>>(m, "Scene", R"doc(
A loaded CVG scene: terminal objects (points, volumes, procedural fields) combined by CVG
operators (docs/scene-format.md). Scene.load(path), Scene.from_yaml(text), Scene.from_dict(d),
or SceneBuilder(...).build().)doc")
      .def_static(
          "load",
          [](const std::string& path, const std::vector<std::string>& dataPath) {
            py::gil_scoped_release release;
            return std::shared_ptr<Scene>(Scene::load(path, sceneOptionsOf(dataPath)));
          },
          py::arg("path"), py::kw_only(), py::arg("data_path") = std::vector<std::string>{})
      .def_static(
          "from_yaml",
          [](const std::string& text, const std::string& name,
             const std::vector<std::string>& dataPath) {
            py::gil_scoped_release release;
            return std::shared_ptr<Scene>(Scene::fromYaml(text, name, sceneOptionsOf(dataPath)));
          },
          py::arg("text"), py::kw_only(), py::arg("name") = "<string>",
          py::arg("data_path") = std::vector<std::string>{},
          "A scene file's text; `name` stands for the file in errors; relative data files are "
          "found from the current folder and data_path.")
      .def(
          "evaluate",
          [](const Scene& s, const py::object& q, bool color, bool gradient,
             std::optional<int> threads) {
            const py::array qa = floatArray(q, "q", 2, 3);
            std::vector<Vec3d> copy;
            const std::span<const Vec3d> qs = positions(qa, copy);
            const auto n = static_cast<py::ssize_t>(qs.size());
            std::vector<VolumeSample> out(qs.size());
            const unsigned flags = (color ? kEvalColor : 0u) | (gradient ? kEvalGradient : 0u);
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
          },
          py::arg("q"), py::kw_only(), py::arg("color") = true, py::arg("gradient") = false,
          py::arg("threads") = py::none(),
          "(O, R, G, B) at the (N, 3) world positions q: four (N,) float64 arrays (R, G, B None "
          "with color=False), and with gradient=True a fifth, dO/dq (N, 3); without the GIL.")
      .def_property_readonly("bounds", [](const Scene& s) { return tupleOf(s.bounds()); })
      .def_property_readonly("stats", &sceneStats)
      .def_property_readonly("path", &Scene::path);

  py::class_<SceneBuilder>(m, "SceneBuilder", R"doc(
Builds a scene in code with the scene file's objects and keys (docs/scene-format.md):
points, volume, procedural, cvg, scene, camera, render; then build(). Values are checked as a
file's are; build() raises pbvo.Error with every problem found.)doc")
      .def(py::init([](const std::vector<std::string>& dataPath) {
             SceneBuilder b(sceneOptionsOf(dataPath));
             return b;
           }),
           py::kw_only(), py::arg("data_path") = std::vector<std::string>{})
      .def(
          "points",
          [](SceneBuilder& b, const std::string& id, const py::object& points,
             const std::string& kernel, double eta, const std::string& blend,
             const std::string& index, const py::object& radius, const py::object& value,
             const py::object& raster, const std::string& field, const py::object& maxEdge,
             const py::object& bbox, const py::object& transform, const py::object& opacity,
             const py::object& color) -> SceneBuilder& {
            PointObject p;
            if (py::isinstance<py::str>(points))
              p.file = points.cast<std::string>();
            else
              p.points = pointSetOf(points);
            p.kernel = argument("kernel", [&] { return Kernel::parse(kernel); });
            p.blend = argument("eta", [&] { return blendOf(blend, eta); });
            p.index = index;
            p.radius = attribute(radius, "radius");
            p.value = attribute(value, "value");
            if (!raster.is_none()) p.raster = raster.cast<double>();
            if (field != "rbf" && field != "delaunay")
              throw py::value_error("field must be 'rbf' or 'delaunay', got '" + field + "'");
            if (field == "delaunay") p.field = PointObject::Field::Delaunay;
            if (!maxEdge.is_none()) p.maxEdge = maxEdge.cast<double>();
            return b.points(id, std::move(p), commonOf(bbox, transform, opacity, color));
          },
          py::arg("id"), py::arg("points"), py::kw_only(),
          py::arg("kernel") = "chen:alpha1=1.2,alpha2=3", py::arg("eta") = 1.0,
          py::arg("blend") = "eq2", py::arg("index") = "auto", py::arg("radius") = py::none(),
          py::arg("value") = py::none(), py::arg("raster") = py::none(), py::arg("field") = "rbf",
          py::arg("max_edge") = py::none(), py::arg("bbox") = py::none(),
          py::arg("transform") = py::none(), py::arg("opacity") = py::none(),
          py::arg("color") = py::none(), py::return_value_policy::reference_internal,
          "A points object from a pbvo.PointSet or a point file's path; field='delaunay' (with "
          "max_edge) interpolates barycentrically on the Delaunay tetrahedralisation instead.")
      .def(
          "volume",
          [](SceneBuilder& b, const std::string& id, const py::object& volume,
             const std::string& grid, const py::object& voxelSize, const std::string& frame,
             const std::string& nonFinite, const py::object& bbox, const py::object& transform,
             const py::object& opacity, const py::object& color) -> SceneBuilder& {
            VolumeObject v;
            ObjectCommon c = commonOf(bbox, transform, opacity, color);
            if (frame == "file")
              v.frame = VolumeObject::Frame::File;
            else if (frame != "voxels")
              throw py::value_error("frame must be 'voxels' or 'file', got '" + frame + "'");
            if (v.frame == VolumeObject::Frame::File && !voxelSize.is_none())
              throw py::value_error("voxel_size does not apply with frame='file'");
            if (py::isinstance<py::str>(volume)) {
              v.file = volume.cast<std::string>();
              v.load.grid = grid;
              v.load.nonFinite = nonFiniteOf(nonFinite);
              if (!voxelSize.is_none()) v.load.voxelSize = voxelSizeOf(voxelSize);
            } else {
              if (!py::isinstance<Volume>(volume))
                throw py::type_error("volume must be a pbvo.Volume or a path, got " +
                                     typeName(volume));
              const Volume& pv = volume.cast<const Volume&>();
              if (!grid.empty() || !voxelSize.is_none() || nonFinite != "refuse")
                throw py::value_error("grid, voxel_size and non_finite apply to volume files");
              if (v.frame == VolumeObject::Frame::File && pv.data->format() == "dense")
                throw py::value_error(
                    "frame='file' applies to volumes loaded from files (an array volume is placed "
                    "by its origin)");
              v.data = pv.data;
              if (!c.bbox && v.frame == VolumeObject::Frame::Voxels) c.bbox = pv.worldBox();
            }
            return b.volume(id, std::move(v), std::move(c));
          },
          py::arg("id"), py::arg("volume"), py::kw_only(), py::arg("grid") = "",
          py::arg("voxel_size") = py::none(), py::arg("frame") = "voxels",
          py::arg("non_finite") = "refuse", py::arg("bbox") = py::none(),
          py::arg("transform") = py::none(), py::arg("opacity") = py::none(),
          py::arg("color") = py::none(), py::return_value_policy::reference_internal,
          "A volume object from a pbvo.Volume (placed by its origin, if it has one) or a volume "
          "file's path; frame='file' places it by the file's own placement (Volume.file_frame), "
          "non_finite='background' loads NaN and inf voxels as background.")
      .def(
          "procedural",
          [](SceneBuilder& b, const std::string& id, const std::string& field,
             const py::object& value, int resolution, std::uint64_t seed, int octaves,
             double lacunarity, double gain, const py::object& bbox, const py::object& transform,
             const py::object& opacity, const py::object& color) -> SceneBuilder& {
            const RandomFieldParams rp{resolution, seed, octaves, lacunarity, gain};
            const std::optional<double> constant =
                value.is_none() ? std::nullopt : std::optional<double>(value.cast<double>());
            ProceduralField f =
                argument("field", [&] { return ProceduralField::named(field, rp, constant); });
            return b.procedural(id, std::move(f), commonOf(bbox, transform, opacity, color));
          },
          py::arg("id"), py::arg("field"), py::kw_only(), py::arg("value") = py::none(),
          py::arg("resolution") = 16, py::arg("seed") = 1, py::arg("octaves") = 1,
          py::arg("lacunarity") = 2.0, py::arg("gain") = 0.5, py::arg("bbox") = py::none(),
          py::arg("transform") = py::none(), py::arg("opacity") = py::none(),
          py::arg("color") = py::none(), py::return_value_policy::reference_internal)
      .def(
          "cvg",
          [](SceneBuilder& b, const std::string& id, const std::string& term,
             const py::object& transform) -> SceneBuilder& {
            return b.cvg(id, term, transformOf(transform));
          },
          py::arg("id"), py::arg("term"), py::kw_only(), py::arg("transform") = py::none(),
          py::return_value_policy::reference_internal)
      .def("scene", &SceneBuilder::scene, py::arg("term"),
           py::return_value_policy::reference_internal)
      .def(
          "camera",
          [](SceneBuilder& b, const py::kwargs& kw) -> SceneBuilder& {
            CameraSpec c;
            cameraFields().apply(c, kw, "camera");
            return b.camera(c);
          },
          py::return_value_policy::reference_internal,
          "type, eye, at, up, fov, view_height, width, height, spp (a file's camera keys)")
      .def(
          "render",
          [](SceneBuilder& b, const py::kwargs& kw) -> SceneBuilder& {
            RenderSpec r;
            renderFields().apply(r, kw, "render");
            return b.render(r);
          },
          py::return_value_policy::reference_internal, "a file's render keys")
      .def("build", [](const SceneBuilder& b) {
        py::gil_scoped_release release;
        return std::shared_ptr<Scene>(b.build());
      });

  m.def(
      "render",
      [](const std::shared_ptr<Scene>& scene, std::optional<int> width, std::optional<int> height,
         std::optional<int> spp, const std::string& mode, std::optional<double> step,
         std::optional<double> earlyTermination, const std::string& skip,
         std::optional<int> threads) {
        RenderSettings s = RenderSettings::from(*scene);
        if (width) s.camera.width = *width;
        if (height) s.camera.height = *height;
        if (spp) s.camera.spp = *spp;
        if (!mode.empty()) s.render.mode = modeOf(mode);
        if (step) s.render.step = *step;
        if (earlyTermination) s.render.earlyTermination = *earlyTermination;
        if (!skip.empty()) {
          const auto k = parseSkipping(skip);
          if (!k)
            throw py::value_error("skip must be " + oneOf(skippingNames()) + ", got '" + skip +
                                  "'");
          s.skipping = *k;
        }
        Image image;
        RenderStats stats;
        parallel(threads, [&] {
          image = argument("render", [&] { return pbvo::render(*scene, s, &stats); });
        });
        const py::ssize_t h = image.height, w = image.width;
        py::array_t<float> rgba(std::vector<py::ssize_t>{h, w, 4});
        std::copy(image.rgba.begin(), image.rgba.end(), rgba.mutable_data());
        py::object depth = py::none();
        if (!image.depth.empty()) {
          py::array_t<float> d(std::vector<py::ssize_t>{h, w});
          std::copy(image.depth.begin(), image.depth.end(), d.mutable_data());
          depth = d;
        }
        return py::make_tuple(rgba, depth, renderStats(stats));
      },
      py::arg("scene"), py::kw_only(), py::arg("width") = py::none(),
      py::arg("height") = py::none(), py::arg("spp") = py::none(), py::arg("mode") = "",
      py::arg("step") = py::none(), py::arg("early_termination") = py::none(), py::arg("skip") = "",
      py::arg("threads") = py::none());
}

}  // namespace pbvo::python
