// A scene file as parsed: the object specifications and the sections, before any data is loaded.
// The phases of Scene::load (scene_builder.cpp) pass it on; only the parse phase sees YAML. Private.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "pbvo/field/blend.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/field/kernel.hpp"
#include "pbvo/points/point_io.hpp"
#include "pbvo/field/procedural.hpp"
#include "pbvo/scene/scene.hpp"
#include "pbvo/scene/scene_builder.hpp"
#include "pbvo/core/transfer.hpp"
#include "pbvo/core/transform.hpp"
#include "pbvo/volume/volume.hpp"
#include "scene/scene_impl.hpp"
#include "scene/term.hpp"

namespace pbvo::detail {

/// The keys every terminal object takes (cvg objects take only the transform).
using CommonSpec = ObjectCommon;

/// A points object as the builder takes it, with where its keys are written (scene files).
struct PointsSpec : PointObject {
  FileLoc fileLoc, indexLoc;
};

struct VolumeSpec : VolumeObject {
  FileLoc fileLoc;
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

  /// The `file:` of a points or volume object, or null (also for data in memory).
  const std::string* dataFile() const {
    const std::string* f = nullptr;
    if (const auto* p = std::get_if<PointsSpec>(&spec)) f = &p->file;
    if (const auto* v = std::get_if<VolumeSpec>(&spec)) f = &v->file;
    return f && !f->empty() ? f : nullptr;
  }
  /// The `file:` and `files` of a points or volume object, or nulls.
  std::pair<std::string*, std::vector<std::string>*> fileKeys() {
    if (auto* p = std::get_if<PointsSpec>(&spec)) return {&p->file, &p->files};
    if (auto* v = std::get_if<VolumeSpec>(&spec)) return {&v->file, &v->files};
    return {nullptr, nullptr};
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
  AnimationSpec animation;
  bool timeSeries = false;  ///< set by file resolution: a reachable object's file is a series
};

}  // namespace pbvo::detail
