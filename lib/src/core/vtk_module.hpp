// The interface between libpbvo and the VTK reader module (libpbvo_vtk.so), which alone links
// VTK: the volume formats .vti, legacy .vtk (structured points) and .mha/.mhd (MetaImage), and the
// point formats .vtp and .vtu. VTK's IO brings about 60 shared libraries;
// the module is loaded when the first such file is read (moduleSymbol). Private to libpbvo.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace pbvo::detail {

/// A volume as VTK reads it: voxels x fastest and where voxel (i, j, k) is,
/// origin + direction · diag(spacing) · ((i, j, k) + first).
struct VtkVolume {
  std::array<std::int64_t, 3> dims{0, 0, 0};
  std::array<std::int64_t, 3> first{0, 0, 0};  ///< the extent's first index
  std::array<double, 3> spacing{1, 1, 1}, origin{0, 0, 0};
  std::array<double, 9> direction{1, 0, 0, 0, 1, 0, 0, 0, 1};  ///< row-major
  std::string array;  ///< the point-data array read
  std::vector<float> values;
};

/// A point set as VTK reads it: positions and each point-data array's components by name
/// (an array of one component by its own name, of k by NAME_0 ... NAME_k-1, a colour array of
/// 3 or 4 unsigned chars as red, green, blue), with the integer maximum of integer types.
struct VtkPoints {
  std::vector<std::array<double, 3>> positions;
  struct Array {
    std::string name;
    std::vector<double> values;
    double integerMax = 0;
  };
  std::vector<Array> arrays;
};

/// The module's readers: each fills `out` and returns "" or why it could not (VTK's own errors
/// included).
struct VtkReaders {
  std::string (*readVolume)(const std::string& path, VtkVolume& out);
  std::string (*readPoints)(const std::string& path, VtkPoints& out);
};

/// The module's one export: its readers.
inline constexpr const char* kVtkModuleSymbol = "pbvo_vtk_readers";
inline constexpr const char* kVtkModule = "libpbvo_vtk.so";

/// The readers of the module, loaded on first use; @throws Error naming `path` when the module
/// cannot be loaded (module.cpp's reasons).
const VtkReaders& vtkReaders(const std::string& path);

}  // namespace pbvo::detail
