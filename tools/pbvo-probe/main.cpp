// pbvo-probe: evaluates a point-based volume object's field V(q), or a whole CVG scene's
// (O, R, G, B), at the positions of a CSV file.
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <CLI/CLI.hpp>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "pbvo/pbvo.hpp"
#include "pbvo/scene/scene.hpp"
#include "stats_json.hpp"
#include "tool_main.hpp"

namespace {

using pbvo::tools::Clock;
using pbvo::tools::secondsSince;

// Reads "x,y,z" lines. A first line that is not numeric is a header; blank lines are skipped.
std::vector<pbvo::Vec3d> readQueries(const std::string& path) {
  std::ifstream is(path);
  if (!is) throw pbvo::Error(pbvo::FileLoc{path}, "cannot open the query file");
  std::vector<pbvo::Vec3d> queries;
  std::string line;
  int lineNo = 0;
  bool first = true;
  while (std::getline(is, line)) {
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const bool header = first;
    first = false;
    pbvo::Vec3d q;
    std::size_t start = 0;
    for (int k = 0; k < 3; ++k) {
      const std::size_t comma = line.find(',', start);
      auto fail = [&](std::size_t column, const std::string& message) {
        throw pbvo::Error(pbvo::FileLoc{path, lineNo, static_cast<int>(column) + 1}, message);
      };
      if (k < 2 && comma == std::string::npos) {
        if (header) break;
        fail(line.size(), "expected 3 comma-separated numbers x,y,z");
      }
      if (k == 2 && comma != std::string::npos) {
        if (header) break;
        fail(comma, "more than 3 columns");
      }
      const std::size_t end = k == 2 ? line.size() : comma;
      const std::string field = line.substr(start, end - start);
      if (!pbvo::parseDouble(field, q[k])) {
        if (header) break;
        fail(start, "expected a finite number, got '" + field + "'");
      }
      start = end + 1;
      if (k == 2) queries.push_back(q);
    }
  }
  if (is.bad()) throw pbvo::Error(pbvo::FileLoc{path}, "read error");
  return queries;
}

struct Options {
  std::string points, scene, queries, out, stats;
  std::string kernel = pbvo::Kernel{}.spec();
  std::optional<double> radius, value;
  std::string radiusFrom, radiusMap, valueFrom, valueMap, colorFrom, colorMap, colormap;
  std::optional<double> eta;
  std::string blend = "eq2";
  std::string index = pbvo::PointObject{}.index;  // the scenes' and Python's default
  std::string field = "rbf";
  std::string particleType;  // HDF5 snapshots
  std::string support = "auto", massFrom, densityFrom;  // SPH particles
  bool periodic = false;
  std::vector<double> periodicBox;
  std::optional<double> maxEdge;
  bool gradient = false, quiet = false;
  int threads = 0;
};

pbvo::AttributeSource attribute(const char* what, const std::optional<double>& constant,
                                const std::string& from, const std::string& map) {
  const std::string name(what);
  if (constant && !from.empty())
    throw pbvo::Error("--" + name + " and --" + name + "-from exclude each other");
  if (!map.empty() && from.empty())
    throw pbvo::Error("--" + name + "-map needs --" + name + "-from");
  if (constant) return pbvo::AttributeSource::constant(*constant);
  if (from.empty()) return {};
  if (map.empty()) return pbvo::AttributeSource::property(from);
  return pbvo::AttributeSource::property(from, pbvo::LinearMap::parse(map, "--" + name + "-map"));
}

// --color-from/--color-map/--colormap as a ColorSource (none without --color-from).
pbvo::ColorSource colorSource(const Options& o) {
  pbvo::ColorSource none;
  none.kind = pbvo::ColorSource::Kind::None;
  if (o.colorFrom.empty()) {
    if (!o.colorMap.empty() || !o.colormap.empty())
      throw pbvo::Error("--color-map and --colormap need --color-from");
    return none;
  }
  std::optional<pbvo::ColorTransferFunction> colormap;
  if (!o.colormap.empty()) {
    std::vector<double> v;
    std::string_view rest = o.colormap;
    while (true) {
      const auto comma = rest.find(',');
      double x = 0;
      if (!pbvo::parseDouble(rest.substr(0, comma), x))
        throw pbvo::Error("--colormap '" + o.colormap +
                          "': expected finite numbers S,R,G,B[,S,R,G,B...]");
      v.push_back(x);
      if (comma == std::string_view::npos) break;
      rest = rest.substr(comma + 1);
    }
    if (v.size() % 4 != 0)
      throw pbvo::Error("--colormap '" + o.colormap + "': expected groups of four S,R,G,B");
    std::vector<std::pair<double, pbvo::Rgbd>> points;
    for (std::size_t i = 0; i < v.size(); i += 4)
      points.push_back({v[i], pbvo::Rgbd{v[i + 1], v[i + 2], v[i + 3]}});
    try {
      colormap.emplace(std::move(points));
    } catch (const pbvo::Error& e) {
      throw pbvo::Error("--colormap: " + e.message());
    }
  }
  return pbvo::ColorSource::fromProperty(attribute("color", std::nullopt, o.colorFrom, o.colorMap),
                                         std::move(colormap));
}

// Writes "x,y,z,<values>" rows to --out (atomically) or stdout; returns the seconds it took.
double writeRows(const Options& o, const std::vector<pbvo::Vec3d>& queries,
                 const std::string& header,
                 const std::function<void(std::size_t, std::string&)>& values) {
  const auto start = Clock::now();
  auto write = [&](std::ostream& os) {
    os << header << "\n";
    std::string line;
    for (std::size_t i = 0; i < queries.size(); ++i) {
      const pbvo::Vec3d& q = queries[i];
      line =
          pbvo::formatDouble(q.x) + "," + pbvo::formatDouble(q.y) + "," + pbvo::formatDouble(q.z);
      values(i, line);
      line += '\n';
      os << line;
    }
  };
  if (o.out.empty()) {
    write(std::cout);
    std::cout.flush();
  } else {
    pbvo::writeFileAtomically(o.out, write);
  }
  return secondsSince(start);
}

// The stats' `outputs` section: the values file ("-": stdout) and its columns.
nlohmann::json outputs(const Options& o, const std::string& header) {
  return {{"values", o.out.empty() ? "-" : o.out}, {"columns", header}};
}

void append(std::string& line, double v) {
  line += ',';
  line += pbvo::formatDouble(v);
}

// The queries and the points of --points mode, each read with its time.
struct PointInputs {
  pbvo::PointLoadOptions load;
  std::vector<pbvo::Vec3d> queries;
  std::shared_ptr<const pbvo::PointSet> points;
  double readSeconds = 0, loadSeconds = 0;
};

// `sph`: the blend needs particle weights; `kernel`: the one the support convention refers to.
PointInputs readPointInputs(const Options& o, bool sph = false,
                            const pbvo::Kernel& kernel = pbvo::Kernel{}) {
  PointInputs in;
  in.load.particleWeights = sph;
  in.load.periodic = o.periodic || !o.periodicBox.empty();
  if (!o.periodicBox.empty())
    in.load.periodicBox = pbvo::Box3d{{o.periodicBox[0], o.periodicBox[1], o.periodicBox[2]},
                                      {o.periodicBox[3], o.periodicBox[4], o.periodicBox[5]}};
  pbvo::setSupport(in.load, o.support, kernel);
  if (!sph && !(o.massFrom.empty() && o.densityFrom.empty()))
    throw pbvo::Error("--mass-from and --density-from apply to --blend sph and sph-normalised");
  if (!o.massFrom.empty()) in.load.mass = pbvo::AttributeSource::property(o.massFrom);
  if (!o.densityFrom.empty()) in.load.density = pbvo::AttributeSource::property(o.densityFrom);
  in.load.radius = attribute("radius", o.radius, o.radiusFrom, o.radiusMap);
  in.load.value = attribute("value", o.value, o.valueFrom, o.valueMap);
  in.load.color = colorSource(o);
  in.load.radiusFromSpacing = o.field == "delaunay";
  in.load.particleType = o.particleType;
  auto t = Clock::now();
  in.queries = readQueries(o.queries);
  in.readSeconds = secondsSince(t);
  t = Clock::now();
  in.points = std::make_shared<const pbvo::PointSet>(pbvo::loadPointSet(o.points, in.load));
  in.loadSeconds = secondsSince(t);
  return in;
}

struct FieldRows {
  std::string header;
  double evaluateSeconds = 0, writeSeconds = 0;
};

// V (with --gradient dV/dq, with --color-from the property's colours R, G, B blended with the
// same weights, from the same query) of `field` (PointField or DelaunayField) at the queries,
// written as the output's rows.
template <class Field>
FieldRows writeFieldRows(const Options& o, const std::vector<pbvo::Vec3d>& queries,
                         const Field& field) {
  FieldRows r;
  const bool color = !o.colorFrom.empty();
  const auto t = Clock::now();
  std::vector<typename Field::Sample> samples(queries.size());
  if constexpr (std::is_same_v<Field, pbvo::PointField>)
    field.samples(queries, samples, o.gradient, color);
  else
    field.samples(queries, samples, color);
  r.evaluateSeconds = secondsSince(t);
  r.header =
      std::string("x,y,z,V") + (o.gradient ? ",dV/dx,dV/dy,dV/dz" : "") + (color ? ",R,G,B" : "");
  r.writeSeconds = writeRows(o, queries, r.header, [&](std::size_t i, std::string& line) {
    const auto& s = samples[i];
    append(line, s.value);
    if (o.gradient)
      for (int a = 0; a < 3; ++a)
        append(line, s.gradient[a]);
    if (color)
      for (const double c : {s.color.r, s.color.g, s.color.b})
        append(line, c);
  });
  return r;
}

// The stats sections of every --points run: inputs, outputs and timings.
nlohmann::json pointRunStats(const Options& o, const PointInputs& in, const FieldRows& rows,
                             double buildSeconds) {
  return {{"inputs", {{"points", o.points}, {"queries", o.queries}}},
          {"outputs", outputs(o, rows.header)},
          {"timings",
           {{"queries_read_seconds", in.readSeconds},
            {"load_seconds", in.loadSeconds},
            {"index_build_seconds", buildSeconds},
            {"evaluate_seconds", rows.evaluateSeconds},
            {"write_seconds", rows.writeSeconds}}}};
}

// A periodic box as [[x0, y0, z0], [x1, y1, z1]], or false.
nlohmann::json periodJson(const std::optional<pbvo::Box3d>& b) {
  if (!b) return false;
  return {{b->lo.x, b->lo.y, b->lo.z}, {b->hi.x, b->hi.y, b->hi.z}};
}

int runPoints(const Options& o) {
  const pbvo::Kernel kernel = pbvo::Kernel::parse(o.kernel);
  const pbvo::Blend blend = pbvo::Blend::parse(o.blend, o.eta, "--blend");
  const PointInputs in = readPointInputs(o, blend.isSph(), kernel);
  const std::vector<pbvo::Vec3d>& queries = in.queries;
  const auto& points = in.points;
  // `auto` weighs the build against this job's queries.
  const std::string spec =
      o.index == "auto" ? "auto:queries=" + std::to_string(queries.size()) : o.index;
  std::shared_ptr<const pbvo::InfluenceIndex> index = pbvo::makeIndex(points, spec);
  const pbvo::PointField field(index, kernel, blend);
  const FieldRows rows = writeFieldRows(o, queries, field);

  if (!o.stats.empty()) {
    const pbvo::PointField::Counters c = field.batchCounters();
    const pbvo::IndexStats is = index->stats();
    const pbvo::Box3d& d = points->domain();
    const double n = static_cast<double>(std::max<std::uint64_t>(c.queries, 1));
    nlohmann::json stats = pointRunStats(o, in, rows, is.buildSeconds);
    stats.update(nlohmann::json{
        {"work",
         {{"queries", queries.size()},
          {"candidates_tested", c.candidates},
          {"kernel_evaluations", c.influences},
          {"mean_candidates_per_query", static_cast<double>(c.candidates) / n},
          {"mean_kernel_evaluations_per_query", static_cast<double>(c.influences) / n}}},
        {"index",
         pbvo::tools::indexSection(
             {{o.points, {}, is, o.index == "auto" ? static_cast<double>(queries.size()) : 0.0}})},
        {"points",
         {{"count", points->size()},
          {"domain", {{d.lo.x, d.lo.y, d.lo.z}, {d.hi.x, d.hi.y, d.hi.z}}},
          {"radius_min", points->minRadius()},
          {"radius_max", points->maxRadius()},
          {"radius", in.load.radius.describe()},
          {"value", in.load.value.describe()},
          {"color", o.colorFrom.empty() ? "none" : in.load.color.mapped.describe()},
          {"support", o.support},
          {"periodic", periodJson(points->period())},
          {"metadata", pbvo::tools::metadataJson(points->metadata())}}},
        {"field",
         {{"kernel", kernel.spec()},
          {"blend", blend.rule() == pbvo::Blend::Rule::Sum ? "eq1"
                    : blend.rule() == pbvo::Blend::Rule::Normalized
                        ? "eq2:eta=" + pbvo::formatDouble(blend.eta())
                        : std::string(blend.name())}}}});
    pbvo::tools::writeStats(o.stats, "pbvo-probe", std::move(stats));
  }
  return 0;
}

// --field delaunay: barycentric interpolation on the Delaunay tetrahedralisation (delaunay.hpp).
int runDelaunay(const Options& o, const CLI::App& app) {
  for (const char* opt : {"--kernel", "--eta", "--blend", "--index"})
    if (app.count(opt)) throw pbvo::Error(std::string(opt) + " does not apply to --field delaunay");
  const PointInputs in = readPointInputs(o);
  pbvo::DelaunayOptions d;
  d.maxEdge = o.maxEdge;
  std::unique_ptr<const pbvo::DelaunayField> built;
  try {
    built = std::make_unique<const pbvo::DelaunayField>(in.points, d);
  } catch (const pbvo::Error& e) {  // too few, coplanar or collinear points: name their file
    throw pbvo::Error(o.points + ": " + e.message());
  }
  const pbvo::DelaunayField& field = *built;
  const FieldRows rows = writeFieldRows(o, in.queries, field);
  if (!o.stats.empty()) {
    const pbvo::DelaunayStats& s = field.stats();
    const double n = static_cast<double>(std::max<std::uint64_t>(field.batchSamples(), 1));
    nlohmann::json stats = pointRunStats(o, in, rows, s.buildSeconds);
    stats.update(nlohmann::json{
        {"work",
         {{"queries", in.queries.size()},
          {"delaunay_cells_visited", field.batchCellsVisited()},
          {"mean_cells_per_query", static_cast<double>(field.batchCellsVisited()) / n}}},
        {"field",
         {{"kind", "delaunay"},
          {"max_edge", o.maxEdge ? nlohmann::json(*o.maxEdge) : nlohmann::json("auto")},
          {"points", s.points},
          {"merged_duplicates", s.mergedDuplicates},
          {"tetrahedra", s.tetrahedra},
          {"support_tetrahedra", s.supportTetrahedra},
          {"bytes", s.bytes},
          {"bytes_per_point", static_cast<double>(s.bytes) / static_cast<double>(s.points)}}}});
    pbvo::tools::writeStats(o.stats, "pbvo-probe", std::move(stats));
  }
  return 0;
}

int runScene(const Options& o, const CLI::App& app) {
  for (const char* opt :
       {"--kernel", "--radius", "--radius-from", "--radius-map", "--value", "--value-from",
        "--value-map", "--color-from", "--color-map", "--colormap", "--eta", "--blend", "--index"})
    if (app.count(opt) > 0)
      throw pbvo::Error(std::string(opt) + " applies to --points; a scene sets it per object");
  auto t = Clock::now();
  const std::vector<pbvo::Vec3d> queries = readQueries(o.queries);
  const double readSeconds = secondsSince(t);
  pbvo::SceneOptions load;
  load.job.queries = static_cast<double>(queries.size());
  const std::unique_ptr<pbvo::Scene> scene = pbvo::Scene::load(o.scene, load);
  pbvo::tools::printWarnings("pbvo-probe", scene->stats().warnings, o.quiet);

  t = Clock::now();
  const unsigned flags = pbvo::kEvalColor | (o.gradient ? pbvo::kEvalGradient : 0u);
  std::vector<pbvo::VolumeSample> samples(queries.size());
  tbb::enumerable_thread_specific<std::unique_ptr<pbvo::SceneContext>> contexts(
      [&] { return scene->makeContext(); });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, queries.size(), 256),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      pbvo::SceneContext& ctx = *contexts.local();
                      for (std::size_t i = r.begin(); i != r.end(); ++i)
                        samples[i] = scene->evaluate(queries[i], flags, ctx);
                    });
  const double evaluateSeconds = secondsSince(t);

  const std::string header = o.gradient ? "x,y,z,O,R,G,B,dO/dx,dO/dy,dO/dz" : "x,y,z,O,R,G,B";
  const double writeSeconds = writeRows(o, queries, header, [&](std::size_t i, std::string& line) {
    const pbvo::VolumeSample& s = samples[i];
    for (const double v : {s.opacity, s.color.r, s.color.g, s.color.b})
      append(line, v);
    if (o.gradient)
      for (int a = 0; a < 3; ++a)
        append(line, s.gradient[a]);
  });

  if (!o.stats.empty()) {
    pbvo::SceneCounters total;
    for (const auto& c : contexts)
      total += c->counters();
    nlohmann::json timings = pbvo::tools::sceneTimings(scene->stats());
    timings.update({{"queries_read_seconds", readSeconds},
                    {"evaluate_seconds", evaluateSeconds},
                    {"write_seconds", writeSeconds}});
    nlohmann::json work = pbvo::tools::sceneWork(total);
    work["queries"] = queries.size();
    pbvo::tools::writeStats(o.stats, "pbvo-probe",
                            {{"inputs", {{"scene", o.scene}, {"queries", o.queries}}},
                             {"outputs", outputs(o, header)},
                             {"timings", timings},
                             {"work", work},
                             {"index", pbvo::tools::indexSection(scene->stats().indexes)},
                             {"scene", pbvo::tools::sceneSection(*scene)}});
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "pbvo-probe: evaluate the scalar field V(q) of a point-based volume object "
      "(Chen 2005, Eq. 1/2), or the (O, R, G, B) of a CVG scene, at the positions of a "
      "CSV file."};
  app.footer(
      "Examples:\n"
      "  pbvo-probe --points bun_zipper.ply --queries q.csv --radius-from confidence \\\n"
      "             --radius-map 0,1,0.002,0.006 --kernel chen:alpha1=1.2,alpha2=3 --gradient\n"
      "  pbvo-probe --scene scenes/example.yaml --queries q.csv --stats stats.json\n"
      "Q.csv holds one x,y,z per line (a non-numeric first line is a header). Output: x,y,z,V\n"
      "[,dV/dx,dV/dy,dV/dz][,R,G,B] for --points, x,y,z,O,R,G,B[,dO/dx,dO/dy,dO/dz] for --scene,\n"
      "in shortest round-trip numbers (exact to the last bit).\n"
      "Exit status: 0 on success, 2 on bad options or bad input.");
  app.add_option("--points", o.points,
                 "Point file (.ply, .xyz, .off, .csv, .pcd, .las, .vtp, .vtu, .vdb points, or an "
                 ".hdf5 particle snapshot)");
  app.add_option("--scene", o.scene,
                 "CVG scene file (.yaml or .json); positions in world coordinates");
  app.add_option("--queries", o.queries, "CSV of query positions x,y,z")->required();
  app.add_option("--out", o.out, "Output CSV (default: stdout)");
  app.add_option("--kernel", o.kernel, pbvo::kernels().usages(" | "))->capture_default_str();
  app.add_option("--radius", o.radius,
                 "Constant radius of influence (default: a pscale or radius property)");
  app.add_option("--particle-type", o.particleType,
                 "HDF5 snapshots: the particle group, PartType0 (default) to PartType5")
      ->check(CLI::IsMember({"PartType0", "PartType1", "PartType2", "PartType3", "PartType4",
                             "PartType5"}));
  app.add_option("--radius-from", o.radiusFrom, "Vertex property giving the radius");
  app.add_option("--radius-map", o.radiusMap,
                 "IN_LO,IN_HI,OUT_LO,OUT_HI linear map of the property");
  app.add_option("--value", o.value, "Constant value v_i (default: a value property, else 1)");
  app.add_option("--value-from", o.valueFrom, "Vertex property giving the value");
  app.add_option("--value-map", o.valueMap, "IN_LO,IN_HI,OUT_LO,OUT_HI linear map of the property");
  app.add_option("--color-from", o.colorFrom,
                 "Vertex property whose colours to blend (adds R,G,B columns)");
  app.add_option("--color-map", o.colorMap, "IN_LO,IN_HI,OUT_LO,OUT_HI linear map of it");
  app.add_option("--colormap", o.colormap,
                 "S,R,G,B[,S,R,G,B...] colour map of the mapped property (default: grey 0..1)");
  app.add_option("--eta", o.eta, "eta of Eq. (2), in [0, 1] (default 1)");
  app.add_option("--blend", o.blend,
                 "eq2 (Eq. 2, default), sum (Eq. 1), sph (the SPH sum) or sph-normalised")
      ->capture_default_str();
  app.add_option("--support", o.support,
                 "The smoothing-length convention: auto (SWIFT's files gamma, others h), h (the "
                 "radius is the kernel's support H, as "
                 "Gadget writes it), 2h (H = 2h, SPLASH), gamma (SWIFT's H = gamma h) or a factor")
      ->capture_default_str();
  app.add_flag("--periodic", o.periodic,
               "A periodic box: balls reach across its faces, queries outside are wrapped in "
               "(the box: --periodic-box, or an HDF5 snapshot's [0, BoxSize])");
  app.add_option("--periodic-box", o.periodicBox, "x0,y0,z0,x1,y1,z1: the periodic box")
      ->delimiter(',')
      ->expected(6);
  app.add_option("--mass-from", o.massFrom,
                 "sph blends: the particle masses (default: Masses or mass)");
  app.add_option("--density-from", o.densityFrom,
                 "sph blends: the particle densities (default: Density, Densities or density)");
  std::string indexHelp;  // the registry's structures with their defaults
  for (const pbvo::IndexType& t : pbvo::indexTypes())
    indexHelp += (indexHelp.empty() ? "" : " | ") + t.usage();
  app.add_option("--index", o.index, indexHelp)->capture_default_str();
  app.add_option("--field", o.field,
                 "rbf (Eq. 1/2 over kernels) or delaunay (barycentric on the Delaunay "
                 "tetrahedralisation; --kernel, --eta, --blend, --index do not apply)")
      ->check(CLI::IsMember({"rbf", "delaunay"}))
      ->capture_default_str();
  app.add_option("--max-edge", o.maxEdge,
                 "--field delaunay: the support's longest tetrahedron edge (default: 3 local "
                 "spacings)");
  app.add_flag("--gradient", o.gradient, "Add the analytic gradient columns");
  pbvo::tools::addStatsOption(app, o.stats);
  pbvo::tools::addThreadsOption(app, o.threads);
  app.add_flag("--quiet", o.quiet, "No warnings on stderr");
  return pbvo::tools::toolMain("pbvo-probe", app, argc, argv, [&] {
    if (o.points.empty() == o.scene.empty())
      throw pbvo::Error("give exactly one of --points FILE or --scene FILE");
    const pbvo::tools::ThreadLimit threads(o.threads);
    if (o.field == "delaunay" && o.points.empty())
      throw pbvo::Error("--field delaunay applies to --points");
    if (o.maxEdge && o.field != "delaunay") throw pbvo::Error("--max-edge applies to --field delaunay");
    if (!o.scene.empty()) return runScene(o, app);
    return o.field == "delaunay" ? runDelaunay(o, app) : runPoints(o);
  });
}
