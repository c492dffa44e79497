// SceneBuilder: a scene built in code renders the bytes of the same scene from a file, whose
// loader is the builder's client; the builder's values get the file's checks and messages.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "pbvo/pbvo.hpp"
#include "pbvo/render/render.hpp"
#include "pbvo/scene/scene.hpp"
#include "pbvo/scene/scene_builder.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using pbvo::Vec3d;

// A 24 x 20 x 16 volume whose voxels hold a smooth blob (written to a .vdb for the file scene).
std::shared_ptr<const pbvo::VolumeData> blob() {
  const std::array<std::int64_t, 3> n{24, 20, 16};
  std::vector<float> v(static_cast<std::size_t>(n[0] * n[1] * n[2]));
  std::size_t o = 0;
  for (std::int64_t k = 0; k < n[2]; ++k)
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t i = 0; i < n[0]; ++i) {
        const double x = (i - 11.5) / 12, y = (j - 9.5) / 10, z = (k - 7.5) / 8;
        v[o++] = static_cast<float>(std::exp(-3 * (x * x + y * y + z * z)));
      }
  return pbvo::VolumeData::fromDense(n, v, {1, 1, 1}, "blob");
}

// The scene both ways: the bunny's points (radius from its confidence), the blob volume, a
// random field, a cvg object with a transform, and four operators.
const char* kSceneFile = R"(
objects:
  bunny:
    type: points
    file: BUNNY
    radius: {from: confidence, map: [0, 1, 0.002, 0.006]}
    kernel: chen:alpha1=1.2,alpha2=3
    index: octree
    bbox: [[-0.1, 0.03, -0.07], [0.07, 0.19, 0.07]]
    opacity: [[0, 0], [0.3, 0.6], [1, 0.9]]
    color: [0.9, 0.7, 0.5]
  blob:
    type: volume
    file: BLOB
    bbox: [[-0.05, 0.05, -0.05], [0.05, 0.15, 0.05]]
    opacity: [[0, 0], [0.5, 0], [1, 0.5]]
    color: [[0, 0.2, 0.2, 1], [1, 1, 0.3, 0.2]]
  noise:
    type: procedural
    field: random
    resolution: 8
    seed: 7
    bbox: [[-0.12, 0.02, -0.02], [0.1, 0.2, 0.02]]
    opacity: [[0, 0], [1, 0.2]]
  pair:
    type: cvg
    term: blend(bunny, blob)
    transform:
      - rotate: {axis: [0, 1, 0], degrees: 20}
      - translate: [0.01, 0, 0]
scene: union(pair, difference(noise, bunny))
camera: {eye: [0, 0.11, 0.5], at: [0, 0.11, 0], fov: 28, width: 48, height: 40}
render: {step: 0.002, early_termination: 0.99, iso: 0.3}
)";

std::unique_ptr<pbvo::Scene> builtScene(const std::string& blobFile) {
  pbvo::SceneBuilder b;
  pbvo::PointObject bunny;
  pbvo::PointLoadOptions lo;
  lo.radius =
      pbvo::AttributeSource::property("confidence", pbvo::LinearMap::make(0, 1, 0.002, 0.006));
  bunny.points =
      std::make_shared<const pbvo::PointSet>(pbvo::loadPointSet(pbvo::test::bunnyPath(), lo));
  bunny.kernel = pbvo::Kernel::parse("chen:alpha1=1.2,alpha2=3");
  bunny.index = "octree";
  pbvo::ObjectCommon bc;
  bc.bbox = pbvo::Box3d{{-0.1, 0.03, -0.07}, {0.07, 0.19, 0.07}};
  bc.opacity = pbvo::TransferFunction({{0, 0}, {0.3, 0.6}, {1, 0.9}});
  bc.color.constant = {0.9, 0.7, 0.5};
  b.points("bunny", bunny, bc);

  pbvo::VolumeObject blobObject;
  blobObject.file = blobFile;  // from the file, as the scene file has it
  pbvo::ObjectCommon vc;
  vc.bbox = pbvo::Box3d{{-0.05, 0.05, -0.05}, {0.05, 0.15, 0.05}};
  vc.opacity = pbvo::TransferFunction({{0, 0}, {0.5, 0}, {1, 0.5}});
  vc.color.kind = pbvo::ColorSpec::Kind::Transfer;
  vc.color.transfer = pbvo::ColorTransferFunction({{0, {0.2, 0.2, 1}}, {1, {1, 0.3, 0.2}}});
  b.volume("blob", blobObject, vc);

  pbvo::RandomFieldParams rp;
  rp.resolution = 8;
  rp.seed = 7;
  pbvo::ObjectCommon nc;
  nc.bbox = pbvo::Box3d{{-0.12, 0.02, -0.02}, {0.1, 0.2, 0.02}};
  nc.opacity = pbvo::TransferFunction({{0, 0}, {1, 0.2}});
  b.procedural("noise", pbvo::ProceduralField::random(rp), nc);

  b.cvg("pair", "blend(bunny, blob)",
        pbvo::Affine3::translation({0.01, 0, 0}) * pbvo::Affine3::rotation({0, 1, 0}, 20));
  b.scene("union(pair, difference(noise, bunny))");
  pbvo::CameraSpec c;
  c.eye = {0, 0.11, 0.5};
  c.at = {0, 0.11, 0};
  c.fov = 28;
  c.width = 48;
  c.height = 40;
  b.camera(c);
  pbvo::RenderSpec r;
  r.step = 0.002;
  r.earlyTermination = 0.99;
  r.iso = 0.3;
  b.render(r);
  return b.build();
}

