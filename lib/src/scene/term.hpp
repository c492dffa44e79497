// The CVG term language of scene files: an object id, or OP(term, term, ...) with OP one of
// union, intersection, difference (exactly two operands) and blend. Private to the library.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "pbvo/error.hpp"

namespace pbvo::detail {

struct Term {
  enum class Kind { Ref, Union, Intersection, Difference, Blend };
  Kind kind = Kind::Ref;
  std::string id;  ///< Ref: the object id
  FileLoc loc;     ///< where the id or operator name starts
  std::vector<Term> operands;
};

/// Parses `text`, whose first character is at `start` (line and column). Operators nested deeper
/// than `maxDepth` are refused while parsing, so that neither the parser nor any later walk of the
/// term recurses without bound.
/// @throws Error at the exact line:column of the problem.
Term parseTerm(const std::string& text, const FileLoc& start, std::size_t maxDepth);

/// Appends the ids referenced by `t` to `out` (with their locations).
void collectRefs(const Term& t, std::vector<const Term*>& out);

}  // namespace pbvo::detail
