// Scene::load: YAML -> validated object specs -> reachable data loaded once -> the node DAG.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>
#include <variant>

#include "pbvo/format.hpp"
#include "pbvo/point_io.hpp"
#include "scene/scene_impl.hpp"
#include "scene/term.hpp"
#include "scene/yaml_reader.hpp"

namespace pbvo {

namespace {

namespace fs = std::filesystem;
using detail::MapReader;
using detail::Term;
using detail::YamlReader;
using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// ---------------------------------------------------------------------------------------------
// Object specifications, as read from the file.

struct CommonSpec {
  std::optional<Box3d> bbox;
  std::optional<Affine3> transform;
  std::optional<TransferFunction> opacity;
  ColorSpec color;
};

struct PointsSpec {
  std::string file;
  FileLoc fileLoc;
  Kernel kernel;
  Blend blend;
  AttributeSource radius, value;
  std::string index = "auto";
  FileLoc indexLoc;
  std::optional<double> raster;  ///< pre-sample V on a grid of this edge (data units)
};

struct VolumeSpec {
  std::string file;
  FileLoc fileLoc;
  VolumeLoadOptions load;
};

struct ProceduralSpec {
  std::optional<ProceduralField> field;
};

struct CvgSpec {
  Term term;
};

struct ObjectSpec {
  std::string id, type;
  FileLoc loc;
  CommonSpec common;
  std::variant<std::monostate, PointsSpec, VolumeSpec, ProceduralSpec, CvgSpec> spec;
  std::string resolvedFile;
};

// Where a term's first character is: quoted scalars start one column after their mark.
FileLoc termStart(const YamlReader& r, const YAML::Node& n) {
  FileLoc l = r.loc(n);
  if (n.Tag() == "!" && l.column > 0) ++l.column;
  return l;
}

class SceneParser {
 public:
  SceneParser(YamlReader& r, const std::string& path, const SceneOptions& options)
      : r_(r), path_(path), options_(options) {}

  void parse(const YAML::Node& root) {
    MapReader top(r_, root, "the scene file");
    if (!top.valid()) return;
    parseDataPath(top.get("data_path"));
    const YAML::Node objects = top.require("objects");
    const YAML::Node scene = top.require("scene");
    const YAML::Node camera = top.get("camera");
    const YAML::Node render = top.get("render");
    top.finish();
    if (objects.IsDefined()) parseObjects(objects);
    if (scene.IsDefined()) {
      if (const auto text = r_.string(scene, "scene")) {
        try {
          sceneTerm_ = detail::parseTerm(*text, termStart(r_, scene), options_.maxNesting);
        } catch (const Error& e) {
          r_.error(e.where(), "scene: " + e.message());
        }
      }
    }
    if (camera.IsDefined()) parseCamera(camera);
    if (render.IsDefined()) parseRender(render);
    if (r_.failed()) return;
    checkReferences();
  }

  // ------------------------------------------------------------------ resolution and loading
  std::vector<std::string> searchFolders() const {
    std::vector<std::string> dirs{fs::path(path_).parent_path().string()};
    if (dirs[0].empty()) dirs[0] = ".";
    for (const std::string& d : dataPath_)
      dirs.push_back((fs::path(dirs[0]) / d).lexically_normal().string());
    for (const std::string& d : options_.dataPaths)
      dirs.push_back(d);
    if (const char* env = std::getenv("PBVO_DATA_PATH")) {
      std::stringstream ss(env);
      std::string d;
      while (std::getline(ss, d, ':'))
        if (!d.empty()) dirs.push_back(d);
    }
    return dirs;
  }

  void resolveFiles() {
    const std::vector<std::string> dirs = searchFolders();
    for (const std::string& id : reachableOrder_) {
      ObjectSpec& o = objects_.at(id);
      const std::string* file = nullptr;
      const FileLoc* loc = nullptr;
      if (auto* p = std::get_if<PointsSpec>(&o.spec)) file = &p->file, loc = &p->fileLoc;
      if (auto* v = std::get_if<VolumeSpec>(&o.spec)) file = &v->file, loc = &v->fileLoc;
      if (!file) continue;
      if (fs::path(*file).is_absolute()) {
        if (fs::exists(*file)) o.resolvedFile = *file;
      } else {
        for (const std::string& d : dirs) {
          const fs::path candidate = fs::path(d) / *file;
          std::error_code ec;
          if (fs::is_regular_file(candidate, ec)) {
            o.resolvedFile = candidate.lexically_normal().string();
            break;
          }
        }
      }
      if (o.resolvedFile.empty()) {
        std::string searched;
        for (const std::string& d :
             fs::path(*file).is_absolute() ? std::vector<std::string>{} : dirs)
          searched += (searched.empty() ? "" : ", ") + d;
        r_.error(*loc, "object '" + id + "': data file '" + *file + "' not found" +
                           (searched.empty() ? std::string() : " (searched: " + searched + ")"));
      }
    }
  }