// Equal bytes of two float arrays (memcmp, which must not see the null data of empty ones).
bool sameBytes(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

bool sameBytes(const pbvo::Image& a, const pbvo::Image& b) {
  return a.width == b.width && a.height == b.height && sameBytes(a.rgba, b.rgba) &&
         sameBytes(a.depth, b.depth);
}

TEST(SceneBuilder, TheSceneBuiltInCodeRendersTheBytesOfTheSceneFile) {
  const fs::path dir = pbvo::test::scratchDir("scene-builder");
  const std::string blobFile = (dir / "blob.vdb").string();
  blob()->writeVdb(blobFile);
  std::string text = kSceneFile;
  text.replace(text.find("BUNNY"), 5, pbvo::test::bunnyPath());
  text.replace(text.find("BLOB"), 4, blobFile);
  std::ofstream(dir / "scene.yaml") << text;
  const auto fromFile = pbvo::Scene::load((dir / "scene.yaml").string());
  const auto fromText = pbvo::Scene::fromYaml(text);
  const auto built = builtScene(blobFile);
  for (const auto mode : {pbvo::RenderSpec::Mode::Dvr, pbvo::RenderSpec::Mode::Iso}) {
    pbvo::RenderSettings sf = pbvo::RenderSettings::from(*fromFile);
    pbvo::RenderSettings sb = pbvo::RenderSettings::from(*built);
    sf.render.mode = sb.render.mode = mode;
    pbvo::RenderStats stats;
    const pbvo::Image a = pbvo::render(*fromFile, sf, &stats);
    const pbvo::Image b = pbvo::render(*built, sb);
    pbvo::RenderSettings st = pbvo::RenderSettings::from(*fromText);
    st.render.mode = mode;
    const pbvo::Image t = pbvo::render(*fromText, st);
    ASSERT_EQ(a.width, 48);
    ASSERT_EQ(a.height, 40);
    double alpha = 0;
    for (std::size_t i = 3; i < a.rgba.size(); i += 4)
      alpha += a.rgba[i];
    std::printf("[ builder ] %s: alpha sum %.3f over 1920 pixels, %llu samples\n",
                std::string(pbvo::toString(mode)).c_str(), alpha,
                static_cast<unsigned long long>(stats.samples));
    EXPECT_GT(alpha, 50);  // the view shows the scene
    EXPECT_TRUE(sameBytes(a, b)) << toString(mode);
    EXPECT_TRUE(sameBytes(a, t)) << toString(mode);
  }
}

// The message of the first error of `f`, without its location.
template <class F>
std::string firstError(F&& f) {
  try {
    f();
  } catch (const pbvo::ErrorList& e) {
    return e.errors().empty() ? e.message() : e.errors()[0].message();
  } catch (const pbvo::Error& e) {
    return e.message();
  }
  return "no error";
}

std::string yamlError(const std::string& objects, const std::string& rest = "") {
  return firstError([&] { pbvo::Scene::fromYaml("objects:\n" + objects + "\nscene: a\n" + rest); });
}

TEST(SceneBuilder, ValuesGetTheChecksAndMessagesOfTheFileLoader) {
  const std::string ball = "  a: {type: procedural, field: sphere}";
  const auto built = [](auto&& add) {
    return firstError([&] {
      pbvo::SceneBuilder b;
      add(b);
      b.scene("a");
      b.build();
    });
  };
  const auto sphere = [](pbvo::SceneBuilder& b, pbvo::ObjectCommon c = {}) {
    b.procedural("a", pbvo::ProceduralField::sphere(), c);
  };
  // Camera and render values: the same rule and message either way.
  for (const auto& [key, value, set] :
       std::vector<std::tuple<std::string, std::string, std::function<void(pbvo::CameraSpec&)>>>{
           {"fov", "200", [](pbvo::CameraSpec& c) { c.fov = 200; }},
           {"width", "0", [](pbvo::CameraSpec& c) { c.width = 0; }},
           {"spp", "2000", [](pbvo::CameraSpec& c) { c.spp = 2000; }},
           {"view_height", "-1", [](pbvo::CameraSpec& c) { c.viewHeight = -1; }}}) {
    const std::string fromFile = yamlError(ball, "camera: {" + key + ": " + value + "}");
    const std::string fromCode = built([&, &set = set](pbvo::SceneBuilder& b) {
      sphere(b);
      pbvo::CameraSpec c;
      set(c);
      b.camera(c);
    });
    EXPECT_NE(fromFile.find("camera: " + key + " must be"), std::string::npos) << fromFile;
    EXPECT_EQ(fromCode, fromFile);
  }
  for (const auto& [key, value, set] :
       std::vector<std::tuple<std::string, std::string, std::function<void(pbvo::RenderSpec&)>>>{
           {"step", "-1", [](pbvo::RenderSpec& r) { r.step = -1; }},
           {"early_termination", "0", [](pbvo::RenderSpec& r) { r.earlyTermination = 0; }},
           {"iso", "1.5", [](pbvo::RenderSpec& r) { r.iso = 1.5; }},
           {"shininess", "1e5", [](pbvo::RenderSpec& r) { r.shininess = 1e5; }},
           {"tile", "0", [](pbvo::RenderSpec& r) { r.tileSize = 0; }},
           {"refine_threshold", "0", [](pbvo::RenderSpec& r) { r.refineThreshold = 0; }},
           {"refine_factor", "4096", [](pbvo::RenderSpec& r) { r.refineFactor = 4096; }}}) {
    const std::string fromFile = yamlError(ball, "render: {" + key + ": " + value + "}");
    const std::string fromCode = built([&, &set = set](pbvo::SceneBuilder& b) {
      sphere(b);
      pbvo::RenderSpec r;
      set(r);
      b.render(r);
    });
    EXPECT_NE(fromFile.find("render: " + key + " must be"), std::string::npos) << fromFile;
    EXPECT_EQ(fromCode, fromFile);
  }
  // Object keys.
  EXPECT_EQ(built([&](pbvo::SceneBuilder& b) {
              pbvo::ObjectCommon c;
              c.bbox = pbvo::Box3d{{1, 0, 0}, {0, 1, 1}};
              sphere(b, c);
            }),
            yamlError("  a: {type: procedural, field: sphere, bbox: [[1, 0, 0], [0, 1, 1]]}"));
  EXPECT_EQ(built([&](pbvo::SceneBuilder& b) {
              pbvo::ObjectCommon c;
              c.color.constant = {2, 0, 0};
              sphere(b, c);
            }),
            yamlError("  a: {type: procedural, field: sphere, color: [2, 0, 0]}"));
  EXPECT_EQ(built([&](pbvo::SceneBuilder& b) {
              pbvo::ObjectCommon c;
              c.color.kind = pbvo::ColorSpec::Kind::PerPoint;
              sphere(b, c);
            }),
            yamlError("  a: {type: procedural, field: sphere, color: per-point}"));
  EXPECT_EQ(built([&](pbvo::SceneBuilder& b) {
              pbvo::PointObject p;
              p.file = "x.ply";
              p.radius = pbvo::AttributeSource::constant(0);
              b.points("a", p);
            }),
            yamlError("  a: {type: points, file: x.ply, radius: 0}"));
  EXPECT_EQ(built([&](pbvo::SceneBuilder& b) {
              pbvo::PointObject p;
              p.file = "no-such-file.ply";
              b.points("a", p);
            }).substr(0, 52),
            yamlError("  a: {type: points, file: no-such-file.ply}").substr(0, 52));
  // Ids and terms, with the loader's "did you mean".
  const std::string unknown = firstError([] {
    pbvo::SceneBuilder b;
    b.procedural("ball", pbvo::ProceduralField::sphere());
    b.scene("union(ball, bal)");
    b.build();
  });
  EXPECT_EQ(unknown, firstError([] {
              pbvo::Scene::fromYaml(
                  "objects:\n  ball: {type: procedural, field: sphere}\nscene: union(ball, bal)\n");
            }));
  EXPECT_EQ(unknown, "unknown object id 'bal' (did you mean 'ball'?)");
  EXPECT_EQ(built([&](pbvo::SceneBuilder& b) {
              sphere(b);
              sphere(b);
            }),
            "object id 'a' defined twice");
  EXPECT_EQ(built([&](pbvo::SceneBuilder& b) {
              b.procedural("union", pbvo::ProceduralField::sphere());
            }).substr(0, 24),
            "object id 'union' must s");
  // Where the term's error is: column 13 of the root term.
  try {
    pbvo::SceneBuilder b;
    b.procedural("ball", pbvo::ProceduralField::sphere());
    b.scene("union(ball, bal)");
    b.build();
    ADD_FAILURE() << "no error";
  } catch (const pbvo::ErrorList& e) {
    ASSERT_EQ(e.errors().size(), 1u);
    EXPECT_EQ(e.errors()[0].where().toString(), "scene term:1:13");
  }
}

TEST(SceneBuilder, DataInMemoryIsCheckedAndShared) {
  const auto points = std::make_shared<const pbvo::PointSet>(
      std::vector<Vec3d>{{0, 0, 0}, {0.5, 0, 0}}, std::vector<double>{0.3, 0.3},
      std::vector<double>{1, 1});
  const auto firstOf = [](auto&& add) {
    return firstError([&] {
      pbvo::SceneBuilder b;
      add(b);
      b.scene("a");
      b.build();
    });
  };
  EXPECT_EQ(firstOf([](pbvo::SceneBuilder& b) { b.points("a", pbvo::PointObject{}); }),
            "object 'a': give either a point file or points in memory");
  EXPECT_EQ(firstOf([&](pbvo::SceneBuilder& b) {
              pbvo::PointObject p;
              p.points = points;
              p.file = "x.ply";
              b.points("a", p);
            }),
            "object 'a': give either a point file or points in memory");
  EXPECT_EQ(firstOf([&](pbvo::SceneBuilder& b) {
              pbvo::PointObject p;
              p.points = points;
              p.radius = pbvo::AttributeSource::constant(1);
              b.points("a", p);
            }),
            "object 'a': radius and value apply to point files (points in memory carry their own)");
  EXPECT_EQ(firstOf([&](pbvo::SceneBuilder& b) {
              pbvo::PointObject p;
              p.points = points;
              pbvo::ObjectCommon c;
              c.color.kind = pbvo::ColorSpec::Kind::PerPoint;
              b.points("a", p, c);
            }),
            "object 'a': color 'per-point' needs points with colours");
  EXPECT_EQ(firstOf([](pbvo::SceneBuilder& b) { b.volume("a", pbvo::VolumeObject{}); }),
            "object 'a': give either a volume file or a volume in memory");
  EXPECT_EQ(firstError([] { pbvo::SceneBuilder().build(); }),
            "the scene has no root term (SceneBuilder::scene, the file's 'scene')");
  // Two objects on one PointSet in memory: one point set and one index in the stats.
  pbvo::SceneBuilder b;
  pbvo::PointObject p;
  p.points = points;
  p.index = "brute";
  b.points("a", p).points("b", p).scene("union(a, b)");
  const auto scene = b.build();
  ASSERT_EQ(scene->stats().files.size(), 1u);
  EXPECT_EQ(scene->stats().files[0].path, "(in memory)");
  EXPECT_EQ(scene->stats().files[0].objects, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(scene->stats().indexes.size(), 1u);
  // Twice the same scene from one builder: equal fields.
  const auto again = b.build();
  auto c1 = scene->makeContext(), c2 = again->makeContext();
  for (const Vec3d q : {Vec3d{0.1, 0.05, 0}, Vec3d{0.4, -0.1, 0.05}})
    EXPECT_EQ(scene->evaluate(q, pbvo::kEvalColor, *c1), again->evaluate(q, pbvo::kEvalColor, *c2));
}

}  // namespace
