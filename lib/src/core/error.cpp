#include "pbvo/core/error.hpp"

namespace pbvo {

std::string FileLoc::toString() const {
  std::string s = file;
  if (line > 0) {
    s += ":" + std::to_string(line);
    if (column > 0) s += ":" + std::to_string(column);
  }
  return s;
}

Error::Error(const std::string& message) : std::runtime_error(message), message_(message) {}

Error::Error(const FileLoc& where, const std::string& message)
    : std::runtime_error(where.toString().empty() ? message : where.toString() + ": " + message),
      where_(where),
      message_(message) {}

namespace {

std::string joinLines(const std::vector<Error>& errors) {
  std::string s;
  for (const Error& e : errors)
    s += (s.empty() ? "" : "\n") + std::string(e.what());
  return s;
}

}  // namespace

ErrorList::ErrorList(std::vector<Error> errors)
    : Error(joinLines(errors)), errors_(std::move(errors)) {}

}  // namespace pbvo