  std::unique_ptr<Scene::Impl> build() {
    auto impl = std::make_unique<Scene::Impl>();
    impl->path = path_;
    impl->camera = camera_;
    impl->render = render_;
    SceneStats& st = impl->stats;
    st.reachable = reachableOrder_;
    for (const auto& [id, o] : objects_)
      if (!reachable_.count(id)) {
        st.unreachable.push_back(id);
        st.warnings.push_back(path_ + ": object '" + id +
                              "' is not reachable from 'scene' and was not loaded");
      }
    loadSources(*impl);
    r_.throwIfFailed();
    std::map<std::string, const SceneNode*> built;
    impl->root = buildTerm(*impl, sceneTerm_, built);
    // Instances and the smallest feature, over every path from the root.
    std::map<const SceneNode*, std::size_t> paths;
    std::function<std::size_t(const SceneNode*)> count = [&](const SceneNode* n) -> std::size_t {
      if (auto it = paths.find(n); it != paths.end()) return it->second;
      std::size_t c = n->kind == SceneNode::Kind::Terminal ? 1 : 0;
      for (const SceneNode* child : n->children)
        c += count(child);
      return paths[n] = c;
    };
    st.terminalInstances = impl->root ? count(impl->root) : 0;
    // The smallest feature in world units: a terminal's own, scaled by each transform above it.
    std::map<const SceneNode*, double> feature;
    std::function<double(const SceneNode*)> smallest = [&](const SceneNode* n) -> double {
      if (auto it = feature.find(n); it != feature.end()) return it->second;
      double f = INFINITY;
      if (n->kind == SceneNode::Kind::Terminal) {
        const Vec3d k = n->worldToData.scale();
        f = n->source->smallestFeature() / std::max({k.x, k.y, k.z});
      }
      for (const SceneNode* c : n->children)
        f = std::min(f, smallest(c));
      if (n->transformed) f *= smallestColumnNorm(n->toParent);
      return feature[n] = f;
    };
    impl->smallestFeature = impl->root ? smallest(impl->root) : INFINITY;
    return impl;
  }

 private:
  // ------------------------------------------------------------------ top-level sections
  void parseDataPath(const YAML::Node& n) {
    if (!n.IsDefined()) return;
    if (n.IsScalar()) {
      dataPath_.push_back(n.Scalar());
      return;
    }
    if (!n.IsSequence()) {
      r_.error(n, "data_path must be a folder or a list of folders");
      return;
    }
    for (const YAML::Node& d : n)
      if (const auto s = r_.string(d, "data_path entry")) dataPath_.push_back(*s);
  }

  void parseObjects(const YAML::Node& objects) {
    if (!objects.IsMap()) {
      r_.error(objects, "objects must be a map of id: object");
      return;
    }
    std::set<std::string> seen;
    for (auto it = objects.begin(); it != objects.end(); ++it) {
      const std::string id = it->first.Scalar();
      if (!detail::isObjectId(id)) {
        r_.error(
            it->first,
            "object id '" + id +
                "' must start with a letter or '_', contain only letters, digits, '_', '-', '.', "
                "and not be an operator name");
        continue;
      }
      if (!seen.insert(id).second) {
        r_.error(it->first, "object id '" + id + "' defined twice");
        continue;
      }
      ObjectSpec o;
      o.id = id;
      o.loc = r_.loc(it->first);
      parseObject(o, it->second);
      order_.push_back(id);
      objects_.emplace(id, std::move(o));
    }
  }

  void parseObject(ObjectSpec& o, const YAML::Node& node) {
    MapReader m(r_, node, "object '" + o.id + "'");
    if (!m.valid()) return;
    const YAML::Node typeNode = m.require("type");
    const auto type = typeNode.IsDefined() ? r_.string(typeNode, "type") : std::nullopt;
    if (!type) return;
    o.type = *type;
    const std::string what = "object '" + o.id + "'";
    if (o.type == "points") {
      o.spec = parsePoints(m, what);
      parseCommon(m, o.common, what, true);
    } else if (o.type == "volume") {
      o.spec = parseVolume(m, what);
      parseCommon(m, o.common, what, false);
    } else if (o.type == "procedural") {
      o.spec = parseProcedural(m, what);
      parseCommon(m, o.common, what, false);
    } else if (o.type == "cvg") {
      CvgSpec c;
      const YAML::Node t = m.require("term");
      if (t.IsDefined())
        if (const auto text = r_.string(t, what + ": term")) {
          try {
            c.term = detail::parseTerm(*text, termStart(r_, t), options_.maxNesting);
          } catch (const Error& e) {
            r_.error(e.where(), what + ": term: " + e.message());
          }
        }
      o.common.transform = parseTransform(m.get("transform"), what);
      o.spec = std::move(c);
    } else {
      r_.error(typeNode, what + ": unknown type '" + o.type +
                             "' (expected points, volume, procedural or cvg)");
      return;
    }
    m.finish();
  }

  // ------------------------------------------------------------------ terminal objects
  PointsSpec parsePoints(MapReader& m, const std::string& what) {
    PointsSpec p;
    const YAML::Node file = m.require("file");
    if (file.IsDefined())
      if (const auto f = r_.string(file, what + ": file")) p.file = *f, p.fileLoc = r_.loc(file);
    if (const YAML::Node k = m.get("kernel"); k.IsDefined()) {
      if (const auto spec = specString(k, what + ": kernel")) {
        try {
          p.kernel = Kernel::parse(*spec);
        } catch (const Error& e) {
          r_.error(k, what + ": " + e.message());
        }
      }
    }
    double eta = 1.0;
    if (const YAML::Node e = m.get("eta"); e.IsDefined())
      if (const auto v = r_.numberIn(e, what + ": eta", 0, 1)) eta = *v;
    p.blend = Blend::normalized(eta);
    if (const YAML::Node b = m.get("blend"); b.IsDefined())
      if (const auto s = r_.string(b, what + ": blend")) {
        if (*s == "sum")
          p.blend = Blend::sum();
        else if (*s != "eq2")
          r_.error(b, what + ": blend must be eq2 (Eq. 2) or sum (Eq. 1), got '" + *s + "'");
      }
    // Unset radius and value take the file's pscale/radius and value properties (point_io.hpp).
    if (const YAML::Node radius = m.get("radius"); radius.IsDefined())
      p.radius = attribute(radius, what + ": radius", true);
    if (const YAML::Node v = m.get("value"); v.IsDefined())
      p.value = attribute(v, what + ": value", false);
    if (const YAML::Node r = m.get("raster"); r.IsDefined())
      if (const auto v = r_.numberIn(r, what + ": raster", 0, INFINITY, true)) p.raster = *v;
    if (const YAML::Node i = m.get("index"); i.IsDefined()) {
      p.indexLoc = r_.loc(i);
      if (const auto spec = specString(i, what + ": index")) p.index = *spec;
    }
    return p;
  }

