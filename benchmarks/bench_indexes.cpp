// Section "indexes": every structure on every cloud, on the camera-ray query set: build time,
// memory, single-thread time per query, candidates against true influencers, the speedup over
// brute force and the throughput with 1 and 2 threads.
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <array>
#include <iostream>

#include "bench.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/index/influence.hpp"

namespace pbvo::bench {

namespace {

// Brute force on an evenly spaced subset when the cloud is large (the per-query time is what
// compares).
std::vector<Vec3d> bruteSubset(const std::vector<Vec3d>& queries, std::size_t points) {
  const std::size_t bruteCount = std::min(
      queries.size(),
      std::max<std::size_t>(200, static_cast<std::size_t>(2e9 / static_cast<double>(points))));
  std::vector<Vec3d> bruteQueries;
  for (std::size_t k = 0; k < bruteCount; ++k)
    bruteQueries.push_back(queries[k * queries.size() / bruteCount]);
  return bruteQueries;
}

// Queries per second of the same queries with 1 and with 2 threads.
std::array<double, 2> throughputs(const pbvo::InfluenceIndex& index, const std::vector<Vec3d>& qs) {
  std::array<double, 2> throughput = {0, 0};
  for (int threads = 1; threads <= 2; ++threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    const auto t2 = Clock::now();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, qs.size(), 512),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        pbvo::QueryContext c;
                        for (std::size_t k = r.begin(); k != r.end(); ++k)
                          index.query(qs[k], c);
                      });
    throughput[threads - 1] = static_cast<double>(qs.size()) / since(t2);
  }
  return throughput;
}

// The row of structure `spec` on `w`, queried at `qs`. `bruteSeconds` is brute force's time per
// query: set by its own row, which comes first, and divided by in the others.
json structureRow(const Workload& w, const std::string& spec, const std::vector<Vec3d>& qs,
                  double& bruteSeconds) {
  const auto t0 = Clock::now();
  std::shared_ptr<const pbvo::InfluenceIndex> index;
  try {
    index = pbvo::makeIndex(w.points, spec);
  } catch (const pbvo::Error& e) {  // e.g. the memory cap: reported, not fatal
    return {{"workload", w.name},
            {"points", w.points->size()},
            {"structure", spec},
            {"error", e.what()}};
  }
  const double build = since(t0);
  const std::size_t nq = qs.size();
  pbvo::QueryContext ctx;
  std::uint64_t influences = 0;
  const auto t1 = Clock::now();
  for (std::size_t k = 0; k < nq; ++k) {
    index->query(qs[k], ctx);
    influences += ctx.result.size();
  }
  const double perQuery = since(t1) / static_cast<double>(nq);
  if (spec == "brute") bruteSeconds = perQuery;
  const std::array<double, 2> throughput = throughputs(*index, qs);
  const pbvo::IndexStats st = index->stats();
  return {{"workload", w.name},
          {"points", w.points->size()},
          {"structure", spec},
          {"parameters", st.parameters},
          {"build_seconds", build},
          {"bytes", st.bytes},
          {"queries", nq},
          {"seconds_per_query", perQuery},
          {"mean_candidates", static_cast<double>(ctx.candidates) / static_cast<double>(nq)},
          {"mean_influences", static_cast<double>(influences) / static_cast<double>(nq)},
          {"speedup_per_query", bruteSeconds / perQuery},
          {"queries_per_second_1_thread", throughput[0]},
          {"queries_per_second_2_threads", throughput[1]},
          {"thread_scaling", throughput[1] / throughput[0]}};
}

}  // namespace

json indexesSection(const Run& r) {
  std::vector<Workload> all = r.w.table1;
  all.insert(all.end(), {r.w.bunny, r.w.skull, r.w.wild});
  all.insert(all.end(), r.w.scaling.begin(), r.w.scaling.end());
  json rows = json::array();
  for (const Workload& w : all) {
    const auto queries = cameraSamples(*w.points, r.mode.queries);
    std::cerr << "  indexes: " << w.name << " (" << w.points->size() << " points, "
              << queries.size() << " queries)\n";
    const std::vector<Vec3d> bruteQueries = bruteSubset(queries, w.points->size());
    double bruteSeconds = 0;
    for (const std::string& spec : structures())
      rows.push_back(structureRow(w, spec, spec == "brute" ? bruteQueries : queries, bruteSeconds));
  }
  return rows;
}

}  // namespace pbvo::bench
