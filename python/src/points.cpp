// pbvo.PointSet: point clouds from NumPy arrays (read in place) or files, and their stored
// attributes back as arrays.
#include <pybind11/stl.h>

#include <memory>

#include "arrays.hpp"
#include "bindings.hpp"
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
                                     const py::object& value, bool colors) {
  PointLoadOptions o;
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

std::string pointSetRepr(const PointSet& p) {
  return "<pbvo.PointSet of " + std::to_string(p.size()) + " points from '" + p.source() + "'>";
}

}  // namespace

std::shared_ptr<const PointSet> pointSetOf(const py::handle& h) {
  if (!py::isinstance<PointSet>(h))
    throw py::type_error("points must be a pbvo.PointSet, got " + typeName(h));
  return h.cast<std::shared_ptr<PointSet>>();
}

void bindPointSet(py::module_& m) {
  py::class_<PointSet, std::shared_ptr<PointSet>>(m, "PointSet", R"doc(
A validated, immutable point cloud: positions, radii of influence, values v_i and optional
colours, stored in Morton order (positions to within 6e-8 of each radius, radii and values as
float). Attribute arrays are read in place (float32 or float64, any strides) into the store.

PointSet(positions, radii, values=None, colors=None)
  positions: (N, 3); radii: a number or (N,); values: a number or (N,), default 1;
  colors: None or (N, 3) in [0, 1].)doc")
      .def(py::init(&newPointSet), py::arg("positions"), py::arg("radii"),
           py::arg("values") = py::none(), py::arg("colors") = py::none())
      .def_static(
          "load", &loadPoints, py::arg("path"), py::arg("radius") = py::none(),
          py::arg("value") = py::none(), py::arg("colors") = false,
          "A point file (.ply, .xyz, .off, .vdb); radius and value as a scene file's keys: a "
          "number, a property name, or {'from': NAME, 'map': [IN_LO, IN_HI, OUT_LO, OUT_HI]}.")
      .def("__len__", &PointSet::size)
      .def_property_readonly("positions", &pointPositions,
                             "(N, 3) float64, the stored positions in storage order")
      .def_property_readonly("radii", &pointRadii)
      .def_property_readonly("values", &pointValues)
      .def_property_readonly("colors", &pointColors)
      .def_property_readonly("input_index", &inputIndices,
                             "(N,) uint32: the input position of each stored point")
      .def_property_readonly("domain", &pointDomain,
                             "((x0, y0, z0), (x1, y1, z1)): the balls' bounding box")
      .def_property_readonly("source", &PointSet::source)
      .def_property_readonly("memory_bytes", &PointSet::memoryBytes)
      .def("__repr__", &pointSetRepr);
}

}  // namespace pbvo::python
