// Volumes in their files' own frames (`frame: file`): NIfTI sform and qform, a rotated .vdb
// transform and the INR origin, each against files the tests write with voxels holding a function
// of their own world coordinates and the tests' own index <-> world maps.
#include <gtest/gtest.h>
#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "pbvo/core/error.hpp"
#include "pbvo/field/extract.hpp"
#include "pbvo/core/format.hpp"
#include "pbvo/core/generators.hpp"
#include "pbvo/scene/scene.hpp"
#include "pbvo/volume/volume.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using pbvo::Vec3d;

constexpr std::array<std::int64_t, 3> kDims{6, 5, 4};

// An index -> world map x = A i + t, as the test itself computes it.
struct Frame {
  double a[3][3];
  Vec3d t;
  Vec3d apply(const Vec3d& i) const {
    return {a[0][0] * i.x + a[0][1] * i.y + a[0][2] * i.z + t.x,
            a[1][0] * i.x + a[1][1] * i.y + a[1][2] * i.z + t.y,
            a[2][0] * i.x + a[2][1] * i.y + a[2][2] * i.z + t.z};
  }
};

// The function of world coordinates the voxels hold.
double f(const Vec3d& w) {
  return w.x + 2 * w.y - 3 * w.z + 0.5;
}

// The voxels (x fastest) of kDims, voxel (i, j, k) holding float(f(frame(i + origin))).
std::vector<float> voxelsOf(const Frame& frame, const Vec3d& origin = {0, 0, 0}) {
  std::vector<float> v;
  for (std::int64_t k = 0; k < kDims[2]; ++k)
    for (std::int64_t j = 0; j < kDims[1]; ++j)
      for (std::int64_t i = 0; i < kDims[0]; ++i)
        v.push_back(
            static_cast<float>(f(frame.apply(origin + Vec3d{double(i), double(j), double(k)}))));
  return v;
}

// Trilinear interpolation of `v` at index position u (relative to voxel (0, 0, 0)).
double trilinear(const std::vector<float>& v, const Vec3d& u) {
  const int i = static_cast<int>(std::floor(u.x)), j = static_cast<int>(std::floor(u.y)),
            k = static_cast<int>(std::floor(u.z));
  double s = 0;
  for (int c = 0; c < 8; ++c) {
    const int x = i + (c & 1), y = j + ((c >> 1) & 1), z = k + ((c >> 2) & 1);
    const double wx = (c & 1) ? u.x - i : 1 - (u.x - i),
                 wy = ((c >> 1) & 1) ? u.y - j : 1 - (u.y - j),
                 wz = ((c >> 2) & 1) ? u.z - k : 1 - (u.z - k);
    if (x >= kDims[0] || y >= kDims[1] || z >= kDims[2]) continue;
    s += wx * wy * wz * v[static_cast<std::size_t>(x + kDims[0] * (y + kDims[1] * z))];
  }
  return s;
}

template <class T>
void put(std::string& bytes, std::size_t at, T v) {
  std::memcpy(bytes.data() + at, &v, sizeof v);
}

// A NIfTI-1 single file (offsets of nifti1.h) of float32 voxels with the given pixdim (pixdim[0]
// is qfac), qform and sform fields.
struct NiftiHeader {
  Vec3d pixdim{1, 1, 1};
  float qfac = 1;
  std::int16_t qformCode = 0, sformCode = 0;
  float quatern[3] = {0, 0, 0}, qoffset[3] = {0, 0, 0};
  float srow[3][4] = {};
};

// A header whose sform (code `code`) is `frame`.
NiftiHeader sformHeader(const Frame& frame, std::int16_t code) {
  NiftiHeader h;
  h.sformCode = code;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      h.srow[r][c] = static_cast<float>(frame.a[r][c]);
    h.srow[r][3] = static_cast<float>(frame.t[r]);
  }
  return h;
}

