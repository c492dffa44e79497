// pbvo.extract: the voxels of a pbvo.Volume near an iso-value as a pbvo.PointSet (Chen 2005
// section 3.3, as pbvo-extract does it).
#include "pbvo/field/extract.hpp"

#include <pybind11/stl.h>

#include <memory>

#include "arrays.hpp"
#include "bindings.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo::python {

namespace {

// parse() with the library's Error raised as ValueError: its message names the argument.
template <class F>
auto parsed(F&& parse) -> decltype(parse()) {
  try {
    return parse();
  } catch (const Error& e) {
    throw py::value_error(e.message());
  }
}

// "40%" or 40.0 as (value, is a percentage).
std::pair<double, bool> level(const py::handle& v, const char* name) {
  if (py::isinstance<py::str>(v))
    return parsed([&] { return parseNumberOrPercent(v.cast<std::string>(), name); });
  if (isNumber(v)) return {v.cast<double>(), false};
  throw py::type_error(std::string(name) + " must be a number or a string such as '40%'");
}

ExtractOptions extractOptionsOf(const py::object& iso, const py::object& epsilon,
                                const std::string& direction, const py::object& radius, bool world,
                                bool fileFrame, bool normalizedValue) {
  ExtractOptions o;
  const auto [isoValue, isoPercent] = level(iso, "iso");
  o.iso = isoValue;
  o.isoPercent = isoPercent;
  o.epsilonPercent = level(epsilon, "epsilon").first;
  o.direction = parsed([&] { return parseExtractDirection(direction, "direction"); });
  if (!(py::isinstance<py::str>(radius) && radius.cast<std::string>() == "auto")) {
    if (!isNumber(radius)) throw py::type_error("radius must be 'auto' or a number of voxels");
    o.radius = radius.cast<double>();
  }
  o.world = world;
  o.fileFrame = fileFrame;
  o.normalizedValue = normalizedValue;
  return o;
}

std::shared_ptr<PointSet> extract(const py::object& volume, const py::object& iso,
                                  const py::object& epsilon, const std::string& direction,
                                  const py::object& radius, bool world, bool fileFrame,
                                  bool normalizedValue) {
  const ExtractOptions o =
      extractOptionsOf(iso, epsilon, direction, radius, world, fileFrame, normalizedValue);
  const std::shared_ptr<const VolumeData> v = volumeOf(volume);
  py::gil_scoped_release release;
  return argument("extract",
                  [&] { return std::make_shared<PointSet>(extractPoints(*v, o).points); });
}

}  // namespace

void bindExtract(py::module_& m) {
  m.def("extract", &extract, py::arg("volume"), py::kw_only(), py::arg("iso") = "40%",
        py::arg("epsilon") = formatDouble(ExtractOptions{}.epsilonPercent) + "%", py::arg("direction") = "auto", py::arg("radius") = "auto",
        py::arg("world") = false, py::arg("file_frame") = false,
        py::arg("normalized_value") = false,
        "The voxels within epsilon of iso as points (Chen 2005 section 3.3, pbvo-extract): iso "
        "absolute or a percentage of the value range, epsilon a percentage, radius in voxels or "
        "auto; positions in voxel indices, index x voxel size with world=True, or at the file's "
        "own placement (Volume.file_frame) with file_frame=True.");
}

}  // namespace pbvo::python
