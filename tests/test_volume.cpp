// Volume loaders and trilinear sampling against independent decodings of the same files, and
// every registered format against files of known voxels that the tests write themselves.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <tuple>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "pbvo/core/generators.hpp"
#include "pbvo/field/volume_sampler.hpp"
#include "pbvo/volume/volume.hpp"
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

// The known volume of the format tests: distinct non-zero integers (so that every encoding below
// holds them exactly and none is inactive background), negative in the middle slice.
constexpr std::array<std::int64_t, 3> kKnownDims{5, 4, 3};
const Vec3d kKnownVoxelSize{0.5, 1.25, 2};

float knownVoxel(std::int64_t i, std::int64_t j, std::int64_t k) {
  const auto v = static_cast<float>(1 + i + kKnownDims[0] * (j + kKnownDims[1] * k));
  return k == 1 ? -v : v;
}

// `v` in the given byte order.
template <class T>
void appendValue(std::string& bytes, T v, bool bigEndian) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof v);
  if (bigEndian != (std::endian::native == std::endian::big)) std::reverse(b, b + sizeof(T));
  bytes.append(reinterpret_cast<const char*>(b), sizeof b);
}

// The known voxels, x fastest, each stored as T((v - inter) / slope).
template <class T>
std::string knownVoxels(bool bigEndian, double slope = 1, double inter = 0) {
  std::string bytes;
  for (std::int64_t k = 0; k < kKnownDims[2]; ++k)
    for (std::int64_t j = 0; j < kKnownDims[1]; ++j)
      for (std::int64_t i = 0; i < kKnownDims[0]; ++i)
        appendValue(bytes, static_cast<T>((knownVoxel(i, j, k) - inter) / slope), bigEndian);
  return bytes;
}

// INRIMAGE-4: a 256-byte text header ending with "##}\n", then the voxels.
std::string inrFile(const std::string& type, int bits, const std::string& cpu,
                    const std::string& voxels) {
  std::string h = "#INRIMAGE-4#{\nXDIM=" + std::to_string(kKnownDims[0]) +
                  "\nYDIM=" + std::to_string(kKnownDims[1]) +
                  "\nZDIM=" + std::to_string(kKnownDims[2]) + "\nVDIM=1\nTYPE=" + type +
                  "\nPIXSIZE=" + std::to_string(bits) + " bits\nCPU=" + cpu +
                  "\nVX=" + pbvo::formatDouble(kKnownVoxelSize.x) +
                  "\nVY=" + pbvo::formatDouble(kKnownVoxelSize.y) +
                  "\nVZ=" + pbvo::formatDouble(kKnownVoxelSize.z) + "\n";
  h.resize(252, '\n');
  return h + "##}\n" + voxels;
}

template <class T>
void put(std::string& bytes, std::size_t at, T v) {
  std::memcpy(bytes.data() + at, &v, sizeof v);
}

// NIfTI-1 single file: the 348-byte header (offsets of nifti1.h), 4 extension bytes, the voxels.
std::string nifti1File(std::int16_t datatype, std::int16_t bitpix, float slope, float inter,
                       const std::string& voxels) {
  std::string h(352, '\0');
  put(h, 0, std::int32_t{348});
  for (std::size_t a = 0; a < 8; ++a) {  // dim[0] = 3 axes; dim, pixdim [1..3] = x, y, z
    const bool axis = a >= 1 && a <= 3;
    put(h, 40 + 2 * a, std::int16_t(a == 0 ? 3 : axis ? kKnownDims[a - 1] : 1));
    put(h, 76 + 4 * a, float(axis ? kKnownVoxelSize[int(a) - 1] : 1));
  }
  put(h, 70, datatype);
  put(h, 72, bitpix);
  put(h, 108, 352.0f);  // vox_offset
  put(h, 112, slope);
  put(h, 116, inter);
  std::memcpy(h.data() + 344, "n+1\0", 4);
  return h + voxels;
}