  // A kernel or index given as "name:key=value,..." or as a map {name: ..., key: value}.
  std::optional<std::string> specString(const YAML::Node& n, const std::string& what) {
    if (n.IsScalar()) return n.Scalar();
    MapReader m(r_, n, what);
    if (!m.valid()) return std::nullopt;
    const YAML::Node name = m.require("name");
    if (!name.IsDefined()) return std::nullopt;
    const auto nm = r_.string(name, what + ": name");
    if (!nm) return std::nullopt;
    std::string spec = *nm, sep = ":";
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (key == "name") continue;
      m.get(key);
      if (!it->second.IsScalar()) {
        r_.error(it->second, what + ": parameter '" + key + "' must be a scalar");
        return std::nullopt;
      }
      spec += sep + key + "=" + it->second.Scalar();
      sep = ",";
    }
    return spec;
  }

  AttributeSource attribute(const YAML::Node& n, const std::string& what, bool positive) {
    if (n.IsScalar()) {
      const auto v = positive ? r_.numberIn(n, what, 0, INFINITY, true) : r_.number(n, what);
      return v ? AttributeSource::constant(*v) : AttributeSource{};
    }
    MapReader m(r_, n, what);
    if (!m.valid()) return {};
    const YAML::Node from = m.require("from");
    const YAML::Node map = m.get("map");
    m.finish();
    if (!from.IsDefined()) return {};
    const auto name = r_.string(from, what + ": from");
    if (!name) return {};
    if (!map.IsDefined()) return AttributeSource::property(*name);
    if (!map.IsSequence() || map.size() != 4) {
      r_.error(map, what + ": map must be [IN_LO, IN_HI, OUT_LO, OUT_HI]");
      return {};
    }
    double v[4];
    for (std::size_t i = 0; i < 4; ++i) {
      const auto x = r_.number(map[i], what + ": map");
      if (!x) return {};
      v[i] = *x;
    }
    try {
      return AttributeSource::property(*name, LinearMap::make(v[0], v[1], v[2], v[3]));
    } catch (const Error& e) {
      r_.error(map, what + ": " + e.message());
      return {};
    }
  }

  VolumeSpec parseVolume(MapReader& m, const std::string& what) {
    VolumeSpec v;
    v.load.maxVoxels = options_.maxVoxels;
    const YAML::Node file = m.require("file");
    if (file.IsDefined())
      if (const auto f = r_.string(file, what + ": file")) v.file = *f, v.fileLoc = r_.loc(file);
    if (const YAML::Node g = m.get("grid"); g.IsDefined())
      if (const auto s = r_.string(g, what + ": grid")) v.load.grid = *s;
    if (const YAML::Node vs = m.get("voxel_size"); vs.IsDefined()) {
      if (vs.IsScalar()) {
        if (const auto s = r_.numberIn(vs, what + ": voxel_size", 0, INFINITY, true))
          v.load.voxelSize = Vec3d{*s, *s, *s};
      } else if (const auto s3 = r_.vec3(vs, what + ": voxel_size")) {
        if (s3->x > 0 && s3->y > 0 && s3->z > 0)
          v.load.voxelSize = *s3;
        else
          r_.error(vs, what + ": voxel_size must be > 0");
      }
    }
    if (const YAML::Node raw = m.get("raw"); raw.IsDefined()) {
      MapReader rm(r_, raw, what + ": raw");
      if (rm.valid()) {
        RawLayout layout;
        const YAML::Node dims = rm.require("dims");
        if (dims.IsDefined()) {
          if (!dims.IsSequence() || dims.size() != 3)
            r_.error(dims, what + ": raw: dims must be [Nx, Ny, Nz]");
          else
            for (std::size_t a = 0; a < 3; ++a)
              if (const auto d = r_.integerIn(dims[a], what + ": raw: dims", 1, 1ll << 31))
                layout.dims[a] = *d;
        }
        if (const YAML::Node t = rm.require("type"); t.IsDefined())
          if (const auto s = r_.string(t, what + ": raw: type")) {
            try {
              layout.type = parseVoxelType(*s);
            } catch (const Error& e) {
              r_.error(t, what + ": raw: " + e.message());
            }
          }
        if (const YAML::Node e = rm.get("endian"); e.IsDefined())
          if (const auto s = r_.string(e, what + ": raw: endian")) {
            if (*s == "big")
              layout.bigEndian = true;
            else if (*s != "little")
              r_.error(e, what + ": raw: endian must be little or big, got '" + *s + "'");
          }
        if (const YAML::Node o = rm.get("offset"); o.IsDefined())
          if (const auto off = r_.integerIn(o, what + ": raw: offset", 0, 1ll << 53))
            layout.offset = static_cast<std::uint64_t>(*off);
        rm.finish();
        v.load.raw = layout;
      }
    }
    return v;
  }

