// pbvo.SceneBuilder: a scene built in code with the scene file's objects and keys, each call's
// keywords checked as the file's keys are.
#include "pbvo/scene/scene_builder.hpp"

#include <pybind11/stl.h>

#include <algorithm>
#include <functional>
#include <memory>

#include "arrays.hpp"
#include "bindings.hpp"
#include "pbvo/scene/scene.hpp"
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

// A property colour {"from": NAME, "map": ..., "colormap": ...}.
ColorSource propertyColorOf(const py::dict& d) {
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
  return ColorSource::fromProperty(std::move(a), std::move(colormap));
}

// The `color` keyword: (r, g, b), [(s, r, g, b), ...], "per-point", a property colour or None.
ColorSpec colorOf(const py::handle& color) {
  ColorSpec c;
  if (py::isinstance<py::str>(color)) {
    if (color.cast<std::string>() != "per-point")
      throw py::value_error(
          "color must be (r, g, b), [(s, r, g, b), ...], 'per-point' or {'from': property, "
          "'map': ..., 'colormap': ...}");
    c.kind = ColorSpec::Kind::PerPoint;
  } else if (py::isinstance<py::dict>(color)) {
    c.property = propertyColorOf(color.cast<py::dict>());
    c.kind = ColorSpec::Kind::Property;
  } else if (!color.is_none()) {
    const auto rows = color.cast<std::vector<py::object>>();
    if (rows.size() == 3 && !py::isinstance<py::sequence>(rows[0])) {
      const Vec3d k = vec3(color, "color");
      c.constant = {k.x, k.y, k.z};
    } else {
      c.transfer = colorTransferOf(color, "color");
      c.kind = ColorSpec::Kind::Transfer;
    }
  }
  return c;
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
  c.color = colorOf(color);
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

// render's projection {"scale": "log" | "linear", "range": (lo, hi), "colormap": [(s, r, g, b), ...]}
// (scene-format.md), checked as a scene file's.
ProjectionSpec projectionOf(const py::handle& v) {
  if (!py::isinstance<py::dict>(v))
    throw py::type_error("projection must be a dict of scale, range, colormap, got " + typeName(v));
  ProjectionSpec p;
  for (const auto& [k, value] : v.cast<py::dict>()) {
    const std::string key = py::str(k);
    if (key == "scale") {
      const std::string scale = value.cast<std::string>();
      if (scale != "log" && scale != "linear")
        throw py::value_error("projection: scale must be log or linear, got '" + scale + "'");
      p.scale = scale == "log" ? ProjectionSpec::Scale::Log : ProjectionSpec::Scale::Linear;
    } else if (key == "colormap") {
      p.colormap = colorTransferOf(value, "projection: colormap");
    } else if (key != "range") {
      throw py::value_error("projection: unknown key '" + key + "' (expected scale, range, colormap)");
    }
  }
  if (v.cast<py::dict>().contains("range")) {
    const auto range = v.cast<py::dict>()["range"].cast<std::vector<double>>();
    const bool log = p.scale == ProjectionSpec::Scale::Log;
    if (range.size() != 2 || !(range[0] < range[1]) || (log && !(range[0] > 0)))
      throw py::value_error("projection: range must be (lo, hi) with lo < hi (and lo > 0 for "
                            "scale log)");
    p.range = std::pair{range[0], range[1]};
  }
  return p;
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
      {"projection", [](R& r, const py::handle& v) { r.projection = projectionOf(v); }},
  }};
  return f;
}

SceneBuilder newSceneBuilder(const std::vector<std::string>& dataPath) {
  return SceneBuilder(sceneOptionsOf(dataPath));
}

SceneBuilder& addPoints(SceneBuilder& b, const std::string& id, const py::object& points,
                        const std::string& kernel, double eta, const std::string& blend,
                        const std::string& index, const py::object& radius, const py::object& value,
                        const py::object& raster, const std::string& field,
                        const py::object& maxEdge, const py::object& bbox,
                        const py::object& transform, const py::object& opacity,
                        const py::object& color, const std::string& particles,
                        const std::string& support, const py::object& mass,
                        const py::object& density, const py::object& periodic) {
  PointObject p;
  p.particles = particles;
  p.support = support;
  p.mass = attribute(mass, "mass");
  p.density = attribute(density, "density");
  if (!periodic.is_none() && !(py::isinstance<py::bool_>(periodic) && !periodic.cast<bool>())) {
    p.periodic = true;
    if (!py::isinstance<py::bool_>(periodic)) p.periodicBox = boxOf(periodic, "periodic");
  }
  if (py::isinstance<py::str>(points)) {
    p.file = points.cast<std::string>();  // {frame} in it: a time series
  } else if (py::isinstance<py::list>(points) || py::isinstance<py::tuple>(points)) {
    p.files = points.cast<std::vector<std::string>>();  // a time series, frame k the k-th
  } else {
    p.points = pointSetOf(points);
    // A PointSet made with properties= is mapped as a file is when a mapping is asked for.
    const bool mapped = !radius.is_none() || !value.is_none() || py::isinstance<py::dict>(color);
    if (auto properties = pointPropertiesOf(points); properties && mapped) {
      p.properties = std::move(properties);
      p.points.reset();
    }
  }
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
}

