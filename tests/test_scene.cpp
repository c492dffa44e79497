// CVG scenes: the issue's example scene, DAG sharing, reachability, operator short-circuits,
// transforms, colours and gradients, and the malformed scene files of tests/scenes/bad.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <regex>
#include <string>

#include "pbvo/pbvo.hpp"
#include "pbvo/scene/scene.hpp"
#include "pbvo/field/volume_sampler.hpp"
#include "pbvo/volume/volume.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using pbvo::Vec3d;

std::string dataDir() {
  return (fs::path(PBVO_SOURCE_DIR) / "data").string();
}

// Writes a scene file into `dir`; "DATA" in the text becomes the project's data folder.
std::string writeScene(const fs::path& dir, const std::string& name, std::string text) {
  for (auto p = text.find("DATA"); p != std::string::npos; p = text.find("DATA"))
    text.replace(p, 4, dataDir());
  const fs::path path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

pbvo::VolumeSample at(const pbvo::Scene& s, const Vec3d& p, unsigned flags = pbvo::kEvalColor) {
  auto ctx = s.makeContext();
  return s.evaluate(p, flags, *ctx);
}

// Checks the example's union(hollow, hollow2, head) on a grid over the head's box against the
// volume sampled independently; returns the number of failures.
int expectUnionWithVolume(const pbvo::Scene& scene, const pbvo::VolumeData& volume,
                          const pbvo::TransferFunction& tf) {
  const pbvo::Box3d box{{-0.09, 0.03, -0.06}, {0.06, 0.19, 0.06}};
  const pbvo::BoxMap map(box, volume.indexDomain());
  pbvo::VolumeSampler sampler(volume);
  auto ctx = scene.makeContext();
  int failures = 0, headWins = 0;
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; ++j)
      for (int k = 0; k <= 10; ++k) {
        const Vec3d q = box.lo + Vec3d{i * 0.015, j * 0.016, k * 0.012};
        const double ref = tf(sampler.sample(map.apply(q)));
        const pbvo::VolumeSample v = scene.evaluate(q, pbvo::kEvalColor, *ctx);
        if (v.opacity < ref) ++failures;
        if (v.color == pbvo::Rgbd{0.9, 0.9, 0.9}) {
          failures += v.opacity != ref;
          headWins += ref > 0;
        }
      }
  EXPECT_GT(headWins, 100);
  return failures;
}

TEST(Scene, TheIssueExampleLoadsAndProbes) {
  ASSERT_FALSE(pbvo::test::bunnyPath().empty());
  ASSERT_FALSE(pbvo::test::dataFile("mri/ch2.nii.gz").empty());
  const auto scene =
      pbvo::Scene::load((fs::path(PBVO_SOURCE_DIR) / "scenes" / "example.yaml").string());
  const pbvo::SceneStats& st = scene->stats();
  EXPECT_EQ(st.files.size(), 2u);  // the bunny and the head, once each
  EXPECT_EQ(st.indexes.size(), 1u);
  EXPECT_EQ(st.terminalInstances, 5u);  // (bunny, cyl) twice, head once
  EXPECT_TRUE(st.unreachable.empty());
  EXPECT_EQ(scene->camera().fov, 30);
  EXPECT_EQ(scene->render().step, 0.0005);

  // A bunny point: inside the hollowed bunny, away from the cylinder: O = V = 1 (w_sum > 1).
  const Vec3d p{-0.0378297, 0.12794, 0.00447467};
  pbvo::VolumeSample s = at(*scene, p);
  EXPECT_EQ(s.opacity, 1.0);
  EXPECT_EQ(s.color, (pbvo::Rgbd{0.9, 0.75, 0.6}));
  // The same point of the translated copy (hollow2, +0.2 in x).
  s = at(*scene, p + Vec3d{0.2, 0, 0});
  EXPECT_EQ(s.opacity, 1.0);
  EXPECT_EQ(s.color, (pbvo::Rgbd{0.9, 0.75, 0.6}));

  // In the head's box: union = max, so O >= TF(trilinear(ch2)) at the mapped position, with
  // equality (and the head's colour) wherever the head is the more opaque operand.
  const auto head = pbvo::VolumeData::load(pbvo::test::dataFile("mri/ch2.nii.gz"));
  EXPECT_EQ(
      expectUnionWithVolume(*scene, *head, pbvo::TransferFunction({{0, 0}, {60, 0}, {120, 1}})), 0);
  EXPECT_EQ(at(*scene, {5, 5, 5}).opacity, 0.0);
}

