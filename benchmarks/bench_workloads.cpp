// The workloads of pbvo-bench: Table 1's seeded clouds, the Stanford bunny, points extracted from
// the skull volume, a cloud of wildly varying radii, balls of constant density for scaling, and
// the peers' bunny of one radius.
#include <cmath>

#include "bench.hpp"
#include "pbvo/core/generators.hpp"
#include "pbvo/field/extract.hpp"
#include "pbvo/points/point_io.hpp"
#include "pbvo/volume/volume.hpp"

namespace pbvo::bench {

namespace {

std::shared_ptr<const pbvo::PointSet> withRadius(std::vector<Vec3d> p, double r) {
  const std::size_t n = p.size();
  return std::make_shared<const pbvo::PointSet>(std::move(p), std::vector<double>(n, r),
                                                std::vector<double>(n, 1.0));
}

// A generated cloud, written to dir/name.ply (once: the file depends on the seed alone).
Workload synthetic(const fs::path& dir, const std::string& name,
                   std::shared_ptr<const pbvo::PointSet> ps, const std::string& note) {
  const std::string file = (dir / (name + ".ply")).string();
  if (!fs::exists(file)) pbvo::writePointSetPly(file, *ps);
  return {name, file, "{from: radius}", std::move(ps), note};
}

// Table 1's generators (seeded), r = 0.1 in the unit sphere as for Table 2.
std::vector<Workload> tableOneClouds(const Mode& m, const fs::path& work) {
  std::vector<Workload> clouds;
  for (const std::size_t n : m.table1 ? std::vector<std::size_t>{10, 100, 1000, 10000}
                                      : std::vector<std::size_t>{1000, 10000}) {
    clouds.push_back(synthetic(work, "sphere-" + std::to_string(n),
                               withRadius(pbvo::randomPointsOnSphere(n, 1), 0.1),
                               "uniform on the unit sphere, r = 0.1"));
    clouds.push_back(synthetic(work, "ball-" + std::to_string(n),
                               withRadius(pbvo::randomPointsInBall(n, 2), 0.1),
                               "uniform in the unit ball, r = 0.1"));
  }
  return clouds;
}

Workload bunnyCloud(const std::string& data) {
  pbvo::PointLoadOptions bo;
  bo.radius =
      pbvo::AttributeSource::property("confidence", pbvo::LinearMap::make(0, 1, 0.002, 0.006));
  const std::string bunnyFile = (fs::path(data) / "stanford-bunny" / "bun_zipper.ply").string();
  return {"bunny", bunnyFile, "{from: confidence, map: [0, 1, 0.002, 0.006]}",
          std::make_shared<const pbvo::PointSet>(pbvo::loadPointSet(bunnyFile, bo)),
          "Stanford bunny, 35947 points, r from confidence in [0.002, 0.006]"};
}

Workload skullCloud(const std::string& data, const fs::path& work) {
  const auto skullVolume =
      pbvo::VolumeData::load((fs::path(data) / "cgal" / "images" / "skull_2.9.inr").string());
  pbvo::ExtractOptions eo;
  eo.iso = 40;
  eo.isoPercent = true;
  eo.epsilonPercent = 10;
  eo.radius = 4;
  const std::string skullFile = (work / "skull-extracted.vdb").string();
  const pbvo::ExtractResult ex = pbvo::extractPoints(*skullVolume, eo);
  pbvo::writePointSetVdb(skullFile, ex.points);
  return {"skull-extracted", skullFile, "{from: pscale}",
          std::make_shared<const pbvo::PointSet>(ex.points),
          "skull_2.9.inr voxels in [40%, 50%] of the range, r = 4 voxels"};
}

Workload wildRadiiCloud(const fs::path& work) {
  pbvo::UniformRandom wr(12);
  std::vector<Vec3d> wp(20000);
  std::vector<double> wrad(wp.size());
  for (std::size_t i = 0; i < wp.size(); ++i) {
    wp[i] = {wr.next(), wr.next(), wr.next()};
    wrad[i] = std::pow(10.0, -4 + 3 * wr.next());
  }
  return synthetic(
      work, "wild-radii",
      std::make_shared<const pbvo::PointSet>(wp, wrad, std::vector<double>(wp.size(), 1.0)),
      "20000 points in the unit cube, radii log-uniform in [1e-4, 1e-1]");
}

std::vector<Workload> scalingClouds(const Mode& m, const fs::path& work) {
  std::vector<Workload> clouds;
  for (const std::size_t n : m.scaling) {
    // Constant density: the ball's radius grows as n^(1/3) (10^4 points per unit ball).
    const double R = std::cbrt(static_cast<double>(n) / 1e4);
    clouds.push_back(synthetic(work, "ball-scaled-" + std::to_string(n),
                               withRadius(pbvo::randomPointsInBall(n, 3, R), 0.1),
                               "uniform in a ball of radius (n/10^4)^(1/3), r = 0.1"));
  }
  return clouds;
}

// The peers' workload: a constant radius so that VTK's Gaussian kernel (one radius) computes the
// same field, and values varying over the bunny (v = 0.5 + 0.25 (sin 50x + cos 50y)) so that
// agreement means something.
Workload peerCloud(const Workload& bunny, const fs::path& work) {
  std::vector<Vec3d> p = bunny.points->copyPositions();
  std::vector<double> v(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    v[i] = 0.5 + 0.25 * (std::sin(50 * p[i].x) + std::cos(50 * p[i].y));
  return synthetic(
      work, "bunny-r0.004",
      std::make_shared<const pbvo::PointSet>(p, std::vector<double>(p.size(), kPeerRadius), v),
      "bunny points, r = 0.004, v = 0.5 + 0.25 (sin 50x + cos 50y)");
}

}  // namespace

Workloads prepareWorkloads(const Mode& m, const std::string& data, const fs::path& work) {
  Workloads w;
  w.table1 = tableOneClouds(m, work);
  w.bunny = bunnyCloud(data);
  w.skull = skullCloud(data, work);
  w.wild = wildRadiiCloud(work);
  w.scaling = scalingClouds(m, work);
  w.peer = peerCloud(w.bunny, work);
  return w;
}

}  // namespace pbvo::bench
