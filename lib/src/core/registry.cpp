#include "pbvo/core/registry.hpp"

#include "core/closest.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo {

RegistryNames::RegistryNames(std::string what, std::vector<std::string> names)
    : what_(std::move(what)), names_(std::move(names)) {}

std::string RegistryNames::choices() const {
  return oneOf(names_);
}

std::string RegistryNames::closest(std::string_view name) const {
  return detail::closest(std::string(name), names_);
}

std::string RegistryNames::didYouMean(std::string_view name) const {
  const std::string best = closest(name);
  return best.empty() ? "" : "; did you mean '" + best + "'?";
}

std::string RegistryNames::unknownMessage(std::string_view name) const {
  return "unknown " + what_ + " '" + std::string(name) + "' (expected " + choices() + ")" +
         didYouMean(name);
}

std::string usage(std::string_view name, const std::vector<Parameter>& parameters) {
  std::string s(name);
  for (std::size_t k = 0; k < parameters.size(); ++k)
    s += (k == 0 ? "[:" : ",") + parameters[k].name + "=" + parameters[k].defaultValue;
  return parameters.empty() ? s : s + "]";
}

void throwUnknownName(const RegistryNames& names, std::string_view name,
                      std::string_view context) {
  const std::string message = names.unknownMessage(name);
  throw Error(context.empty() ? message : std::string(context) + ": " + message);
}

}  // namespace pbvo