TEST(Scene, TheExampleWithTheCtSkullInPlaceOfTheHead) {
  const auto dir = pbvo::test::scratchDir("scene-skull");
  ASSERT_FALSE(pbvo::test::dataFile("cgal/images/skull_2.9.inr").empty());
  std::ifstream is(fs::path(PBVO_SOURCE_DIR) / "scenes" / "example.yaml");
  std::string text((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
  text = std::regex_replace(text, std::regex("data_path: \\[\\.\\./data\\]"), "data_path: [DATA]");
  text = std::regex_replace(text, std::regex("file: mri/ch2.nii.gz"),
                            "file: cgal/images/skull_2.9.inr");
  text =
      std::regex_replace(text, std::regex("opacity: \\[\\[0, 0\\], \\[60, 0\\], \\[120, 1\\]\\]"),
                         "opacity: [[0, 0], [1.5, 0], [3, 1]]");
  const auto scene = pbvo::Scene::load(writeScene(dir, "skull.yaml", text));
  EXPECT_EQ(scene->stats().files.size(), 2u);
  EXPECT_EQ(scene->stats().files[1].kind, "volume");
  EXPECT_EQ(
      scene->stats().files[1].elements,
      pbvo::VolumeData::load(pbvo::test::dataFile("cgal/images/skull_2.9.inr"))->activeVoxels());
  const auto skull = pbvo::VolumeData::load(pbvo::test::dataFile("cgal/images/skull_2.9.inr"));
  EXPECT_EQ(
      expectUnionWithVolume(*scene, *skull, pbvo::TransferFunction({{0, 0}, {1.5, 0}, {3, 1}})), 0);
}

TEST(Scene, FourInstancesShareOneLoadAndOneIndex) {
  const auto dir = pbvo::test::scratchDir("scene-dag");
  const std::string path = writeScene(dir, "four.yaml", R"(
data_path: [DATA]
objects:
  bunny:
    type: points
    file: stanford-bunny/bun_zipper.ply
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    index: {name: octree, hmax: 7, pmax: 10}
  b1: {type: cvg, term: bunny, transform: {translate: [0.3, 0, 0]}}
  b2: {type: cvg, term: bunny, transform: {translate: [0.6, 0, 0]}}
  b3: {type: cvg, term: bunny, transform: {rotate: {axis: [0, 1, 0], degrees: 90}, translate: [1, 0, 0]}}
scene: union(bunny, b1, b2, b3)
)");
  const auto scene = pbvo::Scene::load(path);
  const pbvo::SceneStats& st = scene->stats();
  ASSERT_EQ(st.files.size(), 1u);
  EXPECT_EQ(st.files[0].elements, 35947u);
  EXPECT_EQ(st.indexes.size(), 1u);
  EXPECT_EQ(st.terminalInstances, 4u);
  EXPECT_EQ(scene->terminalInstances().size(), 4u);
  const Vec3d p{-0.0378297, 0.12794, 0.00447467};
  auto ctx = scene->makeContext();
  for (const Vec3d q : {p, p + Vec3d{0.3, 0, 0}, p + Vec3d{0.6, 0, 0}, Vec3d{p.z + 1, p.y, -p.x}})
    EXPECT_EQ(scene->evaluate(q, pbvo::kEvalOpacity, *ctx).opacity, 1.0);
  EXPECT_EQ(ctx->counters().pointQueries,
            4u);  // one point evaluation per sample: boxes skip the rest
}

// A file is read once per distinct way of reading it (radius, value, colour; raw layout, voxel
// size) and an index built once per distinct (point set, index spec).
TEST(Scene, OneLoadPerDistinctReadingAndOneIndexPerDistinctSpec) {
  const auto dir = pbvo::test::scratchDir("scene-cache-keys");
  pbvo::writePointSetPly(
      (dir / "p.ply").string(),
      pbvo::PointSet({{0, 0, 0}, {0.5, 0, 0}}, {0.5, 0.5}, {1, 0.5}, {{1, 0, 0}, {0, 0, 1}}));
  std::string voxels(64, '\0');
  for (std::size_t i = 0; i < voxels.size(); ++i)
    voxels[i] = static_cast<char>(i);
  std::ofstream(dir / "v.raw", std::ios::binary) << voxels;
  const auto scene = pbvo::Scene::load(writeScene(dir, "keys.yaml", R"(
objects:
  a: {type: points, file: p.ply, radius: 0.5, index: octree}
  b: {type: points, file: p.ply, radius: 0.5, index: octree, transform: {translate: [1, 0, 0]}}
  c: {type: points, file: p.ply, radius: 0.4}
  d: {type: points, file: p.ply, radius: {from: radius}}
  e: {type: points, file: p.ply, radius: {from: radius, map: [0, 1, 0.3, 0.6]}}
  f: {type: points, file: p.ply, radius: {from: radius, map: [0, 1, 0.3, 0.6]}, color: per-point}
  g: {type: points, file: p.ply, radius: 0.5, index: brute}
  h: {type: points, file: p.ply, radius: 0.5, value: 0.5, index: brute}
  va: {type: volume, file: v.raw, raw: {dims: [4, 4, 4], type: uint8}}
  vb: {type: volume, file: v.raw, raw: {dims: [4, 4, 4], type: uint8}, transform: {scale: 2}}
  vc: {type: volume, file: v.raw, raw: {dims: [4, 4, 4], type: uint8}, voxel_size: 2}
  vd: {type: volume, file: v.raw, raw: {dims: [4, 4, 4], type: uint8}, voxel_size: [2, 2, 2]}
  ve: {type: volume, file: v.raw, raw: {dims: [4, 4, 2], type: uint16}}
  vf: {type: volume, file: v.raw, raw: {dims: [4, 4, 2], type: uint16, endian: big}}
  vg: {type: volume, file: v.raw, raw: {dims: [4, 4, 3], type: uint8, offset: 16}}
scene: union(a, b, c, d, e, f, g, h, va, vb, vc, vd, ve, vf, vg)
)"));
  const pbvo::SceneStats& st = scene->stats();
  std::vector<std::vector<std::string>> files, indexes;
  for (const auto& f : st.files)
    files.push_back(f.objects);
  for (const auto& i : st.indexes)
    indexes.push_back(i.objects);
  using Groups = std::vector<std::vector<std::string>>;
  EXPECT_EQ(files, (Groups{{"a", "b", "g"},
                           {"c"},
                           {"d"},
                           {"e"},
                           {"f"},
                           {"h"},
                           {"va", "vb"},
                           {"vc", "vd"},
                           {"ve"},
                           {"vf"},
                           {"vg"}}));
  EXPECT_EQ(indexes, (Groups{{"a", "b"}, {"c"}, {"d"}, {"e"}, {"f"}, {"g"}, {"h"}}));
}

// The job a caller loads a scene for is checked before anything is read, naming the field.
TEST(Scene, RenderJobIsValidated) {
  const auto dir = pbvo::test::scratchDir("scene-job");
  const std::string path = writeScene(dir, "j.yaml", R"(
objects:
  s: {type: procedural, field: sphere}
scene: s
)");
  const auto fails = [&](const std::string& what, const auto& set) {
    pbvo::SceneOptions o;
    set(o.job);
    try {
      pbvo::Scene::load(path, o);
      ADD_FAILURE() << "no error for " << what;
    } catch (const pbvo::Error& e) {
      EXPECT_NE(std::string(e.what()).find("SceneOptions::job." + what), std::string::npos)
          << e.what();
    }
  };
  fails("width", [](pbvo::RenderJob& j) { j.width = 0; });
  fails("spp", [](pbvo::RenderJob& j) { j.spp = -3; });
  fails("step", [](pbvo::RenderJob& j) { j.step = -1.0; });
  fails("step", [](pbvo::RenderJob& j) { j.step = std::nan(""); });
  fails("queries", [](pbvo::RenderJob& j) { j.queries = -1.0; });
  pbvo::SceneOptions ok;
  ok.job.width = 64, ok.job.height = 32, ok.job.spp = 4, ok.job.step = 0.01, ok.job.queries = 0.0;
  EXPECT_NO_THROW(pbvo::Scene::load(path, ok));
}

TEST(Scene, UnreachableObjectsAreNotLoaded) {
  const auto dir = pbvo::test::scratchDir("scene-unreachable");
  const std::string path = writeScene(dir, "u.yaml", R"(
data_path: [DATA]
objects:
  s: {type: procedural, field: sphere}
  ghost: {type: points, file: stanford-bunny/bun_zipper.ply, radius: 0.004}
  missing: {type: volume, file: does-not-exist.nii.gz}
scene: s
)");
  const auto scene = pbvo::Scene::load(path);
  const pbvo::SceneStats& st = scene->stats();
  EXPECT_TRUE(st.files.empty());
  EXPECT_TRUE(st.indexes.empty());
  EXPECT_EQ(st.unreachable, (std::vector<std::string>{"ghost", "missing"}));
  ASSERT_EQ(st.warnings.size(), 2u);
  EXPECT_NE(st.warnings[0].find("object 'ghost' is not reachable"), std::string::npos);
}

TEST(Scene, OperatorsShortCircuitOnBoxes) {
  const auto dir = pbvo::test::scratchDir("scene-ops");
  auto load = [&](const std::string& term) {
    return pbvo::Scene::load(writeScene(dir, "ops.yaml", R"(
objects:
  a: {type: procedural, field: constant, value: 0.6, bbox: [[0, 0, 0], [2, 2, 2]], color: [1, 0, 0]}
  b: {type: procedural, field: constant, value: 0.3, bbox: [[1, 1, 1], [3, 3, 3]], color: [0, 0, 1]}
scene: )" + term + "\n"));
  };
  const Vec3d onlyA{0.5, 0.5, 0.5}, both{1.5, 1.5, 1.5}, onlyB{2.5, 2.5, 2.5}, none{5, 5, 5};
  auto u = load("union(a, b)");
  EXPECT_EQ(at(*u, onlyA), (pbvo::VolumeSample{0.6, {1, 0, 0}, {}}));
  EXPECT_EQ(at(*u, both), (pbvo::VolumeSample{0.6, {1, 0, 0}, {}}));
  EXPECT_EQ(at(*u, onlyB), (pbvo::VolumeSample{0.3, {0, 0, 1}, {}}));  // absent a: b
  EXPECT_EQ(at(*u, none), pbvo::VolumeSample{});
  EXPECT_EQ(u->bounds(), (pbvo::Box3d{{0, 0, 0}, {3, 3, 3}}));
  auto i = load("intersection(a, b)");
  EXPECT_EQ(at(*i, both), (pbvo::VolumeSample{0.3, {1, 0, 0}, {}}));  // min, SELECT colour
  EXPECT_EQ(at(*i, onlyA), pbvo::VolumeSample{});                     // absent b: empty
  EXPECT_EQ(i->bounds(), (pbvo::Box3d{{1, 1, 1}, {2, 2, 2}}));
  auto d = load("difference(a, b)");
  EXPECT_NEAR(at(*d, both).opacity, 0.3, 1e-15);
  EXPECT_EQ(at(*d, both).color, (pbvo::Rgbd{1, 0, 0}));
  EXPECT_EQ(at(*d, onlyA), (pbvo::VolumeSample{0.6, {1, 0, 0}, {}}));  // absent subtrahend: minuend
  EXPECT_EQ(at(*d, onlyB), pbvo::VolumeSample{});
  EXPECT_EQ(d->bounds(), (pbvo::Box3d{{0, 0, 0}, {2, 2, 2}}));
  auto bl = load("blend(a, b, a)");  // n-ary, folded left
  const pbvo::VolumeSample s = at(*bl, both);
  EXPECT_EQ(s.opacity, 1.0);  // min(1, 0.6 + 0.3 + 0.6)
  EXPECT_NEAR(s.color.r, (0.9 * (0.6 / 0.9) + 0.6) / 1.5,
              1e-15);  // O_ab = 0.9, C_ab = (0.6 C_a + 0.3 C_b) / 0.9
  EXPECT_EQ(at(*bl, onlyB), (pbvo::VolumeSample{0.3, {0, 0, 1}, {}}));
  // Counters: outside a's box nothing below it is evaluated.
  auto ctx = u->makeContext();
  u->evaluate(onlyB, pbvo::kEvalOpacity, *ctx);
  EXPECT_EQ(ctx->counters().terminalEvaluations, 1u);
  EXPECT_EQ(ctx->counters().boxSkips, 1u);
}

// docs/scene-format.md has a line for every operator of the table.
TEST(Scene, TheFormatDocsNameEveryOperator) {
  std::ifstream is(fs::path(PBVO_SOURCE_DIR) / "docs" / "scene-format.md");
  const std::string docs((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
  ASSERT_FALSE(docs.empty());
  for (const pbvo::CvgOperatorRule& row : pbvo::kCvgOperators)
    EXPECT_NE(docs.find("| `" + std::string(row.name) + "("), std::string::npos) << row.name;
}

TEST(Scene, TransformsBoxesAndGradients) {
  const auto dir = pbvo::test::scratchDir("scene-xf");
  const auto scene = pbvo::Scene::load(writeScene(dir, "xf.yaml", R"(
objects:
  s: {type: procedural, field: sphere, bbox: [[0, 0, 0], [2, 2, 2]]}
  moved: {type: cvg, term: s, transform: {translate: [10, 0, 0]}}
  turned:
    type: cvg
    term: s
    transform: [{scale: [1, 2, 1]}, {rotate: {axis: [0, 0, 1], degrees: 90}}, {translate: [0, 20, 0]}]
scene: union(moved, turned)
)"));
  // moved: centre at (11, 1, 1), radius 1 in world units (F = 1 - 2|x_n - c| with x_n = p/2).
  EXPECT_EQ(at(*scene, {11, 1, 1}).opacity, 1.0);
  EXPECT_DOUBLE_EQ(at(*scene, {11.5, 1, 1}).opacity, 0.5);
  EXPECT_EQ(at(*scene, {1, 1, 1}).opacity, 0.0);
  // turned: scale y by 2, rotate 90° about z (x -> y, y -> -x), then translate by (0, 20, 0):
  // the centre (1, 1, 1) goes to (1, 2, 1) -> (-2, 1, 1) -> (-2, 21, 1).
  EXPECT_NEAR(at(*scene, {-2, 21, 1}).opacity, 1.0, 1e-12);
  EXPECT_NEAR(at(*scene, {-3, 21, 1}).opacity, 0.5,
              1e-12);  // 1 along the stretched axis = 0.5 in x_n
  EXPECT_NEAR(at(*scene, {-2, 21.5, 1}).opacity, 0.5, 1e-12);
  // Gradients through the transforms against central differences.
  auto ctx = scene->makeContext();
  for (const Vec3d p : {Vec3d{11.3, 1.2, 0.9}, Vec3d{-2.4, 21.3, 1.2}}) {
    const pbvo::VolumeSample g = scene->evaluate(p, pbvo::kEvalGradient, *ctx);
    for (int a = 0; a < 3; ++a) {
      Vec3d pp = p, pm = p;
      pp[a] += 1e-6;
      pm[a] -= 1e-6;
      const double fd =
          (scene->evaluate(pp, 0, *ctx).opacity - scene->evaluate(pm, 0, *ctx).opacity) / 2e-6;
      EXPECT_NEAR(g.gradient[a], fd, 1e-6);
    }
  }
}

TEST(Scene, ColoursPerPointAndByTransferFunction) {
  const auto dir = pbvo::test::scratchDir("scene-colour");
  pbvo::writePointSetPly(
      (dir / "two.ply").string(),
      pbvo::PointSet({{0, 0, 0}, {1, 0, 0}}, {1, 1}, {1, 1}, {{1, 0, 0}, {0, 0, 1}}));
  const auto scene = pbvo::Scene::load(writeScene(dir, "c.yaml", R"(
objects:
  p: {type: points, file: two.ply, radius: {from: radius}, kernel: sk97, color: per-point}
  q:
    type: points
    file: two.ply
    radius: {from: radius}
    kernel: sk97
    color: [[0, 0, 0, 0], [1, 1, 1, 1]]
    transform: {translate: [0, 10, 0]}
scene: union(p, q)
)"));
  // Two points of radius 1 at x = 0 and 1; at x = 0.25: u = 0.25 and 0.75.
  const double w0 = std::pow(1 - 0.0625, 4), w1 = std::pow(1 - 0.5625, 4);
  const pbvo::VolumeSample s = at(*scene, {0.25, 0, 0});
  EXPECT_NEAR(s.opacity, w0 + w1, 1e-15);  // w_sum < 1, η = 1: V = S
  EXPECT_NEAR(s.color.r, w0 / (w0 + w1), 1e-15);
  EXPECT_NEAR(s.color.b, w1 / (w0 + w1), 1e-15);
  const pbvo::VolumeSample t = at(*scene, {0.25, 10, 0});
  EXPECT_NEAR(t.color.g, w0 + w1, 1e-15);      // grey ramp of V
  EXPECT_EQ(scene->stats().files.size(), 2u);  // with and without colours: two point sets
}

TEST(Scene, JsonScenesLoadToo) {
  const auto dir = pbvo::test::scratchDir("scene-json");
  const auto scene = pbvo::Scene::load(writeScene(dir, "s.json", R"json({
  "objects": {"s": {"type": "procedural", "field": "sphere"}, "c": {"type": "procedural", "field": "cylinder"}},
  "scene": "intersection(s, c)",
  "camera": {"type": "orthographic", "eye": [0.5, 0.5, 3], "at": [0.5, 0.5, 0.5], "view_height": 1.2}
})json"));
  EXPECT_EQ(scene->camera().type, pbvo::CameraSpec::Type::Orthographic);
  EXPECT_DOUBLE_EQ(at(*scene, {0.5, 0.6, 0.5}).opacity, 0.8);
}

// Every file in tests/scenes/bad names the errors it must produce in "# expect: L:C: message".
TEST(Scene, MalformedScenesReportFileLineColumn) {
  const fs::path dir = fs::path(PBVO_SOURCE_DIR) / "tests" / "scenes" / "bad";
  const auto scratch = pbvo::test::scratchDir("scene-bad");
  std::ofstream(scratch / "pts.xyz") << "0 0 0\n";
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    ++files;
    // Run from a copy beside pts.xyz so that only the intended error occurs.
    const fs::path copy = scratch / entry.path().filename();
    fs::copy_file(entry.path(), copy, fs::copy_options::overwrite_existing);
    std::vector<std::string> expected;
    std::ifstream is(copy);
    for (std::string line; std::getline(is, line);)
      if (line.rfind("# expect: ", 0) == 0)
        expected.push_back(copy.string() + ":" + line.substr(10));
    ASSERT_FALSE(expected.empty()) << entry.path();
    try {
      pbvo::Scene::load(copy.string());
      ADD_FAILURE() << entry.path() << " loaded without error";
    } catch (const pbvo::Error& e) {
      const std::string what = e.what();
      for (const std::string& x : expected)
        EXPECT_NE(what.find(x), std::string::npos) << "expected: " << x << "\ngot:\n" << what;
      EXPECT_EQ(static_cast<std::size_t>(std::count(what.begin(), what.end(), '\n')) + 1,
                expected.size())
          << what;
    }
  }
  EXPECT_GE(files, 10);
}

// `raster: h` on a points object samples V pre-rasterised at vertices lo + (i, j, k)·h: exactly
// float(V) at a vertex, and the exact object is unchanged beside it.
TEST(Scene, RasterisedPointsAgreeWithTheFieldAtVertices) {
  const auto dir = pbvo::test::scratchDir("scene-raster");
  pbvo::writePointSetPly((dir / "two.ply").string(),
                         pbvo::PointSet({{0, 0, 0}, {1, 0, 0}}, {1, 1}, {0.5, 1}));
  const auto scene = pbvo::Scene::load(writeScene(dir, "r.yaml", R"(
objects:
  exact: {type: points, file: two.ply, radius: {from: radius}, value: {from: value}, kernel: sk97}
  coarse:
    type: points
    file: two.ply
    radius: {from: radius}
    value: {from: value}
    kernel: sk97
    raster: 0.25
    transform: {translate: [0, 10, 0]}
scene: union(exact, coarse)
)"));
  // Domain lo = (-1, -1, -1); the vertex (5, 4, 4) is at (0.25, 0, 0): u = 0.25, 0.75.
  const double w0 = std::pow(1 - 0.0625, 4), w1 = std::pow(1 - 0.5625, 4);
  const double v = 0.5 * w0 + 1 * w1;  // w_sum < 1, η = 1: V = S
  EXPECT_NEAR(at(*scene, {0.25, 0, 0}).opacity, v, 1e-15);
  EXPECT_EQ(at(*scene, {0.25, 10, 0}).opacity, static_cast<double>(static_cast<float>(v)));
  // Between vertices: the trilinear blend, close to but not equal to V.
  const double mid = at(*scene, {0.375, 10, 0}).opacity;
  EXPECT_NE(mid, at(*scene, {0.375, 0, 0}).opacity);
  EXPECT_NEAR(mid, at(*scene, {0.375, 0, 0}).opacity, 0.05);
}

}  // namespace

namespace {

// Nesting levels = cvg objects + operators on the longest path; the limit is exact and
// configurable, for operators inside one term and for chains of cvg objects alike.
TEST(Scene, NestingLimitIsExactAndConfigurable) {
  const auto dir = pbvo::test::scratchDir("scene-nesting");
  const auto load = [&](const std::string& text, std::size_t limit) {
    pbvo::SceneOptions o;
    o.maxNesting = limit;
    std::ofstream(dir / "n.yaml") << text;
    return pbvo::Scene::load((dir / "n.yaml").string(), o);
  };
  const std::string s = "  s: {type: procedural, field: sphere}\n";
  // A root term of 12 nested unions: 12 levels.
  std::string term = "s";
  for (int i = 0; i < 12; ++i)
    term = "union(s, " + term + ")";
  const std::string deep = "objects:\n" + s + "scene: \"" + term + "\"\n";
  EXPECT_NO_THROW(load(deep, 12));
  EXPECT_THROW(load(deep, 11), pbvo::Error);
  // A chain of 6 cvg objects, each one union: 12 levels.
  std::string chain = "objects:\n" + s;
  for (int i = 0; i < 6; ++i)
    chain += "  c" + std::to_string(i) + ": {type: cvg, term: \"union(s, " +
             (i == 5 ? std::string("s") : "c" + std::to_string(i + 1)) + ")\"}\n";
  chain += "scene: c0\n";
  EXPECT_NO_THROW(load(chain, 12));
  try {
    load(chain, 11);
    ADD_FAILURE() << "loaded beyond the limit";
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("nested deeper than the limit of 11 levels"),
              std::string::npos)
        << e.what();
  }
  // The root term's operators count on top of the chain.
  std::string above = chain;
  above.replace(above.find("scene: c0"), 9, "scene: \"union(s, c0)\"");
  EXPECT_NO_THROW(load(above, 13));
  EXPECT_THROW(load(above, 12), pbvo::Error);
  EXPECT_THROW(load(chain, 0), pbvo::Error);
  EXPECT_THROW(load(chain, pbvo::kMaxNestingLimit + 1), pbvo::Error);
}

// Random balls with radii spread by 4, one object as it is and again shifted by about a radius
// (two instances of one terminal, overlapping), one through a rotation, a scaling and a bbox (so
// the sweep runs in a different frame), and a cloud far from the origin.
std::unique_ptr<pbvo::Scene> sweptScene() {
  const auto dir = pbvo::test::scratchDir("scene-ray-sweeps");
  const auto writeCloud = [&](const std::string& name, double offset, double scale) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> unit(0, 1);
    std::vector<Vec3d> p;
    std::vector<double> r, v;
    for (int i = 0; i < 4000; ++i) {
      p.push_back(Vec3d{offset, offset, offset} + Vec3d{unit(rng), unit(rng), unit(rng)} * scale);
      r.push_back(scale * (0.02 + 0.06 * unit(rng)));
      v.push_back(unit(rng));
    }
    std::vector<pbvo::Rgb> c(p.size(), pbvo::Rgb{0.8f, 0.4f, 0.2f});
    pbvo::writePointSetPly((dir / name).string(), pbvo::PointSet(p, r, v, c));
  };
  writeCloud("near.ply", 0, 1);
  writeCloud("far.ply", 1e9, 1);
  return pbvo::Scene::load(writeScene(dir, "sweeps.yaml", R"(
objects:
  a: {type: points, file: near.ply, kernel: wyvill, color: per-point, index: kdtree}
  b0: {type: points, file: near.ply, kernel: {name: chen, alpha1: 1.2, alpha2: 3},
       bbox: [[0, 0, 0], [0.5, 2, 1]], opacity: [[0, 0], [0.5, 0.4], [1, 0.9]]}
  b: {type: cvg, term: b0, transform: {rotate: {axis: [1, 2, 3], degrees: 40}, translate: [0.2, 0, 0.1]}}
  a2: {type: cvg, term: a, transform: {translate: [0.05, 0, 0]}}
  far: {type: points, file: far.ply}
  sph: {type: points, file: near.ply, kernel: m6, blend: sph, mass: 1e-4, density: 1,
        transform: {translate: [0, 0.1, 0]}, opacity: [[0, 0], [100, 0.5]]}
  per: {type: points, file: near.ply, kernel: m4, periodic: [[0, 0, 0], [1, 1, 1]],
        transform: {translate: [0.3, -0.2, 0.1]}}
scene: union(a, a2, b, far, sph, per)
)"));
}

// Ray sweeps (Scene::beginRay, evaluateOnRay) against Scene::evaluate at the same positions,
// field for field and bit for bit: random balls with radii spread by 4, one object as it is and
// again shifted by about a radius (two instances of one terminal, overlapping), one through a
// rotation, a scaling and a bbox (so the sweep runs in a different frame), samples
// advancing by random steps from 1e-12 to several cells of the ray grid, repeated, and stepping
// back within the last step. A sample further back, and rays far from the origin (beyond the
// sweeps' bound on coordinates / r_min, ray_grid.hpp), fall back to index queries with the same
// values. One object is an SPH sum (its particle weights on the sweep's path too), one a
// periodic box (its images across the faces stored beside the points).
TEST(Scene, RaySweepsGiveExactlyTheValuesOfIndexQueries) {
  const auto scene = sweptScene();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0, 1);
  auto swept = scene->makeContext(), queried = scene->makeContext();
  const unsigned flags = pbvo::kEvalColor | pbvo::kEvalGradient;
  int compared = 0, nonZero = 0, mismatches = 0;
  const auto compare = [&](double t, const Vec3d& o, const Vec3d& d) {
    const pbvo::VolumeSample s = scene->evaluateOnRay(t, flags, *swept);
    const pbvo::VolumeSample e = scene->evaluate(o + d * t, flags, *queried);
    ++compared;
    nonZero += e.opacity > 0;
    mismatches += !(s.opacity == e.opacity && s.color == e.color && s.gradient == e.gradient);
  };
  for (int ray = 0; ray < 300; ++ray) {
    const bool far = ray % 10 == 9;
    const Vec3d base = far ? Vec3d{1e9, 1e9, 1e9} : Vec3d{0, 0, 0};
    const Vec3d from = base + Vec3d{unit(rng), unit(rng), unit(rng)} * 3 - Vec3d{1, 1, 1};
    const Vec3d to = base + Vec3d{unit(rng), unit(rng), unit(rng)};
    const Vec3d d = (to - from) * (0.5 + unit(rng));  // not unit length
    scene->beginRay(from, d, 0, 4, *swept);
    double previous = 0, t = 0;
    while (t < 4) {
      // Every third ray takes long steps (several cells of the ray grid at a time).
      const double step =
          ray % 3 == 0 ? 0.05 + 0.45 * unit(rng) : std::pow(10.0, -12 + 11.5 * unit(rng));
      const double back = previous + (t - previous) * unit(rng);  // within the last step
      previous = t;
      t += step;
      compare(t, from, d);
      if (unit(rng) < 0.2) compare(t, from, d);
      if (ray % 3 == 0 || unit(rng) < 0.2) compare(std::max(previous, back), from, d);
    }
    compare(previous * 0.5, from, d);  // further back: answered by the indexes
    compare(5, from, d);               // beyond the ray's range: the same
  }
  EXPECT_EQ(mismatches, 0) << "of " << compared << " samples";
  EXPECT_GT(nonZero, compared / 20);
  const pbvo::SceneCounters c = swept->counters();
  EXPECT_GT(c.sweptQueries, c.pointQueries / 2) << "the sweeps answered too few samples";
  EXPECT_LT(c.sweptQueries, c.pointQueries) << "the fallbacks never ran";
  EXPECT_GT(c.chords, 0u);
  // Without a begun ray evaluateOnRay is evaluate at the last ray's point, by index queries.
  auto fresh = scene->makeContext();
  EXPECT_EQ(scene->evaluateOnRay(0.5, flags, *fresh).opacity,
            scene->evaluate({0, 0, 0}, flags, *queried).opacity);
  EXPECT_EQ(fresh->counters().sweptQueries, 0u);
}

// Runs (Scene::evaluateRun) on the scene above against Scene::evaluate, field for field and bit
// for bit: runs of 1 to 256 samples with random gaps from 1e-12 to several cells of the ray grid,
// and with and without gradient and colour; every fifth run goes back inside the run before (a
// bisection's points) and some further back (answered by the indexes, the same values).
TEST(Scene, RunsOfSamplesGiveExactlyTheValuesOfIndexQueries) {
  const auto scene = sweptScene();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0, 1);
  auto swept = scene->makeContext(), queried = scene->makeContext();
  int compared = 0, nonZero = 0, mismatches = 0;
  std::vector<double> t;
  std::vector<pbvo::VolumeSample> out;
  for (int ray = 0; ray < 200; ++ray) {
    const bool far = ray % 10 == 9;
    const Vec3d base = far ? Vec3d{1e9, 1e9, 1e9} : Vec3d{0, 0, 0};
    const Vec3d from = base + Vec3d{unit(rng), unit(rng), unit(rng)} * 3 - Vec3d{1, 1, 1};
    const Vec3d d = (base + Vec3d{unit(rng), unit(rng), unit(rng)} - from) * (0.5 + unit(rng));
    const unsigned flags = (ray % 3 == 0 ? pbvo::kEvalColor : 0u) |
                           (ray % 2 == 0 ? pbvo::kEvalGradient : 0u) | pbvo::kEvalOpacity;
    scene->beginRay(from, d, 0, 4, *swept);
    double next = 0, lastStart = 0, lastEnd = 0;
    for (int run = 0; next < 4; ++run) {
      const std::size_t n = 1 + static_cast<std::size_t>(unit(rng) * unit(rng) * 256);
      const double gap = std::pow(10.0, -12 + 11 * unit(rng));
      const bool back = run % 5 == 4;  // inside the run before, or (1 in 4) before it
      double start = back ? lastStart + (lastEnd - lastStart) * unit(rng) : next;
      if (back && run % 20 == 19) start = lastStart * 0.5;
      t.resize(n);
      for (std::size_t j = 0; j < n; ++j) {
        t[j] = start;
        start += back ? (lastEnd - lastStart) * 1e-3 * unit(rng) : gap * (0.5 + unit(rng));
      }
      out.resize(n);
      scene->evaluateRun(t, flags, *swept, out);
      for (std::size_t j = 0; j < n; ++j) {
        const pbvo::VolumeSample e = scene->evaluate(from + d * t[j], flags, *queried);
        ++compared;
        nonZero += e.opacity > 0;
        mismatches += !(out[j].opacity == e.opacity && out[j].color == e.color &&
                        out[j].gradient == e.gradient);
      }
      if (!back) {
        lastStart = t.front();
        lastEnd = t.back();
        next = start;
      }
    }
  }
  EXPECT_EQ(mismatches, 0) << "of " << compared << " samples";
  EXPECT_GT(nonZero, compared / 20);
  const pbvo::SceneCounters c = swept->counters();
  EXPECT_GT(c.sweptQueries, c.pointQueries * 3 / 4) << "the runs answered too few samples";
  EXPECT_LT(c.sweptQueries, c.pointQueries) << "the fallbacks never ran";
  t.assign(257, 0.5);
  out.resize(257);
  EXPECT_THROW(scene->evaluateRun(t, pbvo::kEvalOpacity, *swept, out), pbvo::Error);
}

}  // namespace

namespace {

// A volume with NaN voxels (a brain mask's outside, as SPM and FSL write it): refused by default
// with the option named, loaded with non_finite: background (counted in the stats, part of the
// volume's cache key).
TEST(Scene, NonFiniteVolumesAreRefusedOrBackground) {
  const auto dir = pbvo::test::scratchDir("scene-non-finite");
  std::vector<float> v(4 * 4 * 4, 2.0f);
  for (std::size_t i = 0; i < 16; ++i)
    v[i] = std::numeric_limits<float>::quiet_NaN();  // the slice k = 0
  std::ofstream(dir / "masked.raw", std::ios::binary)
      .write(reinterpret_cast<const char*>(v.data()), static_cast<long>(v.size() * 4));
  const std::string raw = "file: masked.raw, raw: {dims: [4, 4, 4], type: float32}";
  try {
    pbvo::Scene::load(
        writeScene(dir, "refused.yaml", "objects:\n  m: {type: volume, " + raw + "}\nscene: m\n"));
    ADD_FAILURE() << "NaN voxels were accepted";
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "masked.raw: voxel (0, 0, 0) is not finite (non_finite: background"),
              std::string::npos)
        << e.what();
  }
  const auto scene = pbvo::Scene::load(writeScene(
      dir, "background.yaml",
      "objects:\n  m: {type: volume, " + raw + ", non_finite: background}\n  r: {type: volume, " +
          raw + ", non_finite: refuse, transform: {translate: [9, 0, 0]}}\nscene: m\n"));
  ASSERT_EQ(scene->stats().files.size(), 1u);  // r is not reachable
  EXPECT_EQ(scene->stats().files[0].nonFiniteVoxels, 16u);
  EXPECT_EQ(scene->stats().files[0].elements, 48u);
  try {
    pbvo::Scene::load(
        writeScene(dir, "bad.yaml",
                   "objects:\n  m: {type: volume, " + raw + ", non_finite: ignore}\nscene: m\n"));
    ADD_FAILURE();
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "bad.yaml:2:90: object 'm': non_finite must be refuse or background, got "
                  "'ignore'"),
              std::string::npos)
        << e.what();
  }
  try {
    pbvo::Scene::load(writeScene(
        dir, "frame.yaml",
        "objects:\n  m: {type: volume, " + raw + ", frame: file, voxel_size: 2}\nscene: m\n"));
    ADD_FAILURE();
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("voxel_size does not apply with frame: file"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace

// Scene::sampleField against the closed form: a volume whose voxels are their x index (trilinear
// interpolation reproduces it exactly) sampled at the cell centres of an n³ lattice over its data
// box [0, 15]³ gives x = (i + 1/2) / n · 15, n² times each; unknown and cvg objects are refused.
TEST(Scene, TheFieldOfATerminalIsSampledOverItsDataBox) {
  const auto dir = pbvo::test::scratchDir("scene-sample-field");
  std::vector<float> v(16 * 16 * 16);
  for (std::size_t i = 0; i < v.size(); ++i)
    v[i] = static_cast<float>(i % 16);
  std::ofstream(dir / "ramp.raw", std::ios::binary)
      .write(reinterpret_cast<const char*>(v.data()), static_cast<long>(v.size() * 4));
  const auto scene = pbvo::Scene::load(writeScene(
      dir, "ramp.yaml",
      "objects:\n  ramp: {type: volume, file: ramp.raw, raw: {dims: [16, 16, 16], type: float32}}\n"
      "  g: {type: cvg, term: ramp}\nscene: g\n"));
  const int n = 8;
  std::vector<double> got = scene->sampleField("ramp", n);
  ASSERT_EQ(got.size(), static_cast<std::size_t>(n * n * n));
  std::sort(got.begin(), got.end());
  for (int i = 0; i < n; ++i)
    for (int m = 0; m < n * n; ++m)
      EXPECT_NEAR(got[static_cast<std::size_t>(i * n * n + m)], (i + 0.5) / n * 15, 1e-5);
  EXPECT_THROW(scene->sampleField("nothing", n), pbvo::Error);
  EXPECT_THROW(scene->sampleField("g", n), pbvo::Error);
  EXPECT_THROW(scene->sampleField("ramp", 0), pbvo::Error);
}