std::string niftiFile(const NiftiHeader& n, const std::vector<float>& voxels) {
  std::string h(352, '\0');
  put(h, 0, std::int32_t{348});
  for (std::size_t a = 0; a < 8; ++a) {
    const bool axis = a >= 1 && a <= 3;
    put(h, 40 + 2 * a, std::int16_t(a == 0 ? 3 : axis ? kDims[a - 1] : 1));
    put(h, 76 + 4 * a, float(a == 0 ? n.qfac : axis ? n.pixdim[int(a) - 1] : 1));
  }
  put(h, 70, std::int16_t{16});  // DT_FLOAT32
  put(h, 72, std::int16_t{32});
  put(h, 108, 352.0f);  // vox_offset
  put(h, 252, n.qformCode);
  put(h, 254, n.sformCode);
  for (int i = 0; i < 3; ++i) {
    put(h, 256 + 4 * i, n.quatern[i]);
    put(h, 268 + 4 * i, n.qoffset[i]);
    for (int c = 0; c < 4; ++c)
      put(h, 280 + 16 * i + 4 * c, n.srow[i][c]);
  }
  std::memcpy(h.data() + 344, "n+1\0", 4);
  std::string bytes(voxels.size() * 4, '\0');
  std::memcpy(bytes.data(), voxels.data(), bytes.size());
  return h + bytes;
}

void writeBytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary).write(bytes.data(), static_cast<long>(bytes.size()));
}

// A scene of the one volume at `file` with frame: file, its opacity the value mapped linearly
// from [lo, hi] to [0, 1], so that the value is lo + O (hi - lo).
std::unique_ptr<pbvo::Scene> frameScene(const fs::path& dir, const fs::path& file, double lo,
                                        double hi) {
  const fs::path path = dir / "frame.yaml";
  std::ofstream(path) << "objects:\n  v: {type: volume, file: '" << file.string()
                      << "', frame: file, opacity: [[" << pbvo::formatDouble(lo) << ", 0], ["
                      << pbvo::formatDouble(hi) << ", 1]]}\nscene: v\n";
  return pbvo::Scene::load(path.string());
}

