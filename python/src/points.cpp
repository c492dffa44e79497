// pbvo.PointSet: point clouds from NumPy arrays (read in place) or files, and their stored
// attributes back as arrays.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <memory>
#include <span>

#include "arrays.hpp"
#include "bindings.hpp"
#include "pbvo/field/kernel.hpp"
#include "pbvo/points/point_io.hpp"

namespace pbvo::python {

namespace {

// Every point's entry i of `get` as a float64 array, (N, columns) or (N,) with columns 0.
template <class Get>
py::array_t<double> perPoint(const PointSet& p, py::ssize_t columns, const Get& get) {
  const auto n = static_cast<py::ssize_t>(p.size());
  py::array_t<double> out(columns ? std::vector<py::ssize_t>{n, columns}
                                  : std::vector<py::ssize_t>{n});
  double* o = out.mutable_data();
  for (std::size_t i = 0; i < p.size(); ++i)
    get(i, o + i * (columns ? columns : 1));
  return out;
}

// One attribute argument of PointSet(...) as the view `out` of n points: None gives `constant`,
// a number (for a 1-D attribute) is constant too, an array is viewed in place and kept in `hold`.
void viewAttribute(const py::handle& a, const char* name, int ndim, py::ssize_t cols, std::size_t n,
                   double constant, StridedAttribute& out, py::array& hold) {
  if (a.is_none()) {
    out.constant = constant;
    return;
  }
  if (ndim == 1 && isNumber(a)) {
    out.constant = a.cast<double>();
    return;
  }
  hold = floatArray(a, name, ndim, cols);
  if (static_cast<std::size_t>(hold.shape(0)) != n)
    throw py::value_error(std::string(name) + " has " + std::to_string(hold.shape(0)) +
                          " rows, positions " + std::to_string(n));
  out = strided(hold);
}

std::shared_ptr<PointSet> newPointSet(const py::object& positions, const py::object& radii,
                                      const py::object& values, const py::object& colors) {
  const py::array pos = floatArray(positions, "positions", 2, 3);
  const auto n = static_cast<std::size_t>(pos.shape(0));
  PointViews v;
  v.size = n;
  v.positions = strided(pos);
  // Kept alive until the store is built: the views point into them.
  py::array keep[3];
  if (radii.is_none()) throw py::value_error("radii must be given (a number or an (N,) array)");
  viewAttribute(radii, "radii", 1, 0, n, 0, v.radii, keep[0]);
  viewAttribute(values, "values", 1, 0, n, 1, v.values, keep[1]);
  if (!colors.is_none()) viewAttribute(colors, "colors", 2, 3, n, 0, v.colors, keep[2]);
  py::gil_scoped_release release;
  return argument("PointSet", [&] { return std::make_shared<PointSet>(v, "arrays"); });
}

std::shared_ptr<PointSet> loadPoints(const std::string& path, const py::object& radius,
                                     const py::object& value, bool colors,
                                     const std::string& particleType, const std::string& support,
                                     const std::string& kernel, bool sph, const py::object& mass,
                                     const py::object& density, const py::object& periodic) {
  PointLoadOptions o;
  if (!periodic.is_none() && !(py::isinstance<py::bool_>(periodic) && !periodic.cast<bool>())) {
    o.periodic = true;
    if (!py::isinstance<py::bool_>(periodic)) o.periodicBox = boxOf(periodic, "periodic");
  }
  o.particleType = particleType;
  argument("support", [&] {
    setSupport(o, support, Kernel::parse(kernel));
    return 0;
  });
  o.particleWeights = sph;
  o.mass = attribute(mass, "mass");
  o.density = attribute(density, "density");
  o.radius = attribute(radius, "radius");
  o.value = attribute(value, "value");
  o.color.kind = colors ? ColorSource::Kind::Properties : ColorSource::Kind::None;
  py::gil_scoped_release release;
  return std::make_shared<PointSet>(loadPointSet(path, o));
}

py::array_t<double> pointPositions(const PointSet& p) {
  return perPoint(p, 3, [&](std::size_t i, double* o) {
    const Vec3d x = p.position(i);
    o[0] = x.x, o[1] = x.y, o[2] = x.z;
  });
}

py::array_t<double> pointRadii(const PointSet& p) {
  return perPoint(p, 0, [&](std::size_t i, double* o) { *o = p.radius(i); });
}

py::array_t<double> pointValues(const PointSet& p) {
  return perPoint(p, 0, [&](std::size_t i, double* o) { *o = p.value(i); });
}

py::object pointColors(const PointSet& p) {
  if (!p.hasColors()) return py::none();
  return perPoint(p, 3, [&](std::size_t i, double* o) {
    const Rgb& c = p.color(i);
    o[0] = c.r, o[1] = c.g, o[2] = c.b;
  });
}

py::array_t<std::uint32_t> inputIndices(const PointSet& p) {
  py::array_t<std::uint32_t> out(static_cast<py::ssize_t>(p.size()));
  for (std::size_t i = 0; i < p.size(); ++i)
    out.mutable_data()[i] = p.inputIndex(i);
  return out;
}

py::tuple pointDomain(const PointSet& p) {
  return tupleOf(p.domain());
}

void savePoints(const PointSet& p, const std::filesystem::path& file, bool ascii) {
  const std::string path = file.string();
  if (!path.ends_with(".ply") && !path.ends_with(".vdb"))
    throw py::value_error("path must end with .ply or .vdb, got '" + path + "'");
  py::gil_scoped_release release;
  if (path.ends_with(".ply"))  // pbvo.Error naming the file
    writePointSetPly(path, p, ascii);
  else
    writePointSetVdb(path, p);
}

std::string pointSetRepr(const PointSet& p) {
  return "<pbvo.PointSet of " + std::to_string(p.size()) + " points from '" + p.source() + "'>";
}

// The records a PointSet's properties= keep: the positions as given, the named properties and
// the radii, values and colours given (as the properties radius, value, red, green, blue, the
// names a point file's mapping falls back to).
struct PointSetRecords {
  std::shared_ptr<const PointProperties> records;
};

// One attribute argument as a column of n values (a number repeated), appended as `name`.
void addColumn(PointProperties& r, const std::string& name, const py::handle& a, int column = -1) {
  const std::size_t n = r.positions.size();
  std::vector<double>& out = r.properties[name];
  out.resize(n);
  if (isNumber(a)) {
    std::fill(out.begin(), out.end(), a.cast<double>());
    return;
  }
  const py::array arr = column < 0 ? floatArray(a, name.c_str(), 1) : floatArray(a, name.c_str(), 2, 3);
  if (static_cast<std::size_t>(arr.shape(0)) != n)
    throw py::value_error(name + " has " + std::to_string(arr.shape(0)) + " rows, positions " +
                          std::to_string(n));
  const auto d = py::array_t<double, py::array::forcecast>::ensure(arr);
  for (std::size_t i = 0; i < n; ++i)
    out[i] = column < 0 ? d.at(static_cast<py::ssize_t>(i))
                        : d.at(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(column));
}

PointSetRecords newRecords(const py::object& positions, const py::object& radii,
                           const py::object& values, const py::object& colors,
                           const py::dict& properties) {
  auto r = std::make_shared<PointProperties>();
  r->source = "arrays";
  std::vector<Vec3d> storage;
  const std::span<const Vec3d> p = pbvo::python::positions(floatArray(positions, "positions", 2, 3), storage);
  r->positions.assign(p.begin(), p.end());
  addColumn(*r, "radius", radii);
  if (!values.is_none()) addColumn(*r, "value", values);
  if (!colors.is_none())
    for (int k = 0; k < 3; ++k)
      addColumn(*r, k == 0 ? "red" : k == 1 ? "green" : "blue", colors, k);
  for (const auto& [key, array] : properties) {
    if (!py::isinstance<py::str>(key))
      throw py::type_error("properties: names must be strings, got " + typeName(key));
    addColumn(*r, key.cast<std::string>(), array);
  }
  return {std::move(r)};
}

py::dict recordProperties(const PointSetRecords& r) {
  py::dict d;
  for (const auto& [name, values] : r.records->properties)
    d[py::str(name)] = py::array_t<double>(static_cast<py::ssize_t>(values.size()), values.data());
  return d;
}

}  // namespace

std::shared_ptr<const PointProperties> pointPropertiesOf(const py::handle& h) {
  if (!py::hasattr(h, "_records")) return nullptr;
  return h.attr("_records").cast<const PointSetRecords&>().records;
}

std::shared_ptr<const PointSet> pointSetOf(const py::handle& h) {
  if (!py::isinstance<PointSet>(h))
    throw py::type_error("points must be a pbvo.PointSet, got " + typeName(h));
  return h.cast<std::shared_ptr<PointSet>>();
}

void bindPointSet(py::module_& m) {
  py::class_<PointSetRecords>(m, "_PointRecords")
      .def(py::init(&newRecords), py::arg("positions"), py::arg("radii"), py::arg("values"),
           py::arg("colors"), py::arg("properties"))
      .def_property_readonly("properties", &recordProperties);
  py::class_<PointSet, std::shared_ptr<PointSet>>(m, "PointSet", py::dynamic_attr(), R"doc(
A validated, immutable point cloud: positions, radii of influence, values v_i and optional
colours, stored in Morton order (positions to within 6e-8 of each radius, radii and values as
float32, whatever the input's precision). Attribute arrays are read in place (float32 or
float64, any strides; integer arrays are converted to float64 first) into the store.

PointSet(positions, radii, values=None, colors=None, properties=None)
  positions: (N, 3); radii: a number or (N,); values: a number or (N,), default 1;
  colors: None or (N, 3) in [0, 1]; properties: None or {name: (N,) array}, named per-point
  properties that SceneBuilder.points maps by radius, value and color={'from': name, ...} as a
  point file's (the radii, values and colours given are the properties radius, value, red,
  green, blue there; the properties are kept, as float64, beside the store).)doc")
      .def(py::init(&newPointSet), py::arg("positions"), py::arg("radii"),
           py::arg("values") = py::none(), py::arg("colors") = py::none())
      .def_static(
          "load", &loadPoints, py::arg("path"), py::arg("radius") = py::none(),
          py::arg("value") = py::none(), py::arg("colors") = false,
          py::arg("particle_type") = "", py::arg("support") = "auto", py::arg("kernel") = "m4",
          py::arg("sph") = false, py::arg("mass") = py::none(), py::arg("density") = py::none(),
          py::arg("periodic") = false,
          "A point file (.ply, .xyz, .off, .csv, .pcd, .las, .vtp, .vtu, .vdb, or an .hdf5 "
          "particle snapshot: particle_type 'PartType0' (the default) to 'PartType5'); support: "
          "the smoothing-length convention (h, 2h, gamma of `kernel`, or a factor of the radius); "
          "periodic: True (an HDF5 snapshot's [0, BoxSize]) or ((x0, y0, z0), (x1, y1, z1)), "
          "balls reaching across the box's faces; "
          "sph=True also reads each particle's mass and density (default datasets Masses, "
          "Density or Densities) for PointField(blend='sph' or 'sph-normalised'); radius, value, "
          "mass and density as a scene file's keys: a number, a property name, or {'from': NAME, "
          "'map': [IN_LO, IN_HI, OUT_LO, OUT_HI]}.")
      .def("__len__", &PointSet::size)
      .def_property_readonly("positions", &pointPositions,
                             "(N, 3) float64, the stored positions in storage order")
      .def_property_readonly("radii", &pointRadii)
      .def_property_readonly("values", &pointValues)
      .def_property_readonly(
          "weights",
          [](const PointSet& p) -> py::object {
            if (!p.hasWeights()) return py::none();
            return perPoint(p, 0, [&](std::size_t i, double* o) { *o = p.weight(i); });
          },
          "(N,) float64 particle weights m / (rho H^3) in storage order, or None")
      .def_property_readonly("colors", &pointColors)
      .def_property_readonly("input_index", &inputIndices,
                             "(N,) uint32: the input position of each stored point")
      .def_property_readonly("domain", &pointDomain,
                             "((x0, y0, z0), (x1, y1, z1)): the balls' bounding box")
      .def_property_readonly("source", &PointSet::source)
      .def_property_readonly("metadata", &PointSet::metadata,
                             "[(name, text)]: what the file states (an HDF5 snapshot's Header/ "
                             "and Units/ attributes)")
      .def_property_readonly("memory_bytes", &PointSet::memoryBytes)
      .def("save", &savePoints, py::arg("path"), py::kw_only(), py::arg("ascii") = false,
           "Writes the points: .ply (binary, or ASCII with ascii=True; x y z, radius, value and "
           "colours, as pbvo-extract writes them) or .vdb (an OpenVDB PointDataGrid). Atomic.")
      .def("__repr__", &pointSetRepr);
}

}  // namespace pbvo::python
