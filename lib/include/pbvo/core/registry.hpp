/// @file registry.hpp
/// @brief The one shape of pbvo's named choices: kernels, blends, index structures, volume
/// formats, CVG operators, render modes, skipping levels.
///
/// A registry is a table of rows. Every row has a `name` (what scenes, command lines and Python
/// write), a one-line `synopsis`, and may declare `parameters` (each with its default and range);
/// what the row builds or does is in its other columns (a factory, a combine function, ...).
/// Lookup, the "did you mean" of a misspelt name, the lists in messages and the usage lines of
/// help texts and docs all come from the table, so a new row is the whole change.
///
/// Thread safety: a registry is built once (a function-local static) and then only read.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace pbvo {

/// @brief One declared parameter of a registry row, as written in a spec `name:key=value,...`.
struct Parameter {
  std::string name;
  /// As written in a spec, or a symbol (r_mean, r_max) that `meaning` defines.
  std::string defaultValue;
  std::string meaning;
  std::string range = {};  ///< the accepted values ("[0, 1]", "> 0", "on|off"); empty: any
};

/// @brief The part of a registry that does not depend on its row type: names and messages.
class RegistryNames {
 public:
  /// @param what what a row is, for messages: "kernel", "blend", "index structure", ...
  RegistryNames(std::string what, std::vector<std::string> names);

  const std::string& what() const { return what_; }
  /// The rows' names in table order.
  const std::vector<std::string>& names() const { return names_; }
  /// "a, b or c": the names for messages.
  std::string choices() const;
  /// The nearest name to a misspelt one (edit distance ≤ 2), or "".
  std::string closest(std::string_view name) const;
  /// "unknown WHAT 'name' (expected a, b or c); did you mean 'b'?" (the last part only when a
  /// name is near).
  std::string unknownMessage(std::string_view name) const;
  /// "; did you mean 'b'?" or "".
  std::string didYouMean(std::string_view name) const;

 private:
  std::string what_;
  std::vector<std::string> names_;
};

/// @brief `name[:key=default,...]`: a row's spec with every declared parameter at its default.
std::string usage(std::string_view name, const std::vector<Parameter>& parameters);

/// @brief A table of rows (see the file comment); Row has at least `name` and `synopsis`.
template <class Row>
class Registry : public RegistryNames {
 public:
  Registry(std::string what, std::vector<Row> rows)
      : RegistryNames(std::move(what), namesOf(rows)), rows_(std::move(rows)) {}

  const std::vector<Row>& rows() const { return rows_; }
  auto begin() const { return rows_.begin(); }
  auto end() const { return rows_.end(); }
  std::size_t size() const { return rows_.size(); }
  const Row& front() const { return rows_.front(); }
  /// The row called `name`, or nullptr.
  const Row* find(std::string_view name) const {
    for (const Row& row : rows_)
      if (row.name == name) return &row;
    return nullptr;
  }
  /// Every row's usage() joined by `separator` ("a | b[:k=1]"): the list help texts show. Only
  /// for rows that declare parameters.
  std::string usages(std::string_view separator) const {
    std::string s;
    for (const Row& row : rows_)
      s += (s.empty() ? "" : std::string(separator)) + usage(row.name, row.parameters);
    return s;
  }
  /// The row called `name`. @throws Error unknownMessage(name), prefixed by `context` if given.
  const Row& at(std::string_view name, std::string_view context = {}) const {
    if (const Row* row = find(name)) return *row;
    throwUnknown(name, context);
  }

 private:
  static std::vector<std::string> namesOf(const std::vector<Row>& rows) {
    std::vector<std::string> names;
    for (const Row& row : rows)
      names.emplace_back(row.name);
    return names;
  }
  [[noreturn]] void throwUnknown(std::string_view name, std::string_view context) const;

  std::vector<Row> rows_;
};

/// @brief Throws Error(context + ": " + unknownMessage(name)), or without the prefix when empty.
[[noreturn]] void throwUnknownName(const RegistryNames& names, std::string_view name,
                                   std::string_view context);

template <class Row>
void Registry<Row>::throwUnknown(std::string_view name, std::string_view context) const {
  throwUnknownName(*this, name, context);
}

}  // namespace pbvo
