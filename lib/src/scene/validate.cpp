// Validation: references, cycles and nesting depth, then reachability, on the parsed specs.
#include <algorithm>
#include <functional>
#include <set>
#include <utility>

#include "scene/load_phases.hpp"

namespace pbvo::detail {

namespace {

std::string suggestion(const std::string& id, const std::vector<std::string>& defined) {
  const std::string best = closest(id, defined);
  if (!best.empty()) return " (did you mean '" + best + "'?)";
  std::string known;
  for (const std::string& k : defined)
    known += (known.empty() ? "" : ", ") + k;
  return " (defined: " + (known.empty() ? std::string("none") : known) + ")";
}

// Every id the root term and the cvg objects refer to is defined.
bool referencesDefined(const SceneSpec& spec, Diagnostics& d) {
  std::vector<const Term*> refs;
  collectRefs(spec.root, refs);
  for (const std::string& id : spec.order)
    if (const auto* c = std::get_if<CvgSpec>(&spec.objects.at(id).spec)) collectRefs(c->term, refs);
  bool ok = true;
  for (const Term* t : refs)
    if (!spec.objects.count(t->id)) {
      d.error(t->loc, "unknown object id '" + t->id + "'" + suggestion(t->id, spec.order));
      ok = false;
    }
  return ok;
}

// No cycle, and no chain of cvg objects and operators deeper than maxNesting.
bool acyclicAndShallow(const SceneSpec& spec, std::size_t maxNesting, Diagnostics& d) {
  bool ok = true;
  const auto report = [&](const FileLoc& at, const std::string& message) {
    d.error(at, message);
    ok = false;
  };
  // Cycles and nesting: a depth-first search with the path on a stack. `depth` counts the cvg
  // objects and operators above a term; the search stops at the nesting limit, so its own
  // recursion is bounded too. height[id] = the levels below a finished object.
  std::map<std::string, int> state;  // 1 = on the stack, 2 = done
  std::map<std::string, std::size_t> height;
  std::vector<std::string> stack;
  bool tooDeep = false;
  const auto refuseDepth = [&](const FileLoc& at) {
    if (!std::exchange(tooDeep, true))
      report(at, "the scene graph is nested deeper than the limit of " +
                     std::to_string(maxNesting) +
                     " levels (SceneOptions::maxNesting, cvg-render --max-nesting)");
  };
  std::function<std::size_t(const Term&, std::size_t)> termHeight;
  const auto visit = [&](const std::string& id, std::size_t depth) -> std::size_t {
    std::size_t h = 0;
    if (const auto* c = std::get_if<CvgSpec>(&spec.objects.at(id).spec)) {
      state[id] = 1;
      stack.push_back(id);
      h = 1 + termHeight(c->term, depth + 1);
      stack.pop_back();
    }
    state[id] = 2;
    height[id] = h;
    return h;
  };
  termHeight = [&](const Term& t, std::size_t depth) -> std::size_t {
    if (tooDeep) return 0;
    if (t.isRef()) {
      const int st = state[t.id];
      if (st == 1) {
        std::string cycle;
        for (auto it = std::find(stack.begin(), stack.end(), t.id); it != stack.end(); ++it)
          cycle += *it + " -> ";
        report(t.loc, "cycle in the scene graph: " + cycle + t.id);
        return 0;
      }
      if (st == 2) {
        if (depth + height[t.id] > maxNesting) refuseDepth(t.loc);
        return height[t.id];
      }
      if (depth >= maxNesting && std::holds_alternative<CvgSpec>(spec.objects.at(t.id).spec)) {
        refuseDepth(t.loc);
        return 0;
      }
      return visit(t.id, depth);
    }
    if (depth >= maxNesting) {
      refuseDepth(t.loc);
      return 0;
    }
    std::size_t h = 0;
    for (const Term& o : t.operands)
      h = std::max(h, termHeight(o, depth + 1));
    return h + 1;
  };
  for (const std::string& id : spec.order)
    if (state[id] == 0) visit(id, 0);
  termHeight(spec.root, 0);  // the root term's operators sit above everything it references
  return ok;
}

// The ids reachable from the root term, in first-reference order.
std::vector<std::string> reachableIds(const SceneSpec& spec) {
  std::set<std::string> reached;
  std::vector<std::string> order;
  std::function<void(const Term&)> mark = [&](const Term& t) {
    if (!t.isRef()) {
      for (const Term& o : t.operands)
        mark(o);
      return;
    }
    if (!reached.insert(t.id).second) return;
    order.push_back(t.id);
    if (const auto* c = std::get_if<CvgSpec>(&spec.objects.at(t.id).spec)) mark(c->term);
  };
  mark(spec.root);
  return order;
}

}  // namespace

std::vector<std::string> validateScene(const SceneSpec& spec, std::size_t maxNesting,
                                       Diagnostics& d) {
  if (!referencesDefined(spec, d) || !acyclicAndShallow(spec, maxNesting, d)) return {};
  return reachableIds(spec);
}

}  // namespace pbvo::detail
