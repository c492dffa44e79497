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

// animation: keys: [{time, eye, at, up, fov, view_height}, ...]: one keyframe (eye and at
// required), or nothing when one of them is missing or malformed.
std::optional<CameraKey> parseKey(YamlReader& r, const YAML::Node& n, std::size_t i) {
  const std::string what = "animation: keys[" + std::to_string(i) + "]";
  MapReader m(r, n, what);
  if (!m.valid()) return std::nullopt;
  CameraKey k;
  std::optional<double> time;
  std::optional<Vec3d> eye, at;
  if (const YAML::Node x = m.require("time"); x.IsDefined()) time = r.number(x, what + ": time");
  if (const YAML::Node x = m.require("eye"); x.IsDefined()) eye = r.vec3(x, what + ": eye");
  if (const YAML::Node x = m.require("at"); x.IsDefined()) at = r.vec3(x, what + ": at");
  if (const YAML::Node x = m.get("up"); x.IsDefined()) k.up = r.vec3(x, what + ": up");
  if (const YAML::Node x = m.get("fov"); x.IsDefined())
    k.fov = r.numberIn(x, what + ": fov", ranges::kFov);
  if (const YAML::Node x = m.get("view_height"); x.IsDefined())
    k.viewHeight = r.numberIn(x, what + ": view_height", ranges::kViewHeight);
  m.finish();
  if (!time || !eye || !at) return std::nullopt;
  k.time = *time;
  k.eye = *eye;
  k.at = *at;
  return k;
}

// animation: orbit: {axis, degrees, center}.
OrbitSpec parseOrbit(YamlReader& r, const YAML::Node& n) {
  OrbitSpec o;
  MapReader m(r, n, "animation: orbit");
  if (!m.valid()) return o;
  if (const YAML::Node x = m.get("axis"); x.IsDefined())
    if (const auto v = r.vec3(x, "animation: orbit: axis")) o.axis = *v;
  if (const YAML::Node x = m.get("degrees"); x.IsDefined())
    if (const auto v = r.number(x, "animation: orbit: degrees")) o.degrees = *v;
  if (const YAML::Node x = m.get("center"); x.IsDefined())
    o.center = r.vec3(x, "animation: orbit: center");
  m.finish();
  return o;
}

// animation: {frames, rate, keys: [...] | orbit: {...}}; the rules across keys (animation.hpp,
// checkAnimation) when the section's own values read without error.
AnimationSpec parseAnimation(YamlReader& r, const YAML::Node& n) {
  AnimationSpec a;
  const std::size_t before = r.errorCount();
  MapReader m(r, n, "animation");
  if (!m.valid()) return a;
  if (const YAML::Node x = m.require("frames"); x.IsDefined())
    if (const auto v = r.numberIn(x, "animation: frames", ranges::kFrames))
      a.frames = static_cast<int>(*v);
  if (const YAML::Node x = m.get("rate"); x.IsDefined())
    if (const auto v = r.numberIn(x, "animation: rate", ranges::kPositive)) a.rate = *v;
  if (const YAML::Node x = m.get("keys"); x.IsDefined()) {
    if (!x.IsSequence() || x.size() == 0) r.error(x, "animation: keys must be a list of keyframes");
    for (std::size_t i = 0; x.IsSequence() && i < x.size(); ++i)
      if (const std::optional<CameraKey> k = parseKey(r, x[i], i)) a.keys.push_back(*k);
  }
  if (const YAML::Node x = m.get("orbit"); x.IsDefined()) a.orbit = parseOrbit(r, x);
  m.finish();
  if (r.errorCount() == before) checkAnimation(a, r.loc(n), r);
  return a;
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
  const YAML::Node animation = top.get("animation");
  top.finish();
  if (objects.IsDefined()) parseObjects(r, objects, b);
  if (scene.IsDefined()) {
    b.rootGiven = true;
    if (const auto text = r.string(scene, "scene"))
      b.spec.root = b.term(*text, termStart(r, scene), "scene");
  }
  if (camera.IsDefined()) b.spec.camera = parseCamera(r, camera);
  if (render.IsDefined()) b.spec.render = parseRender(r, render);
  if (animation.IsDefined()) b.spec.animation = parseAnimation(r, animation);
}

}  // namespace pbvo::detail
