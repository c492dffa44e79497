// The state of a SceneBuilder: the objects, terms and sections given so far and the errors found
// in them. The parse phase fills it from a file (with each value's location); the public calls
// fill it from code; build() runs the load phases on it. Private.
#pragma once

#include <memory>
#include <string>

#include "pbvo/scene/scene_builder.hpp"
#include "scene/diagnostics.hpp"
#include "scene/scene_spec.hpp"

namespace pbvo {

struct SceneBuilder::Impl {
  SceneOptions options;
  std::string path;  ///< the scene file, or empty for a scene built in code
  detail::SceneSpec spec;
  detail::Diagnostics own;
  detail::Diagnostics* d = &own;  ///< the parse phase's YamlReader while a file is read
  bool rootGiven = false;

  /// True when `id` can name a new object; else records why at `at`.
  bool acceptId(const std::string& id, const FileLoc& at);
  /// Stores an object whose values were checked (by the parse phase or the public calls).
  void add(detail::ObjectSpec o);
  /// The term `text`, whose first character is at `start`; records its errors prefixed by `what`.
  detail::Term term(const std::string& text, const FileLoc& start, const std::string& what);
  /// Validates, resolves, loads and builds (the phases of load_phases.hpp).
  std::unique_ptr<Scene> build() const;
};

}  // namespace pbvo
