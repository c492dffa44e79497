// NumPy arrays in and out of the pbvo module: dtype and shape checks whose messages name the
// argument (TypeError for a wrong dtype, ValueError for a wrong shape), views of float arrays in
// place, and the keyword conversions the classes share.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "pbvo/core/math.hpp"
#include "pbvo/field/blend.hpp"
#include "pbvo/points/point_io.hpp"
#include "pbvo/points/point_set.hpp"
#include "pbvo/scene/scene.hpp"

namespace pbvo::python {

namespace py = pybind11;

/// The Python type name of `h` ("list", "PointSet"), as messages about a wrong type give it.
std::string typeName(const py::handle& h);

/// Whether `v` is a Python float or int.
bool isNumber(const py::handle& v);

/// "(5, 2)": an array's shape as NumPy prints it.
std::string shapeOf(const py::array& a);

/// `a` as a float32 or float64 array of `ndim` dimensions whose last has `columns` entries (0: any
/// number); else TypeError or ValueError naming `name` and what it got.
py::array floatArray(const py::handle& a, const char* name, int ndim, py::ssize_t columns = 0);

/// A strided view of a float array (see floatArray) of `n` rows, or of a scalar (then constant).
StridedAttribute strided(const py::array& a);

/// An (N, 3) query array as N positions: in place when it is C-contiguous float64, else one copy.
/// Fills `storage` when it copies; the span stays valid while both `array` and `storage` live.
std::span<const Vec3d> positions(const py::array& array, std::vector<Vec3d>& storage);

/// Runs `work` with the GIL released on at most `threads` worker threads (0 or none: all).
void parallel(std::optional<int> threads, const std::function<void()>& work);

/// A 3-vector from any sequence of 3 numbers; else ValueError naming `name`.
Vec3d vec3(const py::handle& v, const char* name);
/// ((x0, y0, z0), (x1, y1, z1)) as a box, None as none; `name` names it in errors.
std::optional<Box3d> boxOf(const py::handle& b, const char* name = "bbox");

/// A voxel size: a number (the same on every axis) or 3 numbers; else ValueError naming
/// voxel_size.
Vec3d voxelSizeOf(const py::handle& v);

/// (x, y, z) as a tuple.
py::tuple tupleOf(const Vec3d& v);
/// ((x0, y0, z0), (x1, y1, z1)) of a box as a tuple of its corners.
py::tuple tupleOf(const Box3d& b);

/// A radius or value as the scene file takes it: a number, a property name, or a dict
/// {"from": NAME, "map": [IN_LO, IN_HI, OUT_LO, OUT_HI]}; None: unset.
AttributeSource attribute(const py::handle& v, const char* name);

/// The blend of the `blend` and `eta` keywords (Blend::parse). eta defaults to 1, Eq. (2)'s
/// default, so only another value counts as given (and is refused with blend="sum").
Blend blendOf(const std::string& blend, double eta);

/// The render mode called `s`; else ValueError listing the modes.
RenderSpec::Mode modeOf(const std::string& s);

/// The scene options of the `data_path` keyword: folders searched for data files.
SceneOptions sceneOptionsOf(const std::vector<std::string>& dataPath);

}  // namespace pbvo::python