// NIfTI-2 single file: the 540-byte header (offsets of nifti2.h), 4 extension bytes, the voxels.
std::string nifti2File(std::int16_t datatype, std::int16_t bitpix, double slope, double inter,
                       const std::string& voxels) {
  std::string h(544, '\0');
  put(h, 0, std::int32_t{540});
  std::memcpy(h.data() + 4, "n+2\0\r\n\032\n", 8);
  put(h, 12, datatype);
  put(h, 14, bitpix);
  for (std::size_t a = 0; a < 8; ++a) {
    const bool axis = a >= 1 && a <= 3;
    put(h, 16 + 8 * a, std::int64_t(a == 0 ? 3 : axis ? kKnownDims[a - 1] : 1));
    put(h, 104 + 8 * a, axis ? kKnownVoxelSize[int(a) - 1] : 1.0);
  }
  put(h, 168, std::int64_t{544});  // vox_offset
  put(h, 176, slope);
  put(h, 184, inter);
  return h + voxels;
}

// A .vdb stream written by OpenVDB itself: an int grid, then the known voxels in a FloatGrid with
// voxel (0, 0, 0) at `origin`.
std::string vdbFile(const openvdb::Coord& origin) {
  openvdb::initialize();
  auto labels = openvdb::Int32Grid::create(0);
  labels->setName("labels");
  labels->tree().setValue(origin, 7);
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setName("density");
  openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(1.0);
  xform->preScale(openvdb::Vec3d(kKnownVoxelSize.x, kKnownVoxelSize.y, kKnownVoxelSize.z));
  grid->setTransform(xform);
  auto voxels = grid->getAccessor();
  for (int k = 0; k < kKnownDims[2]; ++k)
    for (int j = 0; j < kKnownDims[1]; ++j)
      for (int i = 0; i < kKnownDims[0]; ++i)
        voxels.setValue(origin.offsetBy(i, j, k), knownVoxel(i, j, k));
  std::ostringstream os(std::ios::binary);
  openvdb::io::Stream(os).write(openvdb::GridPtrVec{labels, grid});
  return os.str();
}

// One way of storing the known volume in a format.
struct Encoding {
  std::string what;
  std::string bytes;
  std::optional<pbvo::RawLayout> raw{};  // the layout a raw file is read with
  Vec3d voxelSize = kKnownVoxelSize;
  Vec3d origin{0, 0, 0};  // the index coordinates of voxel (0, 0, 0)
};

// The encodings of each format, by format name: every registered format needs an entry.
// The known voxels as the text a format's ASCII data holds (integers: exact).
std::string knownVoxelText() {
  std::string text;
  for (std::int64_t k = 0; k < kKnownDims[2]; ++k)
    for (std::int64_t j = 0; j < kKnownDims[1]; ++j)
      for (std::int64_t i = 0; i < kKnownDims[0]; ++i)
        text += std::to_string(static_cast<int>(knownVoxel(i, j, k))) + " ";
  return text;
}

std::string knownSizes(const char* separator) {
  return std::to_string(kKnownDims[0]) + separator + std::to_string(kKnownDims[1]) + separator +
         std::to_string(kKnownDims[2]);
}

// The formats read through VTK and Teem, as their specifications lay them out.
std::string vtiFile() {
  const std::string extent = "0 " + std::to_string(kKnownDims[0] - 1) + " 0 " +
                             std::to_string(kKnownDims[1] - 1) + " 0 " +
                             std::to_string(kKnownDims[2] - 1);
  return "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"0.1\" "
         "byte_order=\"LittleEndian\">\n<ImageData WholeExtent=\"" + extent +
         "\" Origin=\"0 0 0\" Spacing=\"0.5 1.25 2\">\n<Piece Extent=\"" + extent +
         "\">\n<PointData Scalars=\"v\">\n<DataArray type=\"Float32\" Name=\"v\" "
         "format=\"ascii\">" + knownVoxelText() +
         "</DataArray>\n</PointData>\n<CellData>\n</CellData>\n</Piece>\n</ImageData>\n"
         "</VTKFile>\n";
}

