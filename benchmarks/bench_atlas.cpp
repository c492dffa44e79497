// Section "atlas": OpenVDB's own ParticleAtlas iterator, raw (no pbvo code between): for a search
// radius R its result should hold every particle whose ball meets the sphere (q, R), so every ball
// containing q. Counted against brute force: queries missing an influencer, influencers missed,
// particles reported twice. The atlas is built as pbvo builds it (finest voxel
// max(r_min, 1e-3 r_max)).
#include <openvdb/tools/ParticleAtlas.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <iostream>

#include "atlas_particles.hpp"
#include "bench.hpp"
#include "pbvo/core/generators.hpp"
#include "pbvo/index/influence.hpp"

namespace pbvo::bench {

namespace {

// Camera-ray samples (what a render asks), then queries inside the balls and at the points.
std::vector<Vec3d> atlasQueries(const Mode& m, const pbvo::PointSet& ps) {
  const std::size_t count = std::min<std::size_t>(m.queries, 20000);
  std::vector<Vec3d> queries = cameraSamples(ps, count / 2);
  pbvo::UniformRandom rnd(5);
  while (queries.size() < count) {
    const std::size_t i = static_cast<std::size_t>(rnd.next() * static_cast<double>(ps.size()));
    const double r = ps.radius(i);
    queries.push_back(queries.size() % 4 == 0
                          ? ps.position(i)
                          : ps.position(i) +
                                Vec3d{rnd.next() - 0.5, rnd.next() - 0.5, rnd.next() - 0.5} * r);
  }
  return queries;
}

// Brute force's influences of every query: what the atlas should find.
std::vector<std::vector<pbvo::Influence>> bruteInfluences(
    const std::shared_ptr<const pbvo::PointSet>& points, const std::vector<Vec3d>& queries) {
  const pbvo::BruteForceIndex brute(points);
  std::vector<std::vector<pbvo::Influence>> expected(queries.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, queries.size(), 256),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      pbvo::QueryContext c;
                      for (std::size_t k = r.begin(); k != r.end(); ++k) {
                        brute.query(queries[k], c);
                        expected[k] = c.result;
                      }
                    });
  return expected;
}

// What the atlas iterator found for every query at one search radius, against brute force.
struct SearchCounts {
  std::size_t wrong = 0, missed = 0, duplicates = 0, reported = 0;
};

SearchCounts search(openvdb::tools::ParticleIndexAtlas::Iterator& it,
                    const AtlasParticles& particles, double radius,
                    const std::vector<Vec3d>& queries,
                    const std::vector<std::vector<pbvo::Influence>>& expected) {
  SearchCounts n;
  std::vector<std::uint32_t> got;
  for (std::size_t k = 0; k < queries.size(); ++k) {
    const Vec3d& q = queries[k];
    it.worldSpaceSearchAndUpdate(openvdb::Vec3d(q.x, q.y, q.z), radius, particles);
    got.clear();
    for (; it; ++it)
      got.push_back(static_cast<std::uint32_t>(*it));
    n.reported += got.size();
    std::sort(got.begin(), got.end());
    const auto last = std::unique(got.begin(), got.end());
    n.duplicates += static_cast<std::size_t>(got.end() - last);
    got.erase(last, got.end());
    std::size_t miss = 0;
    for (const pbvo::Influence& e : expected[k])
      miss += !std::binary_search(got.begin(), got.end(), e.index);
    n.missed += miss;
    n.wrong += miss > 0;
  }
  return n;
}

void workloadRows(const Mode& m, const Workload& w, json& rows) {
  const pbvo::PointSet& ps = *w.points;
  std::cerr << "  atlas: " << w.name << "\n";
  const std::vector<Vec3d> queries = atlasQueries(m, ps);
  const auto expected = bruteInfluences(w.points, queries);
  const AtlasParticles particles{&ps};
  const double rmax = ps.maxRadius();
  const auto atlas =
      openvdb::tools::ParticleIndexAtlas::create(particles, std::max(ps.minRadius(), 1e-3 * rmax));
  openvdb::tools::ParticleIndexAtlas::Iterator it(*atlas);
  // Radii spanning three decades: search radii beyond 0.1 r_max make the fine levels enumerate
  // millions of voxels per query (20000 queries at 0.1 take seconds, at 1 hours).
  const bool wide = rmax > 16 * ps.minRadius();
  const std::vector<double> factors = wide ? std::vector<double>{0, 1e-6, 1e-3, 1e-2, 0.03, 0.1}
                                           : std::vector<double>{0, 1e-6, 0.25, 0.5, 1, 2, 4};
  for (const double s : factors) {
    const auto t = Clock::now();
    const SearchCounts n = search(it, particles, s * rmax, queries, expected);
    std::cerr << "    search factor " << s << ": " << since(t) << " s\n";
    rows.push_back(
        {{"workload", w.name},
         {"levels", atlas->levels()},
         {"search_factor", s},
         {"search_radius", s * rmax},
         {"queries", queries.size()},
         {"queries_missing_an_influencer", n.wrong},
         {"influences_missed", n.missed},
         {"duplicates_reported", n.duplicates},
         {"seconds_per_query", since(t) / static_cast<double>(queries.size())},
         {"mean_reported", static_cast<double>(n.reported) / static_cast<double>(queries.size())}});
  }
}

}  // namespace

json atlasSection(const Run& r) {
  openvdb::initialize();
  json rows = json::array();
  for (const Workload* w : {&r.w.bunny, &r.w.wild})
    workloadRows(r.mode, *w, rows);
  return rows;
}

}  // namespace pbvo::bench
