// pbvo.PointField and pbvo.index_types: the field V(q) of Eq. (1)/(2) over a point set through
// an acceleration structure, evaluated in parallel without the GIL.
#include "pbvo/field/point_field.hpp"

#include <pybind11/stl.h>

#include <memory>

#include "arrays.hpp"
#include "bindings.hpp"
#include "pbvo/index/influence.hpp"
#include "pbvo/scene/scene_builder.hpp"

namespace pbvo::python {

namespace {

std::shared_ptr<PointField> newPointField(const py::object& points, const std::string& kernel,
                                          const std::string& index, double eta,
                                          const std::string& blend) {
  const std::shared_ptr<const PointSet> p = pointSetOf(points);
  const Kernel k = argument("kernel", [&] { return Kernel::parse(kernel); });
  const Blend b = argument("eta", [&] { return blendOf(blend, eta); });
  std::shared_ptr<const InfluenceIndex> i;
  {
    py::gil_scoped_release release;
    i = argument("index", [&] { return makeIndex(p, index); });
  }
  return std::make_shared<PointField>(std::move(i), k, b);
}

// (V, dV/dq) at qs as an (N,) and an (N, 3) float64 array.
py::tuple valueGradients(const PointField& f, std::span<const Vec3d> qs,
                         std::optional<int> threads) {
  std::vector<ValueGradient> vg(qs.size());
  parallel(threads, [&] { f.valueGradients(qs, vg); });
  const auto n = static_cast<py::ssize_t>(qs.size());
  py::array_t<double> v(n);
  py::array_t<double> g(std::vector<py::ssize_t>{n, 3});
  double* vo = v.mutable_data();
  double* go = g.mutable_data();
  for (std::size_t i = 0; i < vg.size(); ++i) {
    vo[i] = vg[i].value;
    go[3 * i] = vg[i].gradient.x, go[3 * i + 1] = vg[i].gradient.y,
           go[3 * i + 2] = vg[i].gradient.z;
  }
  return py::make_tuple(v, g);
}

py::object values(const PointField& f, const py::object& q, bool gradient,
                  std::optional<int> threads) {
  const py::array qa = floatArray(q, "q", 2, 3);
  std::vector<Vec3d> copy;
  const std::span<const Vec3d> qs = positions(qa, copy);
  if (gradient) return valueGradients(f, qs, threads);
  py::array_t<double> v(static_cast<py::ssize_t>(qs.size()));
  const std::span<double> out(v.mutable_data(), qs.size());
  parallel(threads, [&] { f.values(qs, out); });
  return v;
}

std::string indexOf(const PointField& f) {
  return f.index().stats().parameters;
}

double indexSecondsOf(const PointField& f) {
  return f.index().stats().buildSeconds;
}

std::vector<std::string> indexTypeUsages() {
  std::vector<std::string> names;
  for (const IndexType& t : indexTypes())
    names.push_back(t.usage());
  return names;
}

}  // namespace

void bindPointField(py::module_& m) {
  py::class_<PointField, std::shared_ptr<PointField>>(m, "PointField", R"doc(
The scalar field V(q) of a point set (Chen 2005, Eq. (2) with eta, or the sum of Eq. (1)),
through an acceleration structure that finds exactly the points influencing q.

PointField(points, kernel="chen:alpha1=1.2,alpha2=3", index="auto", eta=1, blend="eq2")
  index: a structure spec (pbvo.index_types()) or auto, which weighs the build against 1e6
  queries.)doc")
      .def(py::init(&newPointField), py::arg("points"),
           py::arg("kernel") = Kernel{}.spec(), py::arg("index") = PointObject{}.index,
           py::arg("eta") = 1.0, py::arg("blend") = "eq2")
      .def("values", &values, py::arg("q"), py::kw_only(), py::arg("gradient") = false,
           py::arg("threads") = py::none(),
           "V at the (N, 3) positions q: an (N,) float64 array, or (V, dV/dq (N, 3)) with "
           "gradient=True. Runs on `threads` worker threads (default all) without the GIL.")
      .def_property_readonly("index", &indexOf)
      .def_property_readonly("index_seconds", &indexSecondsOf);
}

void bindIndexTypes(py::module_& m) {
  m.def("index_types", &indexTypeUsages,
        "The acceleration structures PointField and scene objects take, with their defaults.");
}

}  // namespace pbvo::python
