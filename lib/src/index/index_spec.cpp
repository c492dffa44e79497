#include "index/index_spec.hpp"

#include <algorithm>
#include <stdexcept>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo::detail {

IndexSpec::IndexSpec(Spec parsed, std::string_view text, const IndexType& type)
    : parsed_(std::move(parsed)), text_(text), type_(type) {}

const std::string& IndexSpec::declared(const std::string& key) const {
  if (std::none_of(type_.parameters.begin(), type_.parameters.end(),
                   [&](const IndexParameter& p) { return p.name == key; }))
    throw std::logic_error("index " + type_.name + ": parameter '" + key +
                           "' is read but not registered");
  return key;
}

double IndexSpec::number(const std::string& key, double fallback) {
  return parsed_.number(declared(key), fallback);
}

double IndexSpec::positiveNumber(const std::string& key, double fallback) {
  const double v = number(key, fallback);
  if (!(v > 0)) throw Error("index: " + key + " must be > 0, got " + formatDouble(v));
  return v;
}

std::string IndexSpec::word(const std::string& key, const std::string& fallback) {
  return parsed_.text(declared(key), fallback);
}

bool IndexSpec::flag(const std::string& key, bool fallback) {
  return parsed_.flag(declared(key), fallback);
}

double IndexSpec::bytes(const std::string& key, double fallback) {
  return parsed_.bytes(declared(key), fallback);
}

void IndexSpec::finish() const {
  std::string accepted;
  for (const IndexParameter& p : type_.parameters)
    accepted += (accepted.empty() ? "" : ", ") + p.name;
  parsed_.finish(accepted);
}

}  // namespace pbvo::detail