// A volume file's object: the load keywords apply.
void volumeFile(VolumeObject& v, const std::string& path, const std::string& grid,
                const py::object& voxelSize, const std::string& nonFinite) {
  v.file = path;
  v.load.grid = grid;
  v.load.nonFinite = nonFiniteOf(nonFinite);
  if (!voxelSize.is_none()) v.load.voxelSize = voxelSizeOf(voxelSize);
}

// A pbvo.Volume's object; in the voxel frame with no bbox given, its origin places it (worldBox).
void volumeData(VolumeObject& v, ObjectCommon& c, const py::object& volume, const std::string& grid,
                const py::object& voxelSize, const std::string& nonFinite) {
  if (!py::isinstance<Volume>(volume))
    throw py::type_error("volume must be a pbvo.Volume or a path, got " + typeName(volume));
  const Volume& pv = volume.cast<const Volume&>();
  if (!grid.empty() || !voxelSize.is_none() || nonFinite != "refuse")
    throw py::value_error("grid, voxel_size and non_finite apply to volume files");
  if (v.frame == VolumeObject::Frame::File && pv.data->format() == "dense")
    throw py::value_error(
        "frame='file' applies to volumes loaded from files (an array volume is placed by its "
        "origin)");
  v.data = pv.data;
  if (!c.bbox && v.frame == VolumeObject::Frame::Voxels) c.bbox = pv.worldBox();
}

SceneBuilder& addVolume(SceneBuilder& b, const std::string& id, const py::object& volume,
                        const std::string& grid, const py::object& voxelSize,
                        const std::string& frame, const std::string& nonFinite,
                        const py::object& bbox, const py::object& transform,
                        const py::object& opacity, const py::object& color) {
  VolumeObject v;
  ObjectCommon c = commonOf(bbox, transform, opacity, color);
  if (frame == "file")
    v.frame = VolumeObject::Frame::File;
  else if (frame != "voxels")
    throw py::value_error("frame must be 'voxels' or 'file', got '" + frame + "'");
  if (v.frame == VolumeObject::Frame::File && !voxelSize.is_none())
    throw py::value_error("voxel_size does not apply with frame='file'");
  if (py::isinstance<py::str>(volume))
    volumeFile(v, volume.cast<std::string>(), grid, voxelSize, nonFinite);
  else
    volumeData(v, c, volume, grid, voxelSize, nonFinite);
  return b.volume(id, std::move(v), std::move(c));
}

SceneBuilder& addProcedural(SceneBuilder& b, const std::string& id, const std::string& field,
                            const py::object& value, int resolution, std::uint64_t seed,
                            int octaves, double lacunarity, double gain, const py::object& bbox,
                            const py::object& transform, const py::object& opacity,
                            const py::object& color) {
  const RandomFieldParams rp{resolution, seed, octaves, lacunarity, gain};
  const std::optional<double> constant =
      value.is_none() ? std::nullopt : std::optional<double>(value.cast<double>());
  ProceduralField f =
      argument("field", [&] { return ProceduralField::named(field, rp, constant); });
  return b.procedural(id, std::move(f), commonOf(bbox, transform, opacity, color));
}

SceneBuilder& addCvg(SceneBuilder& b, const std::string& id, const std::string& term,
                     const py::object& transform) {
  return b.cvg(id, term, transformOf(transform));
}

SceneBuilder& setCamera(SceneBuilder& b, const py::kwargs& kw) {
  CameraSpec c;
  cameraFields().apply(c, kw, "camera");
  return b.camera(c);
}

SceneBuilder& setRender(SceneBuilder& b, const py::kwargs& kw) {
  RenderSpec r;
  renderFields().apply(r, kw, "render");
  return b.render(r);
}