  ProceduralSpec parseProcedural(MapReader& m, const std::string& what) {
    ProceduralSpec p;
    const YAML::Node field = m.require("field");
    const YAML::Node value = m.get("value");
    const YAML::Node res = m.get("resolution"), seed = m.get("seed"), oct = m.get("octaves"),
                     lac = m.get("lacunarity"), gain = m.get("gain");
    if (!field.IsDefined()) return p;
    const auto name = r_.string(field, what + ": field");
    if (!name) return p;
    auto unused = [&](const YAML::Node& n, const char* key) {
      if (n.IsDefined())
        r_.error(n, what + ": '" + key + "' does not apply to the " + *name + " field");
    };
    if (*name != "constant") unused(value, "value");
    if (*name != "random")
      for (auto [n, key] : {std::pair{res, "resolution"},
                            {seed, "seed"},
                            {oct, "octaves"},
                            {lac, "lacunarity"},
                            {gain, "gain"}})
        unused(n, key);
    if (*name == "sphere")
      p.field = ProceduralField::sphere();
    else if (*name == "cylinder")
      p.field = ProceduralField::cylinder();
    else if (*name == "parabolic")
      p.field = ProceduralField::parabolic();
    else if (*name == "hyperbolic")
      p.field = ProceduralField::hyperbolic();
    else if (*name == "constant") {
      if (!value.IsDefined())
        r_.error(field, what + ": the constant field needs 'value'");
      else if (const auto v = r_.number(value, what + ": value"))
        p.field = ProceduralField::constant(*v);
    } else if (*name == "random") {
      RandomFieldParams rp;
      if (res.IsDefined())
        if (const auto v = r_.integerIn(res, what + ": resolution", 2, 512))
          rp.resolution = static_cast<int>(*v);
      if (seed.IsDefined())
        if (const auto v = r_.integerIn(seed, what + ": seed", 0, 1ll << 53))
          rp.seed = static_cast<std::uint64_t>(*v);
      if (oct.IsDefined())
        if (const auto v = r_.integerIn(oct, what + ": octaves", 1, 16))
          rp.octaves = static_cast<int>(*v);
      if (lac.IsDefined())
        if (const auto v = r_.numberIn(lac, what + ": lacunarity", 0, 64, true)) rp.lacunarity = *v;
      if (gain.IsDefined())
        if (const auto v = r_.numberIn(gain, what + ": gain", 0, 1, true)) rp.gain = *v;
      p.field = ProceduralField::random(rp);
    } else {
      r_.error(field,
               what + ": unknown field '" + *name +
                   "' (expected sphere, cylinder, parabolic, hyperbolic, random or constant)");
    }
    return p;
  }

  void parseCommon(MapReader& m, CommonSpec& c, const std::string& what, bool points) {
    if (const YAML::Node b = m.get("bbox"); b.IsDefined())
      if (const auto rows = r_.rows(b, what + ": bbox", 3)) {
        if (rows->size() != 2) {
          r_.error(b, what + ": bbox must be [[x0, y0, z0], [x1, y1, z1]]");
        } else {
          Box3d box{{(*rows)[0][0], (*rows)[0][1], (*rows)[0][2]},
                    {(*rows)[1][0], (*rows)[1][1], (*rows)[1][2]}};
          if (!(box.lo.x < box.hi.x && box.lo.y < box.hi.y && box.lo.z < box.hi.z))
            r_.error(b, what + ": bbox needs x0 < x1, y0 < y1 and z0 < z1");
          else
            c.bbox = box;
        }
      }
    c.transform = parseTransform(m.get("transform"), what);
    if (const YAML::Node o = m.get("opacity"); o.IsDefined())
      if (const auto rows = r_.rows(o, what + ": opacity", 2)) {
        std::vector<std::pair<double, double>> pts;
        for (const auto& row : *rows)
          pts.emplace_back(row[0], row[1]);
        try {
          c.opacity.emplace(std::move(pts));
        } catch (const Error& e) {
          r_.error(o, what + ": " + e.message());
        }
      }
    if (const YAML::Node col = m.get("color"); col.IsDefined())
      c.color = parseColor(col, what, points);
  }

  ColorSpec parseColor(const YAML::Node& n, const std::string& what, bool points) {
    ColorSpec c;
    if (n.IsScalar() && n.Scalar() == "per-point") {
      if (!points) r_.error(n, what + ": color 'per-point' applies to point objects only");
      c.kind = ColorSpec::Kind::PerPoint;
      return c;
    }
    if (n.IsSequence() && n.size() == 3 && n[0].IsScalar()) {
      if (const auto v = r_.vec3(n, what + ": color")) {
        if (!(v->x >= 0 && v->x <= 1 && v->y >= 0 && v->y <= 1 && v->z >= 0 && v->z <= 1))
          r_.error(n, what + ": color components must be in [0, 1]");
        c.constant = {v->x, v->y, v->z};
      }
      return c;
    }
    if (n.IsSequence() && n.size() > 0 && n[0].IsSequence()) {
      if (const auto rows = r_.rows(n, what + ": color", 4)) {
        std::vector<std::pair<double, Rgbd>> pts;
        for (const auto& row : *rows)
          pts.push_back({row[0], Rgbd{row[1], row[2], row[3]}});
        try {
          c.transfer.emplace(std::move(pts));
          c.kind = ColorSpec::Kind::Transfer;
        } catch (const Error& e) {
          r_.error(n, what + ": " + e.message());
        }
      }
      return c;
    }
    r_.error(n, what + ": color must be [r, g, b], a transfer function [[s, r, g, b], ...]" +
                    std::string(points ? " or per-point" : ""));
    return c;
  }

