// The parse phase's sections: data_path, objects (dispatching on their type), the scene term,
// camera and render.
#include <cmath>
#include <tuple>

#include "pbvo/scene/render_spec.hpp"
#include "scene/scene_parse.hpp"

namespace pbvo::detail {

namespace {

// Where a term's first character is: quoted scalars start one column after their mark.
FileLoc termStart(const YamlReader& r, const YAML::Node& n) {
  FileLoc l = r.loc(n);
  if (n.Tag() == "!" && l.column > 0) ++l.column;
  return l;
}

void parseDataPath(YamlReader& r, const YAML::Node& n, std::vector<std::string>& dataPath) {
  if (!n.IsDefined()) return;
  if (n.IsScalar()) {
    dataPath.push_back(n.Scalar());
    return;
  }
  if (!n.IsSequence()) {
    r.error(n, "data_path must be a folder or a list of folders");
    return;
  }
  for (const YAML::Node& d : n)
    if (const auto s = r.string(d, "data_path entry")) dataPath.push_back(*s);
}

void parseObject(YamlReader& r, ObjectSpec& o, const YAML::Node& node, SceneBuilder::Impl& b) {
  MapReader m(r, node, "object '" + o.id + "'");
  if (!m.valid()) return;
  const YAML::Node typeNode = m.require("type");
  const auto type = typeNode.IsDefined() ? r.string(typeNode, "type") : std::nullopt;
  if (!type) return;
  o.type = *type;
  const std::string what = "object '" + o.id + "'";
  if (o.type == "points") {
    o.spec = parsePoints(r, m, what);
    parseCommon(r, m, o.common, what, true);
  } else if (o.type == "volume") {
    o.spec = parseVolume(r, m, what, b.options.maxVoxels);
    parseCommon(r, m, o.common, what, false);
  } else if (o.type == "procedural") {
    o.spec = parseProcedural(r, m, what);
    parseCommon(r, m, o.common, what, false);
  } else if (o.type == "cvg") {
    CvgSpec c;
    const YAML::Node t = m.require("term");
    if (t.IsDefined())
      if (const auto text = r.string(t, what + ": term"))
        c.term = b.term(*text, termStart(r, t), what + ": term");
    o.common.transform = parseTransform(r, m.get("transform"), what);
    o.spec = std::move(c);
  } else {
    r.error(typeNode,
            what + ": unknown type '" + o.type + "' (expected points, volume, procedural or cvg)");
    return;
  }
  m.finish();
}

void parseObjects(YamlReader& r, const YAML::Node& objects, SceneBuilder::Impl& b) {
  if (!objects.IsMap()) {
    r.error(objects, "objects must be a map of id: object");
    return;
  }
  for (auto it = objects.begin(); it != objects.end(); ++it) {
    const std::string id = it->first.Scalar();
    if (!b.acceptId(id, r.loc(it->first))) continue;
    ObjectSpec o;
    o.id = id;
    o.loc = r.loc(it->first);
    parseObject(r, o, it->second, b);
    b.add(std::move(o));
  }
}

CameraSpec parseCamera(YamlReader& r, const YAML::Node& n) {
  CameraSpec c;
  MapReader m(r, n, "camera");
  if (!m.valid()) return c;
  c.given = true;
  if (const YAML::Node t = m.get("type"); t.IsDefined())
    if (const auto s = r.string(t, "camera: type")) {
      if (*s == "perspective")
        c.type = CameraSpec::Type::Perspective;
      else if (*s == "orthographic")
        c.type = CameraSpec::Type::Orthographic;
      else
        r.error(t, "camera: type must be perspective or orthographic, got '" + *s + "'");
    }
  auto vec = [&](const char* key, Vec3d& out) {
    if (const YAML::Node v = m.get(key); v.IsDefined())
      if (const auto x = r.vec3(v, std::string("camera: ") + key)) out = *x;
  };
  vec("eye", c.eye);
  vec("at", c.at);
  vec("up", c.up);
  if (const YAML::Node f = m.get("fov"); f.IsDefined())
    if (const auto v = r.numberIn(f, "camera: fov", ranges::kFov)) c.fov = *v;
  if (const YAML::Node h = m.get("view_height"); h.IsDefined())
    if (const auto v = r.numberIn(h, "camera: view_height", ranges::kViewHeight)) c.viewHeight = *v;
  if (const YAML::Node w = m.get("width"); w.IsDefined())
    if (const auto v = r.numberIn(w, "camera: width", ranges::kImageSize))
      c.width = static_cast<int>(*v);
  if (const YAML::Node h = m.get("height"); h.IsDefined())
    if (const auto v = r.numberIn(h, "camera: height", ranges::kImageSize))
      c.height = static_cast<int>(*v);
  if (const YAML::Node s = m.get("spp"); s.IsDefined())
    if (const auto v = r.numberIn(s, "camera: spp", ranges::kSpp)) c.spp = static_cast<int>(*v);
  m.finish();
  // The rules across keys (eye and at differ), the builder's: the values out of range were
  // reported at their keys above and left at their (valid) defaults.
  checkCamera(c, r.loc(n), r);
  return c;
}

// render: projection: {scale: log | linear, range: [lo, hi], colormap: [[s, r, g, b], ...]}.
ProjectionSpec parseProjection(YamlReader& r, const YAML::Node& n) {
  ProjectionSpec p;
  MapReader m(r, n, "render: projection");
  if (!m.valid()) return p;
  if (const YAML::Node x = m.get("scale"); x.IsDefined())
    if (const auto v = r.string(x, "render: projection: scale")) {
      if (*v == "log" || *v == "linear")
        p.scale = *v == "log" ? ProjectionSpec::Scale::Log : ProjectionSpec::Scale::Linear;
      else
        r.error(x, "render: projection: scale must be log or linear, got '" + *v + "'");
    }
  if (const YAML::Node x = m.get("range"); x.IsDefined()) {
    const auto lo = x.IsSequence() && x.size() == 2 ? r.number(x[0], "render: projection: range")
                                                    : std::nullopt;
    const auto hi = lo ? r.number(x[1], "render: projection: range") : std::nullopt;
    if (!x.IsSequence() || x.size() != 2)
      r.error(x, "render: projection: range must be [lo, hi]");
    else if (lo && hi && !(*lo < *hi && (p.scale == ProjectionSpec::Scale::Linear || *lo > 0)))
      r.error(x, "render: projection: range must have lo < hi (and lo > 0 for scale log)");
    else if (lo && hi)
      p.range = std::pair{*lo, *hi};
  }
  if (const YAML::Node x = m.get("colormap"); x.IsDefined())
    p.colormap = colorTransfer(r, x, "render: projection: colormap");
  m.finish();
  return p;
}

RenderSpec parseRender(YamlReader& r, const YAML::Node& n) {
  RenderSpec s;
  MapReader m(r, n, "render");
  if (!m.valid()) return s;
  if (const YAML::Node x = m.get("mode"); x.IsDefined())
    if (const auto v = r.string(x, "render: mode")) {
      if (const RenderModeRow* mode = renderModes().find(*v))
        s.mode = mode->mode;
      else
        r.error(x, "render: mode must be " + renderModes().choices() + ", got '" + *v + "'");
    }
  if (const YAML::Node x = m.get("step"); x.IsDefined())
    if (const auto v = r.numberIn(x, "render: step", ranges::kPositive)) s.step = *v;
  if (const YAML::Node x = m.get("reference_step"); x.IsDefined())
    if (const auto v = r.numberIn(x, "render: reference_step", ranges::kPositive))
      s.referenceStep = *v;
  if (const YAML::Node x = m.get("early_termination"); x.IsDefined())
    if (const auto v = r.numberIn(x, "render: early_termination", ranges::kUnitOpenLo))
      s.earlyTermination = *v;
  if (const YAML::Node x = m.get("background"); x.IsDefined())
    if (const auto v = r.vec3(x, "render: background")) s.background = {v->x, v->y, v->z};
  if (const YAML::Node x = m.get("iso"); x.IsDefined())
    if (const auto v = r.numberIn(x, "render: iso", ranges::kUnitOpenLo)) s.iso = *v;
  if (const YAML::Node x = m.get("shading"); x.IsDefined())
    if (const auto v = r.boolean(x, "render: shading")) s.shading = *v;
  for (auto [key, out, range] : {std::tuple{"ambient", &s.ambient, ranges::kUnit},
                                 {"diffuse", &s.diffuse, ranges::kUnit},
                                 {"specular", &s.specular, ranges::kUnit},
                                 {"shininess", &s.shininess, ranges::kShininess}})
    if (const YAML::Node x = m.get(key); x.IsDefined())
      if (const auto v = r.numberIn(x, std::string("render: ") + key, range)) *out = *v;
  if (const YAML::Node x = m.get("tile"); x.IsDefined())
    if (const auto v = r.numberIn(x, "render: tile", ranges::kTile))
      s.tileSize = static_cast<int>(*v);
  if (const YAML::Node x = m.get("refine_threshold"); x.IsDefined())
    if (const auto v = r.numberIn(x, "render: refine_threshold", ranges::kUnitOpenLo))
      s.refineThreshold = *v;
  if (const YAML::Node x = m.get("refine_factor"); x.IsDefined())
    if (const auto v = r.numberIn(x, "render: refine_factor", ranges::kRefineFactor))
      s.refineFactor = static_cast<int>(*v);
  if (const YAML::Node x = m.get("projection"); x.IsDefined()) s.projection = parseProjection(r, x);
  m.finish();
  return s;
}

}  // namespace

void parseSceneFile(YamlReader& r, const YAML::Node& root, SceneBuilder::Impl& b) {
  MapReader top(r, root, "the scene file");
  if (!top.valid()) return;
  parseDataPath(r, top.get("data_path"), b.spec.dataPath);
  const YAML::Node objects = top.require("objects");
  const YAML::Node scene = top.require("scene");
  const YAML::Node camera = top.get("camera");
  const YAML::Node render = top.get("render");
  top.finish();
  if (objects.IsDefined()) parseObjects(r, objects, b);
  if (scene.IsDefined()) {
    b.rootGiven = true;
    if (const auto text = r.string(scene, "scene"))
      b.spec.root = b.term(*text, termStart(r, scene), "scene");
  }
  if (camera.IsDefined()) b.spec.camera = parseCamera(r, camera);
  if (render.IsDefined()) b.spec.render = parseRender(r, render);
}

}  // namespace pbvo::detail
