// VTK XML point sets (.vtp poly data, .vtu unstructured grids) through the VTK reader module
// (core/vtk_module.hpp): the points and their point-data arrays as properties by name.
#include "core/vtk_module.hpp"
#include "pbvo/core/error.hpp"
#include "points/point_table.hpp"

namespace pbvo::detail {

PointTable readVtkPoints(const std::string& path) {
  VtkPoints v;
  if (const std::string error = vtkReaders(path).readPoints(path, v); !error.empty())
    throw Error(FileLoc{path}, error);
  PointTable t;
  t.positions.reserve(v.positions.size());
  for (const auto& p : v.positions)
    t.positions.push_back({p[0], p[1], p[2]});
  for (VtkPoints::Array& a : v.arrays) {
    RawProperty& p = t.properties[a.name];
    p.values = std::move(a.values);
    p.integerMax = a.integerMax;
  }
  return t;
}

}  // namespace pbvo::detail