  std::optional<Affine3> parseTransform(const YAML::Node& n, const std::string& what) {
    if (!n.IsDefined()) return std::nullopt;
    const std::string w = what + ": transform";
    std::optional<Affine3> result;
    try {
      if (n.IsSequence()) {  // steps applied in the order listed
        Affine3 m;
        for (const YAML::Node& step : n) {
          const auto s = transformStep(step, w, true);
          if (!s) return std::nullopt;
          m = *s * m;
        }
        result = m;
      } else {
        result = transformStep(n, w, false);
      }
      if (result) result->inverse();  // refuses singular maps
    } catch (const Error& e) {
      r_.error(n, w + ": " + e.message());
      return std::nullopt;
    }
    return result;
  }

  // One map of translate/rotate/scale (applied scale, then rotate, then translate) or matrix.
  std::optional<Affine3> transformStep(const YAML::Node& n, const std::string& w, bool single) {
    MapReader m(r_, n, w);
    if (!m.valid()) return std::nullopt;
    const YAML::Node t = m.get("translate"), rot = m.get("rotate"), sc = m.get("scale"),
                     mat = m.get("matrix");
    m.finish();
    const int given = t.IsDefined() + rot.IsDefined() + sc.IsDefined() + mat.IsDefined();
    if (given == 0) {
      r_.error(n, w + ": expected translate, rotate, scale or matrix");
      return std::nullopt;
    }
    if (single && given != 1) {
      r_.error(n, w + ": each step of a transform list takes exactly one of translate, rotate, "
                      "scale, matrix");
      return std::nullopt;
    }
    if (mat.IsDefined()) {
      if (given != 1) {
        r_.error(mat, w + ": matrix excludes translate, rotate and scale");
        return std::nullopt;
      }
      const auto rows = r_.rows(mat, w + ": matrix", 4);
      if (!rows) return std::nullopt;
      if (rows->size() != 4) {
        r_.error(mat, w + ": matrix must have 4 rows of 4 numbers");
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
        const auto s = r_.number(sc, w + ": scale");
        if (!s) return std::nullopt;
        S = Affine3::scaling({*s, *s, *s});
      } else {
        const auto s = r_.vec3(sc, w + ": scale");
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
          const auto x = r_.number(rot[static_cast<std::size_t>(i)], w + ": rotate");
          if (!x) return std::nullopt;
          a[i] = *x;
        }
        axis = a;
        degrees = r_.number(rot[3], w + ": rotate degrees");
      } else {
        MapReader rm(r_, rot, w + ": rotate");
        if (!rm.valid()) return std::nullopt;
        const YAML::Node ax = rm.require("axis"), dg = rm.require("degrees");
        rm.finish();
        if (ax.IsDefined()) axis = r_.vec3(ax, w + ": rotate axis");
        if (dg.IsDefined()) degrees = r_.number(dg, w + ": rotate degrees");
      }
      if (!axis || !degrees) return std::nullopt;
      R = Affine3::rotation(*axis, *degrees);
    }
    if (t.IsDefined()) {
      const auto v = r_.vec3(t, w + ": translate");
      if (!v) return std::nullopt;
      T = Affine3::translation(*v);
    }
    return T * R * S;
  }

  // ------------------------------------------------------------------ camera and render
  void parseCamera(const YAML::Node& n) {
    MapReader m(r_, n, "camera");
    if (!m.valid()) return;
    CameraSpec& c = camera_;
    c.given = true;
    if (const YAML::Node t = m.get("type"); t.IsDefined())
      if (const auto s = r_.string(t, "camera: type")) {
        if (*s == "perspective")
          c.type = CameraSpec::Type::Perspective;
        else if (*s == "orthographic")
          c.type = CameraSpec::Type::Orthographic;
        else
          r_.error(t, "camera: type must be perspective or orthographic, got '" + *s + "'");
      }
    auto vec = [&](const char* key, Vec3d& out) {
      if (const YAML::Node v = m.get(key); v.IsDefined())
        if (const auto x = r_.vec3(v, std::string("camera: ") + key)) out = *x;
    };
    vec("eye", c.eye);
    vec("at", c.at);
    vec("up", c.up);
    if (const YAML::Node f = m.get("fov"); f.IsDefined())
      if (const auto v = r_.numberIn(f, "camera: fov", 0, 180, true, true)) c.fov = *v;
    if (const YAML::Node h = m.get("view_height"); h.IsDefined())
      if (const auto v = r_.numberIn(h, "camera: view_height", 0, INFINITY, true))
        c.viewHeight = *v;
    if (const YAML::Node w = m.get("width"); w.IsDefined())
      if (const auto v = r_.integerIn(w, "camera: width", 1, 32768)) c.width = static_cast<int>(*v);
    if (const YAML::Node h = m.get("height"); h.IsDefined())
      if (const auto v = r_.integerIn(h, "camera: height", 1, 32768))
        c.height = static_cast<int>(*v);
    if (const YAML::Node s = m.get("spp"); s.IsDefined())
      if (const auto v = r_.integerIn(s, "camera: spp", 1, 1024)) c.spp = static_cast<int>(*v);
    m.finish();
    if (length(c.at - c.eye) == 0) r_.error(n, "camera: eye and at must differ");
  }

