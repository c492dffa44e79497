// The CVG term language of scene files: an object id, or OP(term, term, ...) with OP the name of an
// operator of the registry cvgOperators() (cvg.hpp), whose row also gives its number of operands.
// Private to the library.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "pbvo/core/error.hpp"
#include "pbvo/scene/cvg.hpp"

namespace pbvo::detail {

struct Term {
  std::optional<CvgOperator> op;  ///< unset: a reference to the object `id`
  std::string id;                 ///< a reference's object id
  FileLoc loc;                    ///< where the id or operator name starts
  std::vector<Term> operands;
  bool isRef() const { return !op; }
};

/// Whether `s` can name an object: a letter or '_', then letters, digits, '_', '-' or '.', and not
/// an operator's name.
bool isObjectId(const std::string& s);

/// Parses `text`, whose first character is at `start` (line and column). Operators nested deeper
/// than `maxDepth` are refused while parsing, so that neither the parser nor any later walk of the
/// term recurses without bound.
/// @throws Error at the exact line:column of the problem.
Term parseTerm(const std::string& text, const FileLoc& start, std::size_t maxDepth);

/// Appends the ids referenced by `t` to `out` (with their locations).
void collectRefs(const Term& t, std::vector<const Term*>& out);

}  // namespace pbvo::detail
