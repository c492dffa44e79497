// NumPy helpers of the pbvo module (arrays.hpp).
#include "arrays.hpp"

#include <tbb/task_arena.h>

#include <cstring>

#include "pbvo/core/format.hpp"

namespace pbvo::python {

std::string typeName(const py::handle& h) {
  return py::str(py::type::of(h).attr("__name__")).cast<std::string>();
}

bool isNumber(const py::handle& v) {
  return py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v);
}

std::string shapeOf(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i)
    s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

py::array floatArray(const py::handle& a, const char* name, int ndim, py::ssize_t columns) {
  if (!py::isinstance<py::array>(a) && !py::isinstance<py::sequence>(a))
    throw py::type_error(std::string(name) + " must be a NumPy array, got " + typeName(a));
  py::array arr = py::array::ensure(a);
  if (!arr) throw py::type_error(std::string(name) + " must be convertible to a NumPy array");
  const char kind = arr.dtype().kind();
  // Integers (and booleans) convert exactly up to 2^53: a copy as float64.
  if (kind == 'i' || kind == 'u' || kind == 'b') {
    arr = py::array_t<double, py::array::forcecast>::ensure(arr);
  } else if (kind != 'f' || !(arr.itemsize() == 4 || arr.itemsize() == 8)) {
    throw py::type_error(std::string(name) + " must hold numbers (float32, float64 or integers), got " +
                         py::str(arr.dtype()).cast<std::string>());
  }
  if (arr.ndim() != ndim || (columns > 0 && arr.shape(ndim - 1) != columns)) {
    // "(N,)", "(N, 3)", "(X, Y, Z)", "(H, W, 4)".
    std::string want = ndim == 1 ? "(N,)" : ndim == 2 ? "(N, " : ndim == 3 && columns == 0 ? "(X, Y, Z)" : "(H, W, ";
    if (ndim == 2 || (ndim == 3 && columns > 0))
      want += (columns > 0 ? std::to_string(columns) : std::string("M")) + ")";
    throw py::value_error(std::string(name) + " must have shape " + want + ", got " + shapeOf(arr));
  }
  return arr;
}

StridedAttribute strided(const py::array& a) {
  StridedAttribute s;
  s.data = a.data();
  s.type = a.itemsize() == 4 ? StridedAttribute::Type::Float32 : StridedAttribute::Type::Float64;
  s.stride = a.strides(0);
  s.componentStride = a.ndim() > 1 ? a.strides(1) : 0;
  return s;
}

std::span<const Vec3d> positions(const py::array& array, std::vector<Vec3d>& storage) {
  static_assert(sizeof(Vec3d) == 3 * sizeof(double), "Vec3d must be three packed doubles");
  const std::size_t n = static_cast<std::size_t>(array.shape(0));
  const bool inPlace = array.itemsize() == 8 && array.strides(1) == 8 && array.strides(0) == 24;
  if (inPlace) return {static_cast<const Vec3d*>(array.data()), n};
  const StridedAttribute s = strided(array);
  storage.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      const auto* p = static_cast<const unsigned char*>(s.data) +
                      static_cast<std::ptrdiff_t>(i) * s.stride + c * s.componentStride;
      if (s.type == StridedAttribute::Type::Float32) {
        float f;
        std::memcpy(&f, p, 4);
        storage[i][c] = f;
      } else {
        std::memcpy(&storage[i][c], p, 8);
      }
    }
  return storage;
}

void parallel(std::optional<int> threads, const std::function<void()>& work) {
  if (threads && *threads < 1)
    throw py::value_error("threads must be >= 1, got " + std::to_string(*threads));
  py::gil_scoped_release release;
  if (!threads) {
    work();
    return;
  }
  tbb::task_arena arena(*threads);
  arena.execute(work);
}

Vec3d vec3(const py::handle& v, const char* name) {
  try {
    const auto x = v.cast<std::vector<double>>();
    if (x.size() == 3) return {x[0], x[1], x[2]};
  } catch (const py::cast_error&) {
  }
  throw py::value_error(std::string(name) + " must be 3 numbers, got " +
                        py::repr(v).cast<std::string>());
}

std::optional<Box3d> boxOf(const py::handle& b, const char* name) {
  if (b.is_none()) return std::nullopt;
  const auto rows = b.cast<std::vector<py::object>>();
  if (rows.size() != 2)
    throw py::value_error(std::string(name) + " must be ((x0, y0, z0), (x1, y1, z1))");
  return Box3d{vec3(rows[0], name), vec3(rows[1], name)};
}

Vec3d voxelSizeOf(const py::handle& v) {
  return isNumber(v) ? Vec3d{1, 1, 1} * v.cast<double>() : vec3(v, "voxel_size");
}

py::tuple tupleOf(const Vec3d& v) {
  return py::make_tuple(v.x, v.y, v.z);
}

py::tuple tupleOf(const Box3d& b) {
  return py::make_tuple(tupleOf(b.lo), tupleOf(b.hi));
}

AttributeSource attribute(const py::handle& v, const char* name) {
  if (v.is_none()) return {};
  if (py::isinstance<py::str>(v)) return AttributeSource::property(v.cast<std::string>());
  if (py::isinstance<py::dict>(v)) {
    const py::dict d = v.cast<py::dict>();
    for (const auto& [key, unused] : d)
      if (const std::string k = py::str(key); k != "from" && k != "map")
        throw py::value_error(std::string(name) + ": unknown key '" + k + "' (expected from, map)");
    if (!d.contains("from"))
      throw py::value_error(std::string(name) + " needs 'from' (a property name)");
    const std::string from = py::str(d["from"]);
    if (!d.contains("map")) return AttributeSource::property(from);
    const auto m = d["map"].cast<std::vector<double>>();
    if (m.size() != 4)
      throw py::value_error(std::string(name) + ": map must be [IN_LO, IN_HI, OUT_LO, OUT_HI]");
    return AttributeSource::property(from, LinearMap::make(m[0], m[1], m[2], m[3]));
  }
  if (isNumber(v)) return AttributeSource::constant(v.cast<double>());
  throw py::type_error(std::string(name) + " must be a number, a property name or a dict, got " +
                       typeName(v));
}

Blend blendOf(const std::string& blend, double eta) {
  return Blend::parse(blend, eta == 1 ? std::nullopt : std::optional<double>(eta));
}

RenderSpec::Mode modeOf(const std::string& s) {
  if (const auto m = parseRenderMode(s)) return *m;
  throw py::value_error("mode must be " + oneOf(renderModeNames()) + ", got '" + s + "'");
}

SceneOptions sceneOptionsOf(const std::vector<std::string>& dataPath) {
  SceneOptions o;
  o.dataPaths = dataPath;
  return o;
}

}  // namespace pbvo::python