std::string legacyVtkFile() {  // binary legacy VTK data is big-endian
  return "# vtk DataFile Version 3.0\npbvo test\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS " +
         knownSizes(" ") + "\nORIGIN 0 0 0\nSPACING 0.5 1.25 2\nPOINT_DATA " +
         std::to_string(kKnownDims[0] * kKnownDims[1] * kKnownDims[2]) +
         "\nSCALARS v float 1\nLOOKUP_TABLE default\n" + knownVoxels<float>(true);
}

std::string metaImageFile() {
  return "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = True\n"
         "Offset = 0 0 0\nElementSpacing = 0.5 1.25 2\nDimSize = " + knownSizes(" ") +
         "\nElementType = MET_SHORT\nElementDataFile = LOCAL\n" + knownVoxels<std::int16_t>(true);
}

std::string nrrdFile() {
  return "NRRD0004\ntype: float\ndimension: 3\nsizes: " + knownSizes(" ") +
         "\nspacings: 0.5 1.25 2\nendian: big\nencoding: raw\n\n" + knownVoxels<float>(true);
}

// A float TIFF stack, one page per z, written by OpenImageIO (the library that reads it).
std::string tiffStackFile() {
  const auto path = pbvo::test::scratchDir("tiff-stack") / "known.tif";
  auto out = OIIO::ImageOutput::create(path.string());
  const int pages = static_cast<int>(kKnownDims[2]);
  std::vector<OIIO::ImageSpec> specs(pages, OIIO::ImageSpec(static_cast<int>(kKnownDims[0]),
                                                            static_cast<int>(kKnownDims[1]), 1,
                                                            OIIO::TypeDesc::FLOAT));
  out->open(path.string(), pages, specs.data());
  for (int k = 0; k < pages; ++k) {
    if (k > 0) out->open(path.string(), specs[k], OIIO::ImageOutput::AppendSubimage);
    std::vector<float> page;
    for (std::int64_t j = 0; j < kKnownDims[1]; ++j)
      for (std::int64_t i = 0; i < kKnownDims[0]; ++i)
        page.push_back(knownVoxel(i, j, k));
    out->write_image(OIIO::TypeDesc::FLOAT, page.data());
  }
  out->close();
  std::ifstream is(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(is), {});
}

std::map<std::string, std::vector<Encoding>> knownEncodings() {
  using pbvo::VoxelType;
  return {
      {"inr",
       {{"signed fixed 16 bits, CPU=sun (big-endian)",
         inrFile("signed fixed", 16, "sun", knownVoxels<std::int16_t>(true))},
        {"float 32 bits, CPU=decm (little-endian)",
         inrFile("float", 32, "decm", knownVoxels<float>(false))}}},
      {"nifti",
       {{"NIfTI-1, int16 with scl_slope 0.5 and scl_inter 3",
         nifti1File(4, 16, 0.5f, 3.0f, knownVoxels<std::int16_t>(false, 0.5, 3))},
        {"NIfTI-2, float64 with scl_slope 2 and scl_inter -1",
         nifti2File(64, 64, 2.0, -1.0, knownVoxels<double>(false, 2, -1))}}},
      {"vdb",
       {{"a FloatGrid after an Int32Grid",
         vdbFile({-2, 3, 10}),
         {},
         kKnownVoxelSize,
         {-2, 3, 10}}}},
      {"raw",
       {{"float32 big-endian after 7 header bytes",
         std::string(7, 'h') + knownVoxels<float>(true),
         pbvo::RawLayout{kKnownDims, VoxelType::Float32, true, 7},
         {1, 1, 1}},
        {"int8",
         knownVoxels<std::int8_t>(false),
         pbvo::RawLayout{kKnownDims, VoxelType::Int8, false, 0},
         {1, 1, 1}}}},
      {"vti", {{"XML image data, ascii Float32 scalars", vtiFile()}}},
      {"vtk-legacy", {{"STRUCTURED_POINTS, binary float scalars", legacyVtkFile()}}},
      {"metaimage", {{"MET_SHORT, big-endian, data in the file", metaImageFile()}}},
      {"nrrd", {{"float, big-endian, raw encoding", nrrdFile()}}},
      {"tiff-stack", {{"float pages written by OpenImageIO", tiffStackFile(), {}, {1, 1, 1}}}},
  };
}

