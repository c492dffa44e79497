// The parts of the pbvo module (one file each) and what they share. Private to python/.
#pragma once

#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <utility>

#include "pbvo/core/error.hpp"
#include "pbvo/points/point_io.hpp"
#include "pbvo/points/point_set.hpp"
#include "pbvo/volume/volume.hpp"

namespace pbvo::python {

namespace py = pybind11;

// Called in this order: a signature names a pbvo class only once that class is bound.
void bindErrors(py::module_& m);        // module.cpp: pbvo.Error
void bindPointSet(py::module_& m);      // points.cpp: PointSet
void bindPointField(py::module_& m);    // point_field.cpp: PointField
void bindIndexTypes(py::module_& m);    // point_field.cpp: index_types
void bindExtract(py::module_& m);       // extract.cpp: extract
void bindVolume(py::module_& m);        // volumes.cpp: Volume
void bindScene(py::module_& m);         // scenes.cpp: Scene
void bindSceneBuilder(py::module_& m);  // scene_builder.cpp: SceneBuilder
void bindRendering(py::module_& m);     // render.cpp: render
void bindVideo(py::module_& m);         // video.cpp: VideoWriter

/// The PointSet of a pbvo.PointSet (TypeError for anything else).
std::shared_ptr<const PointSet> pointSetOf(const py::handle& h);
/// The named properties a pbvo.PointSet was made with (PointSet(..., properties=...)), as point
/// points for a scene to map by radius, value and colour; null when it has none.
std::shared_ptr<const PointProperties> pointPropertiesOf(const py::handle& h);
/// The volume of a pbvo.Volume (TypeError for anything else).
std::shared_ptr<const VolumeData> volumeOf(const py::handle& h);

/// f() with a pbvo::Error about the argument `name` raised as ValueError naming it (the library
/// validates kernels, blends and index specs; to a Python caller these are bad arguments).
template <class F>
auto argument(const char* name, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const Error& e) {
    throw py::value_error(std::string(name) + ": " + e.message());
  }
}

}  // namespace pbvo::python
