// The parse phase's terminal objects: points, volumes, procedural fields, the keys they all
// take (bbox, transform, opacity) and their colour.
#include <cmath>
#include <utility>
#include <vector>

#include "scene/scene_parse.hpp"

namespace pbvo::detail {

namespace {

// A kernel or index given as "name:key=value,..." or as a map {name: ..., key: value}.
std::optional<std::string> specString(YamlReader& r, const YAML::Node& n, const std::string& what) {
  if (n.IsScalar()) return n.Scalar();
  MapReader m(r, n, what);
  if (!m.valid()) return std::nullopt;
  const YAML::Node name = m.require("name");
  if (!name.IsDefined()) return std::nullopt;
  const auto nm = r.string(name, what + ": name");
  if (!nm) return std::nullopt;
  std::string spec = *nm, sep = ":";
  for (auto it = n.begin(); it != n.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (key == "name") continue;
    m.get(key);
    if (!it->second.IsScalar()) {
      r.error(it->second, what + ": parameter '" + key + "' must be a scalar");
      return std::nullopt;
    }
    spec += sep + key + "=" + it->second.Scalar();
    sep = ",";
  }
  return spec;
}

// A key naming one of two choices: "KEY must be A or B, got 'X'" otherwise; `out` unchanged when
// the key is absent.
template <class E>
void choice(YamlReader& r, MapReader& m, const char* key, const std::string& what,
            const std::pair<const char*, E> (&choices)[2], E& out) {
  const YAML::Node n = m.get(key);
  if (!n.IsDefined()) return;
  const auto s = r.string(n, what + ": " + key);
  if (!s) return;
  for (const auto& [name, value] : choices)
    if (*s == name) {
      out = value;
      return;
    }
  r.error(n, what + ": " + key + " must be " + choices[0].first + " or " + choices[1].first +
                 ", got '" + *s + "'");
}

// `from: NAME` and an optional `map: [IN_LO, IN_HI, OUT_LO, OUT_HI]` of an open map.
AttributeSource propertyAttribute(YamlReader& r, MapReader& m, const std::string& what) {
  const YAML::Node from = m.require("from");
  const YAML::Node map = m.get("map");
  if (!from.IsDefined()) return {};
  const auto name = r.string(from, what + ": from");
  if (!name) return {};
  if (!map.IsDefined()) return AttributeSource::property(*name);
  if (!map.IsSequence() || map.size() != 4) {
    r.error(map, what + ": map must be [IN_LO, IN_HI, OUT_LO, OUT_HI]");
    return {};
  }
  double v[4];
  for (std::size_t i = 0; i < 4; ++i) {
    const auto x = r.number(map[i], what + ": map");
    if (!x) return {};
    v[i] = *x;
  }
  try {
    return AttributeSource::property(*name, LinearMap::make(v[0], v[1], v[2], v[3]));
  } catch (const Error& e) {
    r.error(map, what + ": " + e.message());
    return {};
  }
}

AttributeSource attribute(YamlReader& r, const YAML::Node& n, const std::string& what,
                          bool positive) {
  if (n.IsScalar()) {
    const auto v = positive ? r.numberIn(n, what, ranges::kPositive) : r.number(n, what);
    return v ? AttributeSource::constant(*v) : AttributeSource{};
  }
  MapReader m(r, n, what);
  if (!m.valid()) return {};
  AttributeSource a = propertyAttribute(r, m, what);
  m.finish();
  return a;
}

}  // namespace

std::optional<ColorTransferFunction> colorTransfer(YamlReader& r, const YAML::Node& n,
                                                   const std::string& what) {
  const auto rows = r.rows(n, what, 4);
  if (!rows) return std::nullopt;
  std::vector<std::pair<double, Rgbd>> pts;
  for (const auto& row : *rows)
    pts.push_back({row[0], Rgbd{row[1], row[2], row[3]}});
  try {
    return ColorTransferFunction(std::move(pts));
  } catch (const Error& e) {
    r.error(n, what + ": " + e.message());
    return std::nullopt;
  }
}

namespace {

ColorSpec parseColor(YamlReader& r, const YAML::Node& n, const std::string& what, bool points) {
  ColorSpec c;
  if (n.IsScalar() && n.Scalar() == "per-point") {
    if (!points) r.error(n, what + ": color 'per-point' applies to point objects only");
    c.kind = ColorSpec::Kind::PerPoint;
    return c;
  }
  if (n.IsSequence() && n.size() == 3 && n[0].IsScalar()) {
    if (const auto v = r.vec3(n, what + ": color")) {
      if (!(v->x >= 0 && v->x <= 1 && v->y >= 0 && v->y <= 1 && v->z >= 0 && v->z <= 1))
        r.error(n, what + ": color components must be in [0, 1]");
      c.constant = {v->x, v->y, v->z};
    }
    return c;
  }
  if (n.IsSequence() && n.size() > 0 && n[0].IsSequence()) {
    if ((c.transfer = colorTransfer(r, n, what + ": color"))) c.kind = ColorSpec::Kind::Transfer;
    return c;
  }
  if (n.IsMap()) {  // {from: NAME, map: [...], colormap: [[s, r, g, b], ...]}
    if (!points) r.error(n, what + ": color from a property applies to point objects only");
    MapReader m(r, n, what + ": color");
    if (!m.valid()) return c;
    AttributeSource from = propertyAttribute(r, m, what + ": color");
    std::optional<ColorTransferFunction> colormap;
    if (const YAML::Node cm = m.get("colormap"); cm.IsDefined())
      colormap = colorTransfer(r, cm, what + ": color: colormap");
    m.finish();
    if (from.kind() == AttributeSource::Kind::Property) {
      c.kind = ColorSpec::Kind::Property;
      c.property = ColorSource::fromProperty(std::move(from), std::move(colormap));
    }
    return c;
  }
  r.error(n, what + ": color must be [r, g, b], a transfer function [[s, r, g, b], ...]" +
                 std::string(points ? ", per-point or {from: PROPERTY, map, colormap}" : ""));
  return c;
}

}  // namespace

namespace {

// [[x0, y0, z0], [x1, y1, z1]] with x0 < x1, y0 < y1, z0 < z1 (`what` names it in errors).
std::optional<Box3d> box(YamlReader& r, const YAML::Node& n, const std::string& what) {
  const auto rows = r.rows(n, what, 3);
  if (!rows) return std::nullopt;
  if (rows->size() != 2) {
    r.error(n, what + " must be [[x0, y0, z0], [x1, y1, z1]]");
    return std::nullopt;
  }
  const Box3d b{{(*rows)[0][0], (*rows)[0][1], (*rows)[0][2]},
                {(*rows)[1][0], (*rows)[1][1], (*rows)[1][2]}};
  if (b.lo.x < b.hi.x && b.lo.y < b.hi.y && b.lo.z < b.hi.z) return b;
  r.error(n, what + " needs x0 < x1, y0 < y1 and z0 < z1");
  return std::nullopt;
}

// `periodic: true` (the file's box), `false`, or the box [[x0, y0, z0], [x1, y1, z1]].
void parsePeriodic(YamlReader& r, const YAML::Node& n, const std::string& what, PointsSpec& p) {
  if (n.IsSequence()) {
    p.periodicBox = box(r, n, what + ": periodic");
    p.periodic = p.periodicBox.has_value();
  } else if (const auto on = r.boolean(n, what + ": periodic")) {
    p.periodic = *on;
  }
}

// file: NAME, or a time series [NAME, ...] (frame k's file the k-th).
void parseFile(YamlReader& r, const YAML::Node& n, const std::string& what, std::string& file,
               std::vector<std::string>& files, FileLoc& loc) {
  if (!n.IsDefined()) return;
  loc = r.loc(n);
  if (!n.IsSequence()) {
    if (const auto f = r.string(n, what + ": file")) file = *f;
    return;
  }
  if (n.size() == 0) r.error(n, what + ": file: a time series needs at least one file");
  for (std::size_t i = 0; i < n.size(); ++i)
    if (const auto f = r.string(n[i], what + ": file[" + std::to_string(i) + "]"))
      files.push_back(*f);
}

}  // namespace

PointsSpec parsePoints(YamlReader& r, MapReader& m, const std::string& what) {
  PointsSpec p;
  parseFile(r, m.require("file"), what, p.file, p.files, p.fileLoc);
  if (const YAML::Node k = m.get("kernel"); k.IsDefined()) {
    if (const auto spec = specString(r, k, what + ": kernel")) {
      try {
        p.kernel = Kernel::parse(*spec);
      } catch (const Error& e) {
        r.error(k, what + ": " + e.message());
      }
    }
  }
  std::optional<double> eta;
  if (const YAML::Node e = m.get("eta"); e.IsDefined())
    eta = r.numberIn(e, what + ": eta", ranges::kUnit);
  const YAML::Node b = m.get("blend");
  const std::optional<std::string> name =
      b.IsDefined() ? r.string(b, what + ": blend") : std::optional<std::string>("eq2");
  if (name) {
    try {
      p.blend = Blend::parse(*name, eta, what + ": blend");
    } catch (const Error& e) {
      r.error(b.IsDefined() ? b : m.get("eta"), e.message());
    }
  }
  // Unset radius and value take the file's pscale/radius and value properties (point_io.hpp).
  if (const YAML::Node radius = m.get("radius"); radius.IsDefined())
    p.radius = attribute(r, radius, what + ": radius", true);
  if (const YAML::Node v = m.get("value"); v.IsDefined())
    p.value = attribute(r, v, what + ": value", false);
  if (const YAML::Node particles = m.get("particles"); particles.IsDefined())
    if (const auto s = r.string(particles, what + ": particles")) p.particles = *s;
  if (const YAML::Node periodic = m.get("periodic"); periodic.IsDefined())
    parsePeriodic(r, periodic, what, p);
  if (const YAML::Node support = m.get("support"); support.IsDefined()) {
    try {
      if (!support.IsScalar()) throw Error("support must be h, 2h, gamma or a number");
      supportScale(support.Scalar(), p.kernel);
      p.support = support.Scalar();
    } catch (const Error& e) {
      r.error(support, what + ": " + e.message());
    }
  }
  for (auto [key, source] : {std::pair{"mass", &p.mass}, std::pair{"density", &p.density}})
    if (const YAML::Node n = m.get(key); n.IsDefined()) {
      if (!p.blend.isSph())
        r.error(n, what + ": '" + key + "' applies to blend: sph and sph-normalised");
      else
        *source = attribute(r, n, what + ": " + key, false);
    }
  if (const YAML::Node raster = m.get("raster"); raster.IsDefined())
    if (const auto v = r.numberIn(raster, what + ": raster", ranges::kPositive)) p.raster = *v;
  if (const YAML::Node i = m.get("index"); i.IsDefined()) {
    p.indexLoc = r.loc(i);
    if (const auto spec = specString(r, i, what + ": index")) p.index = *spec;
  }
  choice(r, m, "field", what,
         {{"rbf", PointObject::Field::Rbf}, {"delaunay", PointObject::Field::Delaunay}}, p.field);
  const YAML::Node maxEdge = m.get("max_edge");
  if (maxEdge.IsDefined()) {
    if (p.field != PointObject::Field::Delaunay)
      r.error(maxEdge, what + ": 'max_edge' applies to field: delaunay");
    else if (const auto v = r.numberIn(maxEdge, what + ": max_edge", ranges::kPositive))
      p.maxEdge = *v;
  }
  if (p.field == PointObject::Field::Delaunay)
    for (const char* key : {"kernel", "eta", "blend", "index", "raster"})
      if (m.has(key))
        r.error(m.get(key), what + ": '" + key + "' does not apply to field: delaunay");
  return p;
}

VolumeSpec parseVolume(YamlReader& r, MapReader& m, const std::string& what,
                       std::uint64_t maxVoxels) {
  VolumeSpec v;
  v.load.maxVoxels = maxVoxels;
  parseFile(r, m.require("file"), what, v.file, v.files, v.fileLoc);
  if (const YAML::Node g = m.get("grid"); g.IsDefined())
    if (const auto s = r.string(g, what + ": grid")) v.load.grid = *s;
  if (const YAML::Node vs = m.get("voxel_size"); vs.IsDefined()) {
    if (vs.IsScalar()) {
      if (const auto s = r.numberIn(vs, what + ": voxel_size", ranges::kPositive))
        v.load.voxelSize = Vec3d{*s, *s, *s};
    } else if (const auto s3 = r.vec3(vs, what + ": voxel_size")) {
      if (s3->x > 0 && s3->y > 0 && s3->z > 0)
        v.load.voxelSize = *s3;
      else
        r.error(vs, what + ": voxel_size must be > 0");
    }
  }
  choice(r, m, "frame", what,
         {{"voxels", VolumeObject::Frame::Voxels}, {"file", VolumeObject::Frame::File}}, v.frame);
  if (v.frame == VolumeObject::Frame::File && v.load.voxelSize)
    r.error(m.get("voxel_size"),
            what + ": voxel_size does not apply with frame: file (the file places its voxels)");
  choice(r, m, "non_finite", what,
         {{"refuse", NonFinite::Refuse}, {"background", NonFinite::Background}}, v.load.nonFinite);
  if (const YAML::Node raw = m.get("raw"); raw.IsDefined()) {
    MapReader rm(r, raw, what + ": raw");
    if (rm.valid()) {
      RawLayout layout;
      const YAML::Node dims = rm.require("dims");
      if (dims.IsDefined()) {
        if (!dims.IsSequence() || dims.size() != 3)
          r.error(dims, what + ": raw: dims must be [Nx, Ny, Nz]");
        else
          for (std::size_t a = 0; a < 3; ++a)
            if (const auto d = r.integerIn(dims[a], what + ": raw: dims", 1, 1ll << 31))
              layout.dims[a] = *d;
      }
      if (const YAML::Node t = rm.require("type"); t.IsDefined())
        if (const auto s = r.string(t, what + ": raw: type")) {
          try {
            layout.type = parseVoxelType(*s);
          } catch (const Error& e) {
            r.error(t, what + ": raw: " + e.message());
          }
        }
      if (const YAML::Node e = rm.get("endian"); e.IsDefined())
        if (const auto s = r.string(e, what + ": raw: endian")) {
          if (*s == "big")
            layout.bigEndian = true;
          else if (*s != "little")
            r.error(e, what + ": raw: endian must be little or big, got '" + *s + "'");
        }
      if (const YAML::Node o = rm.get("offset"); o.IsDefined())
        if (const auto off = r.integerIn(o, what + ": raw: offset", 0, 1ll << 53))
          layout.offset = static_cast<std::uint64_t>(*off);
      rm.finish();
      v.load.raw = layout;
    }
  }
  return v;
}

ProceduralSpec parseProcedural(YamlReader& r, MapReader& m, const std::string& what) {
  ProceduralSpec p;
  const YAML::Node field = m.require("field");
  const YAML::Node value = m.get("value");
  const YAML::Node res = m.get("resolution"), seed = m.get("seed"), oct = m.get("octaves"),
                   lac = m.get("lacunarity"), gain = m.get("gain");
  if (!field.IsDefined()) return p;
  const auto name = r.string(field, what + ": field");
  if (!name) return p;
  auto unused = [&](const YAML::Node& n, const char* key) {
    if (n.IsDefined())
      r.error(n, what + ": '" + key + "' does not apply to the " + *name + " field");
  };
  if (*name != "constant") unused(value, "value");
  if (*name != "random")
    for (auto [n, key] : {std::pair{res, "resolution"},
                          {seed, "seed"},
                          {oct, "octaves"},
                          {lac, "lacunarity"},
                          {gain, "gain"}})
      unused(n, key);
  RandomFieldParams rp;
  if (res.IsDefined())
    if (const auto v = r.integerIn(res, what + ": resolution", 2, 512))
      rp.resolution = static_cast<int>(*v);
  if (seed.IsDefined())
    if (const auto v = r.integerIn(seed, what + ": seed", 0, 1ll << 53))
      rp.seed = static_cast<std::uint64_t>(*v);
  if (oct.IsDefined())
    if (const auto v = r.integerIn(oct, what + ": octaves", 1, 16))
      rp.octaves = static_cast<int>(*v);
  if (lac.IsDefined())
    if (const auto v = r.numberIn(lac, what + ": lacunarity", 0, 64, true)) rp.lacunarity = *v;
  if (gain.IsDefined())
    if (const auto v = r.numberIn(gain, what + ": gain", 0, 1, true)) rp.gain = *v;
  std::optional<double> constant;
  if (value.IsDefined()) {
    constant = r.number(value, what + ": value");
    if (!constant) return p;  // recorded; not also "needs 'value'"
  }
  try {
    p.field = ProceduralField::named(*name, rp, constant);
  } catch (const Error& e) {
    r.error(field, what + ": " + e.message());
  }
  return p;
}

void parseCommon(YamlReader& r, MapReader& m, CommonSpec& c, const std::string& what, bool points) {
  if (const YAML::Node b = m.get("bbox"); b.IsDefined()) c.bbox = box(r, b, what + ": bbox");
  c.transform = parseTransform(r, m.get("transform"), what);
  if (const YAML::Node o = m.get("opacity"); o.IsDefined())
    if (const auto rows = r.rows(o, what + ": opacity", 2)) {
      std::vector<std::pair<double, double>> pts;
      for (const auto& row : *rows)
        pts.emplace_back(row[0], row[1]);
      try {
        c.opacity.emplace(std::move(pts));
      } catch (const Error& e) {
        r.error(o, what + ": " + e.message());
      }
    }
  if (const YAML::Node col = m.get("color"); col.IsDefined())
    c.color = parseColor(r, col, what, points);
}

}  // namespace pbvo::detail
