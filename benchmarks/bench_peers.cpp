// Section "peers": field-value throughput of every structure (Blinn, normalised, as VTK computes
// it) and raw candidate searches (no exact filter, no kernel) of nanoflann, OpenVDB's
// ParticleAtlas and brute force, on the peers' workload; also writes the queries, the points and
// our values for benchmarks/vtk_peer.py.
#include <openvdb/tools/ParticleAtlas.h>
#include <tbb/global_control.h>

#include <fstream>
#include <nanoflann.hpp>

#include "atlas_particles.hpp"
#include "bench.hpp"
#include "pbvo/field/blend.hpp"
#include "pbvo/field/kernel.hpp"
#include "pbvo/field/point_field.hpp"
#include "pbvo/index/influence.hpp"

namespace pbvo::bench {

namespace {

// nanoflann's dataset adaptor over a point set.
struct NanoflannCloud {
  const pbvo::PointSet* ps;
  std::size_t kdtree_get_point_count() const { return ps->size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const {
    return ps->position(i)[static_cast<int>(d)];
  }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};

// The input of benchmarks/vtk_peer.py: peer-queries.csv (x,y,z) and peer-points.csv (x,y,z,v).
void writePeerInputs(const fs::path& dir, const Workload& w, const std::vector<Vec3d>& queries) {
  std::ofstream os(dir / "peer-queries.csv");
  os.precision(17);
  for (const Vec3d& q : queries)
    os << q.x << "," << q.y << "," << q.z << "\n";
  std::ofstream ps(dir / "peer-points.csv");
  ps.precision(17);
  for (std::size_t i = 0; i < w.points->size(); ++i) {
    const Vec3d& p = w.points->position(i);
    ps << p.x << "," << p.y << "," << p.z << "," << w.points->value(i) << "\n";
  }
}

// Our field values with structure `spec`, single-threaded; the octree's are written to
// peer-pbvo-values.csv for the comparison with VTK's.
json fieldRow(const fs::path& dir, const Workload& w, const std::string& spec, double beta,
              const std::vector<Vec3d>& queries) {
  std::shared_ptr<const pbvo::InfluenceIndex> index = pbvo::makeIndex(w.points, spec);
  // Ours, as VTK computes it: Blinn exp(-beta u^2) with beta = sharpness^2, weights normalised
  // (Eq. 2 with eta = 0), one radius for every point.
  const pbvo::PointField field(index, pbvo::BlinnKernel(beta), pbvo::Blend::normalized(0.0));
  std::vector<double> v(queries.size());
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  const auto t = Clock::now();
  pbvo::QueryContext c;
  for (std::size_t k = 0; k < queries.size(); ++k)
    v[k] = field.value(queries[k], c);
  const double s = since(t);
  if (spec == "octree") {
    std::ofstream os(dir / "peer-pbvo-values.csv");
    os.precision(17);
    for (const double x : v)
      os << x << "\n";
  }
  return {{"implementation", "pbvo " + spec},
          {"what", "field value (Blinn, normalised)"},
          {"queries_per_second", static_cast<double>(queries.size()) / s}};
}

// The row of a raw search: `found` results of `queries` searches that took `seconds`.
json rawRow(const std::string& implementation, const std::string& what, std::size_t queries,
            double seconds, std::size_t found) {
  return {{"implementation", implementation},
          {"what", what},
          {"queries_per_second", static_cast<double>(queries) / seconds},
          {"mean_found", static_cast<double>(found) / static_cast<double>(queries)}};
}

json nanoflannRow(const pbvo::PointSet& ps, double R, const std::vector<Vec3d>& queries) {
  const NanoflannCloud cloud{&ps};
  using Tree =
      nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, NanoflannCloud>,
                                          NanoflannCloud, 3, std::uint32_t>;
  const auto t0 = Clock::now();
  Tree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  const double build = since(t0);
  std::vector<std::pair<std::uint32_t, double>> matches;
  std::size_t found = 0;
  const auto t = Clock::now();
  for (const Vec3d& q : queries) {
    const double qp[3] = {q.x, q.y, q.z};
    found += tree.radiusSearch(qp, R * R, matches, nanoflann::SearchParams(32, 0, false));
  }
  json row =
      rawRow("nanoflann 1.4 radiusSearch", "raw: points within R", queries.size(), since(t), found);
  row["build_seconds"] = build;
  return row;
}

json atlasRow(const pbvo::PointSet& ps, double R, const std::vector<Vec3d>& queries) {
  openvdb::initialize();
  const AtlasParticles particles{&ps};
  const auto t0 = Clock::now();
  const auto atlas = openvdb::tools::ParticleIndexAtlas::create(particles, R);
  const double build = since(t0);
  openvdb::tools::ParticleIndexAtlas::Iterator it(*atlas);
  std::size_t found = 0;
  const auto t = Clock::now();
  for (const Vec3d& q : queries) {
    it.worldSpaceSearchAndUpdate(openvdb::Vec3d(q.x, q.y, q.z), 0.0, particles);
    found += it.size();
  }
  json row = rawRow("OpenVDB 10 ParticleAtlas iterator",
                    "raw: particles whose ball (radius R) holds q, duplicates included",
                    queries.size(), since(t), found);
  row["build_seconds"] = build;
  return row;
}

json bruteRow(const pbvo::PointSet& ps, double R, const std::vector<Vec3d>& queries) {
  std::size_t found = 0;
  const std::vector<Vec3d> positions = ps.copyPositions();
  const auto t = Clock::now();
  for (const Vec3d& q : queries)
    for (const Vec3d& p : positions)
      found += pbvo::distance2(q, p) < R * R;
  return rawRow("brute force", "raw: points within R", queries.size(), since(t), found);
}

}  // namespace

json peersSection(const Run& r) {
  const Workload& w = r.w.peer;
  const auto queries = cameraSamples(*w.points, r.mode.queries);
  writePeerInputs(r.dir, w, queries);
  json rows = json::array();
  for (const std::string& spec : structures())
    rows.push_back(fieldRow(r.dir, w, spec, kPeerBeta, queries));
  // The peer libraries' own searches within R, single-threaded as ours.
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  rows.push_back(nanoflannRow(*w.points, kPeerRadius, queries));
  rows.push_back(atlasRow(*w.points, kPeerRadius, queries));
  rows.push_back(bruteRow(*w.points, kPeerRadius, queries));
  return rows;
}

}  // namespace pbvo::bench
