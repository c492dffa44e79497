// The names of a table's rows (anything with a `name` member), in table order: the lists that
// messages, help texts and tests read from the registries. Private to the library.
#pragma once

#include <string>
#include <vector>

namespace pbvo::detail {

template <class Rows>
std::vector<std::string> rowNames(const Rows& rows) {
  std::vector<std::string> names;
  for (const auto& row : rows)
    names.emplace_back(row.name);
  return names;
}

}  // namespace pbvo::detail
