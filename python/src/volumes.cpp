// pbvo.Volume: a scalar volume from a NumPy array (indexed [x, y, z]) or a file, and where it
// stands in the world when it carries an origin.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <array>
#include <cmath>
#include <cstring>
#include <vector>

#include "arrays.hpp"
#include "bindings.hpp"
#include "pbvo/core/format.hpp"
#include "volume_object.hpp"

namespace pbvo::python {

namespace {

// The voxels of a 3-D float array (any strides) as float, x fastest, as VolumeData::fromDense
// takes them: array[i, j, k] at i + Nx (j + Ny k).
std::vector<float> denseValues(const py::array& a, const std::array<std::int64_t, 3>& dims) {
  std::vector<float> values(static_cast<std::size_t>(dims[0] * dims[1] * dims[2]));
  const auto* base = static_cast<const unsigned char*>(a.data());
  const bool f32 = a.itemsize() == 4;
  std::size_t o = 0;
  for (py::ssize_t k = 0; k < dims[2]; ++k)
    for (py::ssize_t j = 0; j < dims[1]; ++j)
      for (py::ssize_t i = 0; i < dims[0]; ++i) {
        const unsigned char* p = base + i * a.strides(0) + j * a.strides(1) + k * a.strides(2);
        if (f32) {
          float f;
          std::memcpy(&f, p, 4);
          values[o++] = f;
        } else {
          double d;
          std::memcpy(&d, p, 8);
          values[o++] = static_cast<float>(d);
        }
      }
  return values;
}

Volume newVolume(const py::object& array, const py::object& voxelSize, const py::object& origin) {
  const py::array a = floatArray(array, "array", 3);
  const std::array<std::int64_t, 3> dims{a.shape(0), a.shape(1), a.shape(2)};
  const Vec3d vs = voxelSizeOf(voxelSize);
  const std::vector<float> values = denseValues(a, dims);
  Volume v;
  v.data = argument("Volume", [&] { return VolumeData::fromDense(dims, values, vs, "array"); });
  if (!origin.is_none()) v.origin = vec3(origin, "origin");
  return v;
}

// The raw layout of Volume.load's dims/type/endian/offset keywords, or none without dims.
std::optional<RawLayout> rawLayoutOf(const py::object& dims, const std::string& type,
                                     const std::string& endian, std::uint64_t offset) {
  if (dims.is_none()) {
    if (!type.empty() || !endian.empty() || offset != 0)
      throw py::value_error("type, endian and offset describe a raw file: give dims too");
    return std::nullopt;
  }
  RawLayout raw;
  const Vec3d d = vec3(dims, "dims");
  for (int a = 0; a < 3; ++a) {
    if (!(d[a] >= 1 && d[a] == std::floor(d[a])))
      throw py::value_error("dims must be 3 positive integers, got " + formatDouble(d[a]));
    raw.dims[static_cast<std::size_t>(a)] = static_cast<std::int64_t>(d[a]);
  }
  raw.type = argument("type", [&] { return parseVoxelType(type.empty() ? "uint8" : type); });
  if (!endian.empty() && endian != "little" && endian != "big")
    throw py::value_error("endian must be 'little' or 'big', got '" + endian + "'");
  raw.bigEndian = endian == "big";
  raw.offset = offset;
  return raw;
}

Volume loadVolume(const std::string& path, const std::string& grid, const py::object& voxelSize,
                  const std::string& nonFinite, const py::object& dims, const std::string& type,
                  const std::string& endian, std::uint64_t offset) {
  VolumeLoadOptions o;
  o.grid = grid;
  o.nonFinite = nonFiniteOf(nonFinite);
  if (!voxelSize.is_none()) o.voxelSize = voxelSizeOf(voxelSize);
  o.raw = rawLayoutOf(dims, type, endian, offset);
  Volume v;
  py::gil_scoped_release release;
  v.data = VolumeData::load(path, o);
  return v;
}

py::tuple volumeShape(const Volume& v) {
  const auto n = v.data->dims();
  return py::make_tuple(n[0], n[1], n[2]);
}

py::tuple volumeVoxelSize(const Volume& v) {
  return tupleOf(v.data->voxelSize());
}

py::object volumeOrigin(const Volume& v) {
  if (!v.origin) return py::none();
  return tupleOf(*v.origin);
}

double volumeMin(const Volume& v) {
  return v.data->minValue();
}

double volumeMax(const Volume& v) {
  return v.data->maxValue();
}

std::size_t activeVoxels(const Volume& v) {
  return v.data->activeVoxels();
}

std::size_t nonFiniteVoxels(const Volume& v) {
  return v.data->nonFiniteVoxels();
}

py::tuple fileFrame(const Volume& v) {
  const Affine3 f = argument("file_frame", [&] { return v.data->fileFrame(); });
  py::list rows;
  for (int r = 0; r < 4; ++r)
    rows.append(r < 3
                    ? py::make_tuple(f.linear(r, 0), f.linear(r, 1), f.linear(r, 2), f.offset()[r])
                    : py::make_tuple(0.0, 0.0, 0.0, 1.0));
  return py::tuple(rows);
}

// The voxels as an (Nx, Ny, Nz) float32 array indexed [x, y, z], as Volume(array) takes them.
py::array_t<float> volumeVoxels(const Volume& v) {
  const auto n = v.data->dims();
  const std::vector<float> values = v.data->dense();
  py::array_t<float> out(std::vector<py::ssize_t>{n[0], n[1], n[2]});
  auto o = out.mutable_unchecked<3>();
  std::size_t i = 0;
  for (py::ssize_t z = 0; z < n[2]; ++z)
    for (py::ssize_t y = 0; y < n[1]; ++y)
      for (py::ssize_t x = 0; x < n[0]; ++x)
        o(x, y, z) = values[i++];
  return out;
}

void saveVolume(const Volume& v, const std::filesystem::path& file, const std::string& grid) {
  const std::string path = file.string(), p = path;
  const bool nifti = p.ends_with(".nii") || p.ends_with(".nii.gz");
  if (!nifti && !p.ends_with(".vdb"))
    throw py::value_error("path must end with .vdb, .nii or .nii.gz, got '" + path + "'");
  py::gil_scoped_release release;
  if (nifti)  // pbvo.Error naming the file
    v.data->writeNifti(path);
  else
    v.data->writeVdb(path, grid);
}

std::string volumeSource(const Volume& v) {
  return v.data->source();
}

std::string volumeRepr(const Volume& v) {
  const auto n = v.data->dims();
  return "<pbvo.Volume " + std::to_string(n[0]) + "x" + std::to_string(n[1]) + "x" +
         std::to_string(n[2]) + " from '" + v.data->source() + "'>";
}

}  // namespace

std::shared_ptr<const VolumeData> volumeOf(const py::handle& h) {
  if (!py::isinstance<Volume>(h))
    throw py::type_error("volume must be a pbvo.Volume, got " + typeName(h));
  return h.cast<const Volume&>().data;
}

std::optional<Box3d> Volume::worldBox() const {
  if (!origin) return std::nullopt;
  const auto n = data->dims();
  const Vec3d s = data->voxelSize();
  return Box3d{*origin, *origin + Vec3d{(n[0] - 1) * s.x, (n[1] - 1) * s.y, (n[2] - 1) * s.z}};
}

NonFinite nonFiniteOf(const std::string& name) {
  if (name == "refuse") return NonFinite::Refuse;
  if (name == "background") return NonFinite::Background;
  throw py::value_error("non_finite must be 'refuse' or 'background', got '" + name + "'");
}

void bindVolume(py::module_& m) {
  py::class_<Volume>(m, "Volume", R"doc(
A scalar volume (an OpenVDB FloatGrid), trilinearly interpolated between voxel centres.

Volume(array, voxel_size=1, origin=None)
  array: 3-D, indexed array[x, y, z] (any memory order; float64 and integers are converted:
  voxels are stored as float32);
  voxel_size: a number or 3; origin: where voxel (0, 0, 0) stands in the world. With an origin,
  the volume's world box is origin + [0, N - 1] x voxel_size, which a scene uses when no bbox is
  given; without one, a scene places it like a volume file (the normalised cube, or its bbox).)doc")
      .def(py::init(&newVolume), py::arg("array"), py::arg("voxel_size") = 1.0,
           py::arg("origin") = py::none())
      .def_static(
          "load", &loadVolume, py::arg("path"), py::kw_only(), py::arg("grid") = "",
          py::arg("voxel_size") = py::none(), py::arg("non_finite") = "refuse",
          py::arg("dims") = py::none(), py::arg("type") = "", py::arg("endian") = "",
          py::arg("offset") = 0,
          "A volume file (.vdb, .nii/.nii.gz, .inr/.inr.gz; volume.hpp), or any file as raw "
          "voxels with dims=(nx, ny, nz), type ('uint8', the default, 'int16', 'float32', ...), "
          "endian ('little', the default, or 'big') and offset (bytes before the voxels); the "
          "file's own voxel size unless voxel_size is given (raw: 1); non_finite='background' "
          "loads NaN and inf voxels as background (counted in non_finite_voxels) instead of "
          "refusing the file. Voxels are stored as float32.")
      .def("voxels", &volumeVoxels,
           "The voxels of the index domain as an (Nx, Ny, Nz) float32 array indexed [x, y, z] "
           "(a copy; background voxels 0).")
      .def("save", &saveVolume, py::arg("path"), py::kw_only(), py::arg("grid") = "density",
           "Writes the volume: .vdb (an OpenVDB FloatGrid named grid) or .nii/.nii.gz (NIfTI-1 "
           "float32, pixdim the voxel size, the sform its file_frame). Atomic: a temporary "
           "file renamed.")
      .def_property_readonly("shape", &volumeShape)
      .def_property_readonly("voxel_size", &volumeVoxelSize)
      .def_property_readonly("origin", &volumeOrigin)
      .def_property_readonly("min", &volumeMin)
      .def_property_readonly("max", &volumeMax)
      .def_property_readonly("active_voxels", &activeVoxels)
      .def_property_readonly("non_finite_voxels", &nonFiniteVoxels)
      .def_property_readonly(
          "file_frame", &fileFrame,
          "The file's own placement, voxel index -> world, as 4 rows of a 4x4 matrix (NIfTI "
          "sform or qform, INR origin, the .vdb transform; VolumeData::fileFrame).")
      .def_property_readonly("source", &volumeSource)
      .def("__repr__", &volumeRepr);
}

}  // namespace pbvo::python
