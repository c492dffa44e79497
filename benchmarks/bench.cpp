// pbvo-bench: the measurements of the benchmark suite (benchmarks/run drives it and writes the
// report). Every number is measured in this run; nothing is asserted.
//
// Its sections (sections() below, listed by --help) each write their rows under their name in
// one JSON file, bench.json, beside the workloads and the query set. Each section is in its own
// file, bench_<name>.cpp; what they share is in bench.hpp.
#include "bench.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <fstream>
#include <iostream>

#include "pbvo/core/registry.hpp"

namespace {

namespace fs = std::filesystem;
using pbvo::bench::json;

/// @brief One section of pbvo-bench: its rows are measured by `run`.
struct Section {
  std::string name;      // the key of its rows in bench.json
  std::string synopsis;  // what it measures, for --help
  json (*run)(const pbvo::bench::Run&);
};

// The sections in the order they run.
const pbvo::Registry<Section>& sections() {
  using namespace pbvo::bench;
  static const pbvo::Registry<Section> registry(
      "section",
      {{"indexes",
        "build time, memory, single-thread time per query on camera-ray samples, candidates vs "
        "true influencers, speedup over brute force, 1 -> 2 thread scaling",
        indexesSection},
       {"renders", "DVR and iso render times per structure, speedup over brute force at equal work",
        rendersSection},
       {"table1",
        "the rows of Chen 2005 Table 1 (brute force against the octree on the random clouds)",
        table1Section},
       {"table2", "the rows of Chen 2005 Table 2 (octree, h_max = 7, the paper's rule)",
        table2Section},
       {"error", "error against run time of the approximate options on the bunny", errorSection},
       {"stiff",
        "a jump in the transfer function (a stiff integrand): uniform steps against adaptive "
        "refinement, error against run time (closed-form and fine-step references)",
        stiffSection},
       {"atlas", "ParticleAtlas iterator results against brute force per search radius",
        atlasSection},
       {"peers",
        "field-value throughput of every structure and raw search throughput of nanoflann, the "
        "ParticleAtlas and brute force, plus the query set and our values for the VTK comparison "
        "(benchmarks/vtk_peer.py)",
        peersSection},
       {"delaunay",
        "field: delaunay: build time (2 and 1 threads, CGAL's bare sequential triangulation "
        "beside it), memory per point and the peak during the build for 10^4 .. 10^6 points; ns "
        "per sample and cells visited along whole rays and in a DVR render of the bunny and the "
        "skull",
        delaunaySection}});
  return registry;
}

json workloadsJson(const pbvo::bench::Workloads& w) {
  json list = json::array();
  for (const auto* clouds : {&w.table1, &w.scaling})
    for (const pbvo::bench::Workload& x : *clouds)
      list.push_back({{"name", x.name}, {"points", x.points->size()}, {"note", x.note}});
  for (const pbvo::bench::Workload* x : {&w.bunny, &w.skull, &w.wild})
    list.push_back({{"name", x->name}, {"points", x->points->size()}, {"note", x->note}});
  return list;
}

// Prepares the workloads, runs the `chosen` sections and writes out/bench.json.
void runBench(const std::string& modeName, const std::string& data, const std::string& out,
              const std::vector<std::string>& chosen) {
  using namespace pbvo::bench;
  const Mode m = modeFor(modeName);
  const fs::path dir = fs::absolute(out), work = dir / "workloads";
  fs::create_directories(work);
  json result = {{"mode", m.name}};
  const auto start = Clock::now();
  std::cerr << "pbvo-bench: preparing workloads\n";
  const Workloads w = prepareWorkloads(m, data, work);
  result["workloads"] = workloadsJson(w);
  result["query_set"] =
      "lattice samples (step r_min / 2) of 64 x 64 orthographic rays along -z through the "
      "domain, subsampled evenly in ray order";
  result["peer_workload"] = {{"file", w.peer.file},
                             {"radius", kPeerRadius},
                             {"sharpness", kPeerSharpness},
                             {"beta", kPeerBeta}};
  const Run run{m, dir, w};
  for (const Section& s : sections())
    if (std::find(chosen.begin(), chosen.end(), s.name) != chosen.end())
      result[s.name] = s.run(run);
  result["seconds"] = since(start);
  std::ofstream(dir / "bench.json") << result.dump(2) << "\n";
  std::cerr << "pbvo-bench: done in " << since(start) << " s -> " << (dir / "bench.json").string()
            << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::string modeName = "standard", out = "results/bench", data = "data";
  std::vector<std::string> chosen = sections().names();
  std::string help = "Sections (all by default; each writes its rows under its name):\n";
  for (const Section& s : sections())
    help += "  " + s.name + ": " + s.synopsis + "\n";
  CLI::App app{"pbvo-bench: the measurements of benchmarks/run (JSON)"};
  app.add_option("--mode", modeName, "quick | standard | full")
      ->check(CLI::IsMember({"quick", "standard", "full"}));
  app.add_option("--out", out, "Output folder");
  app.add_option("--data", data, "The project's data folder");
  app.add_option("--sections", chosen, "Sections to run (below)")
      ->check(CLI::IsMember(sections().names()));
  bool listStructures = false;
  app.add_flag("--list-structures", listStructures,
               "Print the structures every section compares, one per line, and exit");
  app.footer(help);
  CLI11_PARSE(app, argc, argv);
  if (listStructures) {
    for (const std::string& s : pbvo::bench::structures())
      std::cout << s << "\n";
    return 0;
  }
  try {
    // Scenes written into `out` refer to files by absolute path.
    runBench(modeName, fs::absolute(data).string(), out, chosen);
  } catch (const std::exception& e) {
    std::cerr << "pbvo-bench: error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