// Loads `file` in frameScene, probes it at frame(u) for random index positions u inside the volume
// (relative to voxel `origin`) and expects the trilinear interpolant of `voxels` at u to 1e-9,
// f(frame(u)) to the voxels' float rounding and the gradient ∇f / (hi - lo); the world box must be
// the image of the index domain.
void expectFileFrame(const fs::path& dir, const fs::path& file, const Frame& frame,
                     const std::vector<float>& voxels, const Vec3d& origin = {0, 0, 0}) {
  double lo = INFINITY, hi = -INFINITY;
  for (const float v : voxels)
    lo = std::min<double>(lo, v), hi = std::max<double>(hi, v);
  const auto loaded = frameScene(dir, file, lo, hi);
  const pbvo::Scene& scene = *loaded;
  pbvo::Box3d box{{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
  for (int c = 0; c < 8; ++c) {
    const Vec3d corner = frame.apply(origin + Vec3d{(c & 1) ? kDims[0] - 1.0 : 0.0,
                                                    ((c >> 1) & 1) ? kDims[1] - 1.0 : 0.0,
                                                    ((c >> 2) & 1) ? kDims[2] - 1.0 : 0.0});
    for (int a = 0; a < 3; ++a)
      box.lo[a] = std::min(box.lo[a], corner[a]), box.hi[a] = std::max(box.hi[a], corner[a]);
  }
  const pbvo::Box3d bounds = scene.bounds();
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(bounds.lo[a], box.lo[a], 1e-9 * (1 + std::fabs(box.lo[a])));
    EXPECT_NEAR(bounds.hi[a], box.hi[a], 1e-9 * (1 + std::fabs(box.hi[a])));
  }
  auto ctx = scene.makeContext();
  pbvo::UniformRandom rnd(77);
  double worst = 0;
  for (int n = 0; n < 2000; ++n) {
    const Vec3d u{rnd.next() * (kDims[0] - 1), rnd.next() * (kDims[1] - 1),
                  rnd.next() * (kDims[2] - 1)};
    const Vec3d p = frame.apply(origin + u);
    const pbvo::VolumeSample sample = scene.evaluate(p, pbvo::kEvalGradient, *ctx);
    const double got = lo + sample.opacity * (hi - lo);
    // The interpolant of a linear f is f up to the voxels' rounding: dO/dp = ∇f / (hi - lo), with
    // ∇f = (1, 2, -3) in world coordinates, through the inverse frame's transpose.
    const Vec3d grad = sample.gradient * (hi - lo);
    ASSERT_NEAR(grad.x, 1, 1e-3);
    ASSERT_NEAR(grad.y, 2, 1e-3);
    ASSERT_NEAR(grad.z, -3, 1e-3);
    const double want = trilinear(voxels, u);
    worst = std::max(worst, std::fabs(got - want));
    ASSERT_NEAR(got, want, 1e-9) << "at world " << p.x << ", " << p.y << ", " << p.z;
    ASSERT_NEAR(got, f(p), 1e-4 * (1 + std::fabs(f(p))));  // the voxels' float rounding
  }
  std::cout << "[          ] 2000 probes: largest |value - trilinear reference| " << worst << "\n";
}

// A NIfTI-1 file whose sform rotates, scales and translates (its qform, also set, must lose).
TEST(Frames, NiftiSformPlacesTheVoxels) {
  const auto dir = pbvo::test::scratchDir("frames-sform");
  // Columns (0, 0, 2.5), (-4, 3, 0), (3, 4, 0): a rotation times diag(2.5, 5, 5), dyadic in float.
  const Frame frame{{{0, -4, 3}, {0, 3, 4}, {2.5, 0, 0}}, {-40.25, 12.5, 7.75}};
  NiftiHeader h = sformHeader(frame, 2);
  h.pixdim = {2.5, 5, 5};
  h.qformCode = 1;  // an identity qform placed elsewhere
  h.qoffset[0] = h.qoffset[1] = h.qoffset[2] = 100;
  const std::vector<float> voxels = voxelsOf(frame);
  writeBytes(dir / "sform.nii", niftiFile(h, voxels));
  expectFileFrame(dir, dir / "sform.nii", frame, voxels);

  // A singular sform cannot place the voxels: refused under frame: file, naming the file.
  NiftiHeader flat = sformHeader(Frame{{{1, 0, 0}, {0, 1, 0}, {0, 0, 0}}, {0, 0, 0}}, 1);
  writeBytes(dir / "flat.nii", niftiFile(flat, voxels));
  try {
    frameScene(dir, dir / "flat.nii", 0, 1);
    ADD_FAILURE() << "a singular sform was accepted";
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "flat.nii").string() +
                                         ": the sform cannot place the voxels"),
              std::string::npos)
        << e.what();
  }
  // Neither code set: NIfTI's method 1, diag(pixdim) from voxel (0, 0, 0) at the origin.
  NiftiHeader none;
  none.pixdim = {2.5, 5, 5};
  writeBytes(dir / "none.nii", niftiFile(none, voxels));
  EXPECT_EQ(frameScene(dir, dir / "none.nii", 0, 1)->bounds(),
            (pbvo::Box3d{{0, 0, 0}, {5 * 2.5, 4 * 5.0, 3 * 5.0}}));
}

// A NIfTI-1 file with only a qform: the quaternion (b, c, d) = (1/2, 1/2, 0), a 90° turn about
// (1, 1, 0)/√2, pixdim (1.5, 2, 2.5), qfac -1 (a left-handed index frame) and an offset.
TEST(Frames, NiftiQformPlacesTheVoxels) {
  const auto dir = pbvo::test::scratchDir("frames-qform");
  const double b = 0.5, c = 0.5, d = 0, a = std::sqrt(1 - b * b - c * c - d * d);
  const double r[3][3] = {
      {a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)},
      {2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b)},
      {2 * (b * d - a * c), 2 * (c * d + a * b), a * a + d * d - b * b - c * c}};
  const Vec3d scale{1.5, 2, -2.5};  // pixdim times qfac on the k axis
  Frame frame{{}, {10.5, -20.25, 3}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      frame.a[i][j] = r[i][j] * scale[j];
  NiftiHeader h;
  h.pixdim = {1.5, 2, 2.5};
  h.qfac = -1;
  h.qformCode = 1;
  h.quatern[0] = static_cast<float>(b), h.quatern[1] = static_cast<float>(c);
  for (int i = 0; i < 3; ++i)
    h.qoffset[i] = static_cast<float>(frame.t[i]);
  const std::vector<float> voxels = voxelsOf(frame);
  writeBytes(dir / "qform.nii", niftiFile(h, voxels));
  expectFileFrame(dir, dir / "qform.nii", frame, voxels);

  // Without frame: file the same file keeps [0, N-1] x pixdim (every existing scene unchanged).
  const fs::path plain = dir / "plain.yaml";
  std::ofstream(plain) << "objects:\n  v: {type: volume, file: qform.nii}\nscene: v\n";
  const pbvo::Box3d bounds = pbvo::Scene::load(plain.string())->bounds();
  EXPECT_EQ(bounds, (pbvo::Box3d{{0, 0, 0}, {5 * 1.5, 4 * 2.0, 3 * 2.5}}));
}

