// Point loaders: the bunny with the paper's property mapping, PLY/XYZ/OFF round trips, and the
// errors a user must get (file name, vertex index or header line:column).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "pbvo/pbvo.hpp"
#include "stored_points.hpp"
#include "test_data.hpp"

namespace {

using pbvo::Vec3d;

std::string writeText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path.string();
}

// Expects loadPointSet to throw an Error whose message contains every needle.
void expectLoadError(const std::string& path, const pbvo::PointLoadOptions& opts,
                     std::initializer_list<std::string> needles) {
  try {
    pbvo::loadPointSet(path, opts);
    ADD_FAILURE() << "no error for " << path;
  } catch (const pbvo::Error& e) {
    for (const std::string& n : needles)
      EXPECT_NE(std::string(e.what()).find(n), std::string::npos)
          << "'" << n << "' not in: " << e.what();
  }
}

pbvo::PointLoadOptions constantRadius(double r) {
  pbvo::PointLoadOptions o;
  o.radius = pbvo::AttributeSource::constant(r);
  return o;
}

TEST(PointIO, BunnyWithPaperMapping) {
  pbvo::PointLoadOptions o;
  o.radius =
      pbvo::AttributeSource::property("confidence", pbvo::LinearMap::make(0, 1, 0.002, 0.006));
  o.value = pbvo::AttributeSource::property("intensity");
  const std::string path = pbvo::test::bunnyPath();
  ASSERT_FALSE(path.empty());
  const pbvo::PointSet ps = pbvo::loadPointSet(path, o);
  ASSERT_EQ(ps.size(), 35947u);
  // First vertex of bun_zipper.ply: -0.0378297 0.12794 0.00447467 0.850855 0.5. Float data are
  // stored exactly (see blockOrigin in point_set.cpp); the radius and value are float.
  const std::size_t first = pbvo::test::storedIndex(ps, 0);
  EXPECT_EQ(ps.position(first).x, static_cast<double>(-0.0378297f));
  EXPECT_EQ(ps.position(first).y, static_cast<double>(0.12794f));
  EXPECT_EQ(ps.position(first).z, static_cast<double>(0.00447467f));
  EXPECT_NEAR(ps.radius(first), 0.002 + 0.850855 * 0.004, 1e-9);
  EXPECT_EQ(ps.value(first), 0.5);
  EXPECT_GE(ps.minRadius(), 0.002);
  EXPECT_LE(ps.maxRadius(), 0.006);
  // The paper's data domain, computed independently here.
  pbvo::Box3d d;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const double r = ps.radius(i);
    d.expand(ps.position(i) - Vec3d{r, r, r});
    d.expand(ps.position(i) + Vec3d{r, r, r});
  }
  EXPECT_EQ(ps.domain(), d);
  EXPECT_FALSE(ps.hasColors());
}

TEST(PointIO, LinearMapClampsItsInput) {
  const pbvo::LinearMap m = pbvo::LinearMap::make(0.2, 0.6, 1, 3);
  EXPECT_DOUBLE_EQ(m(0.4), 2.0);
  EXPECT_DOUBLE_EQ(m(-5), 1.0);
  EXPECT_DOUBLE_EQ(m(9), 3.0);
  EXPECT_DOUBLE_EQ(pbvo::LinearMap::make(0, 1, 1, 0)(0.25), 0.75);  // decreasing maps allowed
  EXPECT_THROW(pbvo::LinearMap::make(1, 1, 0, 1), pbvo::Error);
  EXPECT_THROW(pbvo::LinearMap::parse("0,1,2", "--radius-map"), pbvo::Error);
  EXPECT_THROW(pbvo::LinearMap::parse("0,1,2,x", "--radius-map"), pbvo::Error);
  EXPECT_THROW(pbvo::LinearMap::parse("0,1,2,3,4", "--radius-map"), pbvo::Error);
  const pbvo::LinearMap p = pbvo::LinearMap::parse("0,1,0.002,0.006", "--radius-map");
  EXPECT_DOUBLE_EQ(p(0.5), 0.004);
}

