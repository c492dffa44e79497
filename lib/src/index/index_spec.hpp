// The parsed spec a registered structure's factory reads: only the parameters its registry entry
// declares, so that the entry (shown by the tools' help and the docs) is the whole truth. Private.
#pragma once

#include <string>
#include <string_view>

#include "core/spec.hpp"
#include "pbvo/index/influence.hpp"

namespace pbvo::detail {

class IndexSpec {
 public:
  IndexSpec(Spec parsed, std::string_view text, const IndexType& type);

  /// The spec as written, for messages.
  const std::string& text() const { return text_; }
  /// Removes and returns a declared parameter (see Spec), or `fallback` when absent.
  double number(const std::string& key, double fallback);
  double positiveNumber(const std::string& key, double fallback);
  std::string word(const std::string& key, const std::string& fallback);
  bool flag(const std::string& key, bool fallback);
  double bytes(const std::string& key, double fallback);
  /// @throws Error if parameters are left over, naming them and the entry's parameters.
  void finish() const;

 private:
  /// @throws std::logic_error if the entry does not declare `key` (a factory out of step with
  /// its registry entry).
  const std::string& declared(const std::string& key) const;

  Spec parsed_;
  std::string text_;
  const IndexType& type_;
};

}  // namespace pbvo::detail
