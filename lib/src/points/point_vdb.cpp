// Point sets as OpenVDB PointDataGrids (the format of pbvo-extract's .vdb output).
#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>
#include <openvdb/points/PointAttribute.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointDataGrid.h>
#include <openvdb/tools/PointIndexGrid.h>

#include <cmath>

#include "pbvo/core/atomic_file.hpp"
#include "pbvo/core/error.hpp"
#include "points/point_table.hpp"
#include "core/openvdb.hpp"

namespace pbvo::detail {

namespace {

using openvdb::points::PointDataGrid;

template <class T>
bool readScalar(const openvdb::points::PointDataTree& tree, std::size_t index,
                const std::string& type, const char* typeName, std::vector<double>& out) {
  if (type != typeName) return false;
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
    openvdb::points::AttributeHandle<T> h(leaf->constAttributeArray(index));
    for (auto idx = leaf->beginIndexOn(); idx; ++idx)
      out.push_back(static_cast<double>(h.get(*idx)));
  }
  return true;
}

}  // namespace

PointTable readPointDataGrid(const std::string& path) {
  initializeOpenVdb();
  const FileLoc where{path};
  PointDataGrid::Ptr grid;
  std::string available;
  forEachVdbGrid(path, [&](openvdb::io::File& file, const std::string& name,
                           const openvdb::GridBase& metadata) {
    available += (available.empty() ? "" : ", ") + name;
    if (grid || !metadata.isType<PointDataGrid>()) return;
    if (name == "points" || !grid) grid = openvdb::gridPtrCast<PointDataGrid>(file.readGrid(name));
  });
  if (!grid)
    throw Error(where,
                "no point data grid (grids: " + (available.empty() ? "none" : available) + ")");
  PointTable t;
  const auto& tree = grid->tree();
  auto first = tree.cbeginLeaf();
  if (!first) return t;
  const auto& desc = first->attributeSet().descriptor();
  const std::size_t pIndex = desc.find("P");
  if (pIndex == openvdb::points::AttributeSet::INVALID_POS)
    throw Error(where, "the point grid has no P attribute");
  const openvdb::math::Transform& xf = grid->transform();
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
    openvdb::points::AttributeHandle<openvdb::Vec3f> p(leaf->constAttributeArray(pIndex));
    for (auto idx = leaf->beginIndexOn(); idx; ++idx) {
      const openvdb::Vec3d w =
          xf.indexToWorld(openvdb::Vec3d(p.get(*idx)) + idx.getCoord().asVec3d());
      t.positions.push_back({w.x(), w.y(), w.z()});
      if (!isFinite(t.positions.back()))
        throw Error(where,
                    "point " + std::to_string(t.positions.size() - 1) + ": non-finite position");
    }
  }
  for (const auto& [name, index] : desc.map()) {
    if (name == "P") continue;
    const std::string type = desc.valueType(index);
    if (name == "Cd" && type == "vec3s") {
      RawProperty rgb[3];
      for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
        openvdb::points::AttributeHandle<openvdb::Vec3f> h(leaf->constAttributeArray(index));
        for (auto idx = leaf->beginIndexOn(); idx; ++idx)
          for (int k = 0; k < 3; ++k)
            rgb[k].values.push_back(h.get(*idx)[k]);
      }
      t.properties["red"] = std::move(rgb[0]);
      t.properties["green"] = std::move(rgb[1]);
      t.properties["blue"] = std::move(rgb[2]);
      continue;
    }
    RawProperty prop;
    if (readScalar<float>(tree, index, type, "float", prop.values) ||
        readScalar<double>(tree, index, type, "double", prop.values) ||
        readScalar<std::int32_t>(tree, index, type, "int32", prop.values) ||
        readScalar<std::int64_t>(tree, index, type, "int64", prop.values))
      t.properties.emplace(name, std::move(prop));
  }
  return t;
}

void writePointDataGrid(const std::string& path, const PointSet& points) {
  initializeOpenVdb();
  std::vector<openvdb::Vec3R> positions;
  positions.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3d p = points.position(i);
    positions.emplace_back(p.x, p.y, p.z);
  }
  const openvdb::points::PointAttributeVector<openvdb::Vec3R> wrapper(positions);
  // A power-of-two voxel size keeps world -> voxel-offset -> world exact for dyadic positions.
  const double suggested = openvdb::points::computeVoxelSize(wrapper, 8);
  const double voxelSize = std::exp2(std::round(std::log2(suggested > 0 ? suggested : 1.0)));
  const auto xf = openvdb::math::Transform::createLinearTransform(voxelSize);
  const auto indexGrid =
      openvdb::tools::createPointIndexGrid<openvdb::tools::PointIndexGrid>(wrapper, *xf);
  PointDataGrid::Ptr grid =
      openvdb::points::createPointDataGrid<openvdb::points::NullCodec, PointDataGrid>(*indexGrid,
                                                                                      wrapper, *xf);
  auto& tree = grid->tree();
  auto attribute = [&](const char* name, const std::vector<float>& values) {
    openvdb::points::appendAttribute<float>(tree, name);
    openvdb::points::populateAttribute(tree, indexGrid->tree(), name,
                                       openvdb::points::PointAttributeVector<float>(values));
  };
  std::vector<float> radii(points.size()), values(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    radii[i] = static_cast<float>(points.radius(i));
    values[i] = static_cast<float>(points.value(i));
  }
  attribute("pscale", radii);
  attribute("value", values);
  if (points.hasColors()) {
    std::vector<openvdb::Vec3f> cd;
    for (std::size_t i = 0; i < points.size(); ++i)
      cd.emplace_back(points.color(i).r, points.color(i).g, points.color(i).b);
    openvdb::points::appendAttribute<openvdb::Vec3f>(tree, "Cd");
    openvdb::points::populateAttribute(tree, indexGrid->tree(), "Cd",
                                       openvdb::points::PointAttributeVector<openvdb::Vec3f>(cd));
  }
  grid->setName("points");
  // vdb_print -m shows grid metadata but not point attributes: name them here.
  grid->insertMeta("attributes",
                   openvdb::StringMetadata(
                       points.hasColors() ? "P (vec3s), pscale (float), value (float), Cd (vec3s)"
                                          : "P (vec3s), pscale (float), value (float)"));
  grid->insertMeta("point_count", openvdb::Int64Metadata(static_cast<std::int64_t>(points.size())));
  writeFileViaTemporary(path, [&](const std::string& tmp) {
    try {
      openvdb::io::File file(tmp);
      if (openvdb::io::Archive::hasBloscCompression())
        file.setCompression(openvdb::io::COMPRESS_BLOSC);
      file.write({grid});
      file.close();
    } catch (const openvdb::Exception& e) {
      throw Error(FileLoc{path}, std::string("cannot write the OpenVDB file: ") + e.what());
    }
  });
}

}  // namespace pbvo::detail