TEST(PointIO, PlyRoundTripBinaryAndAscii) {
  const auto dir = pbvo::test::scratchDir("ply-roundtrip");
  std::vector<Vec3d> p = {{1e6 + 0.123456789012, -2.5, 3}, {0, 1e-9, -7}, {0.1, 0.2, 0.3}};
  const pbvo::PointSet ps(p, {0.5, 1e-8, 2}, {0.25, -1, 7.5},
                          {{1, 0, 0}, {0, 128 / 255.0f, 0}, {0, 0, 1}}, "mem");
  for (const bool ascii : {false, true}) {
    const std::string path = (dir / (ascii ? "a.ply" : "b.ply")).string();
    pbvo::writePointSetPly(path, ps, ascii);
    std::string header(400, '\0');
    std::ifstream(path, std::ios::binary).read(header.data(), 400);
    EXPECT_NE(header.find("comment written by pbvo "), std::string::npos) << header;
    EXPECT_EQ(header.find("CGAL"), std::string::npos) << header;
    pbvo::PointLoadOptions o;
    o.radius = pbvo::AttributeSource::property("radius");
    o.value = pbvo::AttributeSource::property("value");
    const pbvo::PointSet back = pbvo::loadPointSet(path, o);
    ASSERT_EQ(back.size(), 3u);
    // The file holds the stored points in stored order: back's input i is ps's point i. Storing
    // again may move a position by at most kPositionTolerance * r; radii, values and colours are
    // float in both and exact.
    for (std::size_t i = 0; i < back.size(); ++i) {
      const std::size_t j = back.inputIndex(i);
      EXPECT_LE(std::sqrt(pbvo::distance2(back.position(i), ps.position(j))),
                pbvo::kPositionTolerance * ps.radius(j))
          << "ascii=" << ascii << " point " << j;
      EXPECT_EQ(back.radius(i), ps.radius(j));
      EXPECT_EQ(back.value(i), ps.value(j));
      ASSERT_TRUE(back.hasColors());
      EXPECT_EQ(back.color(i), ps.color(j));
    }
    EXPECT_EQ(ps.color(pbvo::test::storedIndex(ps, 1)).g, 128 / 255.0f);
  }
  // No temporary file left behind.
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos);
}

// Points in memory with named properties map exactly as the same points in a file: a PLY file
// with the properties written here byte by byte, loaded with the same options.
TEST(PointIO, PointPropertiesMapAsAFilesDo) {
  const auto dir = pbvo::test::scratchDir("point-records");
  pbvo::PointProperties r;
  r.source = "records";
  std::vector<double> t, c;
  for (int i = 0; i < 50; ++i) {
    r.positions.push_back({0.1 * i, std::sin(i), 1e6 + i});
    t.push_back(0.02 * i);
    c.push_back(1.0 - 0.02 * i);
  }
  r.properties = {{"temperature", t}, {"confidence", c}};
  {
    std::ofstream os(dir / "r.ply", std::ios::binary);
    os << "ply\nformat binary_little_endian 1.0\nelement vertex 50\nproperty double x\n"
          "property double y\nproperty double z\nproperty double temperature\n"
          "property double confidence\nend_header\n";
    for (int i = 0; i < 50; ++i)
      for (const double v : {r.positions[i].x, r.positions[i].y, r.positions[i].z, t[i], c[i]})
        os.write(reinterpret_cast<const char*>(&v), 8);
  }
  pbvo::PointLoadOptions o;
  o.radius = pbvo::AttributeSource::property("confidence", pbvo::LinearMap::make(0, 1, 0.01, 0.05));
  o.value = pbvo::AttributeSource::property("temperature");
  o.color = pbvo::ColorSource::fromProperty(pbvo::AttributeSource::property("temperature"));
  const pbvo::PointSet memory = pbvo::loadPointProperties(r, o);
  const pbvo::PointSet file = pbvo::loadPointSet((dir / "r.ply").string(), o);
  ASSERT_EQ(memory.size(), file.size());
  for (std::size_t i = 0; i < memory.size(); ++i) {
    EXPECT_EQ(memory.position(i), file.position(i));
    EXPECT_EQ(memory.radius(i), file.radius(i));
    EXPECT_EQ(memory.value(i), file.value(i));
    EXPECT_EQ(memory.color(i), file.color(i));
  }
  r.properties["temperature"].pop_back();
  try {
    pbvo::loadPointProperties(r, o);
    ADD_FAILURE();
  } catch (const pbvo::Error& e) {
    EXPECT_EQ(std::string(e.what()), "records: property 'temperature' has 49 values for 50 points");
  }
}