void writeFile(const std::filesystem::path& path, const std::string& bytes, bool gzip) {
  if (!gzip) {
    std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<long>(bytes.size()));
    return;
  }
  gzFile gz = gzopen(path.string().c_str(), "wb");
  gzwrite(gz, bytes.data(), static_cast<unsigned>(bytes.size()));
  gzclose(gz);
}

std::string joined(const std::vector<std::string>& endings) {
  std::string s;
  for (const std::string& e : endings)
    s += (s.empty() ? "" : ", ") + e;
  return s;
}

// The endings of all registered formats, in registry order.
std::vector<std::string> registeredEndings() {
  std::vector<std::string> endings;
  for (const pbvo::VolumeFormat& f : pbvo::volumeFormats())
    endings.insert(endings.end(), f.endings.begin(), f.endings.end());
  return endings;
}

// Every row of the registry, with each of its file-name endings (.gz ones gzip-compressed) and
// each encoding above, reads back the known voxels one by one.
TEST(Volume, EveryRegisteredFormatReadsKnownVoxels) {
  const auto dir = pbvo::test::scratchDir("formats");
  const auto encodings = knownEncodings();
  double lowest = 1e300, highest = -1e300;
  for (std::int64_t k = 0; k < kKnownDims[2]; ++k)
    for (std::int64_t j = 0; j < kKnownDims[1]; ++j)
      for (std::int64_t i = 0; i < kKnownDims[0]; ++i) {
        lowest = std::min<double>(lowest, knownVoxel(i, j, k));
        highest = std::max<double>(highest, knownVoxel(i, j, k));
      }
  for (const pbvo::VolumeFormat& format : pbvo::volumeFormats()) {
    const auto found = encodings.find(format.name);
    if (found == encodings.end()) {
      ADD_FAILURE() << "the registered volume format '" << format.name
                    << "' has no test case: add its encodings to knownEncodings()";
      continue;
    }
    const std::vector<std::string> endings =
        format.endings.empty() ? std::vector<std::string>{".bin"} : format.endings;
    for (const std::string& ending : endings)
      for (std::size_t e = 0; e < found->second.size(); ++e) {
        const Encoding& encoding = found->second[e];
        SCOPED_TRACE(format.name + " " + ending + ": " + encoding.what);
        const auto path = dir / (format.name + "-" + std::to_string(e) + ending);
        writeFile(path, encoding.bytes, ending.ends_with(".gz"));
        pbvo::VolumeLoadOptions options;
        options.raw = encoding.raw;
        const auto vol = pbvo::VolumeData::load(path.string(), options);
        EXPECT_EQ(vol->format(), format.name);
        EXPECT_EQ(vol->dims(), kKnownDims);
        EXPECT_EQ(vol->voxelSize(), encoding.voxelSize);
        EXPECT_EQ(vol->indexDomain().lo, encoding.origin);
        EXPECT_EQ(vol->activeVoxels(),
                  static_cast<std::size_t>(kKnownDims[0] * kKnownDims[1] * kKnownDims[2]));
        EXPECT_EQ(vol->minValue(), lowest);
        EXPECT_EQ(vol->maxValue(), highest);
        pbvo::VolumeSampler sampler(*vol);
        int wrong = 0;
        std::ostringstream firstWrong;
        for (std::int64_t k = 0; k < kKnownDims[2]; ++k)
          for (std::int64_t j = 0; j < kKnownDims[1]; ++j)
            for (std::int64_t i = 0; i < kKnownDims[0]; ++i) {
              const double got =
                  sampler.sample(encoding.origin + Vec3d{double(i), double(j), double(k)});
              if (got != knownVoxel(i, j, k) && wrong++ == 0)
                firstWrong << "voxel (" << i << ", " << j << ", " << k << ") reads " << got
                           << " instead of " << knownVoxel(i, j, k);
            }
        EXPECT_EQ(wrong, 0) << firstWrong.str();
      }
  }
  for (const auto& [name, unused] : encodings)
    EXPECT_TRUE(std::any_of(pbvo::volumeFormats().begin(), pbvo::volumeFormats().end(),
                            [&name = name](const pbvo::VolumeFormat& f) { return f.name == name; }))
        << "test case for the unregistered volume format '" << name << "'";
}

