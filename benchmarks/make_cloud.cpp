// pbvo-make-cloud: the seeded synthetic workloads of the benchmarks: the paper's Table 1/2
// random clouds, large clouds (10^6 to 10^8 points) on a mesh, in a ball or on a sphere with
// radii from the sampling density, and query sets sampled around a point file's points.
#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "cloud_kinds.hpp"
#include "cloud_ply.hpp"
#include "pbvo/pbvo.hpp"
#include "tool_main.hpp"

namespace {

struct CloudOptions {
  std::string kind = "sphere", out, mesh;
  std::size_t n = 10000;
  std::uint64_t seed = 1;
  double radius = 0.14;
  double rmin = 1e-8;
  double neighbours = 13;
  double spread = 4;
  int threads = 0;
};

// The kinds of the paper's tables: built in memory with a given radius, double precision.
void writeTableCloud(const CloudOptions& o) {
  std::vector<pbvo::Vec3d> p;
  std::vector<double> r(o.n, o.radius);
  if (o.kind == "sphere") {
    p = pbvo::randomPointsOnSphere(o.n, o.seed);
  } else if (o.kind == "ball") {
    p = pbvo::randomPointsInBall(o.n, o.seed);
  } else if (o.kind == "coincident") {
    p.assign(o.n, pbvo::Vec3d{});
  } else {
    if (!(o.rmin > 0 && o.rmin <= o.radius)) throw pbvo::Error("--rmin must be in (0, --radius]");
    pbvo::UniformRandom rnd(o.seed);
    p.resize(o.n);
    for (std::size_t i = 0; i < o.n; ++i) {
      p[i] = {rnd.next(), rnd.next(), rnd.next()};
      r[i] = o.rmin * std::pow(o.radius / o.rmin, rnd.next());
    }
  }
  pbvo::writePointSetPly(o.out,
                         pbvo::PointSet(std::move(p), std::move(r), std::vector<double>(o.n, 1.0)));
}

// The large kinds: radii from the density, streamed in float chunks (cloud_ply.hpp).
void writeDensityCloud(const CloudOptions& o) {
  namespace cloud = pbvo::cloud;
  if (!(o.neighbours > 0 && std::isfinite(o.neighbours)))
    throw pbvo::Error("--neighbours must be a number > 0, got " + pbvo::formatDouble(o.neighbours));
  const std::string common = "n=" + std::to_string(o.n) +
                             " neighbours=" + pbvo::formatDouble(o.neighbours) +
                             " seed=" + std::to_string(o.seed);
  const pbvo::tools::ThreadLimit threads(o.threads);
  if (o.kind == "mesh") {
    if (o.mesh.empty()) throw pbvo::Error("--kind mesh needs --mesh FILE");
    const cloud::SurfaceSampler surface(o.mesh);
    const double radius = cloud::surfaceDensityRadius(o.neighbours, surface.area(), o.n);
    const std::string name = std::filesystem::path(o.mesh).filename().string();
    cloud::writeCloudPly(o.out, o.n,
                         {"pbvo-make-cloud kind=mesh mesh=" + name + " " + common,
                          "area=" + pbvo::formatDouble(surface.area()) +
                              " triangles=" + std::to_string(surface.triangleCount()) +
                              " radius=" + pbvo::formatDouble(radius)},
                         surface.sampler(o.seed, radius));
  } else if (o.kind == "volume") {
    const double radius = cloud::ballDensityRadius(o.neighbours, o.n);
    cloud::writeCloudPly(
        o.out, o.n,
        {"pbvo-make-cloud kind=volume " + common, "radius=" + pbvo::formatDouble(radius)},
        cloud::ballSampler(o.seed, radius));
  } else {
    if (!(o.spread >= 1 && std::isfinite(o.spread)))
      throw pbvo::Error("--spread must be a number >= 1, got " + pbvo::formatDouble(o.spread));
    const double radius = cloud::surfaceDensityRadius(o.neighbours, 4 * std::numbers::pi, o.n);
    cloud::writeCloudPly(
        o.out, o.n,
        {"pbvo-make-cloud kind=spread " + common + " spread=" + pbvo::formatDouble(o.spread),
         "geometric_mean_radius=" + pbvo::formatDouble(radius)},
        cloud::spreadSampler(o.seed, radius, o.spread));
  }
}

void writeCloud(const CloudOptions& o, const CLI::App& cmd) {
  const bool table =
      o.kind == "sphere" || o.kind == "ball" || o.kind == "coincident" || o.kind == "radii";
  const bool density = o.kind == "mesh" || o.kind == "volume" || o.kind == "spread";
  if (!table && !density)
    throw pbvo::Error(
        "--kind must be sphere, ball, coincident, radii, mesh, volume or spread, got '" + o.kind +
        "'");
  // An option the kind ignores is a mistake in the command line: say so rather than surprise.
  auto only = [&](const char* option, bool applies, const char* kinds) {
    if (cmd.count(option) > 0 && !applies)
      throw pbvo::Error(std::string(option) + " applies to --kind " + kinds + " only");
  };
  only("--radius", table, "sphere, ball, coincident and radii");
  only("--rmin", o.kind == "radii", "radii");
  only("--neighbours", density, "mesh, volume and spread");
  only("--mesh", o.kind == "mesh", "mesh");
  only("--spread", o.kind == "spread", "spread");
  only("--threads", density, "mesh, volume and spread");
  // pbvo's readers hold at most 2^32 - 2 points (lib/src/points/point_io.cpp).
  constexpr std::size_t kMaxPoints = std::numeric_limits<std::uint32_t>::max() - 1;
  if (o.n == 0 || o.n > kMaxPoints)
    throw pbvo::Error("--n must be in [1, " + std::to_string(kMaxPoints) + "], got " +
                      std::to_string(o.n));
  if (table)
    writeTableCloud(o);
  else
    writeDensityCloud(o);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pbvo-make-cloud: write a seeded random point cloud (PLY) or a query set (CSV)"};
  app.require_subcommand(1);
  CloudOptions o;
  auto* cloud = app.add_subcommand(
      "cloud",
      "n points with a given --radius on (sphere) or in (ball) the unit sphere, all at the origin "
      "(coincident), or in the unit cube with log-uniform radii in [--rmin, --radius] (radii); "
      "or, streamed in bounded memory for 10^6 to 10^8 points, with radii from the sampling "
      "density: uniform on the surface of --mesh (mesh), in the unit ball (volume), or on the "
      "unit sphere with log-uniform radii (spread). The streamed kinds write binary float "
      "x y z radius value, a smooth value in [0.5, 1] and a colour (uchar red green blue) from "
      "the surface normal (mesh, spread) or the position (volume); the file depends on --seed "
      "only, not on --threads");
  cloud->add_option("--kind", o.kind, "sphere | ball | coincident | radii | mesh | volume | spread")
      ->capture_default_str();
  cloud->add_option("--rmin", o.rmin, "Smallest radius for --kind radii")->capture_default_str();
  cloud->add_option("--n", o.n, "Number of points")->capture_default_str();
  cloud->add_option("--seed", o.seed, "Random seed")->capture_default_str();
  cloud
      ->add_option("--radius", o.radius,
                   "Radius of influence of every point (sphere, ball, coincident, radii)")
      ->capture_default_str();
  cloud
      ->add_option("--neighbours", o.neighbours,
                   "K (mesh, volume, spread): the radius makes a ball around a point hold about "
                   "K points: mesh r = sqrt(K A / (pi N)) with A the mesh area, volume "
                   "r = cbrt(K / N), spread the geometric mean r = sqrt(4 K / N)")
      ->capture_default_str();
  cloud->add_option("--mesh", o.mesh, "Triangle or polygon mesh to sample (--kind mesh)");
  cloud
      ->add_option("--spread", o.spread,
                   "F >= 1 (--kind spread): radii are log-uniform in [r / sqrt(F), r sqrt(F)]")
      ->capture_default_str();
  pbvo::tools::addThreadsOption(*cloud, o.threads);
  cloud->add_option("-o,--out", o.out, "Output .ply")->required();

  std::string points;
  double jitter = 1.5;
  auto* queries = app.add_subcommand("queries", "n positions around the points of a point file");
  queries->add_option("--points", points, "Point file")->required();
  queries->add_option("--n", o.n, "Number of queries")->capture_default_str();
  queries->add_option("--seed", o.seed, "Random seed")->capture_default_str();
  queries->add_option("--radius", o.radius, "Offsets are uniform in a cube of +-jitter*radius")
      ->capture_default_str();
  queries->add_option("--jitter", jitter, "Offset scale")->capture_default_str();
  queries->add_option("-o,--out", o.out, "Output .csv")->required();

  return pbvo::tools::toolMain("pbvo-make-cloud", app, argc, argv, [&] {
    if (*cloud) {
      writeCloud(o, *cloud);
      return 0;
    }
    pbvo::PointLoadOptions load;
    load.radius = pbvo::AttributeSource::constant(o.radius);
    const pbvo::PointSet ps = pbvo::loadPointSet(points, load);
    pbvo::UniformRandom rnd(o.seed);
    pbvo::writeFileAtomically(o.out, [&](std::ostream& os) {
      os << "x,y,z\n";
      for (std::size_t i = 0; i < o.n; ++i) {
        const pbvo::Vec3d& c = ps.position(static_cast<std::size_t>(rnd.next() * ps.size()));
        const pbvo::Vec3d q =
            c + pbvo::Vec3d{rnd.next() - 0.5, rnd.next() - 0.5, rnd.next() - 0.5} *
                    (2 * jitter * o.radius);
        os << pbvo::formatDouble(q.x) << "," << pbvo::formatDouble(q.y) << ","
           << pbvo::formatDouble(q.z) << "\n";
      }
    });
    return 0;
  });
}
