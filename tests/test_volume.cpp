// Volume loaders and trilinear sampling against independent decodings of the same files.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "pbvo/error.hpp"
#include "pbvo/generators.hpp"
#include "pbvo/volume.hpp"
#include "test_data.hpp"

namespace {

using pbvo::Vec3d;

// Trilinear interpolation of a dense x-fastest array, the textbook formula.
double trilinear(const std::vector<float>& v, const std::array<std::int64_t, 3>& n,
                 const Vec3d& p) {
  const int i = static_cast<int>(std::floor(p.x)), j = static_cast<int>(std::floor(p.y)),
            k = static_cast<int>(std::floor(p.z));
  const double fx = p.x - i, fy = p.y - j, fz = p.z - k;
  auto at = [&](int x, int y, int z) -> double {
    if (x < 0 || y < 0 || z < 0 || x >= n[0] || y >= n[1] || z >= n[2]) return 0.0;
    return v[static_cast<std::size_t>(x + n[0] * (y + n[1] * z))];
  };
  double s = 0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    s += at(i + dx, j + dy, k + dz) * (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * (dz ? fz : 1 - fz);
  }
  return s;
}

std::vector<float> randomDense(const std::array<std::int64_t, 3>& n, std::uint64_t seed) {
  pbvo::UniformRandom r(seed);
  std::vector<float> v(static_cast<std::size_t>(n[0] * n[1] * n[2]));
  for (float& x : v)
    x = r.next() < 0.3 ? 0.0f : static_cast<float>(100 * r.next());
  return v;
}

// BoxSampler interpolates in float: `tol` is relative to the largest voxel magnitude.
void expectSamplesMatch(const pbvo::VolumeData& vol, const std::vector<float>& dense,
                        const std::array<std::int64_t, 3>& n, double tol) {
  double scale = 1;
  for (const float x : dense)
    scale = std::max(scale, static_cast<double>(std::fabs(x)));
  pbvo::VolumeSampler s(vol);
  pbvo::UniformRandom r(17);
  for (int t = 0; t < 20000; ++t) {
    const Vec3d p{r.next() * (n[0] - 1), r.next() * (n[1] - 1), r.next() * (n[2] - 1)};
    const double ref = trilinear(dense, n, p);
    ASSERT_NEAR(s.sample(p), ref, tol * scale);
    ASSERT_EQ(s.sampleGradient(p).value, s.sample(p));
  }
  // At voxel centres, the voxel value itself.
  EXPECT_EQ(s.sample({1, 2, 3}), dense[static_cast<std::size_t>(1 + n[0] * (2 + n[1] * 3))]);
}

TEST(Volume, DenseGridSamplesTrilinearlyWithGradient) {
  const std::array<std::int64_t, 3> n{9, 7, 5};
  const std::vector<float> v = randomDense(n, 1);
  const auto vol = pbvo::VolumeData::fromDense(n, v, {0.5, 1, 2}, "mem");
  EXPECT_EQ(vol->indexDomain(), (pbvo::Box3d{{0, 0, 0}, {8, 6, 4}}));
  EXPECT_EQ(vol->voxelSize(), (Vec3d{0.5, 1, 2}));
  EXPECT_LT(vol->activeVoxels(), v.size());  // zeros are inactive background
  expectSamplesMatch(*vol, v, n, 1e-5);
  pbvo::VolumeSampler s(*vol);
  const Vec3d p{3.3, 2.7, 1.4};
  const pbvo::ValueGradient g = s.sampleGradient(p);
  for (int a = 0; a < 3; ++a) {
    Vec3d pp = p, pm = p;
    pp[a] += 1e-4;
    pm[a] -= 1e-4;
    EXPECT_NEAR(g.gradient[a], (trilinear(v, n, pp) - trilinear(v, n, pm)) / 2e-4, 1e-3);
  }
}

TEST(Volume, RawLayoutsAndTruncation) {
  const auto dir = pbvo::test::scratchDir("raw");
  const std::array<std::int64_t, 3> n{6, 5, 4};
  const std::vector<float> v = randomDense(n, 2);
  // int16 big-endian after a 17-byte header.
  {
    std::ofstream os(dir / "v.raw", std::ios::binary);
    os << std::string(17, 'h');
    for (const float x : v) {
      const auto i = static_cast<std::int16_t>(std::lround(x));
      const unsigned char b[2] = {static_cast<unsigned char>((i >> 8) & 0xff),
                                  static_cast<unsigned char>(i & 0xff)};
      os.write(reinterpret_cast<const char*>(b), 2);
    }
  }
  std::vector<float> rounded(v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    rounded[i] = static_cast<float>(std::lround(v[i]));
  pbvo::VolumeLoadOptions o;
  o.raw = pbvo::RawLayout{n, pbvo::VoxelType::Int16, true, 17};
  const auto vol = pbvo::VolumeData::load((dir / "v.raw").string(), o);
  EXPECT_EQ(vol->voxelSize(), (Vec3d{1, 1, 1}));
  expectSamplesMatch(*vol, rounded, n, 1e-6);
  // One voxel short: refused with the sizes in the message.
  o.raw->dims = {6, 5, 5};
  try {
    pbvo::VolumeData::load((dir / "v.raw").string(), o);
    ADD_FAILURE();
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated raw volume"), std::string::npos) << e.what();
  }
  // Absurd dimensions are refused before allocating (instantly, no bad_alloc).
  o.raw->dims = {1000000, 1000000, 1000000};
  try {
    pbvo::VolumeData::load((dir / "v.raw").string(), o);
    ADD_FAILURE();
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("exceeds the limit of 2147483648 voxels"),
              std::string::npos)
        << e.what();
  }
}

TEST(Volume, VdbRoundTrip) {
  const auto dir = pbvo::test::scratchDir("vdb");
  const std::array<std::int64_t, 3> n{10, 8, 6};
  const std::vector<float> v = randomDense(n, 3);
  const auto vol = pbvo::VolumeData::fromDense(n, v, {2, 2, 2}, "mem");
  vol->writeVdb((dir / "v.vdb").string(), "density");
  pbvo::VolumeLoadOptions o;
  o.grid = "density";
  const auto back = pbvo::VolumeData::load((dir / "v.vdb").string(), o);
  EXPECT_EQ(back->voxelSize(), (Vec3d{2, 2, 2}));
  EXPECT_EQ(back->format(), "vdb");
  EXPECT_EQ(back->activeVoxels(), vol->activeVoxels());
  pbvo::VolumeSampler a(*vol), b(*back);
  pbvo::UniformRandom r(4);
  for (int t = 0; t < 5000; ++t) {
    const Vec3d p{r.next() * 9, r.next() * 7, r.next() * 5};
    ASSERT_EQ(a.sample(p), b.sample(p));
  }
  o.grid = "nope";
  try {
    pbvo::VolumeData::load((dir / "v.vdb").string(), o);
    ADD_FAILURE();
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("no grid named 'nope' (grids: density (float))"),
              std::string::npos)
        << e.what();
  }
}