// NIfTI-2 (double header fields, offsets of nifti2.h) with an sform that no float holds exactly:
// 30° about (1, 2, 2)/3 (Rodrigues' formula here), scaled (0.7, 1.1, 1.9), offset (-123.456,
// 78.9, 0.1).
TEST(Frames, Nifti2SformInDoublePlacesTheVoxels) {
  const auto dir = pbvo::test::scratchDir("frames-nifti2");
  const double th = M_PI / 6, k[3] = {1.0 / 3, 2.0 / 3, 2.0 / 3}, sc[3] = {0.7, 1.1, 1.9};
  const double cross[3][3] = {{0, -k[2], k[1]}, {k[2], 0, -k[0]}, {-k[1], k[0], 0}};
  Frame frame{{}, {-123.456, 78.9, 0.1}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      frame.a[i][j] = ((i == j ? std::cos(th) : 0.0) + std::sin(th) * cross[i][j] +
                       (1 - std::cos(th)) * k[i] * k[j]) *
                      sc[j];
  const std::vector<float> voxels = voxelsOf(frame);
  std::string h(544, '\0');
  put(h, 0, std::int32_t{540});
  std::memcpy(h.data() + 4, "n+2\0\r\n\032\n", 8);
  put(h, 12, std::int16_t{16});  // DT_FLOAT32
  put(h, 14, std::int16_t{32});
  for (std::size_t a = 0; a < 8; ++a) {
    const bool axis = a >= 1 && a <= 3;
    put(h, 16 + 8 * a, std::int64_t(a == 0 ? 3 : axis ? kDims[a - 1] : 1));
    put(h, 104 + 8 * a, axis ? sc[a - 1] : 1.0);
  }
  put(h, 168, std::int64_t{544});  // vox_offset
  put(h, 348, std::int32_t{1});    // sform_code
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      put(h, 400 + 32 * r + 8 * c, frame.a[r][c]);
    put(h, 400 + 32 * r + 24, frame.t[r]);
  }
  std::string bytes(voxels.size() * 4, '\0');
  std::memcpy(bytes.data(), voxels.data(), bytes.size());
  writeBytes(dir / "double.nii", h + bytes);
  expectFileFrame(dir, dir / "double.nii", frame, voxels);
}

// A .vdb FloatGrid whose transform rotates (about a skew axis), scales and translates, its voxels
// starting at index (-3, 2, 5).
TEST(Frames, VdbRotatedTransformPlacesTheVoxels) {
  const auto dir = pbvo::test::scratchDir("frames-vdb");
  openvdb::initialize();
  openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(1.0);
  xform->preScale(openvdb::Vec3d(0.5, 0.75, 1.25));
  xform->postRotate(0.7, openvdb::math::X_AXIS);
  xform->postRotate(-0.4, openvdb::math::Z_AXIS);
  xform->postTranslate(openvdb::Vec3d(100.5, -3.25, 42));
  ASSERT_TRUE(xform->isLinear());
  // The test's frame: the images of the unit vectors under OpenVDB's own map.
  Frame frame{};
  const openvdb::Vec3d o = xform->indexToWorld(openvdb::Vec3d(0, 0, 0));
  frame.t = {o.x(), o.y(), o.z()};
  for (int c = 0; c < 3; ++c) {
    openvdb::Vec3d e(0, 0, 0);
    e[c] = 1;
    const openvdb::Vec3d w = xform->indexToWorld(e) - o;
    for (int r = 0; r < 3; ++r)
      frame.a[r][c] = w[r];
  }
  const Vec3d origin{-3, 2, 5};
  const std::vector<float> voxels = voxelsOf(frame, origin);
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setName("density");
  grid->setTransform(xform);
  auto acc = grid->getAccessor();
  std::size_t n = 0;
  for (int k = 0; k < kDims[2]; ++k)
    for (int j = 0; j < kDims[1]; ++j)
      for (int i = 0; i < kDims[0]; ++i)
        acc.setValue(openvdb::Coord(i - 3, j + 2, k + 5), voxels[n++]);
  {
    std::ofstream os(dir / "rotated.vdb", std::ios::binary);
    openvdb::io::Stream(os).write(openvdb::GridPtrVec{grid});
  }
  ASSERT_EQ(std::count(voxels.begin(), voxels.end(), 0.0f), 0);  // every voxel active
  expectFileFrame(dir, dir / "rotated.vdb", frame, voxels, origin);
}

