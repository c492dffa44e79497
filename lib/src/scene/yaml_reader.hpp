// Typed, location-aware access to a YAML document that collects every error instead of stopping
// at the first (Diagnostics: each problem reported as file:line:col). Private to the library.
#pragma once

#include <yaml-cpp/yaml.h>

#include <optional>
#include <set>
#include <string>
#include <vector>

#include "pbvo/core/error.hpp"
#include "pbvo/core/math.hpp"
#include "scene/diagnostics.hpp"
#include "scene/spec_checks.hpp"

namespace pbvo::detail {

class YamlReader : public Diagnostics {
 public:
  explicit YamlReader(std::string file) : file_(std::move(file)) {}

  const std::string& file() const { return file_; }
  FileLoc loc(const YAML::Node& n) const;
  using Diagnostics::error;
  void error(const YAML::Node& n, const std::string& message) { error(loc(n), message); }

  // Each reader returns nullopt (after recording an error naming `what`) on a wrong type or a
  // value outside the range.
  std::optional<double> number(const YAML::Node& n, const std::string& what);
  std::optional<double> numberIn(const YAML::Node& n, const std::string& what, const Range& range);
  std::optional<double> numberIn(const YAML::Node& n, const std::string& what, double lo, double hi,
                                 bool loOpen = false, bool hiOpen = false);
  std::optional<long long> integerIn(const YAML::Node& n, const std::string& what, long long lo,
                                     long long hi);
  std::optional<std::string> string(const YAML::Node& n, const std::string& what);
  std::optional<bool> boolean(const YAML::Node& n, const std::string& what);
  std::optional<Vec3d> vec3(const YAML::Node& n, const std::string& what);
  /// A list of lists of exactly `width` numbers each, e.g. transfer-function control points.
  std::optional<std::vector<std::vector<double>>> rows(const YAML::Node& n, const std::string& what,
                                                       std::size_t width);

 private:
  std::string file_;
};

/// Reads a YAML map key by key; finish() reports every key that was never asked for.
class MapReader {
 public:
  /// Records an error (and reads nothing) unless `map` is a map.
  MapReader(YamlReader& r, const YAML::Node& map, std::string what);
  bool valid() const { return valid_; }
  bool has(const std::string& key) const;
  /// The value of `key` (marking it used), or an undefined node.
  YAML::Node get(const std::string& key);
  /// The value of a required key; records "missing key" at the map when absent.
  YAML::Node require(const std::string& key);
  /// Reports unknown keys (with a suggestion when one is a near miss of an accepted key).
  void finish();
  const YAML::Node& node() const { return map_; }

 private:
  YamlReader& r_;
  YAML::Node map_;
  std::string what_;
  bool valid_ = false;
  std::set<std::string> asked_;
};

}  // namespace pbvo::detail
