// The parse phase's transforms: a map of scale, rotate and translate, a list of single steps, or
// a 4x4 matrix; singular maps are refused.
#include "scene/scene_parse.hpp"

namespace pbvo::detail {

namespace {

// One map of translate/rotate/scale (applied scale, then rotate, then translate) or matrix.
std::optional<Affine3> transformStep(YamlReader& r, const YAML::Node& n, const std::string& w,
                                     bool single) {
  MapReader m(r, n, w);
  if (!m.valid()) return std::nullopt;
  const YAML::Node t = m.get("translate"), rot = m.get("rotate"), sc = m.get("scale"),
                   mat = m.get("matrix");
  m.finish();
  const int given = t.IsDefined() + rot.IsDefined() + sc.IsDefined() + mat.IsDefined();
  if (given == 0) {
    r.error(n, w + ": expected translate, rotate, scale or matrix");
    return std::nullopt;
  }
  if (single && given != 1) {
    r.error(n, w + ": each step of a transform list takes exactly one of translate, rotate, "
                   "scale, matrix");
    return std::nullopt;
  }
  if (mat.IsDefined()) {
    if (given != 1) {
      r.error(mat, w + ": matrix excludes translate, rotate and scale");
      return std::nullopt;
    }
    const auto rows = r.rows(mat, w + ": matrix", 4);
    if (!rows) return std::nullopt;
    if (rows->size() != 4) {
      r.error(mat, w + ": matrix must have 4 rows of 4 numbers");
      return std::nullopt;
    }
    double a[4][4];
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        a[i][j] = (*rows)[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
    return Affine3::fromMatrix(a);
  }
  Affine3 S, R, T;
  if (sc.IsDefined()) {
    if (sc.IsScalar()) {
      const auto s = r.number(sc, w + ": scale");
      if (!s) return std::nullopt;
      S = Affine3::scaling({*s, *s, *s});
    } else {
      const auto s = r.vec3(sc, w + ": scale");
      if (!s) return std::nullopt;
      S = Affine3::scaling(*s);
    }
  }
  if (rot.IsDefined()) {
    std::optional<Vec3d> axis;
    std::optional<double> degrees;
    if (rot.IsSequence() && rot.size() == 4) {
      Vec3d a;
      for (int i = 0; i < 3; ++i) {
        const auto x = r.number(rot[static_cast<std::size_t>(i)], w + ": rotate");
        if (!x) return std::nullopt;
        a[i] = *x;
      }
      axis = a;
      degrees = r.number(rot[3], w + ": rotate degrees");
    } else {
      MapReader rm(r, rot, w + ": rotate");
      if (!rm.valid()) return std::nullopt;
      const YAML::Node ax = rm.require("axis"), dg = rm.require("degrees");
      rm.finish();
      if (ax.IsDefined()) axis = r.vec3(ax, w + ": rotate axis");
      if (dg.IsDefined()) degrees = r.number(dg, w + ": rotate degrees");
    }
    if (!axis || !degrees) return std::nullopt;
    R = Affine3::rotation(*axis, *degrees);
  }
  if (t.IsDefined()) {
    const auto v = r.vec3(t, w + ": translate");
    if (!v) return std::nullopt;
    T = Affine3::translation(*v);
  }
  return T * R * S;
}

}  // namespace

std::optional<Affine3> parseTransform(YamlReader& r, const YAML::Node& n, const std::string& what) {
  if (!n.IsDefined()) return std::nullopt;
  const std::string w = what + ": transform";
  std::optional<Affine3> result;
  try {
    if (n.IsSequence()) {  // steps applied in the order listed
      Affine3 m;
      for (const YAML::Node& step : n) {
        const auto s = transformStep(r, step, w, true);
        if (!s) return std::nullopt;
        m = *s * m;
      }
      result = m;
    } else {
      result = transformStep(r, n, w, false);
    }
    if (result) result->inverse();  // refuses singular maps
  } catch (const Error& e) {
    r.error(n, w + ": " + e.message());
    return std::nullopt;
  }
  return result;
}

}  // namespace pbvo::detail