TEST(Volume, UnknownFormatListsTheRegisteredEndings) {
  const std::string endings = joined(registeredEndings());
  EXPECT_EQ(pbvo::volumeFileEndings(), endings);
  const auto path = pbvo::test::scratchDir("unknown-format") / "v.xyz";
  std::ofstream(path) << "0 0 0\n";
  try {
    pbvo::VolumeData::load(path.string());
    ADD_FAILURE();
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown volume format (expected " + endings +
                                         ", or a raw layout: `raw: {dims: [NX, NY, NZ], type: T}` "
                                         "in a scene, pbvo-extract --dims NX,NY,NZ --type T"),
              std::string::npos)
        << e.what();
  }
}

// docs/scene-format.md: the `file` key names every registered ending, and its table of formats
// is the registry, row by row.
TEST(Volume, SceneFormatDocListsTheRegisteredFormats) {
  std::ifstream is(std::filesystem::path(PBVO_SOURCE_DIR) / "docs" / "scene-format.md");
  ASSERT_TRUE(is);
  std::vector<std::string> rows, expected;
  std::string line, fileRow;
  bool inTable = false;
  while (std::getline(is, line)) {
    if (line.rfind("| `file` |", 0) == 0) fileRow = line;
    if (line == "| format | file names | reads |") {
      inTable = true;
    } else if (inTable && line.empty()) {
      break;
    } else if (inTable && line.rfind("|---", 0) != 0) {
      rows.push_back(line);
    }
  }
  for (const pbvo::VolumeFormat& f : pbvo::volumeFormats()) {
    expected.push_back("| `" + f.name + "` | " +
                       (f.endings.empty() ? "any, with `raw`" : joined(f.endings)) + " | " +
                       f.synopsis + " |");
  }
  EXPECT_EQ(rows, expected);
  EXPECT_EQ(
      fileRow.rfind("| `file` | " + joined(registeredEndings()) + ", or a raw file with `raw`", 0),
      0u)
      << fileRow;
}

}  // namespace