  void parseRender(const YAML::Node& n) {
    MapReader m(r_, n, "render");
    if (!m.valid()) return;
    RenderSpec& s = render_;
    if (const YAML::Node x = m.get("mode"); x.IsDefined())
      if (const auto v = r_.string(x, "render: mode")) {
        if (const auto mode = parseRenderMode(*v))
          s.mode = *mode;
        else
          r_.error(x, "render: mode must be " + oneOf(renderModeNames()) + ", got '" + *v + "'");
      }
    if (const YAML::Node x = m.get("step"); x.IsDefined())
      if (const auto v = r_.numberIn(x, "render: step", 0, INFINITY, true)) s.step = *v;
    if (const YAML::Node x = m.get("reference_step"); x.IsDefined())
      if (const auto v = r_.numberIn(x, "render: reference_step", 0, INFINITY, true))
        s.referenceStep = *v;
    if (const YAML::Node x = m.get("early_termination"); x.IsDefined())
      if (const auto v = r_.numberIn(x, "render: early_termination", 0, 1, true))
        s.earlyTermination = *v;
    if (const YAML::Node x = m.get("background"); x.IsDefined())
      if (const auto v = r_.vec3(x, "render: background")) s.background = {v->x, v->y, v->z};
    if (const YAML::Node x = m.get("iso"); x.IsDefined())
      if (const auto v = r_.numberIn(x, "render: iso", 0, 1, true, false)) s.iso = *v;
    if (const YAML::Node x = m.get("shading"); x.IsDefined())
      if (const auto v = r_.boolean(x, "render: shading")) s.shading = *v;
    for (auto [key, out, hi] : {std::tuple{"ambient", &s.ambient, 1.0},
                                {"diffuse", &s.diffuse, 1.0},
                                {"specular", &s.specular, 1.0},
                                {"shininess", &s.shininess, 1e4}})
      if (const YAML::Node x = m.get(key); x.IsDefined())
        if (const auto v = r_.numberIn(x, std::string("render: ") + key, 0, hi)) *out = *v;
    if (const YAML::Node x = m.get("tile"); x.IsDefined())
      if (const auto v = r_.integerIn(x, "render: tile", 1, 4096))
        s.tileSize = static_cast<int>(*v);
    if (const YAML::Node x = m.get("refine_threshold"); x.IsDefined())
      if (const auto v = r_.numberIn(x, "render: refine_threshold", 0, 1, true, false))
        s.refineThreshold = *v;
    if (const YAML::Node x = m.get("refine_factor"); x.IsDefined())
      if (const auto v = r_.integerIn(x, "render: refine_factor", 2, kMaxRefineFactor))
        s.refineFactor = static_cast<int>(*v);
    m.finish();
  }

