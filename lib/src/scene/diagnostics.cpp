#include "scene/diagnostics.hpp"

namespace pbvo::detail {

void Diagnostics::error(const FileLoc& where, const std::string& message) {
  errors_.emplace_back(where, message);
}

void Diagnostics::throwIfFailed() const {
  if (!errors_.empty()) throw ErrorList(errors_);
}

}  // namespace pbvo::detail
