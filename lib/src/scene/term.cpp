#include "scene/term.hpp"

#include <cctype>

namespace pbvo::detail {

namespace {

bool idStart(char c) {
  return std::isalpha(static_cast<unsigned char>(c)) || c == '_';
}

bool idChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
}

class Parser {
 public:
  Parser(const std::string& text, const FileLoc& start, std::size_t maxDepth)
      : s_(text), start_(start), maxDepth_(maxDepth) {}

  Term parse() {
    Term t = term(0);
    skipSpace();
    if (pos_ != s_.size()) fail("unexpected '" + std::string(1, s_[pos_]) + "' after the term");
    return t;
  }

 private:
  FileLoc at(std::size_t pos) const {
    // Terms are single-line scalars; columns count from the scalar's first character.
    FileLoc l = start_;
    if (l.column > 0) l.column += static_cast<int>(pos);
    return l;
  }
  [[noreturn]] void fail(const std::string& message) const { throw Error(at(pos_), message); }

  void skipSpace() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_])))
      ++pos_;
  }

  Term term(std::size_t depth) {
    skipSpace();
    const std::size_t begin = pos_;
    if (pos_ >= s_.size()) fail("expected an object id or an operator");
    if (!idStart(s_[pos_]))
      fail("expected an object id or an operator, got '" + std::string(1, s_[pos_]) + "'");
    while (pos_ < s_.size() && idChar(s_[pos_]))
      ++pos_;
    Term t;
    t.id = s_.substr(begin, pos_ - begin);
    t.loc = at(begin);
    skipSpace();
    if (pos_ >= s_.size() || s_[pos_] != '(') return t;  // a reference
    const CvgOperatorRule* rule = findCvgOperator(t.id);
    if (!rule) {
      pos_ = begin;
      fail(cvgOperators().unknownMessage(t.id));
    }
    t.op = rule->op;
    if (depth >= maxDepth_) {
      pos_ = begin;
      fail("operators nested deeper than the limit of " + std::to_string(maxDepth_) +
           " levels (SceneOptions::maxNesting, cvg-render --max-nesting)");
    }
    ++pos_;  // '('
    for (;;) {
      t.operands.push_back(term(depth + 1));
      skipSpace();
      if (pos_ < s_.size() && s_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (pos_ < s_.size() && s_[pos_] == ')') {
        ++pos_;
        break;
      }
      fail(pos_ < s_.size() ? "expected ',' or ')', got '" + std::string(1, s_[pos_]) + "'"
                            : "missing ')'");
    }
    const std::size_t n = t.operands.size();
    if (n < rule->minOperands || n > rule->maxOperands) {
      const bool few = n < rule->minOperands;
      const char* bound = rule->minOperands == rule->maxOperands ? "exactly"
                          : few                                  ? "at least"
                                                                 : "at most";
      throw Error(t.loc, t.id + " takes " + bound + " " +
                             std::to_string(few ? rule->minOperands : rule->maxOperands) +
                             " operands, got " + std::to_string(n));
    }
    t.id.clear();
    return t;
  }

  const std::string& s_;
  FileLoc start_;
  std::size_t maxDepth_;
  std::size_t pos_ = 0;
};

}  // namespace

bool isObjectId(const std::string& s) {
  if (s.empty() || !idStart(s[0])) return false;
  for (const char c : s)
    if (!idChar(c)) return false;
  return !findCvgOperator(s);
}

Term parseTerm(const std::string& text, const FileLoc& start, std::size_t maxDepth) {
  return Parser(text, start, maxDepth).parse();
}

void collectRefs(const Term& t, std::vector<const Term*>& out) {
  if (t.isRef()) {
    out.push_back(&t);
    return;
  }
  for (const Term& o : t.operands)
    collectRefs(o, out);
}

}  // namespace pbvo::detail
