// pbvo-make-cloud: the seeded synthetic workloads of the benchmarks (the paper's Table 1/2
// random clouds), and query sets sampled around a point file's points.
#include <CLI/CLI.hpp>
#include <cmath>
#include <fstream>
#include <iostream>

#include "pbvo/pbvo.hpp"

int main(int argc, char** argv) {
  CLI::App app{"pbvo-make-cloud: write a seeded random point cloud (PLY) or a query set (CSV)"};
  app.require_subcommand(1);
  std::string kind = "sphere", out;
  std::size_t n = 10000;
  std::uint64_t seed = 1;
  double radius = 0.14;
  double rmin = 1e-8;
  auto* cloud = app.add_subcommand(
      "cloud",
      "n points on (sphere) or in (ball) the unit sphere, all at the origin (coincident), or in "
      "the unit cube with log-uniform radii in [--rmin, --radius] (radii)");
  cloud->add_option("--kind", kind, "sphere | ball | coincident | radii")->capture_default_str();
  cloud->add_option("--rmin", rmin, "Smallest radius for --kind radii")->capture_default_str();
  cloud->add_option("--n", n, "Number of points")->capture_default_str();
  cloud->add_option("--seed", seed, "Random seed")->capture_default_str();
  cloud->add_option("--radius", radius, "Radius of influence of every point")
      ->capture_default_str();
  cloud->add_option("-o,--out", out, "Output .ply")->required();

  std::string points;
  double jitter = 1.5;
  auto* queries = app.add_subcommand("queries", "n positions around the points of a point file");
  queries->add_option("--points", points, "Point file")->required();
  queries->add_option("--n", n, "Number of queries")->capture_default_str();
  queries->add_option("--seed", seed, "Random seed")->capture_default_str();
  queries->add_option("--radius", radius, "Offsets are uniform in a cube of +-jitter*radius")
      ->capture_default_str();
  queries->add_option("--jitter", jitter, "Offset scale")->capture_default_str();
  queries->add_option("-o,--out", out, "Output .csv")->required();
  CLI11_PARSE(app, argc, argv);

  try {
    if (*cloud) {
      std::vector<pbvo::Vec3d> p;
      std::vector<double> r(n, radius);
      if (kind == "sphere") {
        p = pbvo::randomPointsOnSphere(n, seed);
      } else if (kind == "ball") {
        p = pbvo::randomPointsInBall(n, seed);
      } else if (kind == "coincident") {
        p.assign(n, pbvo::Vec3d{});
      } else if (kind == "radii") {
        if (!(rmin > 0 && rmin <= radius)) throw pbvo::Error("--rmin must be in (0, --radius]");
        pbvo::UniformRandom rnd(seed);
        p.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
          p[i] = {rnd.next(), rnd.next(), rnd.next()};
          r[i] = rmin * std::pow(radius / rmin, rnd.next());
        }
      } else {
        throw pbvo::Error("--kind must be sphere, ball, coincident or radii");
      }
      pbvo::writePointSetPly(
          out, pbvo::PointSet(std::move(p), std::move(r), std::vector<double>(n, 1.0)));
    } else {
      pbvo::PointLoadOptions o;
      o.radius = pbvo::AttributeSource::constant(radius);
      const pbvo::PointSet ps = pbvo::loadPointSet(points, o);
      pbvo::UniformRandom rnd(seed);
      pbvo::writeFileAtomically(out, [&](std::ostream& os) {
        os << "x,y,z\n";
        for (std::size_t i = 0; i < n; ++i) {
          const pbvo::Vec3d& c = ps.position(static_cast<std::size_t>(rnd.next() * ps.size()));
          const pbvo::Vec3d q =
              c + pbvo::Vec3d{rnd.next() - 0.5, rnd.next() - 0.5, rnd.next() - 0.5} *
                      (2 * jitter * radius);
          os << pbvo::formatDouble(q.x) << "," << pbvo::formatDouble(q.y) << ","
             << pbvo::formatDouble(q.z) << "\n";
        }
      });
    }
  } catch (const std::exception& e) {
    std::cerr << "pbvo-make-cloud: error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
