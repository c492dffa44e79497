// Loading: the reachable terminal objects' data, each distinct file once and each distinct
// (point set, index) once, found again through typed cache keys.
#include <algorithm>
#include <array>
#include <functional>
#include <map>
#include <memory>
#include <tuple>

#include "index/index_spec.hpp"
#include "index/occupancy.hpp"
#include "pbvo/core/format.hpp"
#include "pbvo/field/delaunay.hpp"
#include "pbvo/points/point_io.hpp"
#include "scene/load_phases.hpp"

namespace pbvo::detail {

namespace {

// The fields of an AttributeSource that decide what it reads (the others keep their defaults).
auto attributeFields(const AttributeSource& a) {
  const LinearMap& m = a.map();
  return std::tuple(a.kind(), a.constantValue(), a.propertyName(), a.hasMap(), m.inLo, m.inHi,
                    m.outLo, m.outHi);
}

// What loadPointSet makes of a file, or a PointSet in memory: objects with equal keys share one
// PointSet.
struct PointSetKey {
  std::string file;
  const PointSet* memory;
  const PointProperties* properties;
  AttributeSource radius, value;
  ColorSource color;
  bool radiusFromSpacing;  // a Delaunay object's: its file may lack radii that others need
  std::string particleType;
  double supportScale;
  bool supportFromFile;
  bool particleWeights;
  AttributeSource mass, density;
  std::optional<Box3d> period;  // the periodic box asked for (an empty box: the file's)

  static auto periodFields(const std::optional<Box3d>& b) {
    return b ? std::tuple(true, b->lo.x, b->lo.y, b->lo.z, b->hi.x, b->hi.y, b->hi.z)
             : std::tuple(false, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
  }
  // The colour source's fields that make different colours (a mapped property, its colour map).
  static auto colorFields(const ColorSource& c) {
    std::vector<std::array<double, 4>> colormap;
    if (c.colormap)
      for (const auto& [v, rgb] : c.colormap->points())
        colormap.push_back({v, rgb.r, rgb.g, rgb.b});
    return std::make_tuple(c.kind, attributeFields(c.mapped), colormap);
  }
  bool operator<(const PointSetKey& o) const {
    return std::make_tuple(std::cref(file), memory, properties, attributeFields(radius),
                           attributeFields(value), colorFields(color), radiusFromSpacing,
                           std::cref(particleType), supportScale, supportFromFile, particleWeights,
                           attributeFields(mass), attributeFields(density), periodFields(period)) <
           std::make_tuple(std::cref(o.file), o.memory, o.properties, attributeFields(o.radius),
                           attributeFields(o.value), colorFields(o.color), o.radiusFromSpacing,
                           std::cref(o.particleType), o.supportScale, o.supportFromFile, o.particleWeights,
                           attributeFields(o.mass), attributeFields(o.density),
                           periodFields(o.period));
  }
};

// How the scene's stats name data given in memory.
std::string memoryName(const std::string& source) {
  return source.empty() ? std::string("(in memory)") : source;
}

// Objects with equal keys share one index: the same point set and the same index spec.
struct IndexKey {
  PointSetKey points;
  std::string spec;  ///< "name:key=value,...", after `auto` and the memory limit are filled in

  bool operator<(const IndexKey& o) const {
    return std::tie(points, spec) < std::tie(o.points, o.spec);
  }
};

// The fields of a raw layout and of a voxel size override, unset ones all alike.
auto rawLayoutFields(const std::optional<RawLayout>& r) {
  return r ? std::tuple(true, r->dims, r->type, r->bigEndian, r->offset)
           : std::tuple(false, std::array<std::int64_t, 3>{}, VoxelType{}, false, std::uint64_t{0});
}
auto voxelSizeFields(const std::optional<Vec3d>& s) {
  return s ? std::tuple(true, s->x, s->y, s->z) : std::tuple(false, 0.0, 0.0, 0.0);
}

// What VolumeData::load makes of a file (maxVoxels is one limit for the whole scene), or a
// volume in memory.
struct VolumeKey {
  std::string file;
  const VolumeData* memory;
  VolumeLoadOptions load;