TEST(PointIO, XyzAndOff) {
  const auto dir = pbvo::test::scratchDir("xyz-off");
  const std::string xyz = writeText(dir / "p.xyz", "0 0 0\n1 2 3\n-1.5 0.25 4\n");
  const pbvo::PointSet a = pbvo::loadPointSet(xyz, constantRadius(0.1));
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a.position(pbvo::test::storedIndex(a, 2)), (Vec3d{-1.5, 0.25, 4}));
  EXPECT_EQ(a.radius(1), static_cast<double>(0.1f));  // radii are stored as float
  EXPECT_EQ(a.value(1), 1.0);
  const std::string off =
      writeText(dir / "p.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n");
  const pbvo::PointSet b = pbvo::loadPointSet(off, constantRadius(0.2));
  ASSERT_EQ(b.size(), 4u);
  EXPECT_EQ(b.position(pbvo::test::storedIndex(b, 3)), (Vec3d{0, 0, 1}));
}

TEST(PointIO, ColoursFromUcharProperties) {
  const auto dir = pbvo::test::scratchDir("colours");
  const std::string path = writeText(dir / "c.ply",
                                     "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
                                     "property float y\nproperty float z\nproperty uchar red\n"
                                     "property uchar green\nproperty uchar blue\nend_header\n"
                                     "0 0 0 255 0 51\n1 1 1 0 255 0\n");
  const pbvo::PointSet ps = pbvo::loadPointSet(path, constantRadius(0.5));
  ASSERT_TRUE(ps.hasColors());
  EXPECT_EQ(ps.color(pbvo::test::storedIndex(ps, 0)), (pbvo::Rgb{1.0f, 0.0f, 0.2f}));
  pbvo::PointLoadOptions none = constantRadius(0.5);
  none.color.kind = pbvo::ColorSource::Kind::None;
  EXPECT_FALSE(pbvo::loadPointSet(path, none).hasColors());
}

