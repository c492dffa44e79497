// Parser for the compact "name:key=value,key=value" option strings used on command lines and in
// scenes (kernels, indexes), and the view of one that a registry row's factory reads. Private to
// the library.
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "pbvo/core/registry.hpp"

namespace pbvo::detail {

/// A parsed "name:key=value,..." string. Parameters are consumed as they are read so that
/// finish() can reject any the caller did not expect (a typo must not be ignored).
class Spec {
 public:
  /// @param what names the option in messages, e.g. "kernel".
  Spec(std::string_view text, std::string_view what);

  const std::string& name() const { return name_; }
  /// What the option is, as messages name it ("kernel", "index").
  const std::string& what() const { return what_; }
  /// The spec as written, with the parameters setDefault added: what messages quote.
  const std::string& text() const { return text_; }
  /// Removes and returns the parameter as a finite number, or `fallback` when absent.
  double number(const std::string& key, double fallback);
  /// Removes and returns a parameter as text, or `fallback` when absent.
  std::string text(const std::string& key, const std::string& fallback);
  /// Removes and returns an on/off parameter (on, off, true, false, 1, 0).
  bool flag(const std::string& key, bool fallback);
  /// Removes and returns a byte count; accepts suffixes K, M, G (powers of 1024).
  double bytes(const std::string& key, double fallback);
  /// Sets `key` to `value` unless the spec sets it. The text then reads as if it had been written
  /// with `key=value` at the end, so that messages and anything keyed by text() see the spec in
  /// effect.
  void setDefault(const std::string& key, const std::string& value);
  /// @throws Error if parameters are left over, naming them and the accepted ones.
  void finish(std::string_view accepted) const;
  /// @throws Error "WHAT 'TEXT': unknown NOUN (expected a, b or c)", with "did you mean" when a
  /// row's name is near: the spec's name is no row of `rows`.
  [[noreturn]] void throwUnknownName(const RegistryNames& rows, std::string_view noun) const;

 private:
  std::string what_, text_, name_;
  std::map<std::string, std::string> params_;
};

/// Whether `parameters` (a registry row's) declare `key`.
bool declares(const std::vector<Parameter>& parameters, std::string_view key);

/// A Spec as a registry row's factory reads it: only the parameters the row declares, so that
/// the row (which help texts and docs show) is the whole truth.
class RowSpec {
 public:
  /// @param row the row's name; `parameters` its declaration, which must outlive this.
  RowSpec(Spec parsed, std::string row, const std::vector<Parameter>& parameters);

  /// The spec as written, for messages.
  const std::string& text() const { return parsed_.text(); }
  /// Removes and returns a declared parameter (see Spec), or `fallback` when absent.
  double number(const std::string& key, double fallback);
  /// number(), which must be > 0.
  double positiveNumber(const std::string& key, double fallback);
  std::string word(const std::string& key, const std::string& fallback);
  bool flag(const std::string& key, bool fallback);
  double bytes(const std::string& key, double fallback);
  /// @throws Error if parameters are left over, naming them and the row's parameters.
  void finish() const;

 private:
  /// @throws std::logic_error if the row does not declare `key` (a factory out of step with its
  /// row).
  const std::string& declared(const std::string& key) const;

  Spec parsed_;
  std::string row_;
  const std::vector<Parameter>& parameters_;
};

}  // namespace pbvo::detail