  bool operator<(const VolumeKey& o) const {
    return std::make_tuple(std::cref(file), memory, std::cref(load.grid), rawLayoutFields(load.raw),
                           voxelSizeFields(load.voxelSize), load.nonFinite) <
           std::make_tuple(std::cref(o.file), o.memory, std::cref(o.load.grid),
                           rawLayoutFields(o.load.raw), voxelSizeFields(o.load.voxelSize),
                           o.load.nonFinite);
  }
};

// A loaded item and its entry in SceneStats (files or indexes), to which each user is added.
template <class T>
struct Cached {
  std::shared_ptr<const T> item;
  std::size_t stat = 0;
};

// The queries a render makes of a point set, for `auto`: rays x the lattice samples a ray spends
// in occupied cells. A convex box's mean projected area is a quarter of its surface (Cauchy), so
// a ray crossing the domain meets V_occupied / (S / 4) of occupied length on average; every ray
// is taken to cross it (an upper bound). Early termination and empty cells inside occupied runs
// are not modelled: on the 10^7-point dragon scene it is 1.44 times the samples evaluated, at 256²
// and at 512² alike.
double expectedRenderQueries(const OccupancyGrid& grid, double rays, double step) {
  const Vec3d e = grid.box().extent();
  const double meanProjectedArea = 0.5 * (e.x * e.y + e.y * e.z + e.z * e.x);
  if (!(meanProjectedArea > 0 && step > 0)) return rays;
  return rays * grid.occupiedVolume() / meanProjectedArea / step;
}

class SourceLoader {
 public:
  SourceLoader(const SceneOptions& options, const SceneSpec& spec, SceneStats& stats)
      : options_(options), spec_(spec), st_(stats) {}

  // A point object: its point set, then a Delaunay field, or its index and either the field
  // over it or a raster of that field.
  std::unique_ptr<Source> points(const ObjectSpec& o, const PointsSpec& p) {
    const PointLoadOptions lo = pointLoadOptions(o, p);
    const PointSetKey key{o.resolvedFile, p.points.get(), p.properties.get(), lo.radius, lo.value,
                          lo.color, lo.radiusFromSpacing, lo.particleType, lo.supportScale, lo.supportFromFile,
                          lo.particleWeights, lo.mass, lo.density,
                          lo.periodic ? lo.periodicBox.value_or(Box3d{}) : std::optional<Box3d>{}};
    const Cached<PointSet>& ps = pointSet(o, p, key, lo);
    if (p.field == PointObject::Field::Delaunay) return delaunay(o, p, key, ps);
    auto& occupancy = occupancy_[key];
    if (!occupancy && !p.raster)
      occupancy =
          std::make_shared<const OccupancyGrid>(*ps.item, OccupancyGrid::resolutionFor(*ps.item));
    const Cached<InfluenceIndex>& index = this->index(o, p, key, ps, occupancy.get());
    if (p.raster) return raster(p, *ps.item, index.item);
    auto& rayGrid = rayGrids_[key];
    if (!rayGrid) rayGrid = std::make_shared<const detail::LazyRayGrid>(ps.item);
    return makePointSource(index.item, p.kernel, p.blend, occupancy, rayGrid);
  }

  // How loadPointSet reads a point object's file: its radius, value and colour sources.
  static PointLoadOptions pointLoadOptions(const ObjectSpec& o, const PointsSpec& p) {
    PointLoadOptions lo;
    lo.radius = p.radius;
    lo.value = p.value;
    lo.radiusFromSpacing = p.field == PointObject::Field::Delaunay;
    lo.particleType = p.particles;
    setSupport(lo, p.support, p.kernel);
    lo.particleWeights = p.blend.isSph() && p.field == PointObject::Field::Rbf;
    lo.mass = p.mass;
    lo.density = p.density;
    lo.periodic = p.periodic;
    lo.periodicBox = p.periodicBox;
    if (o.common.color.kind == ColorSpec::Kind::Property)
      lo.color = o.common.color.property;
    else
      lo.color.kind = o.common.color.kind == ColorSpec::Kind::PerPoint
                          ? ColorSource::Kind::Properties
                          : ColorSource::Kind::None;
    return lo;
  }

  // The point set of a point object, read once per key (or given in memory).
  const Cached<PointSet>& pointSet(const ObjectSpec& o, const PointsSpec& p, const PointSetKey& key,
                                   const PointLoadOptions& lo) {
    auto& ps = pointSets_[key];
    if (!ps.item) {
      const auto t = Clock::now();
      ps.item = p.points    ? p.points
                : p.properties ? std::make_shared<const PointSet>(loadPointProperties(*p.properties, lo))
                : options_.pointLoader
                    ? options_.pointLoader(o.resolvedFile, lo)
                    : std::make_shared<const PointSet>(loadPointSet(o.resolvedFile, lo));
      ps.stat = st_.files.size();
      st_.files.push_back({p.points    ? memoryName(p.points->source())
                           : p.properties ? memoryName(p.properties->source)
                                       : o.resolvedFile,
                           "points",
                           {},
                           secondsSince(t),
                           ps.item->memoryBytes(),
                           ps.item->size(),
                           0,
                           ps.item->metadata()});
    }
    st_.files[ps.stat].objects.push_back(o.id);
    return ps;
  }