TEST(PointIO, ErrorsNameTheFileAndPlace) {
  const auto dir = pbvo::test::scratchDir("point-errors");
  const std::string header3 =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nproperty float confidence\nend_header\n";
  const std::string good =
      writeText(dir / "good.ply", header3 + "0 0 0 0.5\n1 0 0 0.25\n0 1 0 1\n");

  expectLoadError((dir / "missing.ply").string(), constantRadius(1),
                  {"missing.ply", "no such file"});
  expectLoadError(writeText(dir / "p.abc", "1 2 3\n"), constantRadius(1),
                  {"p.abc", "unknown point file format"});
  pbvo::PointLoadOptions o;
  o.radius = pbvo::AttributeSource::property("confidance");
  expectLoadError(
      good, o, {"good.ply", "no vertex property 'confidance'", "available: x, y, z, confidence"});
  expectLoadError(good, pbvo::PointLoadOptions{}, {"good.ply", "no radius given"});
  o.radius = pbvo::AttributeSource::property("confidence", pbvo::LinearMap::make(0, 1, -1, 1));
  expectLoadError(good, o,
                  {"good.ply", "vertex 0: radius 0 (property 'confidence' mapped", "must be > 0"});
  o.radius = pbvo::AttributeSource::property("confidence", pbvo::LinearMap::make(0, 1, -1, 0));
  expectLoadError(good, o, {"vertex 0: radius -0.5"});

  expectLoadError(writeText(dir / "trunc.ply", header3 + "0 0 0 0.5\n1 0"), constantRadius(1),
                  {"trunc.ply", "truncated"});
  expectLoadError(
      writeText(dir / "garbled.ply", header3 + "0 0 0 0.5\n1 zz 0 1\n0 1 0 1\n0 0 0 0\n"),
      constantRadius(1), {"garbled.ply", "malformed data at vertex 1 of 3"});
  expectLoadError(writeText(dir / "huge.ply",
                            "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
                            "property float x\nproperty float y\nproperty float z\nend_header\n"),
                  constantRadius(1), {"huge.ply", "truncated file", "1000000000000 vertex"});
  expectLoadError(writeText(dir / "type.ply",
                            "ply\nformat ascii 1.0\nelement vertex 1\nproperty flaot x\n"
                            "property float y\nproperty float z\nend_header\n0 0 0\n"),
                  constantRadius(1), {"type.ply:4:10: unknown property type 'flaot'"});
  expectLoadError(writeText(dir / "noply.ply", "PLY?\n"), constantRadius(1),
                  {"noply.ply:1:1: not a PLY file"});
  expectLoadError(writeText(dir / "noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\n"),
                  constantRadius(1), {"noend.ply:3", "no end_header"});
  expectLoadError(
      writeText(dir / "empty.ply",
                header3.substr(0, header3.find("3\n")) +
                    "0\nproperty float x\nproperty float y\nproperty float z\nend_header\n"),
      constantRadius(1), {"empty.ply", "no points"});
  expectLoadError(
      writeText(dir / "nox.ply",
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float y\nproperty float z\n"
                "end_header\n0 0\n"),
      constantRadius(1), {"nox.ply", "no property x"});

  // Binary PLY with a NaN coordinate in vertex 2 and an infinite property in vertex 1.
  {
    const std::string path = (dir / "nan.ply").string();
    std::ofstream os(path, std::ios::binary);
    os << "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
          "property float y\nproperty float z\nproperty float confidence\nend_header\n";
    const float rows[3][4] = {{0, 0, 0, 1}, {1, 1, 1, INFINITY}, {NAN, 0, 0, 1}};
    os.write(reinterpret_cast<const char*>(rows), sizeof rows);
    os.close();
    expectLoadError(path, constantRadius(1), {"nan.ply", "vertex 2: non-finite coordinate"});
    pbvo::PointLoadOptions c;
    c.radius = pbvo::AttributeSource::property("confidence");
    const std::string path2 = (dir / "inf.ply").string();
    std::ofstream os2(path2, std::ios::binary);
    os2 << "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
           "property float y\nproperty float z\nproperty float confidence\nend_header\n";
    os2.write(reinterpret_cast<const char*>(rows), 2 * sizeof rows[0]);
    os2.close();
    expectLoadError(path2, c, {"inf.ply", "vertex 1: property 'confidence' is inf"});
  }
}

