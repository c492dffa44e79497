// pbvo-extract's selection against a brute-force count over the skull's voxels, the automatic
// rules, and exact .vdb/.ply round trips of the extracted points.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "pbvo/pbvo.hpp"
#include "project_scenes.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using Dir = pbvo::ExtractOptions::Direction;

// The skull's float voxels straight from the file (256-byte header, little-endian).
std::vector<float> skullVoxels() {
  std::ifstream is(pbvo::test::dataFile("cgal/images/skull_2.9.inr"), std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
  std::vector<float> v(64 * 64 * 64);
  std::memcpy(v.data(), bytes.data() + 256, v.size() * 4);
  return v;
}

TEST(Extract, CountsEqualABruteForceCountOverTheVoxels) {
  const auto volume = pbvo::VolumeData::load(pbvo::test::dataFile("cgal/images/skull_2.9.inr"));
  const std::vector<float> voxels = skullVoxels();
  const double vmin = *std::min_element(voxels.begin(), voxels.end());
  const double vmax = *std::max_element(voxels.begin(), voxels.end());
  const double exactValue = voxels[32 + 64 * (32 + 64 * 32)];  // ε = 0 needs a value that occurs
  struct Case {
    double iso;
    bool percent;
    double eps;
    Dir dir;
  };
  const std::vector<Case> cases = {
      {40, true, 5, Dir::Above},          {40, true, 5, Dir::Below},
      {40, true, 0, Dir::Above},          {exactValue, false, 0, Dir::Above},
      {exactValue, false, 0, Dir::Below}, {40, true, 100, Dir::Above},
      {40, true, 100, Dir::Below},        {10, true, 20, Dir::Above},
      {90, true, 1, Dir::Below},          {0, true, 100, Dir::Above}};
  for (const Case& c : cases) {
    const double tau = c.percent ? vmin + c.iso / 100 * (vmax - vmin) : c.iso;
    const double eps = c.eps / 100 * (vmax - vmin);
    const double lo = c.dir == Dir::Above ? tau : tau - eps,
                 hi = c.dir == Dir::Above ? tau + eps : tau;
    std::size_t expected = 0;
    for (const float v : voxels)
      expected += v >= lo && v <= hi;
    pbvo::ExtractOptions o;
    o.iso = c.iso;
    o.isoPercent = c.percent;
    o.epsilonPercent = c.eps;
    o.direction = c.dir;
    SCOPED_TRACE("iso " + std::to_string(c.iso) + (c.percent ? "%" : "") + " eps " +
                 std::to_string(c.eps) + "%");
    if (expected == 0) {
      EXPECT_THROW(pbvo::extractPoints(*volume, o), pbvo::Error);
      continue;
    }
    const pbvo::ExtractResult r = pbvo::extractPoints(*volume, o);
    EXPECT_EQ(r.points.size(), expected);
    // Every point is a selected voxel, once.
    std::vector<std::size_t> ids;
    for (std::size_t i = 0; i < r.points.size(); ++i) {
      const pbvo::Vec3d& p = r.points.position(i);
      const std::size_t id = static_cast<std::size_t>(p.x + 64 * (p.y + 64 * p.z));
      ASSERT_EQ(static_cast<float>(r.points.value(i)), voxels[id]);
      ids.push_back(id);
    }
    std::sort(ids.begin(), ids.end());
    EXPECT_EQ(std::unique(ids.begin(), ids.end()), ids.end());
  }
}

TEST(Extract, AutomaticDirectionAndRadius) {
  const auto skull = pbvo::VolumeData::load(pbvo::test::dataFile("cgal/images/skull_2.9.inr"));
  pbvo::ExtractOptions o;
  o.iso = 40;
  o.isoPercent = true;
  o.epsilonPercent = 5;
  const pbvo::ExtractResult r = pbvo::extractPoints(*skull, o);
  EXPECT_TRUE(r.directionAutomatic);
  EXPECT_EQ(r.direction, Dir::Above);  // the CT's outside (air) is darker than bone
  EXPECT_LT(r.boundaryMedian, r.tau);
  // r = max(4, 2 (V/N)^(1/3)) over the extracted voxels' bounding box, recomputed here.
  pbvo::Box3d box;
  for (const pbvo::Vec3d& p : r.points.copyPositions())
    box.expand(p);
  const double v =
      (box.hi.x - box.lo.x + 1) * (box.hi.y - box.lo.y + 1) * (box.hi.z - box.lo.z + 1);
  EXPECT_NEAR(r.radiusVoxels, std::max(4.0, 2 * std::cbrt(v / r.points.size())), 1e-12);
  EXPECT_EQ(r.points.radius(0), static_cast<float>(r.radiusVoxels));  // radii are float
  // An inverted volume (bright outside): below.
  std::vector<float> inverted = skullVoxels();
  for (float& x : inverted)
    x = 6.0f - x;
  const auto inv = pbvo::VolumeData::fromDense({64, 64, 64}, inverted, {1, 1, 1}, "inverted");
  const pbvo::ExtractResult ri = pbvo::extractPoints(*inv, o);
  EXPECT_EQ(ri.direction, Dir::Below);
  o.radius = 2.5;
  o.normalizedValue = true;
  const pbvo::ExtractResult rn = pbvo::extractPoints(*skull, o);
  EXPECT_EQ(rn.points.radius(0), 2.5);
  for (const double x : rn.points.copyValues()) {
    ASSERT_GE(x, 0.0);
    ASSERT_LE(x, 1.0);
  }
  o.epsilonPercent = 120;
  EXPECT_THROW(pbvo::extractPoints(*skull, o), pbvo::Error);
}

std::vector<std::array<double, 5>> sortedRows(const pbvo::PointSet& ps) {
  std::vector<std::array<double, 5>> rows;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const pbvo::Vec3d& p = ps.position(i);
    rows.push_back({p.x, p.y, p.z, ps.radius(i), ps.value(i)});
  }
  std::sort(rows.begin(), rows.end());
  return rows;
}

