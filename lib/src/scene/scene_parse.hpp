// The parse phase of Scene::load, the only one that sees YAML: the scene file's sections become a
// SceneSpec, every problem recorded in the YamlReader with its line and column. Private.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "pbvo/scene/scene.hpp"
#include "pbvo/core/transform.hpp"
#include "scene/builder_impl.hpp"
#include "scene/scene_spec.hpp"
#include "scene/yaml_reader.hpp"

namespace pbvo::detail {

/// data_path, objects, scene, camera and render (parse_sections.cpp), into the builder `b`.
void parseSceneFile(YamlReader& r, const YAML::Node& root, SceneBuilder::Impl& b);

// Terminal objects (parse_terminals.cpp): each reads its type's keys from `m` (whose finish() the
// caller calls); `what` names the object in messages.
PointsSpec parsePoints(YamlReader& r, MapReader& m, const std::string& what);
/// `maxVoxels`: SceneOptions::maxVoxels, refused before a volume is allocated.
VolumeSpec parseVolume(YamlReader& r, MapReader& m, const std::string& what,
                       std::uint64_t maxVoxels);
ProceduralSpec parseProcedural(YamlReader& r, MapReader& m, const std::string& what);
/// The keys every terminal takes: bbox, transform, opacity, color (per-point only for `points`).
void parseCommon(YamlReader& r, MapReader& m, CommonSpec& c, const std::string& what, bool points);

/// A colour transfer function [[s, r, g, b], ...] (parse_terminals.cpp); nullopt when wrong
/// (then recorded).
std::optional<ColorTransferFunction> colorTransfer(YamlReader& r, const YAML::Node& n,
                                                   const std::string& what);

/// A `transform` (parse_transform.cpp); nullopt when `n` is undefined or wrong (then recorded).
std::optional<Affine3> parseTransform(YamlReader& r, const YAML::Node& n, const std::string& what);

}  // namespace pbvo::detail
