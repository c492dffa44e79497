// Parser for the compact "name:key=value,key=value" option strings used on command lines
// (kernels, indexes). Private to the library.
#pragma once

#include <map>
#include <string>
#include <string_view>

namespace pbvo::detail {

/// A parsed "name:key=value,..." string. Parameters are consumed as they are read so that
/// finish() can reject any the caller did not expect (a typo must not be ignored).
class Spec {
 public:
  /// @param what names the option in messages, e.g. "kernel".
  Spec(std::string_view text, std::string_view what);

  const std::string& name() const { return name_; }
  /// Removes and returns the parameter as a finite number, or `fallback` when absent.
  double number(const std::string& key, double fallback);
  /// Removes and returns a parameter as text, or `fallback` when absent.
  std::string text(const std::string& key, const std::string& fallback);
  /// Removes and returns an on/off parameter (on, off, true, false, 1, 0).
  bool flag(const std::string& key, bool fallback);
  /// Removes and returns a byte count; accepts suffixes K, M, G (powers of 1024).
  double bytes(const std::string& key, double fallback);
  /// @throws Error if parameters are left over, naming them and the accepted ones.
  void finish(std::string_view accepted) const;

 private:
  std::string what_, text_, name_;
  std::map<std::string, std::string> params_;
};

}  // namespace pbvo::detail
