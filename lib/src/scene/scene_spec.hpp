// A scene file as parsed: the object specifications and the sections, before any data is loaded.
// The phases of Scene::load (scene_load.cpp) pass it on; only the parse phase sees YAML. Private.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "pbvo/blend.hpp"
#include "pbvo/error.hpp"
#include "pbvo/kernel.hpp"
#include "pbvo/point_io.hpp"
#include "pbvo/procedural.hpp"
#include "pbvo/scene.hpp"
#include "pbvo/transfer.hpp"
#include "pbvo/transform.hpp"
#include "pbvo/volume.hpp"
#include "scene/scene_impl.hpp"
#include "scene/term.hpp"

namespace pbvo::detail {

/// The keys every terminal object takes (cvg objects take only the transform).
struct CommonSpec {
  std::optional<Box3d> bbox;
  std::optional<Affine3> transform;
  std::optional<TransferFunction> opacity;
  ColorSpec color;
};

struct PointsSpec {
  std::string file;
  FileLoc fileLoc;
  Kernel kernel;
  Blend blend;
  AttributeSource radius, value;
  std::string index = "auto";
  FileLoc indexLoc;
  std::optional<double> raster;  ///< pre-sample V on a grid of this edge (data units)
};

struct VolumeSpec {
  std::string file;
  FileLoc fileLoc;
  VolumeLoadOptions load;
};

struct ProceduralSpec {
  std::optional<ProceduralField> field;
};

struct CvgSpec {
  Term term;
};

struct ObjectSpec {
  std::string id, type;
  FileLoc loc;
  CommonSpec common;
  std::variant<std::monostate, PointsSpec, VolumeSpec, ProceduralSpec, CvgSpec> spec;
  std::string resolvedFile;  ///< set by file resolution for points and volumes

  /// The `file:` of a points or volume object, or null.
  const std::string* dataFile() const {
    if (const auto* p = std::get_if<PointsSpec>(&spec)) return &p->file;
    if (const auto* v = std::get_if<VolumeSpec>(&spec)) return &v->file;
    return nullptr;
  }
  /// Where that `file:` is written, or null.
  const FileLoc* dataFileLoc() const {
    if (const auto* p = std::get_if<PointsSpec>(&spec)) return &p->fileLoc;
    if (const auto* v = std::get_if<VolumeSpec>(&spec)) return &v->fileLoc;
    return nullptr;
  }
};

struct SceneSpec {
  std::vector<std::string> dataPath;          ///< the file's data_path, as written
  std::map<std::string, ObjectSpec> objects;  ///< by id
  std::vector<std::string> order;             ///< the ids in file order
  Term root;                                  ///< the `scene` term
  CameraSpec camera;
  RenderSpec render;
};

}  // namespace pbvo::detail