// animation(frames, rate=24, keys=[{time, eye, at, up, fov, view_height}, ...], orbit={axis,
// degrees, center}): checked as a file's section.
SceneBuilder& setAnimation(SceneBuilder& b, int frames, double rate, const py::object& keys,
                           const py::object& orbit) {
  AnimationSpec a;
  a.frames = frames;
  a.rate = rate;
  for (const py::handle& item : keys.is_none() ? py::list() : keys.cast<py::list>()) {
    const auto d = item.cast<py::dict>();
    for (const char* required : {"time", "eye", "at"})
      if (!d.contains(required))
        throw py::value_error(std::string("animation: a key needs '") + required + "'");
    CameraKey k;
    k.time = d["time"].cast<double>();
    k.eye = vec3(d["eye"], "animation: key eye");
    k.at = vec3(d["at"], "animation: key at");
    if (d.contains("up")) k.up = vec3(d["up"], "animation: key up");
    if (d.contains("fov")) k.fov = d["fov"].cast<double>();
    if (d.contains("view_height")) k.viewHeight = d["view_height"].cast<double>();
    a.keys.push_back(k);
  }
  if (!orbit.is_none()) {
    const auto d = orbit.cast<py::dict>();
    OrbitSpec o;
    if (d.contains("axis")) o.axis = vec3(d["axis"], "animation: orbit axis");
    if (d.contains("degrees")) o.degrees = d["degrees"].cast<double>();
    if (d.contains("center")) o.center = vec3(d["center"], "animation: orbit center");
    a.orbit = o;
  }
  return b.animation(a);
}

std::shared_ptr<Scene> buildScene(const SceneBuilder& b) {
  py::gil_scoped_release release;
  return std::shared_ptr<Scene>(b.build());
}

}  // namespace

void bindSceneBuilder(py::module_& m) {
  // The calls return the builder itself (the same Python object, not a copy): they chain.
  const auto chained = py::return_value_policy::reference_internal;
  py::class_<SceneBuilder>(m, "SceneBuilder", R"doc(
Builds a scene in code with the scene file's objects and keys (docs/scene-format.md):
points, volume, procedural, cvg, scene, camera, render; then build(). Values are checked as a
file's are; build() raises pbvo.Error with every problem found.)doc")
      .def(py::init(&newSceneBuilder), py::kw_only(),
           py::arg("data_path") = std::vector<std::string>{})
      .def("points", &addPoints, py::arg("id"), py::arg("points"), py::kw_only(),
           py::arg("kernel") = Kernel{}.spec(), py::arg("eta") = 1.0,
           py::arg("blend") = "eq2", py::arg("index") = PointObject{}.index,
           py::arg("radius") = py::none(),
           py::arg("value") = py::none(), py::arg("raster") = py::none(), py::arg("field") = "rbf",
           py::arg("max_edge") = py::none(), py::arg("bbox") = py::none(),
           py::arg("transform") = py::none(), py::arg("opacity") = py::none(),
           py::arg("color") = py::none(), py::arg("particles") = "", py::arg("support") = "auto",
           py::arg("mass") = py::none(), py::arg("density") = py::none(),
           py::arg("periodic") = false, chained,
           "A points object from a pbvo.PointSet or a point file's path (with {frame} in it, or "
           "a list of paths: a time series; particles: an HDF5 "
           "snapshot's particle type; periodic: True or a box, as the scene key; support, mass, "
           "density: as the scene keys, for "
           "blend='sph' and 'sph-normalised'); field='delaunay' (with max_edge) interpolates "
           "barycentrically on the Delaunay tetrahedralisation instead.")
      .def("volume", &addVolume, py::arg("id"), py::arg("volume"), py::kw_only(),
           py::arg("grid") = "", py::arg("voxel_size") = py::none(), py::arg("frame") = "voxels",
           py::arg("non_finite") = "refuse", py::arg("bbox") = py::none(),
           py::arg("transform") = py::none(), py::arg("opacity") = py::none(),
           py::arg("color") = py::none(), chained,
           "A volume object from a pbvo.Volume (placed by its origin, if it has one) or a volume "
           "file's path; frame='file' places it by the file's own placement (Volume.file_frame), "
           "non_finite='background' loads NaN and inf voxels as background.")
      .def("procedural", &addProcedural, py::arg("id"), py::arg("field"), py::kw_only(),
           py::arg("value") = py::none(), py::arg("resolution") = 16, py::arg("seed") = 1,
           py::arg("octaves") = 1, py::arg("lacunarity") = 2.0, py::arg("gain") = 0.5,
           py::arg("bbox") = py::none(), py::arg("transform") = py::none(),
           py::arg("opacity") = py::none(), py::arg("color") = py::none(), chained)
      .def("cvg", &addCvg, py::arg("id"), py::arg("term"), py::kw_only(),
           py::arg("transform") = py::none(), chained)
      .def("scene", &SceneBuilder::scene, py::arg("term"), chained)
      .def("camera", &setCamera, chained,
           "type, eye, at, up, fov, view_height, width, height, spp (a file's camera keys)")
      .def("render", &setRender, chained, "a file's render keys")
      .def("animation", &setAnimation, py::arg("frames"), py::kw_only(), py::arg("rate") = 24.0,
           py::arg("keys") = py::none(), py::arg("orbit") = py::none(), chained,
           "A file's animation section: frames at rate per second, the camera from keys (a list "
           "of dicts of time, eye, at and optional up, fov, view_height) or orbit (a dict of "
           "axis, degrees, center), or the scene's camera on every frame (a time series)")
      .def("build", &buildScene);
}

}  // namespace pbvo::python
