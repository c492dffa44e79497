// Errors collected with their file:line:col instead of stopping at the first (pbrt-style), and
// the "did you mean" of their messages. Every phase of Scene::load reports through one of these;
// only the parse phase knows YAML (yaml_reader.hpp). Private to the library.
#pragma once

#include <string>
#include <vector>

#include "core/closest.hpp"
#include "pbvo/core/error.hpp"

namespace pbvo::detail {

class Diagnostics {
 public:
  void error(const FileLoc& where, const std::string& message);
  bool failed() const { return !errors_.empty(); }
  std::size_t errorCount() const { return errors_.size(); }
  /// Throws ErrorList with everything collected so far, if anything.
  void throwIfFailed() const;

 private:
  std::vector<Error> errors_;
};

}  // namespace pbvo::detail
