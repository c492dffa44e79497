#include "core/spec.hpp"

#include <algorithm>
#include <stdexcept>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo::detail {

Spec::Spec(std::string_view text, std::string_view what) : what_(what), text_(text) {
  const auto colon = text.find(':');
  name_ = std::string(text.substr(0, colon));
  if (name_.empty()) throw Error(what_ + " '" + text_ + "': missing name");
  if (colon == std::string_view::npos) return;
  std::string_view rest = text.substr(colon + 1);
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    const std::string_view item = rest.substr(0, comma);
    const auto eq = item.find('=');
    if (eq == std::string_view::npos || eq == 0 || eq + 1 == item.size())
      throw Error(what_ + " '" + text_ + "': expected key=value, got '" + std::string(item) + "'");
    const std::string key(item.substr(0, eq));
    if (!params_.emplace(key, std::string(item.substr(eq + 1))).second)
      throw Error(what_ + " '" + text_ + "': parameter '" + key + "' given twice");
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
}

double Spec::number(const std::string& key, double fallback) {
  const auto it = params_.find(key);
  if (it == params_.end()) return fallback;
  double v = 0;
  if (!parseDouble(it->second, v))
    throw Error(what_ + " '" + text_ + "': parameter '" + key + "' must be a finite number, got '" +
                it->second + "'");
  params_.erase(it);
  return v;
}

std::string Spec::text(const std::string& key, const std::string& fallback) {
  const auto it = params_.find(key);
  if (it == params_.end()) return fallback;
  const std::string v = it->second;
  params_.erase(it);
  return v;
}

bool Spec::flag(const std::string& key, bool fallback) {
  const auto it = params_.find(key);
  if (it == params_.end()) return fallback;
  const std::string v = it->second;
  params_.erase(it);
  if (v == "on" || v == "true" || v == "1") return true;
  if (v == "off" || v == "false" || v == "0") return false;
  throw Error(what_ + " '" + text_ + "': parameter '" + key + "' must be on or off, got '" + v +
              "'");
}

double Spec::bytes(const std::string& key, double fallback) {
  const auto it = params_.find(key);
  if (it == params_.end()) return fallback;
  std::string v = it->second;
  double scale = 1;
  if (!v.empty()) {
    const char suffix = v.back();
    if (suffix == 'K' || suffix == 'k') scale = 1024.0;
    if (suffix == 'M' || suffix == 'm') scale = 1024.0 * 1024.0;
    if (suffix == 'G' || suffix == 'g') scale = 1024.0 * 1024.0 * 1024.0;
    if (scale != 1) v.pop_back();
  }
  double n = 0;
  if (!parseDouble(v, n) || n <= 0)
    throw Error(what_ + " '" + text_ + "': parameter '" + key +
                "' must be a positive byte count (suffix K, M or G allowed), got '" + it->second +
                "'");
  params_.erase(it);
  return n * scale;
}

void Spec::setDefault(const std::string& key, const std::string& value) {
  if (!params_.emplace(key, value).second) return;
  text_ += std::string(text_.find(':') == std::string::npos ? ":" : ",") + key + "=" + value;
}

void Spec::finish(std::string_view accepted) const {
  if (params_.empty()) return;
  std::string unknown;
  for (const auto& [k, v] : params_)
    unknown += (unknown.empty() ? "" : ", ") + k;
  throw Error(what_ + " '" + text_ + "': unknown parameter(s) " + unknown + " for '" + name_ +
              "' (accepted: " + std::string(accepted.empty() ? "none" : accepted) + ")");
}

void Spec::throwUnknownName(const RegistryNames& rows, std::string_view noun) const {
  throw Error(what_ + " '" + text_ + "': unknown " + std::string(noun) + " (expected " +
              rows.choices() + ")" + rows.didYouMean(name_));
}

bool declares(const std::vector<Parameter>& parameters, std::string_view key) {
  return std::any_of(parameters.begin(), parameters.end(),
                     [&](const Parameter& p) { return p.name == key; });
}

RowSpec::RowSpec(Spec parsed, std::string row, const std::vector<Parameter>& parameters)
    : parsed_(std::move(parsed)), row_(std::move(row)), parameters_(parameters) {}

const std::string& RowSpec::declared(const std::string& key) const {
  if (!declares(parameters_, key))
    throw std::logic_error(parsed_.what() + " " + row_ + ": parameter '" + key +
                           "' is read but not registered");
  return key;
}

double RowSpec::number(const std::string& key, double fallback) {
  return parsed_.number(declared(key), fallback);
}

double RowSpec::positiveNumber(const std::string& key, double fallback) {
  const double v = number(key, fallback);
  if (!(v > 0)) throw Error(parsed_.what() + ": " + key + " must be > 0, got " + formatDouble(v));
  return v;
}

std::string RowSpec::word(const std::string& key, const std::string& fallback) {
  return parsed_.text(declared(key), fallback);
}

bool RowSpec::flag(const std::string& key, bool fallback) {
  return parsed_.flag(declared(key), fallback);
}

double RowSpec::bytes(const std::string& key, double fallback) {
  return parsed_.bytes(declared(key), fallback);
}

void RowSpec::finish() const {
  std::string accepted;
  for (const Parameter& p : parameters_)
    accepted += (accepted.empty() ? "" : ", ") + p.name;
  parsed_.finish(accepted);
}

}  // namespace pbvo::detail