  // The queries `auto` expects of a point object: the job's count if it gives one; else a
  // raster samples the field once per grid vertex, a render along its rays.
  double autoQueries(const PointsSpec& p, const PointSet& points,
                     const OccupancyGrid* occupancy) const {
    const CameraSpec& c = spec_.camera;
    const RenderJob& job = options_.job;
    const double rays = static_cast<double>(job.width.value_or(c.width)) *
                        job.height.value_or(c.height) * job.spp.value_or(c.spp);
    const double step = job.step.value_or(spec_.render.step.value_or(0.5 * points.minRadius()));
    const Vec3d e = points.domain().extent();
    return job.queries ? *job.queries
           : p.raster  ? e.x * e.y * e.z / (*p.raster * *p.raster * *p.raster)
           : occupancy ? expectedRenderQueries(*occupancy, rays, step)
                       : rays;
  }

  // The index spec of a point object: its own, or for `auto` the structure the rule picks for
  // `queries`; a structure with a memory cap (a `memory` parameter in the registry) gets the
  // scene's limit unless the spec sets its own.
  Spec indexSpec(const PointsSpec& p, const PointSet& points, double queries) const {
    Spec spec(p.index == "auto" ? std::string(autoIndexName(points, queries)) : p.index, "index");
    setDeclaredDefault(spec, "memory", std::to_string(options_.indexMemoryLimit));
    return spec;
  }

  // The index of a point object, built once per (point set, spec in effect); its errors are
  // reported at the object's `index:` (or at the object).
  const Cached<InfluenceIndex>& index(const ObjectSpec& o, const PointsSpec& p,
                                      const PointSetKey& key, const Cached<PointSet>& ps,
                                      const OccupancyGrid* occupancy) {
    const double queries = p.index == "auto" ? autoQueries(p, *ps.item, occupancy) : 0;
    try {
      Spec spec = indexSpec(p, *ps.item, queries);
      auto& index = indexes_[IndexKey{key, spec.text()}];
      if (!index.item) {
        const auto t = Clock::now();
        index.item = makeIndex(ps.item, std::move(spec));
        indexSeconds_ += secondsSince(t);
        index.stat = st_.indexes.size();
        st_.indexes.push_back({st_.files[ps.stat].path, {}, index.item->stats(), queries});
      }
      st_.indexes[index.stat].objects.push_back(o.id);
      return index;
    } catch (const Error& e) {
      throw Error(p.indexLoc.file.empty() ? o.loc : p.indexLoc,
                  "object '" + o.id + "': " + e.message());
    }
  }

  // The field over a point object's index sampled at the vertices of its `raster:` grid (timed
  // with the indexes).
  std::unique_ptr<Source> raster(const PointsSpec& p, const PointSet& points,
                                 const std::shared_ptr<const InfluenceIndex>& index) {
    const auto t = Clock::now();
    const PointField field(index, p.kernel, p.blend);
    const auto raster = rasterize(field, *p.raster, options_.maxVoxels);
    indexSeconds_ += secondsSince(t);
    return makeRasterSource(raster, points.domain().lo, *p.raster);
  }

  std::unique_ptr<Source> volume(const ObjectSpec& o, const VolumeSpec& v) {
    auto& vol = volumes_[VolumeKey{o.resolvedFile, v.data.get(), v.load}];
    if (!vol.item) {
      const auto t = Clock::now();
      VolumeLoadOptions load = v.load;
      if (options_.volumeClip) load.clip = options_.volumeClip(o.resolvedFile);
      vol.item = v.data ? v.data : VolumeData::load(o.resolvedFile, load);
      vol.stat = st_.files.size();
      st_.files.push_back({v.data ? memoryName(v.data->source()) : o.resolvedFile,
                           "volume",
                           {},
                           secondsSince(t),
                           vol.item->memoryBytes(),
                           vol.item->activeVoxels(),
                           vol.item->nonFiniteVoxels(),
                           {}});
    }
    st_.files[vol.stat].objects.push_back(o.id);
    for (int a = 0; a < 3; ++a)
      if (vol.item->dims()[a] < 2)
        throw Error(v.fileLoc.file.empty() ? o.loc : v.fileLoc,
                    "object '" + o.id + "': a volume needs at least 2 voxels per axis");
    if (v.frame == VolumeObject::Frame::Voxels) return makeVolumeSource(vol.item, std::nullopt);
    try {
      return makeVolumeSource(vol.item, vol.item->fileFrame());
    } catch (const Error& e) {
      throw Error(v.fileLoc.file.empty() ? o.loc : v.fileLoc,
                  "object '" + o.id + "': frame: file: " + e.what());
    }
  }

