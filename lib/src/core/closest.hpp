// "Did you mean": the nearest of a list of names to a misspelt one. Private to the library.
#pragma once

#include <string>
#include <vector>

namespace pbvo::detail {

/// The candidate closest to `word` by edit distance if it is a near miss (distance <= 2), else "".
std::string closest(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace pbvo::detail