// Every message of the PLY header check, with the line and column it names (a header line
// changed in a file that otherwise loads; comments, obj_info and blank lines are skipped).
TEST(PointIO, EveryPlyHeaderErrorNamesItsLineAndColumn) {
  const auto dir = pbvo::test::scratchDir("ply-header-errors");
  const std::string tail = "property float x\nproperty float y\nproperty float z\nend_header\n";
  const std::string good = "ply\nformat ascii 1.0\nelement vertex 1\n" + tail + "0 0 0\n";
  const auto errorOf = [&](const std::string& name, const std::string& text) -> std::string {
    const std::string path = writeText(dir / name, text);
    try {
      pbvo::loadPointSet(path, constantRadius(1));
    } catch (const pbvo::Error& e) {
      const std::string what = e.what();
      return what.rfind(dir.string() + "/", 0) == 0 ? what.substr(dir.string().size() + 1) : what;
    }
    return "no error";
  };
  // Binary: pbvo's own reader, which takes the header as checked (CGAL's ASCII reader does not
  // skip blank lines).
  EXPECT_EQ(errorOf("good.ply",
                    "ply\ncomment made here\nformat binary_little_endian 1.0\n"
                    "obj_info x\n\nelement vertex 1\n" +
                        tail + std::string(12, '\0')),
            "no error");
  EXPECT_EQ(errorOf("nul.ply", std::string("ply\nform") + '\0' + good.substr(8)),
            "nul.ply:2:5: NUL byte in the PLY header");
  EXPECT_EQ(errorOf("format.ply", "ply\nformat binary 1.0\nelement vertex 1\n" + tail),
            "format.ply:2:8: unknown PLY format 'binary'");
  EXPECT_EQ(errorOf("count.ply", "ply\nformat ascii 1.0\nelement vertex x\n" + tail),
            "count.ply:3:1: expected 'element NAME COUNT'");
  EXPECT_EQ(errorOf("absurd.ply", "ply\nformat ascii 1.0\nelement vertex 1e16\n" + tail),
            "absurd.ply:3:1: element 'vertex' declares an absurd count 1e16");
  EXPECT_EQ(errorOf("early.ply", "ply\nformat ascii 1.0\n" + tail),
            "early.ply:3:1: property before any element");
  EXPECT_EQ(errorOf("list.ply",
                    "ply\nformat ascii 1.0\nelement vertex 1\n"
                    "property list uchar flaot idx\n" +
                        tail),
            "list.ply:4:1: expected 'property list COUNT_TYPE ITEM_TYPE NAME' with known types");
  EXPECT_EQ(errorOf("unnamed.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float\n"),
            "unnamed.ply:4:15: property without a name");
  EXPECT_EQ(errorOf("keyword.ply", "ply\nformat ascii 1.0\n  flob 1\n"),
            "keyword.ply:3:3: unknown PLY header keyword 'flob'");
  EXPECT_EQ(errorOf("empty.ply", ""), "empty.ply: the file is empty");
  EXPECT_EQ(errorOf("noformat.ply", "ply\nelement vertex 1\n" + tail + "0 0 0\n"),
            "noformat.ply:2: PLY header has no format line");
  EXPECT_EQ(errorOf("short.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 2\n" + tail +
                                     std::string(10, 'x')),
            "short.ply: truncated file: the header declares 2 vertex, which need at least 24 "
            "bytes, but only 10 bytes follow the header");
}

TEST(PointIO, PointSetValidation) {
  EXPECT_THROW(pbvo::PointSet({}, {}, {}, {}, "x"), pbvo::Error);
  EXPECT_THROW(pbvo::PointSet({{0, 0, 0}}, {0.0}, {1.0}), pbvo::Error);
  EXPECT_THROW(pbvo::PointSet({{0, 0, 0}}, {1.0}, {NAN}), pbvo::Error);
  EXPECT_THROW(pbvo::PointSet({{0, 0, 0}}, {1.0, 2.0}, {1.0}), pbvo::Error);
  EXPECT_THROW(pbvo::PointSet({{0, 0, 0}}, {1.0}, {1.0}, {{2.0f, 0, 0}}), pbvo::Error);
  try {
    pbvo::PointSet({{0, 0, 0}, {1, 1, 1}}, {1.0, -2.0}, {1.0, 1.0}, {}, "cloud.ply");
  } catch (const pbvo::Error& e) {
    EXPECT_STREQ(e.what(),
                 "cloud.ply: point 1: radius of influence must be finite and > 0, got -2");
  }
}

}  // namespace

namespace {

// Output to an existing pipe or device (e.g. --out /dev/stdout) is written in place: renaming a
// temporary onto it would replace the node itself.
TEST(AtomicFile, WritesIntoPipesInPlaceAndFilesByRename) {
  const auto dir = pbvo::test::scratchDir("atomic");
  const std::string fifo = (dir / "pipe").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] {
    std::ifstream is(fifo);
    std::getline(is, received);
  });
  pbvo::writeFileAtomically(fifo, [](std::ostream& os) { os << "through the pipe\n"; });
  reader.join();
  EXPECT_EQ(received, "through the pipe");
  EXPECT_TRUE(std::filesystem::is_fifo(fifo));

  const std::string file = (dir / "out.txt").string();
  pbvo::writeFileAtomically(file, [](std::ostream& os) { os << "complete\n"; });
  EXPECT_THROW(pbvo::writeFileAtomically(file,
                                         [](std::ostream& os) {
                                           os << "partial";
                                           throw pbvo::Error("interrupted");
                                         }),
               pbvo::Error);
  std::ifstream is(file);
  std::string line;
  std::getline(is, line);
  EXPECT_EQ(line, "complete");  // the failed write left the old file untouched
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir),
                          std::filesystem::directory_iterator()),
            2);
}

}  // namespace
