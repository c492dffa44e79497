// One `auto` rule: for the same cloud and the same job the scene loader (`index: auto`),
// pbvo-probe (`--index auto`) and autoIndexName choose the same structure, from 10^3 to 10^7
// points and with radii spread beyond the rule's factor; and a scene's job is its render.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pbvo/pbvo.hpp"
#include "sanitized.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using pbvo::Vec3d;

struct Cloud {
  std::string name;
  std::size_t points;
  bool onSphere;       // else uniform in a ball
  double radiusRatio;  // 1: one radius; else radii log-uniform over this factor
};

void PrintTo(const Cloud& c, std::ostream* os) {
  *os << c.name;
}

// The cloud at the benchmarks' constant density (10^4 points per unit ball, as pbvo-bench's
// ball-scaled workloads), r = 0.1; spread radii in [0.1 / ratio, 0.1].
pbvo::PointSet makeCloud(const Cloud& c) {
  const double extent = std::cbrt(static_cast<double>(c.points) / 1e4);
  std::vector<Vec3d> p = c.onSphere ? pbvo::randomPointsOnSphere(c.points, 11, extent)
                                    : pbvo::randomPointsInBall(c.points, 12, extent);
  std::vector<double> r(p.size(), 0.1);
  if (c.radiusRatio != 1) {
    pbvo::UniformRandom rnd(13);
    for (double& x : r)
      x = 0.1 * std::pow(c.radiusRatio, -rnd.next());
    r[0] = 0.1, r[1] = 0.1 / c.radiusRatio;  // the full span
  }
  return pbvo::PointSet(std::move(p), std::move(r), std::vector<double>(c.points, 1));
}

class AutoIndex : public testing::TestWithParam<Cloud> {};

TEST_P(AutoIndex, SceneLoaderAndProbeChooseTheSameStructure) {
  const Cloud& c = GetParam();
#ifdef PBVO_TEST_SANITIZED
  if (c.points >= 10000000)
    GTEST_SKIP() << "10^7 points (an ~8 s octree build per path, ~1 GB) are left to the "
                    "unsanitized suite";
#endif
  const fs::path dir = pbvo::test::scratchDir("index-auto-" + c.name);
  const fs::path file = dir / "cloud.ply";
  // Three jobs: the probe's 2 queries, a scene told 10^9 queries, and the scene's own camera.
  constexpr double kSceneQueries = 1e9;
  std::string forProbe, forScene;
  {
    const pbvo::PointSet cloud = makeCloud(c);
    forProbe = pbvo::autoIndexName(cloud, 2);
    forScene = pbvo::autoIndexName(cloud, kSceneQueries);
    pbvo::writePointSetPly(file.string(), cloud);
  }
  // One radius is given on both paths as a number; spread radii come from the file.
  const std::string radius = c.radiusRatio == 1 ? "0.1" : "";

  std::string fromScene;
  {
    std::ofstream(dir / "scene.yaml")
        << "objects:\n  cloud: {type: points, file: cloud.ply, index: auto"
        << (radius.empty() ? "" : ", radius: " + radius) << "}\nscene: cloud\n";
    pbvo::SceneOptions told;
    told.job.queries = kSceneQueries;
    const auto scene = pbvo::Scene::load((dir / "scene.yaml").string(), told);
    ASSERT_EQ(scene->stats().indexes.size(), 1u);
    fromScene = scene->stats().indexes[0].stats.name;
    EXPECT_EQ(scene->stats().indexes[0].autoExpectedQueries, kSceneQueries);
  }
  {
    // Its own job: the estimate is reported, and the choice is the rule's for it.
    const auto scene = pbvo::Scene::load((dir / "scene.yaml").string());
    const auto& built = scene->stats().indexes.at(0);
    EXPECT_GT(built.autoExpectedQueries, 0);
    const pbvo::PointSet cloud = makeCloud(c);
    EXPECT_EQ(built.stats.name, pbvo::autoIndexName(cloud, built.autoExpectedQueries));
  }

  std::ofstream(dir / "queries.csv") << "x,y,z\n0,0,0\n0.05,0,0\n";
  const fs::path stats = dir / "stats.json", err = dir / "stderr.txt";
  const std::string cmd = std::string(PBVO_PROBE_EXE) + " --points '" + file.string() + "'" +
                          (radius.empty() ? "" : " --radius " + radius) +
                          " --index auto --queries '" + (dir / "queries.csv").string() +
                          "' --stats '" + stats.string() + "' > /dev/null 2> '" + err.string() +
                          "'";
  const int status = std::system(cmd.c_str());
  std::stringstream probeErr;
  probeErr << std::ifstream(err).rdbuf();
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd << "\n" << probeErr.str();
  const auto probeStats = nlohmann::json::parse(std::ifstream(stats));
  ASSERT_EQ(probeStats["index"]["built"].size(), 1u);
  const std::string fromProbe = probeStats["index"]["built"][0]["name"];

  EXPECT_EQ(fromScene, forScene);
  EXPECT_EQ(fromProbe, forProbe);
  EXPECT_EQ(probeStats["index"]["built"][0]["auto_expected_queries"], 2);
  std::cout << c.name << ": scene loader (10^9 queries) " << fromScene << ", pbvo-probe (2 queries) "
            << fromProbe << ", autoIndexName " << forScene << " and " << forProbe << "\n";
  fs::remove_all(dir);  // up to 0.4 GB
}

// The clouds cover the table's sizes and a radius spread beyond the VDB grid's factor.
INSTANTIATE_TEST_SUITE_P(Clouds, AutoIndex,
                         testing::Values(Cloud{"sphere_1e3", 1000, true, 1},
                                         Cloud{"sphere_1e5", 100000, true, 1},
                                         Cloud{"ball_1e6", 1000000, false, 1},
                                         Cloud{"ball_1e7", 10000000, false, 1},
                                         Cloud{"ball_1e5_radii_x40", 100000, false, 40}),
                         [](const testing::TestParamInfo<Cloud>& info) { return info.param.name; });

}  // namespace
