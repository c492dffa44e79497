// pbvo.PointSet, pbvo.PointField and pbvo.extract: point clouds from NumPy arrays or files, the
// field V(q) of Eq. (1)/(2) evaluated in parallel without the GIL, points from a volume.
#include <pybind11/stl.h>

#include <memory>

#include "arrays.hpp"
#include "bindings.hpp"
#include "pbvo/field/extract.hpp"
#include "pbvo/field/point_field.hpp"
#include "pbvo/index/influence.hpp"
#include "pbvo/points/point_io.hpp"

namespace pbvo::python {

namespace {

// Every point's entry i of `get` as a float64 array of `shape` (rows of `columns`).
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

std::shared_ptr<const PointSet> fromArrays(const py::handle& positions, const py::handle& radii,
                                           const py::handle& values, const py::handle& colors) {
  const py::array pos = floatArray(positions, "positions", 2, 3);
  const auto n = static_cast<std::size_t>(pos.shape(0));
  PointViews v;
  v.size = n;
  v.positions = strided(pos);
  // Kept alive until the store is built: the views point into them.
  py::array keep[3];
  const auto attribute = [&](const py::handle& a, const char* name, int ndim, py::ssize_t cols,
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
  };
  if (radii.is_none()) throw py::value_error("radii must be given (a number or an (N,) array)");
  attribute(radii, "radii", 1, 0, 0, v.radii, keep[0]);
  attribute(values, "values", 1, 0, 1, v.values, keep[1]);
  if (!colors.is_none()) attribute(colors, "colors", 2, 3, 0, v.colors, keep[2]);
  std::shared_ptr<const PointSet> set;
  {
    py::gil_scoped_release release;
    set = argument("PointSet", [&] { return std::make_shared<const PointSet>(v, "arrays"); });
  }
  return set;
}

// "40%" or 40.0 as (value, is a percentage).
std::pair<double, bool> level(const py::handle& v, const char* name) {
  if (py::isinstance<py::str>(v)) try {
      return parseNumberOrPercent(v.cast<std::string>(), name);
    } catch (const Error& e) {
      throw py::value_error(e.message());  // it names the argument
    }
  if (isNumber(v)) return {v.cast<double>(), false};
  throw py::type_error(std::string(name) + " must be a number or a string such as '40%'");
}

}  // namespace

std::shared_ptr<const PointSet> pointSetOf(const py::handle& h) {
  if (!py::isinstance<PointSet>(h))
    throw py::type_error("points must be a pbvo.PointSet, got " + typeName(h));
  return h.cast<std::shared_ptr<PointSet>>();
}

void bindPoints(py::module_& m) {
  py::class_<PointSet, std::shared_ptr<PointSet>>(m, "PointSet", R"doc(
A validated, immutable point cloud: positions, radii of influence, values v_i and optional
colours, stored in Morton order (positions to within 6e-8 of each radius, radii and values as
float). Attribute arrays are read in place (float32 or float64, any strides) into the store.

PointSet(positions, radii, values=None, colors=None)
  positions: (N, 3); radii: a number or (N,); values: a number or (N,), default 1;
  colors: None or (N, 3) in [0, 1].)doc")
      .def(py::init([](const py::object& positions, const py::object& radii,
                       const py::object& values, const py::object& colors) {
             return std::const_pointer_cast<PointSet>(fromArrays(positions, radii, values, colors));
           }),
           py::arg("positions"), py::arg("radii"), py::arg("values") = py::none(),
           py::arg("colors") = py::none())
      .def_static(
          "load",
          [](const std::string& path, const py::object& radius, const py::object& value,
             bool colors) {
            PointLoadOptions o;
            o.radius = attribute(radius, "radius");
            o.value = attribute(value, "value");
            o.color.kind = colors ? ColorSource::Kind::Properties : ColorSource::Kind::None;
            py::gil_scoped_release release;
            return std::make_shared<PointSet>(loadPointSet(path, o));
          },
          py::arg("path"), py::arg("radius") = py::none(), py::arg("value") = py::none(),
          py::arg("colors") = false,
          "A point file (.ply, .xyz, .off, .vdb); radius and value as a scene file's keys: a "
          "number, a property name, or {'from': NAME, 'map': [IN_LO, IN_HI, OUT_LO, OUT_HI]}.")
      .def("__len__", &PointSet::size)
      .def_property_readonly(
          "positions",
          [](const PointSet& p) {
            return perPoint(p, 3, [&](std::size_t i, double* o) {
              const Vec3d x = p.position(i);
              o[0] = x.x, o[1] = x.y, o[2] = x.z;
            });
          },
          "(N, 3) float64, the stored positions in storage order")
      .def_property_readonly("radii",
                             [](const PointSet& p) {
                               return perPoint(p, 0,
                                               [&](std::size_t i, double* o) { *o = p.radius(i); });
                             })
      .def_property_readonly("values",
                             [](const PointSet& p) {
                               return perPoint(p, 0,
                                               [&](std::size_t i, double* o) { *o = p.value(i); });
                             })
      .def_property_readonly("colors",
                             [](const PointSet& p) -> py::object {
                               if (!p.hasColors()) return py::none();
                               return perPoint(p, 3, [&](std::size_t i, double* o) {
                                 const Rgb& c = p.color(i);
                                 o[0] = c.r, o[1] = c.g, o[2] = c.b;
                               });
                             })
      .def_property_readonly(
          "input_index",
          [](const PointSet& p) {
            py::array_t<std::uint32_t> out(static_cast<py::ssize_t>(p.size()));
            for (std::size_t i = 0; i < p.size(); ++i)
              out.mutable_data()[i] = p.inputIndex(i);
            return out;
          },
          "(N,) uint32: the input position of each stored point")
      .def_property_readonly(
          "domain", [](const PointSet& p) { return tupleOf(p.domain()); },
          "((x0, y0, z0), (x1, y1, z1)): the balls' bounding box")
      .def_property_readonly("source", &PointSet::source)
      .def_property_readonly("memory_bytes", &PointSet::memoryBytes)
      .def("__repr__", [](const PointSet& p) {
        return "<pbvo.PointSet of " + std::to_string(p.size()) + " points from '" + p.source() +
               "'>";
      });

  py::class_<PointField, std::shared_ptr<PointField>>(m, "PointField", R"doc(
The scalar field V(q) of a point set (Chen 2005, Eq. (2) with eta, or the sum of Eq. (1)),
through an acceleration structure that finds exactly the points influencing q.

PointField(points, kernel="chen:alpha1=1.2,alpha2=3", index="auto", eta=1, blend="eq2")
  index: a structure spec (pbvo.index_types()) or auto, which weighs the build against 1e6
  queries.)doc")
      .def(py::init([](const py::object& points, const std::string& kernel,
                       const std::string& index, double eta, const std::string& blend) {
             const std::shared_ptr<const PointSet> p = pointSetOf(points);
             const Kernel k = argument("kernel", [&] { return Kernel::parse(kernel); });
             const Blend b = argument("eta", [&] { return blendOf(blend, eta); });
             std::shared_ptr<const InfluenceIndex> i;
             {
               py::gil_scoped_release release;
               i = argument("index", [&] { return makeIndex(p, index); });
             }
             return std::make_shared<PointField>(std::move(i), k, b);
           }),
           py::arg("points"), py::arg("kernel") = "chen:alpha1=1.2,alpha2=3",
           py::arg("index") = "auto", py::arg("eta") = 1.0, py::arg("blend") = "eq2")
      .def(
          "values",
          [](const PointField& f, const py::object& q, bool gradient,
             std::optional<int> threads) -> py::object {
            const py::array qa = floatArray(q, "q", 2, 3);
            std::vector<Vec3d> copy;
            const std::span<const Vec3d> qs = positions(qa, copy);
            const auto n = static_cast<py::ssize_t>(qs.size());
            py::array_t<double> v(n);
            if (!gradient) {
              const std::span<double> out(v.mutable_data(), qs.size());
              parallel(threads, [&] { f.values(qs, out); });
              return v;
            }
            std::vector<ValueGradient> vg(qs.size());
            parallel(threads, [&] { f.valueGradients(qs, vg); });
            py::array_t<double> g(std::vector<py::ssize_t>{n, 3});
            double* vo = v.mutable_data();
            double* go = g.mutable_data();
            for (std::size_t i = 0; i < vg.size(); ++i) {
              vo[i] = vg[i].value;
              go[3 * i] = vg[i].gradient.x, go[3 * i + 1] = vg[i].gradient.y,
                     go[3 * i + 2] = vg[i].gradient.z;
            }
            return py::make_tuple(v, g);
          },
          py::arg("q"), py::kw_only(), py::arg("gradient") = false, py::arg("threads") = py::none(),
          "V at the (N, 3) positions q: an (N,) float64 array, or (V, dV/dq (N, 3)) with "
          "gradient=True. Runs on `threads` worker threads (default all) without the GIL.")
      .def_property_readonly("index",
                             [](const PointField& f) { return f.index().stats().parameters; })
      .def_property_readonly("index_seconds",
                             [](const PointField& f) { return f.index().stats().buildSeconds; });

  m.def(
      "index_types",
      [] {
        std::vector<std::string> names;
        for (const IndexType& t : indexTypes())
          names.push_back(t.usage());
        return names;
      },
      "The acceleration structures PointField and scene objects take, with their defaults.");

  m.def(
      "extract",
      [](const py::object& volume, const py::object& iso, const py::object& epsilon,
         const std::string& direction, const py::object& radius, bool world, bool fileFrame,
         bool normalizedValue) {
        ExtractOptions o;
        const auto [isoValue, isoPercent] = level(iso, "iso");
        o.iso = isoValue;
        o.isoPercent = isoPercent;
        o.epsilonPercent = level(epsilon, "epsilon").first;
        try {
          o.direction = parseExtractDirection(direction, "direction");
        } catch (const Error& e) {
          throw py::value_error(e.message());  // it names the argument
        }
        if (!(py::isinstance<py::str>(radius) && radius.cast<std::string>() == "auto")) {
          if (!isNumber(radius))
            throw py::type_error("radius must be 'auto' or a number of voxels");
          o.radius = radius.cast<double>();
        }
        o.world = world;
        o.fileFrame = fileFrame;
        o.normalizedValue = normalizedValue;
        const std::shared_ptr<const VolumeData> v = volumeOf(volume);
        py::gil_scoped_release release;
        return argument("extract",
                        [&] { return std::make_shared<PointSet>(extractPoints(*v, o).points); });
      },
      py::arg("volume"), py::kw_only(), py::arg("iso") = "40%", py::arg("epsilon") = "5%",
      py::arg("direction") = "auto", py::arg("radius") = "auto", py::arg("world") = false,
      py::arg("file_frame") = false, py::arg("normalized_value") = false,
      "The voxels within epsilon of iso as points (Chen 2005 section 3.3, pbvo-extract): iso "
      "absolute or a percentage of the value range, epsilon a percentage, radius in voxels or "
      "auto; positions in voxel indices, index x voxel size with world=True, or at the file's "
      "own placement (Volume.file_frame) with file_frame=True.");
}

}  // namespace pbvo::python
