/// @file format.hpp
/// @brief Number formatting and parsing shared by messages, CSV output and statistics.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "pbvo/core/math.hpp"

namespace pbvo {

/// @brief The shortest decimal string that reads back as exactly `v` (std::to_chars), e.g. "1.2",
/// "0.1", "1e-300". Always at least as precise as 17 significant digits; "nan"/"inf" for those.
std::string formatDouble(double v);

/// @brief "[x, y, z]" with formatDouble's digits: reads back exactly, as YAML too.
std::string formatPoint(const Vec3d& p);

/// @brief Parses a finite double from the whole of `s` (surrounding blanks and a leading '+'
/// allowed). @returns false, leaving `out` unchanged, if `s` is not exactly a finite number.
bool parseDouble(std::string_view s, double& out);

/// @brief Names joined for a message: "a", "a or b", "a, b or c".
std::string oneOf(const std::vector<std::string>& names);

}  // namespace pbvo
