#include "scene/yaml_reader.hpp"

#include <cmath>

#include "pbvo/core/format.hpp"

namespace pbvo::detail {

namespace {

std::string kindOf(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Scalar:
      return "'" + n.Scalar() + "'";
    case YAML::NodeType::Null:
      return "nothing";
    default:
      return "an undefined value";
  }
}

}  // namespace

FileLoc YamlReader::loc(const YAML::Node& n) const {
  const YAML::Mark m = n.Mark();
  if (m.is_null()) return FileLoc{file_};
  return FileLoc{file_, m.line + 1, m.column + 1};
}

std::optional<double> YamlReader::number(const YAML::Node& n, const std::string& what) {
  double v = 0;
  if (!n.IsScalar() || !parseDouble(n.Scalar(), v)) {
    error(n, what + " must be a finite number, got " + kindOf(n));
    return std::nullopt;
  }
  return v;
}

std::optional<double> YamlReader::numberIn(const YAML::Node& n, const std::string& what,
                                           const Range& range) {
  const auto v = number(n, what);
  if (!v) return v;
  if (const std::string e = rangeError(what, range, *v); !e.empty()) {
    error(n, e);
    return std::nullopt;
  }
  return v;
}

std::optional<double> YamlReader::numberIn(const YAML::Node& n, const std::string& what, double lo,
                                           double hi, bool loOpen, bool hiOpen) {
  return numberIn(n, what, Range{lo, hi, loOpen, hiOpen});
}

std::optional<long long> YamlReader::integerIn(const YAML::Node& n, const std::string& what,
                                               long long lo, long long hi) {
  const auto v = numberIn(
      n, what, Range{static_cast<double>(lo), static_cast<double>(hi), false, false, true});
  if (!v) return std::nullopt;
  return static_cast<long long>(*v);
}

std::optional<std::string> YamlReader::string(const YAML::Node& n, const std::string& what) {
  if (!n.IsScalar()) {
    error(n, what + " must be a string, got " + kindOf(n));
    return std::nullopt;
  }
  return n.Scalar();
}

std::optional<bool> YamlReader::boolean(const YAML::Node& n, const std::string& what) {
  if (n.IsScalar()) {
    const std::string& s = n.Scalar();
    if (s == "true" || s == "on" || s == "yes") return true;
    if (s == "false" || s == "off" || s == "no") return false;
  }
  error(n, what + " must be true or false, got " + kindOf(n));
  return std::nullopt;
}

std::optional<Vec3d> YamlReader::vec3(const YAML::Node& n, const std::string& what) {
  if (!n.IsSequence() || n.size() != 3) {
    error(n, what + " must be a list of 3 numbers, got " + kindOf(n));
    return std::nullopt;
  }
  Vec3d v;
  for (int a = 0; a < 3; ++a) {
    const auto x = number(n[static_cast<std::size_t>(a)], what + "[" + std::to_string(a) + "]");
    if (!x) return std::nullopt;
    v[a] = *x;
  }
  return v;
}

std::optional<std::vector<std::vector<double>>> YamlReader::rows(const YAML::Node& n,
                                                                 const std::string& what,
                                                                 std::size_t width) {
  if (!n.IsSequence() || n.size() == 0) {
    error(n, what + " must be a non-empty list of [" + std::to_string(width) + " numbers], got " +
                 kindOf(n));
    return std::nullopt;
  }
  std::vector<std::vector<double>> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const YAML::Node row = n[i];
    if (!row.IsSequence() || row.size() != width) {
      error(row, what + " entry " + std::to_string(i) + " must be a list of " +
                     std::to_string(width) + " numbers, got " + kindOf(row));
      return std::nullopt;
    }
    std::vector<double> r;
    for (std::size_t k = 0; k < width; ++k) {
      const auto v = number(row[k], what + " entry " + std::to_string(i));
      if (!v) return std::nullopt;
      r.push_back(*v);
    }
    out.push_back(std::move(r));
  }
  return out;
}

MapReader::MapReader(YamlReader& r, const YAML::Node& map, std::string what)
    : r_(r), map_(map), what_(std::move(what)) {
  if (!map.IsMap()) {
    r_.error(map, what_ + " must be a map of key: value, got " + kindOf(map));
    return;
  }
  valid_ = true;
  std::set<std::string> seen;
  for (auto it = map.begin(); it != map.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (!seen.insert(key).second) r_.error(it->first, what_ + ": key '" + key + "' given twice");
  }
}

bool MapReader::has(const std::string& key) const {
  return valid_ && map_[key].IsDefined();
}

YAML::Node MapReader::get(const std::string& key) {
  asked_.insert(key);
  if (!valid_) return YAML::Node(YAML::NodeType::Undefined);
  for (auto it = map_.begin(); it != map_.end(); ++it)
    if (it->first.Scalar() == key) return it->second;
  return YAML::Node(YAML::NodeType::Undefined);
}

YAML::Node MapReader::require(const std::string& key) {
  YAML::Node n = get(key);
  if (valid_ && !n.IsDefined()) r_.error(map_, what_ + ": missing required key '" + key + "'");
  return n;
}

void MapReader::finish() {
  if (!valid_) return;
  for (auto it = map_.begin(); it != map_.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (asked_.count(key)) continue;
    const std::string best = closest(key, std::vector<std::string>(asked_.begin(), asked_.end()));
    std::string accepted;
    for (const std::string& k : asked_)
      accepted += (accepted.empty() ? "" : ", ") + k;
    r_.error(it->first, "unknown key '" + key + "' in " + what_ +
                            (best.empty() ? "" : " (did you mean '" + best + "'?)") +
                            " (accepted: " + accepted + ")");
  }
}

}  // namespace pbvo::detail
