// Hostile inputs for every tool: malformed point files, volumes and scenes written by the test
// into <build>/test-scratch/<test>/hostile, missing files and unwritable outputs. Each run must end
// within a time limit with exit status 2, exactly one line on stderr that starts with the tool's
// name and names the offending file (with line:column for text formats), and no output file
// (not even a temporary one).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "pbvo/pbvo.hpp"
#include "stored_points.hpp"
#include "test_data.hpp"
#include "tool_run.hpp"

namespace fs = std::filesystem;

namespace {

using pbvo::test::runTool;
using pbvo::test::slurp;
using pbvo::test::ToolRun;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

void write(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

std::string binaryPly(std::uint64_t claimed, std::size_t actual) {
  std::string s = "ply\nformat binary_little_endian 1.0\nelement vertex " +
                  std::to_string(claimed) +
                  "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (std::size_t i = 0; i < actual * 3; ++i) {
    const float f = 0.1f * static_cast<float>(i);
    s.append(reinterpret_cast<const char*>(&f), 4);
  }
  return s;
}

std::string asciiPly(const std::string& properties, std::size_t n, const std::string& body) {
  return "ply\nformat ascii 1.0\nelement vertex " + std::to_string(n) + "\n" + properties +
         "end_header\n" + body;
}

const std::string kXyz = "property float x\nproperty float y\nproperty float z\n";

std::string inr(int x, int y, int z, std::size_t dataBytes) {
  std::string h = "#INRIMAGE-4#{\nXDIM=" + std::to_string(x) + "\nYDIM=" + std::to_string(y) +
                  "\nZDIM=" + std::to_string(z) +
                  "\nVDIM=1\nTYPE=float\nPIXSIZE=32 bits\nCPU=decm\n";
  h.resize(252, '\n');
  h += "##}\n";
  return h + std::string(dataBytes, '\0');
}

// A NIfTI-1 single-file header (348 bytes + 4 extension bytes), float32 voxels.
std::string nifti(std::int16_t x, std::int16_t y, std::int16_t z, std::size_t dataBytes) {
  std::string h(352, '\0');
  const auto put = [&](std::size_t at, const auto v) { std::memcpy(h.data() + at, &v, sizeof v); };
  put(0, std::int32_t{348});
  put(40, std::int16_t{3});
  put(42, x);
  put(44, y);
  put(46, z);
  for (int i = 3; i < 8; ++i)
    put(40 + 2 * static_cast<std::size_t>(i + 1), std::int16_t{1});
  put(70, std::int16_t{16});  // DT_FLOAT32
  put(72, std::int16_t{32});
  for (int i = 0; i < 4; ++i)
    put(76 + 4 * static_cast<std::size_t>(i), 1.0f);
  put(108, 352.0f);
  std::memcpy(h.data() + 344, "n+1\0", 4);
  return h + std::string(dataBytes, '\0');
}

std::string sceneWith(const std::string& objects, const std::string& root) {
  return "objects:\n" + objects + "scene: " + root +
         "\ncamera: {eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], fov: 30, width: 8, height: 8}\n";
}

struct Case {
  std::string what;    // for messages
  std::string args;    // the tool's arguments
  std::string needle;  // the file (and location) the error must name
};

class Hostile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = pbvo::test::scratchDir("hostile");
    out_ = dir_ / "out";
    fs::create_directories(out_);
    write(dir_ / "ok.csv", "0.5,0.5,0.5\n");
  }

  void expectRefused(const std::string& tool, const std::string& exe, const Case& c) {
    SCOPED_TRACE(tool + ": " + c.what);
    const ToolRun r = runTool(exe, c.args, dir_);
    EXPECT_EQ(r.status, 2) << c.args << "\nstderr: " << r.err;
    EXPECT_EQ(r.err.rfind(tool + ": error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << "expected '" << c.needle << "' in\n"
                                                       << r.err;
    EXPECT_TRUE(fs::is_empty(out_)) << "output left behind by " << c.args;
    fs::remove_all(out_);
    fs::create_directories(out_);
  }

  fs::path dir_, out_;
};

// Malformed point files, through pbvo-probe and through a cvg-render scene.
TEST_F(Hostile, PointFiles) {
  struct File {
    std::string name, bytes, needle, radius = "--radius 0.1";
  };
  const std::vector<File> files = {
      {"truncated.ply", asciiPly(kXyz, 10, "0 0 0\n1 1 1\n0.5 0.5"), "truncated.ply"},
      {"garbled.ply", asciiPly(kXyz, 2, "0 0 0\n1 abc 1\n"), "garbled.ply"},
      {"truncated-binary.ply", binaryPly(10, 3).substr(0, 150), "truncated-binary.ply"},
      {"huge-count.ply", binaryPly(1000000000000ull, 2), "huge-count.ply"},
      {"not-ply.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "not-ply.ply"},
      {"wrong-type.ply",
       asciiPly("property quaternion x\nproperty float y\nproperty float z\n", 1, "0 0 0\n"),
       "wrong-type.ply"},
      // Found by fuzz_points: CGAL dereferenced a null pointer for integer coordinates.
      {"uchar-x.ply",
       asciiPly("property uchar x\nproperty float y\nproperty float z\n", 1, "1 0 0\n"),
       "uchar-x.ply: PLY vertex property x has type uchar"},
      {"twice-x.ply", asciiPly("property float x\n" + kXyz, 1, "1 0 0 0\n"),
       "twice-x.ply: PLY vertex property x appears more than once"},
      // Found by fuzz_points too: a second vertex element that CGAL would not read.
      {"two-vertex-elements.ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty int x\nproperty float y\nproperty "
       "float z\nelement vertex 1\n" +
           kXyz + "end_header\n1 0 0\n1 0 0\n",
       "two-vertex-elements.ply: PLY header defines the vertex element twice"},
      {"twice-c.ply", asciiPly(kXyz + "property short c\nproperty float c\n", 1, "0 0 0 1 1\n"),
       "twice-c.ply: PLY vertex property c appears more than once"},
      // Found by fuzz_points: a vertex list claiming 2^31 entries kept CGAL looping.
      {"vertex-list.ply", asciiPly(kXyz + "property list int int ids\n", 1, "0 0 0 2147483647 1\n"),
       "vertex-list.ply: PLY vertex property ids is a list"},
      {"faces-first.ply",
       "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\nelement "
       "vertex 1\n" +
           kXyz + "end_header\n3 0 0 0\n0 0 0\n",
       "faces-first.ply: the PLY vertex element must be the first element"},
      {"nan.ply", asciiPly(kXyz, 2, "0 0 0\nnan 1 1\n"), "nan.ply"},
      {"inf.xyz", "0 0 0\ninf 1 1\n", "inf.xyz:2: expected point coordinates"},
      {"garbled.xyz", "0 0 0\n1 1 x\n", "garbled.xyz:2: expected point coordinates"},
      {"zero-radius.ply", asciiPly(kXyz + "property float radius\n", 2, "0 0 0 0.1\n1 1 1 0\n"),
       "zero-radius.ply", "--radius-from radius"},
      {"negative-radius.ply",
       asciiPly(kXyz + "property float radius\n", 2, "0 0 0 0.1\n1 1 1 -0.5\n"),
       "negative-radius.ply", "--radius-from radius"},
      {"empty.ply", "", "empty.ply"},
      {"truncated.off", "OFF\n5 0 0\n0 0 0\n", "truncated.off"},
  };
  for (const File& f : files) {
    write(dir_ / f.name, f.bytes);
    expectRefused("pbvo-probe", PBVO_PROBE_EXE,
                  {f.name,
                   "--points " + q(dir_ / f.name) + " " + f.radius + " --queries " +
                       q(dir_ / "ok.csv") + " --out " + q(out_ / "v.csv"),
                   f.needle});
    const std::string radius =
        f.radius == "--radius 0.1" ? "radius: 0.1" : "radius: {from: radius}";
    write(dir_ / "points.yaml",
          sceneWith("  p: {type: points, file: " + (dir_ / f.name).string() + ", " + radius + "}\n",
                    "p"));
    expectRefused(
        "cvg-render", PBVO_RENDER_EXE,
        {f.name, q(dir_ / "points.yaml") + " -o " + q(out_ / "i.png") + " --quiet", f.needle});
  }
  expectRefused(
      "pbvo-probe", PBVO_PROBE_EXE,
      {"missing point file",
       "--points " + q(dir_ / "missing.ply") + " --radius 1 --queries " + q(dir_ / "ok.csv"),
       "missing.ply: no such file"});
}

// Volume headers with absurd dimensions and truncated data, through pbvo-extract and cvg-render.
TEST_F(Hostile, VolumeFiles) {
  struct File {
    std::string name, bytes, needle, extractArgs, sceneRaw;
  };
  const std::vector<File> files = {
      {"absurd.inr", inr(100000, 100000, 100000, 16), "absurd.inr", "", ""},
      {"negative.inr", inr(-4, 4, 4, 16), "negative.inr", "", ""},
      {"truncated.inr", inr(16, 16, 16, 1000), "truncated.inr", "", ""},
      {"garbled.inr", "#INRIMAGE-4#{\nXDIM=abc\n", "garbled.inr", "", ""},
      {"absurd.nii", nifti(32767, 32767, 32767, 16), "absurd.nii", "", ""},
      {"negative.nii", nifti(-5, 8, 8, 16), "negative.nii", "", ""},
      {"truncated.nii", nifti(16, 16, 16, 100), "truncated.nii", "", ""},
      {"short.nii", std::string(100, '\0'), "short.nii", "", ""},
      {"truncated.raw", std::string(100, '\0'), "truncated.raw", " --dims 64,64,64 --type float32",
       ", raw: {dims: [64, 64, 64], type: float32, endian: little, offset: 0}"},
      {"absurd.raw", std::string(100, '\0'), "absurd.raw",
       " --dims 100000,100000,100000 --type uint8",
       ", raw: {dims: [100000, 100000, 100000], type: uint8, endian: little, offset: 0}"},
      {"garbage.vdb", "not a vdb file at all", "garbage.vdb", "", ""},
  };
  for (const File& f : files) {
    write(dir_ / f.name, f.bytes);
    expectRefused(
        "pbvo-extract", PBVO_EXTRACT_EXE,
        {f.name,
         q(dir_ / f.name) + " --iso 50%" + f.extractArgs + " -o " + q(out_ / "p.vdb") + " --quiet",
         f.needle});
    write(dir_ / "volume.yaml",
          sceneWith("  v: {type: volume, file: " + (dir_ / f.name).string() + f.sceneRaw + "}\n",
                    "v"));
    expectRefused(
        "cvg-render", PBVO_RENDER_EXE,
        {f.name, q(dir_ / "volume.yaml") + " -o " + q(out_ / "i.png") + " --quiet", f.needle});
  }
  expectRefused("pbvo-extract", PBVO_EXTRACT_EXE,
                {"missing volume", q(dir_ / "missing.inr") + " --iso 50% -o " + q(out_ / "p.vdb"),
                 "missing.inr: no such file"});
}

// Scenes: cycles, unknown ids, deep nesting, huge numbers, wrong types, syntax errors, through
// cvg-render and pbvo-probe --scene; the error names scene.yaml:line:col.
TEST_F(Hostile, Scenes) {
  const std::string s = "  s: {type: procedural, field: sphere}\n";
  std::string deepTerm;
  for (int i = 0; i < 10000; ++i)
    deepTerm += "union(s, ";
  deepTerm += "s" + std::string(10000, ')');
  std::string chain;
  for (int i = 0; i < 10000; ++i)
    chain += "  c" + std::to_string(i) + ": {type: cvg, term: \"union(s, c" +
             std::to_string(i + 1) + ")\"}\n";
  chain += "  c10000: {type: procedural, field: sphere}\n";
  struct Text {
    std::string what, text, needle;
  };
  const std::vector<Text> scenes = {
      {"cycle",
       sceneWith(s + "  a: {type: cvg, term: \"union(s, b)\"}\n  b: {type: cvg, term: \"union(a, "
                     "s)\"}\n",
                 "a"),
       "scene.yaml:4:31"},
      {"unknown id", sceneWith(s, "union(s, nothere)"), "scene.yaml:3:17"},
      {"deep term", sceneWith(s, "\"" + deepTerm + "\""), "scene.yaml:3:"},
      {"deep chain", sceneWith(s + chain, "c0"), "scene.yaml:"},
      {"huge number",
       sceneWith("  s: {type: procedural, field: sphere, bbox: [[0, 0, 0], [1e400, 1, 1]]}\n", "s"),
       "scene.yaml:2:"},
      {"huge size",
       "objects:\n" + s +
           "scene: s\ncamera: {eye: [0.5, 0.5, 3], at: [0.5, 0.5, 0.5], width: 1e12}\n",
       "scene.yaml:4:"},
      {"wrong type", sceneWith("  s: {type: procedural, field: [1, 2]}\n", "s"), "scene.yaml:2:"},
      {"objects not a map", "objects: 3\nscene: s\n", "scene.yaml:1:"},
      {"syntax error", "objects: {s: [\nscene: s\n", "scene.yaml:"},
      {"binary garbage", std::string("\x01\x02\xff\xfe{[", 6), "scene.yaml"},
  };
  for (const Text& t : scenes) {
    write(dir_ / "scene.yaml", t.text);
    expectRefused(
        "cvg-render", PBVO_RENDER_EXE,
        {t.what, q(dir_ / "scene.yaml") + " -o " + q(out_ / "i.png") + " --quiet", t.needle});
    expectRefused("pbvo-probe", PBVO_PROBE_EXE,
                  {t.what,
                   "--scene " + q(dir_ / "scene.yaml") + " --queries " + q(dir_ / "ok.csv") +
                       " --out " + q(out_ / "v.csv"),
                   t.needle});
  }
  expectRefused("cvg-render", PBVO_RENDER_EXE,
                {"missing scene", q(dir_ / "missing.yaml") + " -o " + q(out_ / "i.png"),
                 "missing.yaml: no such file"});
}

// Unwritable outputs: a missing folder, a folder in place of the file, /proc.
TEST_F(Hostile, UnwritableOutputs) {
  write(dir_ / "ok.yaml", sceneWith("  s: {type: procedural, field: sphere}\n", "s"));
  write(dir_ / "p.xyz", "0.5 0.5 0.5\n");
  const std::string skull = pbvo::test::dataFile("cgal/images/skull_2.9.inr");
  for (const fs::path& target : {out_ / "no-such-dir" / "x", fs::path("/proc/pbvo-cannot-write")}) {
    expectRefused(
        "cvg-render", PBVO_RENDER_EXE,
        {"unwritable", q(dir_ / "ok.yaml") + " -o " + q(target.string() + ".png") + " --quiet",
         target.filename().string() + ".png"});
    expectRefused("pbvo-probe", PBVO_PROBE_EXE,
                  {"unwritable",
                   "--points " + q(dir_ / "p.xyz") + " --radius 0.1 --queries " +
                       q(dir_ / "ok.csv") + " --out " + q(target.string() + ".csv"),
                   target.filename().string() + ".csv"});
    expectRefused(
        "pbvo-extract", PBVO_EXTRACT_EXE,
        {"unwritable", q(skull) + " --iso 50% -o " + q(target.string() + ".vdb") + " --quiet",
         target.filename().string() + ".vdb"});
  }
}

}  // namespace

namespace {

// Found by fuzz_points: a face claiming 2^31 - 1 indices kept CGAL's reader looping past the end
// of the file. Only the vertex element is read now: the points load, the faces are ignored.
TEST(HostileLoad, AbsurdListCountsAfterTheVerticesAreNotRead) {
  const auto dir = pbvo::test::scratchDir("hostile-lists");
  write(dir / "faces.ply",
        asciiPly(kXyz, 3, "0 0 0\n1 0 0\n0 1 0\n")
                .insert(asciiPly(kXyz, 3, "").find("end_header"),
                        "element face 1\nproperty list int int vertex_indices\n") +
            "2147483647 0 1 2\n");
  pbvo::PointLoadOptions o;
  o.radius = pbvo::AttributeSource::constant(0.1);
  const pbvo::PointSet ps = pbvo::loadPointSet((dir / "faces.ply").string(), o);
  ASSERT_EQ(ps.size(), 3u);
  EXPECT_EQ(ps.position(pbvo::test::storedIndex(ps, 1)).x, 1.0);
  EXPECT_EQ(ps.position(pbvo::test::storedIndex(ps, 2)).y, 1.0);
}

}  // namespace