// The CT skull of libcgal-demo: its float voxels decoded here straight from the file.
TEST(Volume, InrSkullMatchesItsBytes) {
  const std::string path = pbvo::test::dataFile("cgal/images/skull_2.9.inr");
  ASSERT_FALSE(path.empty());
  std::ifstream is(path, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
  ASSERT_EQ(bytes.size(), 256u + 64u * 64 * 64 * 4);
  std::vector<float> dense(64 * 64 * 64);
  std::memcpy(dense.data(), bytes.data() + 256, dense.size() * 4);  // CPU=decm: little-endian
  const auto vol = pbvo::VolumeData::load(path);
  EXPECT_EQ(vol->dims(), (std::array<std::int64_t, 3>{64, 64, 64}));
  EXPECT_NEAR(vol->voxelSize().x, 3.94305, 1e-12);
  EXPECT_NEAR(vol->voxelSize().z, 3.65079, 1e-12);
  expectSamplesMatch(*vol, dense, {64, 64, 64}, 1e-5);
  EXPECT_FLOAT_EQ(static_cast<float>(vol->maxValue()),
                  *std::max_element(dense.begin(), dense.end()));

  // Truncated and garbled copies.
  const auto dir = pbvo::test::scratchDir("inr");
  std::ofstream(dir / "trunc.inr", std::ios::binary).write(bytes.data(), 256 + 1000);
  EXPECT_THROW(pbvo::VolumeData::load((dir / "trunc.inr").string()), pbvo::Error);
  std::string header(bytes.data(), 256);
  header.replace(header.find("XDIM=64"), 7, "XDIM=9999999");
  header.erase(header.find("\n\n"), 5);  // keep the 256-byte header block
  std::ofstream(dir / "huge.inr", std::ios::binary) << header;
  try {
    pbvo::VolumeData::load((dir / "huge.inr").string());
    ADD_FAILURE();
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("exceeds the limit"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "bad.inr", std::ios::binary) << std::string(256, 'x');
  EXPECT_THROW(pbvo::VolumeData::load((dir / "bad.inr").string()), pbvo::Error);
  // .inr.gz reads the same voxels.
  gzFile gz = gzopen((dir / "skull.inr.gz").string().c_str(), "wb");
  gzwrite(gz, bytes.data(), static_cast<unsigned>(bytes.size()));
  gzclose(gz);
  const auto vgz = pbvo::VolumeData::load((dir / "skull.inr.gz").string());
  expectSamplesMatch(*vgz, dense, {64, 64, 64}, 1e-5);
}

// The MRI head of mricron-data: uint8 voxels after the 352-byte NIfTI-1 header, decoded here with
// zlib alone.
TEST(Volume, NiftiHeadMatchesItsBytes) {
  const std::string path = pbvo::test::dataFile("mri/ch2.nii.gz");
  ASSERT_FALSE(path.empty());
  gzFile gz = gzopen(path.c_str(), "rb");
  std::vector<unsigned char> bytes;
  unsigned char buf[65536];
  int got;
  while ((got = gzread(gz, buf, sizeof buf)) > 0)
    bytes.insert(bytes.end(), buf, buf + got);
  gzclose(gz);
  std::int16_t dim[8];
  std::memcpy(dim, bytes.data() + 40, sizeof dim);
  std::int16_t datatype;
  std::memcpy(&datatype, bytes.data() + 70, 2);
  float voxOffset;
  std::memcpy(&voxOffset, bytes.data() + 108, 4);
  ASSERT_EQ(datatype, 2);  // DT_UINT8
  const std::array<std::int64_t, 3> n{dim[1], dim[2], dim[3]};
  std::vector<float> dense(static_cast<std::size_t>(n[0] * n[1] * n[2]));
  for (std::size_t i = 0; i < dense.size(); ++i)
    dense[i] = bytes[static_cast<std::size_t>(voxOffset) + i];
  const auto vol = pbvo::VolumeData::load(path);
  EXPECT_EQ(vol->dims(), n);
  EXPECT_EQ(vol->format(), "nifti");
  expectSamplesMatch(*vol, dense, n, 1e-6);
}

}  // namespace
