// pbvo-probe: evaluates the field V(q) of a point-based volume object at given positions.
#include <tbb/global_control.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "pbvo/pbvo.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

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
  std::string points, queries, out, stats;
  std::string kernel = "chen:alpha1=1.2,alpha2=3";
  std::optional<double> radius, value;
  std::string radiusFrom, radiusMap, valueFrom, valueMap;
  double eta = 1.0;
  std::string blend = "eq2";
  std::string index = "octree";
  bool gradient = false;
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

int run(const Options& o) {
  std::optional<tbb::global_control> threads;
  if (o.threads > 0) threads.emplace(tbb::global_control::max_allowed_parallelism, o.threads);

  const pbvo::Kernel kernel = pbvo::Kernel::parse(o.kernel);
  pbvo::Blend blend;
  if (o.blend == "sum") {
    blend = pbvo::Blend::sum();
  } else if (o.blend == "eq2") {
    blend = pbvo::Blend::normalized(o.eta);
  } else {
    throw pbvo::Error("--blend must be sum (Eq. 1) or eq2 (Eq. 2), got '" + o.blend + "'");
  }
  pbvo::PointLoadOptions load;
  load.radius = attribute("radius", o.radius, o.radiusFrom, o.radiusMap);
  if (load.radius.kind() == pbvo::AttributeSource::Kind::Unset)
    throw pbvo::Error("give the radius of influence: --radius R or --radius-from PROPERTY");
  load.value = attribute("value", o.value, o.valueFrom, o.valueMap);
  if (load.value.kind() == pbvo::AttributeSource::Kind::Unset)
    load.value = pbvo::AttributeSource::constant(1.0);
  load.color.kind = pbvo::ColorSource::Kind::None;

  auto t = Clock::now();
  const std::vector<pbvo::Vec3d> queries = readQueries(o.queries);
  const double parseSeconds = secondsSince(t);
  t = Clock::now();
  auto points = std::make_shared<const pbvo::PointSet>(pbvo::loadPointSet(o.points, load));
  const double loadSeconds = secondsSince(t);
  std::shared_ptr<const pbvo::InfluenceIndex> index = pbvo::makeIndex(points, o.index);
  const pbvo::PointField field(index, kernel, blend);

  t = Clock::now();
  std::vector<double> values;
  std::vector<pbvo::ValueGradient> grads;
  if (o.gradient) {
    grads.resize(queries.size());
    field.valueGradients(queries, grads);
  } else {
    values.resize(queries.size());
    field.values(queries, values);
  }
  const double querySeconds = secondsSince(t);

  auto writeCsv = [&](std::ostream& os) {
    os << (o.gradient ? "x,y,z,V,dV/dx,dV/dy,dV/dz\n" : "x,y,z,V\n");
    std::string line;
    for (std::size_t i = 0; i < queries.size(); ++i) {
      const pbvo::Vec3d& q = queries[i];
      line =
          pbvo::formatDouble(q.x) + "," + pbvo::formatDouble(q.y) + "," + pbvo::formatDouble(q.z);
      if (o.gradient) {
        const pbvo::ValueGradient& g = grads[i];
        line += "," + pbvo::formatDouble(g.value) + "," + pbvo::formatDouble(g.gradient.x) + "," +
                pbvo::formatDouble(g.gradient.y) + "," + pbvo::formatDouble(g.gradient.z);
      } else {
        line += "," + pbvo::formatDouble(values[i]);
      }
      line += '\n';
      os << line;
    }
  };
  if (o.out.empty()) {
    writeCsv(std::cout);
    std::cout.flush();
  } else {
    pbvo::writeFileAtomically(o.out, writeCsv);
  }

  if (!o.stats.empty()) {
    const pbvo::IndexStats s = index->stats();
    const pbvo::PointField::Counters c = field.batchCounters();
    const pbvo::Box3d& d = points->domain();
    const double n = static_cast<double>(std::max<std::uint64_t>(c.queries, 1));
    nlohmann::json j = {
        {"points",
         {{"file", o.points},
          {"count", points->size()},
          {"domain", {{d.lo.x, d.lo.y, d.lo.z}, {d.hi.x, d.hi.y, d.hi.z}}},
          {"radius_min", points->minRadius()},
          {"radius_max", points->maxRadius()},
          {"radius", load.radius.describe()},
          {"value", load.value.describe()},
          {"load_seconds", loadSeconds}}},
        {"kernel", kernel.spec()},
        {"blend", o.blend == "sum" ? "eq1" : "eq2:eta=" + pbvo::formatDouble(o.eta)},
        {"index",
         {{"name", s.name},
          {"parameters", s.parameters},
          {"build_seconds", s.buildSeconds},
          {"bytes", s.bytes},
          {"megabytes", static_cast<double>(s.bytes) / 1e6},
          {"height", s.height},
          {"nodes", s.nodes},
          {"terminal_nodes", s.terminalNodes},
          {"nonempty_terminal_nodes", s.nonEmptyTerminalNodes},
          {"min_points_per_leaf", s.minPointsPerLeaf},
          {"max_points_per_leaf", s.maxPointsPerLeaf},
          {"stored_indices", s.storedIndices}}},
        {"queries",
         {{"file", o.queries},
          {"count", queries.size()},
          {"parse_seconds", parseSeconds},
          {"evaluate_seconds", querySeconds},
          {"gradient", o.gradient},
          {"candidates_tested", c.candidates},
          {"influences", c.influences},
          {"mean_candidates", static_cast<double>(c.candidates) / n},
          {"mean_influences", static_cast<double>(c.influences) / n}}},
        {"threads", o.threads > 0 ? o.threads
                                  : static_cast<int>(tbb::global_control::active_value(
                                        tbb::global_control::max_allowed_parallelism))}};
    pbvo::writeFileAtomically(o.stats, [&](std::ostream& os) { os << j.dump(2) << "\n"; });
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "pbvo-probe: evaluate the scalar field V(q) of a point-based volume object "
      "(Chen 2005, Eq. 1/2) at the positions of a CSV file."};
  app.footer(
      "Example (the Stanford bunny, radius from confidence as in the paper):\n"
      "  pbvo-probe --points bun_zipper.ply --queries q.csv --radius-from confidence \\\n"
      "             --radius-map 0,1,0.002,0.006 --kernel chen:alpha1=1.2,alpha2=3 --gradient\n"
      "Q.csv holds one x,y,z per line (a non-numeric first line is a header). Output: x,y,z,V\n"
      "[,dV/dx,dV/dy,dV/dz] with shortest round-trip numbers (exact to the last bit).\n"
      "Exit status: 0 on success, 2 on bad options or bad input.");
  app.add_option("--points", o.points, "Point file (.ply, .xyz, .off)")->required();
  app.add_option("--queries", o.queries, "CSV of query positions x,y,z (point file coordinates)")
      ->required();
  app.add_option("--out", o.out, "Output CSV (default: stdout)");
  app.add_option("--kernel", o.kernel,
                 "blinn:beta=2 | nishimura | wyvill | sk97 | chen:alpha1=1.2,alpha2=3 | wendland")
      ->capture_default_str();
  app.add_option("--radius", o.radius, "Constant radius of influence");
  app.add_option("--radius-from", o.radiusFrom, "Vertex property giving the radius");
  app.add_option("--radius-map", o.radiusMap,
                 "IN_LO,IN_HI,OUT_LO,OUT_HI linear map of the property");
  app.add_option("--value", o.value, "Constant value v_i (default 1)");
  app.add_option("--value-from", o.valueFrom, "Vertex property giving the value");
  app.add_option("--value-map", o.valueMap, "IN_LO,IN_HI,OUT_LO,OUT_HI linear map of the property");
  app.add_option("--eta", o.eta, "eta of Eq. (2), in [0, 1]")->capture_default_str();
  app.add_option("--blend", o.blend, "eq2 (Eq. 2, default) or sum (Eq. 1)")->capture_default_str();
  app.add_option("--index", o.index, "brute | octree[:hmax=7,pmax=10,cache=on,prune=on,memory=4G]")
      ->capture_default_str();
  app.add_flag("--gradient", o.gradient, "Add the analytic gradient dV/dx,dV/dy,dV/dz");
  app.add_option("--stats", o.stats, "Write index statistics and timings as JSON");
  app.add_option("--threads", o.threads, "Worker threads (default: all cores)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "pbvo-probe: error: " << e.what() << " (see --help)\n";
    return 2;
  }
  try {
    return run(o);
  } catch (const pbvo::Error& e) {
    std::cerr << "pbvo-probe: error: " << e.what() << "\n";
  } catch (const std::bad_alloc&) {
    std::cerr << "pbvo-probe: error: out of memory\n";
  } catch (const std::exception& e) {
    std::cerr << "pbvo-probe: error: " << e.what() << "\n";
  }
  return 2;
}