TEST(Extract, VdbAndPlyRoundTripsAreExact) {
  const auto dir = pbvo::test::scratchDir("extract-roundtrip");
  const auto skull = pbvo::VolumeData::load(pbvo::test::dataFile("cgal/images/skull_2.9.inr"));
  pbvo::ExtractOptions o;
  o.iso = 40;
  o.isoPercent = true;
  o.epsilonPercent = 10;
  const pbvo::ExtractResult r = pbvo::extractPoints(*skull, o);
  // The .vdb stores float attributes: compare against the float-rounded originals.
  std::vector<double> radii(r.points.copyRadii()), values(r.points.copyValues());
  for (double& x : radii)
    x = static_cast<float>(x);
  for (double& x : values)
    x = static_cast<float>(x);
  const pbvo::PointSet asFloat(r.points.copyPositions(), radii, values);
  const std::string vdb = (dir / "skull.vdb").string(), ply = (dir / "skull.ply").string();
  pbvo::writePointSetVdb(vdb, r.points);
  pbvo::writePointSetPly(ply, r.points);
  const pbvo::PointSet fromVdb =
      pbvo::loadPointSet(vdb, {});  // pscale and value mapped automatically
  const pbvo::PointSet fromPly = pbvo::loadPointSet(ply, {});  // radius and value likewise
  EXPECT_EQ(fromVdb.size(), r.points.size());
  EXPECT_TRUE(sortedRows(fromVdb) == sortedRows(asFloat))
      << "the .vdb round trip changed a position or attribute";
  EXPECT_TRUE(sortedRows(fromPly) == sortedRows(r.points))
      << "the .ply round trip changed a position or attribute";
  // Colours (Cd) too.
  const pbvo::PointSet coloured({{1, 2, 3}, {4, 5, 6}}, {1, 2}, {0.5, 0.25},
                                {{1, 0, 0}, {0, 0.5f, 1}});
  pbvo::writePointSetVdb((dir / "c.vdb").string(), coloured);
  pbvo::PointLoadOptions lo;
  lo.color.kind = pbvo::ColorSource::Kind::Properties;
  const pbvo::PointSet c = pbvo::loadPointSet((dir / "c.vdb").string(), lo);
  ASSERT_TRUE(c.hasColors());
  for (std::size_t i = 0; i < 2; ++i) {
    const std::size_t j = c.position(i) == coloured.position(0) ? 0 : 1;
    EXPECT_EQ(c.color(i), coloured.color(j));
    EXPECT_EQ(c.value(i), coloured.value(j));
  }
  // vdb_print (Debian libopenvdb-tools) lists the grid, its attributes in the metadata.
  const std::string listing = (dir / "vdb_print.txt").string();
  ASSERT_EQ(std::system(("vdb_print -m '" + vdb + "' > '" + listing + "' 2>&1").c_str()), 0)
      << "vdb_print failed (install libopenvdb-tools)";
  std::ifstream is(listing);
  const std::string text((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("points"), std::string::npos) << text;
  EXPECT_NE(text.find("ptdataidx32"), std::string::npos) << text;
  EXPECT_NE(text.find("attributes: P (vec3s), pscale (float), value (float)"), std::string::npos)
      << text;
  EXPECT_NE(text.find("point_count: " + std::to_string(r.points.size())), std::string::npos)
      << text;
}

TEST(Extract, ToolWritesBothFormatsAndRefusesBadInput) {
  const auto dir = pbvo::test::scratchDir("extract-cli");
  const std::string skull = pbvo::test::dataFile("cgal/images/skull_2.9.inr");
  auto run = [&](const std::string& args, std::string* err = nullptr) {
    const std::string e = (dir / "err.txt").string();
    const int raw =
        std::system((std::string(PBVO_EXTRACT_EXE) + " " + args + " 2> '" + e + "'").c_str());
    if (err) {
      std::ifstream is(e);
      *err = std::string((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
    }
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  };
  std::string err;
  ASSERT_EQ(run("'" + skull + "' -o '" + (dir / "s.vdb").string() +
                    "' --iso 40% --epsilon 5% --stats '" + (dir / "s.json").string() + "'",
                &err),
            0)
      << err;
  EXPECT_NE(err.find("direction above (the median of the boundary voxels"), std::string::npos)
      << err;
  ASSERT_EQ(
      run("'" + skull + "' -o '" + (dir / "s.ply").string() + "' --iso 40% --epsilon 5% --quiet"),
      0);
  EXPECT_EQ(pbvo::loadPointSet((dir / "s.vdb").string(), {}).size(),
            pbvo::loadPointSet((dir / "s.ply").string(), {}).size());
  // The stats layout every tool shares (docs/stats.md), with the count the file itself holds.
  const auto stats = nlohmann::json::parse(std::ifstream(dir / "s.json"));
  EXPECT_EQ(stats["tool"], "pbvo-extract");
  for (const char* key : {"version", "inputs", "outputs", "timings", "work", "index"})
    EXPECT_TRUE(stats.contains(key)) << key;
  EXPECT_TRUE(stats["index"]["built"].empty());
  EXPECT_GT(stats["peak_memory_bytes"].get<double>(), 0);
  EXPECT_GE(stats["timings"]["total_seconds"].get<double>(),
            stats["timings"]["load_seconds"].get<double>());
  EXPECT_EQ(stats["work"]["points_extracted"].get<std::size_t>(),
            pbvo::loadPointSet((dir / "s.vdb").string(), {}).size());
  for (const auto& [args, needle] : std::vector<std::pair<std::string, std::string>>{
           {"--iso abc", "--iso must be a number or a percentage"},
           {"--iso 40% --epsilon 150%", "epsilon must be in [0%, 100%]"},
           {"--iso 99999", "no voxel has a value in"},
           {"--iso 40% --radius -2", "--radius must be a number of voxels > 0"},
           {"--iso 40% --direction up", "--direction must be above, below or auto"}}) {
    EXPECT_EQ(run("'" + skull + "' -o '" + (dir / "bad.vdb").string() + "' " + args, &err), 2)
        << args;
    EXPECT_NE(err.find(needle), std::string::npos) << args << ": " << err;
    EXPECT_FALSE(fs::exists(dir / "bad.vdb"));
  }
  EXPECT_EQ(run("'" + skull + "' -o '" + (dir / "bad.txt").string() + "' --iso 40%", &err), 2);
  EXPECT_NE(err.find("the output must be .vdb"), std::string::npos) << err;
  EXPECT_EQ(
      run("'" + (dir / "none.inr").string() + "' -o '" + (dir / "bad.vdb").string() + "' --iso 1",
          &err),
      2);
  EXPECT_NE(err.find("none.inr: no such file"), std::string::npos) << err;
}

}  // namespace

namespace {

// scenes/skull-and-pbvo.yaml renders the volume and its PBVO side by side.
TEST(Extract, SkullAndItsPbvoInOneScene) {
  const auto scene =
      pbvo::test::loadProjectScene(fs::path(PBVO_SOURCE_DIR) / "scenes" / "skull-and-pbvo.yaml");
  EXPECT_EQ(scene->stats().files.size(), 2u);
  pbvo::RenderSettings s = pbvo::RenderSettings::from(*scene);
  s.camera.width = 128;
  s.camera.height = 64;
  const pbvo::Image im = pbvo::render(*scene, s);
  double left = 0, right = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x)
      (x < im.width / 2 ? left : right) += im.pixel(x, y)[3];
  EXPECT_GT(left, 300.0);   // the volume
  EXPECT_GT(right, 300.0);  // the PBVO
}

}  // namespace
