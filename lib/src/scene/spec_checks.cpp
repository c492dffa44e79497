// The rules of a scene's values (spec_checks.hpp), shared by the parse phase and SceneBuilder.
#include "scene/spec_checks.hpp"

#include <tuple>

#include "pbvo/core/format.hpp"

namespace pbvo::detail {

std::string rangeError(const std::string& what, const Range& range, double v) {
  const bool ok = (range.loOpen ? v > range.lo : v >= range.lo) &&
                  (range.hiOpen ? v < range.hi : v <= range.hi) &&
                  (!range.integer || v == std::floor(v));
  if (ok) return {};
  const std::string hi = std::isinf(range.hi) ? "inf" : formatDouble(range.hi);
  return what + " must be " + (range.integer ? "an integer in " : "in ") +
         (range.loOpen ? "(" : "[") + formatDouble(range.lo) + ", " + hi +
         (range.hiOpen ? ")" : "]") + ", got " + formatDouble(v);
}

namespace {

void check(Diagnostics& d, const FileLoc& at, const std::string& what, const Range& r, double v) {
  if (const std::string e = rangeError(what, r, v); !e.empty()) d.error(at, e);
}

bool finite(const Vec3d& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

}  // namespace

void checkCamera(const CameraSpec& c, const FileLoc& at, Diagnostics& d) {
  for (const auto& [key, v] : {std::pair{"eye", c.eye}, {"at", c.at}, {"up", c.up}})
    if (!finite(v)) d.error(at, std::string("camera: ") + key + " must be finite");
  check(d, at, "camera: fov", ranges::kFov, c.fov);
  check(d, at, "camera: view_height", ranges::kViewHeight, c.viewHeight);
  check(d, at, "camera: width", ranges::kImageSize, c.width);
  check(d, at, "camera: height", ranges::kImageSize, c.height);
  check(d, at, "camera: spp", ranges::kSpp, c.spp);
  if (length(c.at - c.eye) == 0) d.error(at, "camera: eye and at must differ");
}

void checkAnimation(const AnimationSpec& a, const FileLoc& at, Diagnostics& d) {
  check(d, at, "animation: frames", ranges::kFrames, a.frames);
  check(d, at, "animation: rate", ranges::kPositive, a.rate);
  if (!a.keys.empty() && a.orbit)
    d.error(at, "animation: give either keys or orbit (the camera of each frame), not both");
  for (std::size_t i = 0; i < a.keys.size(); ++i) {
    const CameraKey& k = a.keys[i];
    const std::string key = "animation: keys[" + std::to_string(i) + "]";
    if (!std::isfinite(k.time)) d.error(at, key + ": time must be finite");
    if (i > 0 && !(k.time > a.keys[i - 1].time))
      d.error(at, key + ": time must be after the previous key's (" +
                      formatDouble(a.keys[i - 1].time) + "), got " + formatDouble(k.time));
    if (!finite(k.eye) || !finite(k.at) || length(k.at - k.eye) == 0)
      d.error(at, key + ": eye and at must be finite and differ");
    if (k.up && (!finite(*k.up) || length(*k.up) == 0))
      d.error(at, key + ": up must be finite and not zero");
    if (k.fov) check(d, at, key + ": fov", ranges::kFov, *k.fov);
    if (k.viewHeight) check(d, at, key + ": view_height", ranges::kViewHeight, *k.viewHeight);
  }
  if (a.orbit) {
    if (!finite(a.orbit->axis) || length(a.orbit->axis) == 0)
      d.error(at, "animation: orbit: axis must be finite and not zero");
    if (!std::isfinite(a.orbit->degrees)) d.error(at, "animation: orbit: degrees must be finite");
    if (a.orbit->center && !finite(*a.orbit->center))
      d.error(at, "animation: orbit: center must be finite");
  }
}

void checkRender(const RenderSpec& s, const FileLoc& at, Diagnostics& d) {
  if (s.step) check(d, at, "render: step", ranges::kPositive, *s.step);
  if (s.referenceStep) check(d, at, "render: reference_step", ranges::kPositive, *s.referenceStep);
  check(d, at, "render: early_termination", ranges::kUnitOpenLo, s.earlyTermination);
  if (!(std::isfinite(s.background.r) && std::isfinite(s.background.g) &&
        std::isfinite(s.background.b)))
    d.error(at, "render: background must be finite");
  check(d, at, "render: iso", ranges::kUnitOpenLo, s.iso);
  for (const auto& [key, v, r] : {std::tuple{"ambient", s.ambient, ranges::kUnit},
                                  {"diffuse", s.diffuse, ranges::kUnit},
                                  {"specular", s.specular, ranges::kUnit},
                                  {"shininess", s.shininess, ranges::kShininess}})
    check(d, at, std::string("render: ") + key, r, v);
  check(d, at, "render: tile", ranges::kTile, s.tileSize);
  if (s.refineThreshold)
    check(d, at, "render: refine_threshold", ranges::kUnitOpenLo, *s.refineThreshold);
  check(d, at, "render: refine_factor", ranges::kRefineFactor, s.refineFactor);
}

void checkCommon(const ObjectCommon& c, const std::string& what, bool points, const FileLoc& at,
                 Diagnostics& d) {
  if (c.bbox) {
    const Box3d& b = *c.bbox;
    if (!(finite(b.lo) && finite(b.hi) && b.lo.x < b.hi.x && b.lo.y < b.hi.y && b.lo.z < b.hi.z))
      d.error(at, what + ": bbox needs x0 < x1, y0 < y1 and z0 < z1");
  }
  const ColorSpec& col = c.color;
  switch (col.kind) {
    case ColorSpec::Kind::Constant: {
      const Rgbd& k = col.constant;
      if (!(k.r >= 0 && k.r <= 1 && k.g >= 0 && k.g <= 1 && k.b >= 0 && k.b <= 1))
        d.error(at, what + ": color components must be in [0, 1]");
      break;
    }
    case ColorSpec::Kind::Transfer:
      if (!col.transfer) d.error(at, what + ": color: a transfer colour needs its function");
      break;
    case ColorSpec::Kind::PerPoint:
      if (!points) d.error(at, what + ": color 'per-point' applies to point objects only");
      break;
    case ColorSpec::Kind::Property:
      if (!points) d.error(at, what + ": color from a property applies to point objects only");
      if (col.property.kind != ColorSource::Kind::Mapped)
        d.error(at, what + ": color: a property colour needs ColorSource::fromProperty");
      break;
  }
}

void checkPoints(const PointObject& p, const ObjectCommon& c, const std::string& what,
                 const FileLoc& at, Diagnostics& d) {
  if (!p.file.empty() + !p.files.empty() + !!p.points + !!p.properties != 1) {
    d.error(at, what + ": give either a point file or points in memory");
    return;
  }
  if (p.points) {
    if (p.radius.kind() != AttributeSource::Kind::Unset ||
        p.value.kind() != AttributeSource::Kind::Unset)
      d.error(at,
              what + ": radius and value apply to point files (points in memory carry their own)");
    if (c.color.kind == ColorSpec::Kind::PerPoint && !p.points->hasColors())
      d.error(at, what + ": color 'per-point' needs points with colours");
    if (c.color.kind == ColorSpec::Kind::Property)
      d.error(at, what +
                      ": color from a property applies to point files (points in memory "
                      "carry their own colours: per-point)");
  }
  if (p.radius.kind() == AttributeSource::Kind::Constant)
    check(d, at, what + ": radius", ranges::kPositive, p.radius.constantValue());
  if (p.raster) check(d, at, what + ": raster", ranges::kPositive, *p.raster);
  if (p.maxEdge) {
    if (p.field != PointObject::Field::Delaunay)
      d.error(at, what + ": 'max_edge' applies to field: delaunay");
    check(d, at, what + ": max_edge", ranges::kPositive, *p.maxEdge);
  }
  if (p.field == PointObject::Field::Delaunay && p.raster)
    d.error(at, what + ": 'raster' does not apply to field: delaunay");
  try {
    supportScale(p.support, p.kernel);
  } catch (const Error& e) {
    d.error(at, what + ": " + e.message());
  }
  if (!p.blend.isSph() && (p.mass.kind() != AttributeSource::Kind::Unset ||
                           p.density.kind() != AttributeSource::Kind::Unset))
    d.error(at, what + ": mass and density apply to blend: sph and sph-normalised");

  if (p.index.empty()) d.error(at, what + ": index must not be empty (auto or a structure)");
}

void checkVolume(const VolumeObject& v, const std::string& what, const FileLoc& at,
                 Diagnostics& d) {
  if (!v.file.empty() + !v.files.empty() + !!v.data != 1) {
    d.error(at, what + ": give either a volume file or a volume in memory");
    return;
  }
  if (v.load.voxelSize) {
    const Vec3d& s = *v.load.voxelSize;
    if (!(finite(s) && s.x > 0 && s.y > 0 && s.z > 0))
      d.error(at, what + ": voxel_size must be > 0");
    if (v.frame == VolumeObject::Frame::File)
      d.error(at, what + ": voxel_size does not apply with frame: file (the file places its voxels)");
  }
}

}  // namespace pbvo::detail