  // A Delaunay field, one per (point set, max_edge), listed with the indexes.
  std::unique_ptr<Source> delaunay(const ObjectSpec& o, const PointsSpec& p, const PointSetKey& key,
                                   const Cached<PointSet>& ps) {
    auto& field = delaunays_[{key, p.maxEdge.value_or(0)}];
    if (!field.item) {
      DelaunayOptions d;
      d.maxEdge = p.maxEdge;
      d.memoryLimit = options_.indexMemoryLimit;
      try {
        field.item = std::make_shared<const DelaunayField>(ps.item, d);
      } catch (const Error& e) {
        throw Error(o.loc, "object '" + o.id + "': " + e.message());
      }
      const DelaunayStats& s = field.item->stats();
      indexSeconds_ += s.buildSeconds;
      IndexStats is;
      is.name = "delaunay";
      is.parameters = "delaunay:max_edge=" + (p.maxEdge ? formatDouble(*p.maxEdge) : "auto");
      is.buildSeconds = s.buildSeconds;
      is.bytes = s.bytes;
      is.nodes = s.tetrahedra;
      is.terminalNodes = s.supportTetrahedra;
      field.stat = st_.indexes.size();
      st_.indexes.push_back({st_.files[ps.stat].path, {}, is, 0});
    }
    st_.indexes[field.stat].objects.push_back(o.id);
    return makeDelaunaySource(field.item);
  }

  /// Seconds spent building indexes and rasters (SceneStats::indexSeconds).
  double indexSeconds() const { return indexSeconds_; }

 private:
  const SceneOptions& options_;
  const SceneSpec& spec_;
  SceneStats& st_;
  std::map<PointSetKey, Cached<PointSet>> pointSets_;
  std::map<PointSetKey, std::shared_ptr<const OccupancyGrid>> occupancy_;
  std::map<PointSetKey, std::shared_ptr<const detail::LazyRayGrid>> rayGrids_;
  std::map<IndexKey, Cached<InfluenceIndex>> indexes_;
  std::map<VolumeKey, Cached<VolumeData>> volumes_;
  std::map<std::pair<PointSetKey, double>, Cached<DelaunayField>> delaunays_;
  double indexSeconds_ = 0;
};

}  // namespace

std::map<std::string, const Source*> loadSources(const SceneSpec& spec,
                                                 const std::vector<std::string>& reachable,
                                                 const std::string& scenePath,
                                                 const SceneOptions& options, Scene::Impl& impl,
                                                 Diagnostics& d) {
  std::map<std::string, const Source*> sources;
  SourceLoader loader(options, spec, impl.stats);
  const auto start = Clock::now();
  for (const std::string& id : reachable) {
    const ObjectSpec& o = spec.objects.at(id);
    try {
      std::unique_ptr<Source> source;
      if (const auto* p = std::get_if<PointsSpec>(&o.spec))
        source = loader.points(o, *p);
      else if (const auto* v = std::get_if<VolumeSpec>(&o.spec))
        source = loader.volume(o, *v);
      else if (const auto* pr = std::get_if<ProceduralSpec>(&o.spec))
        source = makeProceduralSource(*pr->field);
      if (source) {
        source->slot = impl.sources.size();
        sources[id] = source.get();
        impl.sources.push_back(std::move(source));
      }
    } catch (const Error& e) {
      // Errors located in the scene file stand as they are; data-file errors get the location
      // of the object's `file:` key in front.
      if (e.where().file == scenePath) {
        d.error(e.where(), e.message());
      } else {
        const FileLoc* fileKey = o.dataFileLoc();
        d.error(fileKey ? *fileKey : o.loc, "object '" + id + "': " + e.what());
      }
    }
  }
  impl.stats.indexSeconds = loader.indexSeconds();
  impl.stats.loadSeconds = secondsSince(start) - loader.indexSeconds();
  return sources;
}

}  // namespace pbvo::detail
