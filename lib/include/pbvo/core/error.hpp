/// @file error.hpp
/// @brief The one exception type of pbvo, carrying where in which file a problem was found.
///
/// Every user-facing failure (a bad file, a bad parameter, an exceeded resource limit) is a
/// pbvo::Error whose what() is a single line: "file:line:col: message", "file: message" or just
/// "message". Tools print what() and exit with status 2.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace pbvo {

/// @brief A position in a text file (1-based line and column; 0 means "unknown").
struct FileLoc {
  std::string file;
  int line = 0;
  int column = 0;

  /// "file:line:col", "file:line", "file" or "" depending on what is known.
  std::string toString() const;
};

/// @brief Error raised for invalid input, invalid parameters and exceeded limits.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message);
  Error(const FileLoc& where, const std::string& message);

  /// The message without the location prefix.
  const std::string& message() const { return message_; }
  const FileLoc& where() const { return where_; }

 private:
  FileLoc where_;
  std::string message_;
};

/// @brief Several errors found in one pass over an input (e.g. a scene file), reported together.
///
/// what() holds one line per error, in the order found.
class ErrorList : public Error {
 public:
  explicit ErrorList(std::vector<Error> errors);
  const std::vector<Error>& errors() const { return errors_; }

 private:
  std::vector<Error> errors_;
};

}  // namespace pbvo