namespace {

// A raw file larger than its layout is refused with both sizes and the layouts that fill it; a
// float file read in the other byte order is refused naming the byte order (not as non-finite
// voxels); the right layout and byte order read it.
TEST(Volume, RawFilesLargerThanTheLayoutOrOfTheOtherByteOrderAreRefused) {
  const auto dir = pbvo::test::scratchDir("raw-layouts");
  const std::array<std::int64_t, 3> n{8, 8, 8};
  std::vector<float> v(512);
  for (std::size_t i = 0; i < v.size(); ++i)
    v[i] = 0.25f + 0.5f * std::sin(0.1f * static_cast<float>(i));  // in (0, 1): smooth data
  {
    std::ofstream os(dir / "v.raw", std::ios::binary);
    for (const float x : v) {  // big-endian float32
      std::uint32_t b;
      std::memcpy(&b, &x, 4);
      const unsigned char be[4] = {static_cast<unsigned char>(b >> 24),
                                   static_cast<unsigned char>(b >> 16),
                                   static_cast<unsigned char>(b >> 8),
                                   static_cast<unsigned char>(b)};
      os.write(reinterpret_cast<const char*>(be), 4);
    }
  }
  const std::string path = (dir / "v.raw").string();
  const auto message = [&](const pbvo::RawLayout& layout) {
    pbvo::VolumeLoadOptions o;
    o.raw = layout;
    try {
      pbvo::VolumeData::load(path, o);
    } catch (const pbvo::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // 2048 bytes: 8 x 8 x 8 float32 (or 8 x 8 x 32 uint8, 8 x 8 x 16 int16, ...).
  EXPECT_EQ(message({{8, 8, 7}, pbvo::VoxelType::Float32, true, 0}),
            path + ": raw volume larger than its layout: 8 x 8 x 7 float32 needs 1792 bytes "
                   "after offset 0, the file has 2048; layouts that fill it: 8 x 8 x 32 uint8, "
                   "8 x 8 x 32 int8, 8 x 8 x 16 uint16, 8 x 8 x 16 int16, 8 x 8 x 8 uint32, "
                   "8 x 8 x 8 int32, 8 x 8 x 8 float32 or 8 x 8 x 4 float64");
  EXPECT_NE(message({n, pbvo::VoxelType::UInt8, true, 0}).find("layouts that fill it"),
            std::string::npos);
  const std::string swapped = message({n, pbvo::VoxelType::Float32, false, 0});
  EXPECT_NE(swapped.find(path + ": wrong byte order: read as little-endian float32 voxel "),
            std::string::npos)
      << swapped;
  EXPECT_NE(swapped.find("read as big-endian every voxel is finite, in [" +
                         pbvo::formatDouble(*std::min_element(v.begin(), v.end())) + ", " +
                         pbvo::formatDouble(*std::max_element(v.begin(), v.end())) +
                         "] (raw: endian: big"),
            std::string::npos)
      << swapped;
  EXPECT_EQ(message({n, pbvo::VoxelType::Float32, true, 0}), "");
}

// NaN and ±inf voxels: refused by default with a message naming the option, or made inactive
// background (0) and counted, every finite voxel sampling as before. A raw float32 file and a
// .vdb grid with non-finite voxels and a non-finite tile.
TEST(Volume, NonFiniteVoxelsAreRefusedOrBackground) {
  const auto dir = pbvo::test::scratchDir("non-finite");
  const std::array<std::int64_t, 3> n{6, 5, 4};
  std::vector<float> v = randomDense(n, 7);
  const float nan = std::numeric_limits<float>::quiet_NaN(),
              inf = std::numeric_limits<float>::infinity();
  const std::size_t bad[] = {1, 2 + 6 * (3 + 5 * 1), 119};  // (1,0,0), (2,3,1), (5,4,3)
  v[bad[0]] = nan, v[bad[1]] = inf, v[bad[2]] = -inf;
  {
    std::ofstream os(dir / "v.raw", std::ios::binary);
    os.write(reinterpret_cast<const char*>(v.data()), static_cast<long>(v.size() * 4));
  }
  pbvo::VolumeLoadOptions o;
  o.raw = pbvo::RawLayout{n, pbvo::VoxelType::Float32, false, 0};
  try {
    pbvo::VolumeData::load((dir / "v.raw").string(), o);
    ADD_FAILURE() << "non-finite voxels were accepted";
  } catch (const pbvo::Error& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "v.raw").string() +
                  ": voxel (1, 0, 0) is not finite (non_finite: background, pbvo-extract "
                  "--non-finite background, loads NaN and inf voxels as background)");
  }
  o.nonFinite = pbvo::NonFinite::Background;
  const auto vol = pbvo::VolumeData::load((dir / "v.raw").string(), o);
  EXPECT_EQ(vol->nonFiniteVoxels(), 3u);
  std::vector<float> zeroed = v;
  for (const std::size_t i : bad)
    zeroed[i] = 0;
  expectSamplesMatch(*vol, zeroed, n, 1e-6);
  EXPECT_EQ(vol->minValue(), std::min(0.0f, *std::min_element(zeroed.begin(), zeroed.end())));
  EXPECT_EQ(vol->maxValue(), *std::max_element(zeroed.begin(), zeroed.end()));

  // A .vdb grid: two non-finite voxels, a non-finite 8^3 tile and a 4096^3 root tile beside finite
  // voxels.
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setName("density");
  auto acc = grid->getAccessor();
  for (int i = 0; i < 4; ++i)
    acc.setValue(openvdb::Coord(i, 0, 0), 1.0f + i);
  acc.setValue(openvdb::Coord(1, 1, 0), nan);
  acc.setValue(openvdb::Coord(2, 1, 0), -inf);
  grid->tree().addTile(1, openvdb::Coord(16, 0, 0), nan, true);
  grid->tree().addTile(3, openvdb::Coord(8192, 0, 0), inf, true);  // 4096³ voxels, filled whole
  {
    std::ofstream os(dir / "g.vdb", std::ios::binary);
    openvdb::io::Stream(os).write(openvdb::GridPtrVec{grid});
  }
  try {
    pbvo::VolumeData::load((dir / "g.vdb").string());
    ADD_FAILURE() << "non-finite voxels were accepted";
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("g.vdb: grid 'density' holds a value that is not finite "
                                         "(non_finite: background"),
              std::string::npos)
        << e.what();
  }
  pbvo::VolumeLoadOptions b;
  b.nonFinite = pbvo::NonFinite::Background;
  const auto g = pbvo::VolumeData::load((dir / "g.vdb").string(), b);
  EXPECT_EQ(g->nonFiniteVoxels(), 2u + 512u + (std::size_t{1} << 36));
  EXPECT_EQ(g->activeVoxels(), 4u);
  EXPECT_EQ(g->indexDomain(), (pbvo::Box3d{{0, 0, 0}, {3, 0, 0}}));
  EXPECT_EQ(g->minValue(), 1.0);
  EXPECT_EQ(g->maxValue(), 4.0);
  pbvo::VolumeSampler s(*g);
  EXPECT_EQ(s.sample({1.5, 0, 0}), 2.5);
  EXPECT_EQ(s.sample({1, 1, 0}), 0.0);
}

}  // namespace