// INR: VX/VY/VZ and the origin TX/TY/TZ; a rotation RX/RY/RZ is refused under frame: file.
TEST(Frames, InrOriginPlacesTheVoxelsAndRotationIsRefused) {
  const auto dir = pbvo::test::scratchDir("frames-inr");
  const Frame frame{{{0.5, 0, 0}, {0, 1.25, 0}, {0, 0, 2}}, {-7.5, 3.25, 100}};
  const std::vector<float> voxels = voxelsOf(frame);
  const auto inr = [&](const std::string& extra) {
    std::string h =
        "#INRIMAGE-4#{\nXDIM=6\nYDIM=5\nZDIM=4\nVDIM=1\nTYPE=float\nPIXSIZE=32 bits\n"
        "CPU=decm\nVX=0.5\nVY=1.25\nVZ=2\nTX=-7.5\nTY=3.25\nTZ=100\n" +
        extra;
    h.resize(252, '\n');
    std::string bytes(voxels.size() * 4, '\0');
    std::memcpy(bytes.data(), voxels.data(), bytes.size());
    return h + "##}\n" + bytes;
  };
  writeBytes(dir / "origin.inr", inr(""));
  expectFileFrame(dir, dir / "origin.inr", frame, voxels);

  writeBytes(dir / "rotated.inr", inr("RX=0.3\n"));
  try {
    frameScene(dir, dir / "rotated.inr", 0, 1);
    ADD_FAILURE() << "a rotated INR file was accepted with frame: file";
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame: file: " + (dir / "rotated.inr").string() +
                                         ": the rotation RX/RY/RZ of the INR header"),
              std::string::npos)
        << e.what();
  }
}

// pbvo-extract's fileFrame writes each voxel at frame(i, j, k), the radius scaled by |det A|^(1/3).
TEST(Frames, ExtractWritesPointsInTheFileFrame) {
  const auto dir = pbvo::test::scratchDir("frames-extract");
  const Frame frame{{{0, -4, 3}, {0, 3, 4}, {2.5, 0, 0}}, {-40.25, 12.5, 7.75}};
  const NiftiHeader h = sformHeader(frame, 1);
  std::vector<float> voxels(static_cast<std::size_t>(kDims[0] * kDims[1] * kDims[2]), 1.0f);
  voxels[1 + kDims[0] * (2 + kDims[1] * 3)] = 10;  // voxel (1, 2, 3)
  writeBytes(dir / "one.nii", niftiFile(h, voxels));
  const auto volume = pbvo::VolumeData::load((dir / "one.nii").string());
  pbvo::ExtractOptions o;
  o.iso = 5;
  o.direction = pbvo::ExtractOptions::Direction::Above;
  o.epsilonPercent = 100;
  o.radius = 2;
  o.fileFrame = true;
  const pbvo::ExtractResult r = pbvo::extractPoints(*volume, o);
  ASSERT_EQ(r.points.size(), 1u);
  const Vec3d want = frame.apply({1, 2, 3});
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(r.points.position(0)[a], want[a], 1e-5);
  // |det A| = 2.5 * 5 * 5 = 62.5: a ball of 2 voxels has radius 2 * 62.5^(1/3) in world units.
  EXPECT_NEAR(r.points.radius(0), 2 * std::cbrt(62.5), 1e-6);
  o.world = true;
  EXPECT_THROW(pbvo::extractPoints(*volume, o), pbvo::Error);
}

}  // namespace