  // ------------------------------------------------------------------ references, cycles
  void checkReferences() {
    std::vector<const Term*> refs;
    detail::collectRefs(sceneTerm_, refs);
    for (const std::string& id : order_) {
      ObjectSpec& o = objects_.at(id);
      if (const auto* c = std::get_if<CvgSpec>(&o.spec)) detail::collectRefs(c->term, refs);
    }
    for (const Term* t : refs)
      if (!objects_.count(t->id))
        r_.error(t->loc, "unknown object id '" + t->id + "'" + suggestion(t->id));
    if (r_.failed()) return;
    // Cycles and nesting: a depth-first search with the path on a stack. `depth` counts the cvg
    // objects and operators above a term; the search stops at the nesting limit, so its own
    // recursion is bounded too. height[id] = the levels below a finished object.
    std::map<std::string, int> state;  // 1 = on the stack, 2 = done
    std::map<std::string, std::size_t> height;
    std::vector<std::string> stack;
    bool tooDeep = false;
    const auto refuseDepth = [&](const FileLoc& at) {
      if (!std::exchange(tooDeep, true))
        r_.error(at, "the scene graph is nested deeper than the limit of " +
                         std::to_string(options_.maxNesting) +
                         " levels (SceneOptions::maxNesting, cvg-render --max-nesting)");
    };
    std::function<std::size_t(const Term&, std::size_t)> termHeight;
    const auto visit = [&](const std::string& id, std::size_t depth) -> std::size_t {
      std::size_t h = 0;
      if (const auto* c = std::get_if<CvgSpec>(&objects_.at(id).spec)) {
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
          r_.error(t.loc, "cycle in the scene graph: " + cycle + t.id);
          return 0;
        }
        if (st == 2) {
          if (depth + height[t.id] > options_.maxNesting) refuseDepth(t.loc);
          return height[t.id];
        }
        if (depth >= options_.maxNesting &&
            std::holds_alternative<CvgSpec>(objects_.at(t.id).spec)) {
          refuseDepth(t.loc);
          return 0;
        }
        return visit(t.id, depth);
      }
      if (depth >= options_.maxNesting) {
        refuseDepth(t.loc);
        return 0;
      }
      std::size_t h = 0;
      for (const Term& o : t.operands)
        h = std::max(h, termHeight(o, depth + 1));
      return h + 1;
    };
    for (const std::string& id : order_)
      if (state[id] == 0) visit(id, 0);
    termHeight(sceneTerm_, 0);  // the root term's operators sit above everything it references
    if (r_.failed()) return;
    // Reachability from the root term, in first-reference order.
    std::function<void(const Term&)> mark = [&](const Term& t) {
      if (!t.isRef()) {
        for (const Term& o : t.operands)
          mark(o);
        return;
      }
      if (!reachable_.insert(t.id).second) return;
      reachableOrder_.push_back(t.id);
      if (const auto* c = std::get_if<CvgSpec>(&objects_.at(t.id).spec)) mark(c->term);
    };
    mark(sceneTerm_);
  }

  std::string suggestion(const std::string& id) const {
    const std::string best = detail::closest(id, order_);
    if (!best.empty()) return " (did you mean '" + best + "'?)";
    std::string known;
    for (const std::string& k : order_)
      known += (known.empty() ? "" : ", ") + k;
    return " (defined: " + (known.empty() ? std::string("none") : known) + ")";
  }

  // ------------------------------------------------------------------ loading
  void loadSources(Scene::Impl& impl) {
    SceneStats& st = impl.stats;
    std::map<std::string, std::shared_ptr<const PointSet>> pointSets;
    std::map<std::string, std::shared_ptr<const InfluenceIndex>> indexes;
    std::map<std::string, std::shared_ptr<const VolumeData>> volumes;
    std::map<std::string, std::size_t> fileStat, indexStat;
    const auto start = Clock::now();
    double indexSeconds = 0;
    for (const std::string& id : reachableOrder_) {
      ObjectSpec& o = objects_.at(id);
      try {
        std::unique_ptr<Source> source;
        if (auto* p = std::get_if<PointsSpec>(&o.spec)) {
          PointLoadOptions lo;
          lo.radius = p->radius;
          lo.value = p->value;
          lo.color.kind = o.common.color.kind == ColorSpec::Kind::PerPoint
                              ? ColorSource::Kind::Properties
                              : ColorSource::Kind::None;
          const std::string key = o.resolvedFile + "|" + lo.radius.describe() + "|" +
                                  lo.value.describe() +
                                  (lo.color.kind == ColorSource::Kind::Properties ? "|rgb" : "");
          auto& ps = pointSets[key];
          if (!ps) {
            const auto t = Clock::now();
            ps = std::make_shared<const PointSet>(loadPointSet(o.resolvedFile, lo));
            fileStat[key] = st.files.size();
            st.files.push_back(
                {o.resolvedFile, "points", {}, secondsSince(t), ps->memoryBytes(), ps->size()});
          }
          st.files[fileStat[key]].objects.push_back(id);
          std::string spec = p->index;
          if (spec == "auto") spec = autoIndexName(*ps);
          if ((spec.rfind("octree", 0) == 0 || spec.rfind("vdb-grid", 0) == 0) &&
              spec.find("memory=") == std::string::npos)
            spec += std::string(spec.find(':') == std::string::npos ? ":" : ",") +
                    "memory=" + std::to_string(options_.indexMemoryLimit);
          auto& index = indexes[key + "|" + spec];
          if (!index) {
            const auto t = Clock::now();
            try {
              index = makeIndex(ps, spec);
            } catch (const Error& e) {
              throw Error(p->indexLoc.file.empty() ? o.loc : p->indexLoc,
                          "object '" + id + "': " + e.message());
            }
            indexSeconds += secondsSince(t);
            indexStat[key + "|" + spec] = st.indexes.size();
            st.indexes.push_back({o.resolvedFile, {}, index->stats()});
          }
          st.indexes[indexStat[key + "|" + spec]].objects.push_back(id);
          if (p->raster) {
            const auto t = Clock::now();
            const PointField field(index, p->kernel, p->blend);
            const auto raster = rasterize(field, *p->raster, options_.maxVoxels);
            indexSeconds += secondsSince(t);
            source = makeRasterSource(raster, ps->domain().lo, *p->raster);
          } else {
            source = makePointSource(index, p->kernel, p->blend);
          }
        } else if (auto* v = std::get_if<VolumeSpec>(&o.spec)) {
          std::string key = o.resolvedFile + "|" + v->load.grid;
          if (v->load.raw) {
            const RawLayout& l = *v->load.raw;
            key += "|raw:" + std::to_string(l.dims[0]) + "x" + std::to_string(l.dims[1]) + "x" +
                   std::to_string(l.dims[2]) + ":" + std::to_string(static_cast<int>(l.type)) +
                   ":" + (l.bigEndian ? "be" : "le") + ":" + std::to_string(l.offset);
          }
          if (v->load.voxelSize) {
            const Vec3d& s = *v->load.voxelSize;
            key += "|vs:" + formatDouble(s.x) + "," + formatDouble(s.y) + "," + formatDouble(s.z);
          }
          auto& vol = volumes[key];
          if (!vol) {
            const auto t = Clock::now();
            vol = VolumeData::load(o.resolvedFile, v->load);
            fileStat[key] = st.files.size();
            st.files.push_back({o.resolvedFile,
                                "volume",
                                {},
                                secondsSince(t),
                                vol->memoryBytes(),
                                vol->activeVoxels()});
          }
          st.files[fileStat[key]].objects.push_back(id);
          for (int a = 0; a < 3; ++a)
            if (vol->dims()[a] < 2)
              throw Error(v->fileLoc,
                          "object '" + id + "': a volume needs at least 2 voxels per axis");
          source = makeVolumeSource(vol);
        } else if (auto* pr = std::get_if<ProceduralSpec>(&o.spec)) {
          source = makeProceduralSource(*pr->field);
        }
        if (source) {
          source->slot = impl.sources.size();
          sources_[id] = source.get();
          impl.sources.push_back(std::move(source));
        }
      } catch (const Error& e) {
        // Errors located in the scene file stand as they are; data-file errors get the location
        // of the object's `file:` key in front.
        if (e.where().file == path_) {
          r_.error(e.where(), e.message());
        } else {
          const FileLoc* fileKey = nullptr;
          if (const auto* p = std::get_if<PointsSpec>(&o.spec)) fileKey = &p->fileLoc;
          if (const auto* v = std::get_if<VolumeSpec>(&o.spec)) fileKey = &v->fileLoc;
          r_.error(fileKey ? *fileKey : o.loc, "object '" + id + "': " + e.what());
        }
      }
    }
    st.indexSeconds = indexSeconds;
    st.loadSeconds = secondsSince(start) - indexSeconds;
  }

  // ------------------------------------------------------------------ the node DAG
  SceneNode* newNode(Scene::Impl& impl, SceneNode::Kind kind, std::string name) {
    impl.nodes.push_back(std::make_unique<SceneNode>());
    SceneNode* n = impl.nodes.back().get();
    n->kind = kind;
    n->name = std::move(name);
    return n;
  }

  static void finishBoxes(SceneNode& n, const std::optional<Affine3>& transform) {
    if (transform && !transform->isIdentity()) {
      n.transformed = true;
      n.toParent = *transform;
      n.fromParent = transform->inverse();
      n.parentBox = n.toParent.applyToBox(n.localBox);
    } else {
      n.parentBox = n.localBox;
    }
  }

  const SceneNode* buildObject(Scene::Impl& impl, const std::string& id,
                               std::map<std::string, const SceneNode*>& built) {
    if (auto it = built.find(id); it != built.end()) return it->second;
    const ObjectSpec& o = objects_.at(id);
    SceneNode* n;
    if (const auto* c = std::get_if<CvgSpec>(&o.spec)) {
      n = newNode(impl, SceneNode::Kind::Group, id);
      const SceneNode* child = buildTerm(impl, c->term, built);
      n->children.push_back(child);
      n->localBox = child->parentBox;
    } else {
      n = newNode(impl, SceneNode::Kind::Terminal, id);
      n->source = sources_.at(id);
      n->localBox = o.common.bbox ? *o.common.bbox : n->source->defaultWorldBox();
      n->worldToData = BoxMap(n->localBox, n->source->dataBox());
      n->opacity = o.common.opacity;
      n->color = o.common.color;
    }
    finishBoxes(*n, o.common.transform);
    built[id] = n;
    return n;
  }

  // A length scale of an affine map: its smallest column norm (exact for scalings and rotations).
  static double smallestColumnNorm(const Affine3& t) {
    double s = INFINITY;
    for (int c = 0; c < 3; ++c)
      s = std::min(s, std::sqrt(sqr(t.linear(0, c)) + sqr(t.linear(1, c)) + sqr(t.linear(2, c))));
    return s;
  }

  const SceneNode* buildTerm(Scene::Impl& impl, const Term& t,
                             std::map<std::string, const SceneNode*>& built) {
    if (t.isRef()) return buildObject(impl, t.id, built);
    const CvgOperatorRule& rule = cvgOperatorRule(*t.op);
    SceneNode* n = newNode(impl, SceneNode::Kind::Operator, std::string(rule.name));
    n->rule = &rule;
    std::vector<Box3d> boxes;
    for (const Term& o : t.operands) {
      n->children.push_back(buildTerm(impl, o, built));
      boxes.push_back(n->children.back()->parentBox);
    }
    n->localBox = rule.box(boxes);
    n->parentBox = n->localBox;
    return n;
  }

 private:
  YamlReader& r_;
  std::string path_;
  const SceneOptions& options_;
  std::vector<std::string> dataPath_;
  std::map<std::string, ObjectSpec> objects_;
  std::vector<std::string> order_;
  Term sceneTerm_;
  CameraSpec camera_;
  RenderSpec render_;
  std::set<std::string> reachable_;
  std::vector<std::string> reachableOrder_;
  std::map<std::string, const Source*> sources_;
};

}  // namespace

std::unique_ptr<Scene> Scene::load(const std::string& path, const SceneOptions& options) {
  const auto start = Clock::now();
  if (options.maxNesting < 1 || options.maxNesting > kMaxNestingLimit)
    throw Error("SceneOptions::maxNesting must be in [1, " + std::to_string(kMaxNestingLimit) +
                "], got " + std::to_string(options.maxNesting));
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw Error(FileLoc{path}, fs::exists(path, ec) ? "not a regular file" : "no such file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::ParserException& e) {
    throw Error(FileLoc{path, e.mark.line + 1, e.mark.column + 1}, e.msg);
  } catch (const YAML::Exception& e) {
    throw Error(FileLoc{path}, e.what());
  }
  YamlReader r(path);
  SceneParser parser(r, path, options);
  parser.parse(root);
  r.throwIfFailed();
  parser.resolveFiles();
  r.throwIfFailed();
  const double parseSeconds = secondsSince(start);
  std::unique_ptr<Impl> impl = parser.build();
  impl->stats.parseSeconds = parseSeconds;
  return std::unique_ptr<Scene>(new Scene(std::move(impl)));
}

}  // namespace pbvo