namespace {

// The registry's rows in the order the fuzz harness's selector byte assumes (its seeds' first
// bytes: 0 .inr, 1 .nii, 2 .vdb, 3 raw, 4 .inr.gz, 5 .nii.gz), each with a reader.
TEST(Volume, TheFormatRowsKeepTheFuzzSelectorsOrder) {
  // The rows pbvo parses itself (the ones the fuzz harness feeds), in their order.
  std::vector<std::string> own;
  for (const pbvo::VolumeFormat& f : pbvo::volumeFormats())
    if (f.library.empty()) own.push_back(f.name);
  EXPECT_EQ(own, (std::vector<std::string>{"inr", "nifti", "vdb", "raw"}));
  EXPECT_EQ(pbvo::volumeFileEndings(),
            ".inr, .inr.gz, .nii, .nii.gz, .vdb, .vti, .vtk, .mha, .mhd, .nrrd, .nhdr, .tif, .tiff");
  for (const pbvo::VolumeFormat& f : pbvo::volumeFormats())
    EXPECT_NE(f.read, nullptr) << f.name;
  ASSERT_NE(pbvo::volumeFormats().find("raw"), nullptr);
  EXPECT_TRUE(pbvo::volumeFormats().find("raw")->endings.empty());
}

TEST(Volume, VoxelTypesParseByNameAndAlias) {
  using pbvo::VoxelType;
  const std::vector<std::tuple<std::string, std::string, VoxelType>> types = {
      {"uint8", "uchar", VoxelType::UInt8},     {"int8", "char", VoxelType::Int8},
      {"uint16", "ushort", VoxelType::UInt16},  {"int16", "short", VoxelType::Int16},
      {"uint32", "uint", VoxelType::UInt32},    {"int32", "int", VoxelType::Int32},
      {"float32", "float", VoxelType::Float32}, {"float64", "double", VoxelType::Float64}};
  for (const auto& [name, alias, type] : types) {
    EXPECT_EQ(pbvo::parseVoxelType(name), type) << name;
    EXPECT_EQ(pbvo::parseVoxelType(alias), type) << alias;
  }
  const std::string expected =
      "unknown voxel type '%' (expected uint8, int8, uint16, int16, uint32, int32, float32 or "
      "float64)";
  for (const auto& [name, suffix] : std::vector<std::pair<std::string, std::string>>{
           {"half", ""}, {"uint9", "; did you mean 'uint8'?"}}) {
    try {
      pbvo::parseVoxelType(name);
      ADD_FAILURE() << name << " was accepted";
    } catch (const pbvo::Error& e) {
      std::string message = expected;
      message.replace(message.find('%'), 1, name);
      EXPECT_EQ(std::string(e.what()), message + suffix);
    }
  }
}

// Each INR header error with its message (and the file:line:col of a bad value): one header
// line replaced in a file that otherwise reads.
TEST(Volume, InrHeaderErrorsNameTheProblem) {
  const auto dir = pbvo::test::scratchDir("inr-errors");
  const std::string good = inrFile("float", 32, "decm", knownVoxels<float>(false));
  const auto load = [&](const std::string& name, const std::string& bytes) -> std::string {
    const auto path = dir / name;
    std::ofstream(path, std::ios::binary) << bytes;
    try {
      pbvo::VolumeData::load(path.string());
    } catch (const pbvo::Error& e) {
      const std::string what = e.what();
      return what.rfind(path.string(), 0) == 0 ? what.substr(path.string().size()) : what;
    }
    return "no error";
  };
  const auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    const std::size_t end = s.find("##}");  // the header stays 256 bytes: its padding adjusted
    if (end > 252)
      s.erase(252, end - 252);
    else
      s.insert(end, 252 - end, '\n');
    return s;
  };
  EXPECT_EQ(load("good.inr", good), "no error");
  EXPECT_EQ(load("xdim.inr", replaced("XDIM=5", "XDIM=4.5")),
            ":2:6: XDIM must be an integer, got '4.5'");
  EXPECT_EQ(load("vx.inr", replaced("\nVX=", "\nVX=a")), ":9:4: VX must be a number, got 'a0.5'");
  EXPECT_EQ(load("pixsize.inr", replaced("PIXSIZE=32", "PIXSIZE=x")), ":7:9: bad PIXSIZE 'x bits'");
  // fuzz_volume's find: a size beyond any integer type was converted unchecked (UBSan).
  EXPECT_EQ(load("huge.inr", replaced("PIXSIZE=32", "PIXSIZE=6.66667e39")),
            ":7:9: bad PIXSIZE '6.66667e39 bits'");
  EXPECT_EQ(load("half.inr", replaced("PIXSIZE=32", "PIXSIZE=32.5")),
            ":7:9: bad PIXSIZE '32.5 bits'");
  EXPECT_EQ(load("vdim.inr", replaced("VDIM=1", "VDIM=3")),
            ": only scalar INR images are supported (VDIM=3)");
  EXPECT_EQ(load("type.inr", replaced("PIXSIZE=32", "PIXSIZE=16")),
            ": unsupported INR voxel type 'float' with PIXSIZE 16");
  EXPECT_EQ(load("cpu.inr", replaced("CPU=decm", "CPU=vax")),
            ": unknown INR CPU 'vax' (expected decm, alpha, pc, sun or sgi)");
  EXPECT_EQ(load("magic.inr", "#INRIMAGE-5#{" + good.substr(13)),
            ":1:1: not an INR file (expected #INRIMAGE-4#{)");
  EXPECT_EQ(load("short.inr", good.substr(0, 100)), ": truncated INR header");
  std::string unterminated = good.substr(0, 256);
  unterminated.replace(252, 3, "\n\n\n");
  EXPECT_EQ(load("unterminated.inr", unterminated), ": truncated INR header");
  EXPECT_EQ(load("unterminated64.inr", unterminated + std::string(63 * 256, '\n')),
            ": INR header has no ##} terminator");
  const std::size_t bytes = good.size() - 256;
  EXPECT_EQ(load("data.inr", good.substr(0, good.size() - 1)),
            ": truncated INR file: " + std::to_string(bytes / 4) + " voxels need " +
                std::to_string(bytes) + " bytes after the header, the file has " +
                std::to_string(bytes - 1));
  const std::string gzPath = (dir / "data.inr.gz").string();
  gzFile gz = gzopen(gzPath.c_str(), "wb");
  gzwrite(gz, good.data(), static_cast<unsigned>(good.size() - 1));
  gzclose(gz);
  try {
    pbvo::VolumeData::load(gzPath);
    ADD_FAILURE() << "a truncated .inr.gz was accepted";
  } catch (const pbvo::Error& e) {
    EXPECT_EQ(std::string(e.what()), gzPath + ": truncated INR data: expected " +
                                         std::to_string(bytes) + " bytes, got " +
                                         std::to_string(bytes - 1));
  }
}

}  // namespace
