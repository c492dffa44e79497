// Graph building: the node DAG of the root term with every node's box, then what is counted over
// every path from the root (terminal instances, the smallest feature).
#include <algorithm>
#include <cmath>
#include <functional>

#include "scene/load_phases.hpp"

namespace pbvo::detail {

namespace {

// A length scale of an affine map: its smallest column norm (exact for scalings and rotations).
double smallestColumnNorm(const Affine3& t) {
  double s = INFINITY;
  for (int c = 0; c < 3; ++c)
    s = std::min(s, std::sqrt(sqr(t.linear(0, c)) + sqr(t.linear(1, c)) + sqr(t.linear(2, c))));
  return s;
}

// An object's transform, and its box in the parent's frame.
void finishBoxes(SceneNode& n, const std::optional<Affine3>& transform) {
  if (transform && !transform->isIdentity()) {
    n.transformed = true;
    n.toParent = *transform;
    n.fromParent = transform->inverse();
    n.parentBox = n.toParent.applyToBox(n.localBox);
  } else {
    n.parentBox = n.localBox;
  }
}

class GraphBuilder {
 public:
  GraphBuilder(const SceneSpec& spec, const std::map<std::string, const Source*>& sources,
               Scene::Impl& impl)
      : spec_(spec), sources_(sources), impl_(impl) {}

  const SceneNode* term(const Term& t) {
    if (t.isRef()) return object(t.id);
    const CvgOperatorRule& rule = cvgOperatorRule(*t.op);
    SceneNode* n = newNode(SceneNode::Kind::Operator, std::string(rule.name));
    n->rule = &rule;
    std::vector<Box3d> boxes;
    for (const Term& o : t.operands) {
      n->children.push_back(term(o));
      boxes.push_back(n->children.back()->parentBox);
    }
    n->localBox = rule.box(boxes);
    n->parentBox = n->localBox;
    return n;
  }

 private:
  SceneNode* newNode(SceneNode::Kind kind, std::string name) {
    impl_.nodes.push_back(std::make_unique<SceneNode>());
    SceneNode* n = impl_.nodes.back().get();
    n->kind = kind;
    n->name = std::move(name);
    return n;
  }

  // One node per object, however many terms use it.
  const SceneNode* object(const std::string& id) {
    if (auto it = built_.find(id); it != built_.end()) return it->second;
    const ObjectSpec& o = spec_.objects.at(id);
    SceneNode* n;
    if (const auto* c = std::get_if<CvgSpec>(&o.spec)) {
      n = newNode(SceneNode::Kind::Group, id);
      const SceneNode* child = term(c->term);
      n->children.push_back(child);
      n->localBox = child->parentBox;
    } else {
      n = newNode(SceneNode::Kind::Terminal, id);
      n->source = sources_.at(id);
      n->localBox = o.common.bbox ? *o.common.bbox : n->source->defaultWorldBox();
      n->worldToData = BoxMap(n->localBox, n->source->dataBox());
      n->opacity = o.common.opacity;
      n->color = o.common.color;
    }
    finishBoxes(*n, o.common.transform);
    built_[id] = n;
    return n;
  }

  const SceneSpec& spec_;
  const std::map<std::string, const Source*>& sources_;
  Scene::Impl& impl_;
  std::map<std::string, const SceneNode*> built_;
};

}  // namespace

void buildGraph(const SceneSpec& spec, const std::map<std::string, const Source*>& sources,
                Scene::Impl& impl) {
  impl.root = GraphBuilder(spec, sources, impl).term(spec.root);
  // Instances and the smallest feature, over every path from the root.
  std::map<const SceneNode*, std::size_t> paths;
  std::function<std::size_t(const SceneNode*)> count = [&](const SceneNode* n) -> std::size_t {
    if (auto it = paths.find(n); it != paths.end()) return it->second;
    std::size_t c = n->kind == SceneNode::Kind::Terminal ? 1 : 0;
    for (const SceneNode* child : n->children)
      c += count(child);
    return paths[n] = c;
  };
  impl.stats.terminalInstances = impl.root ? count(impl.root) : 0;
  // The smallest feature in world units: a terminal's own, scaled by each transform above it;
  // and the terminal it comes from.
  struct Smallest {
    double size = INFINITY;
    const SceneNode* terminal = nullptr;
    std::string what;
  };
  std::map<const SceneNode*, Smallest> feature;
  std::function<Smallest(const SceneNode*)> smallest = [&](const SceneNode* n) -> Smallest {
    if (auto it = feature.find(n); it != feature.end()) return it->second;
    Smallest f;
    if (n->kind == SceneNode::Kind::Terminal) {
      const Vec3d k = n->worldToData.scale();
      const Feature own = n->source->smallestFeature();
      if (own.size < INFINITY) f = {own.size / std::max({k.x, k.y, k.z}), n, own.what};
    }
    for (const SceneNode* c : n->children)
      if (Smallest s = smallest(c); s.size < f.size) f = std::move(s);
    if (n->transformed) f.size *= smallestColumnNorm(n->toParent);
    return feature[n] = f;
  };
  const Smallest f = impl.root ? smallest(impl.root) : Smallest{};
  impl.smallestFeature = f.size;
  if (f.terminal) {
    impl.smallestFeatureOrigin = "object '" + f.terminal->name + "': " + f.what;
  } else if (impl.root && !impl.root->parentBox.empty()) {
    const Vec3d e = impl.root->parentBox.extent();
    impl.smallestFeature = std::max({e.x, e.y, e.z}) / 256.0;
    impl.smallestFeatureOrigin = "1/256 of the scene's bounds (no object has a smaller feature)";
  }
}

}  // namespace pbvo::detail
