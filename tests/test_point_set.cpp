// The compact point store against references computed here: the Morton order as a stable sort by
// a key interleaved bit by bit, each stored attribute against the input point it came from, the
// domain by brute force, and a float PLY file (streamed in chunks) against the same points handed
// over as arrays.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <vector>

#include "pbvo/pbvo.hpp"
#include "test_data.hpp"

namespace {

using pbvo::Vec3d;

// The key of the header's definition: 2^21 cells per axis over the bounding cube of the input,
// bit b of the x, y, z cell at bits 3b, 3b + 1, 3b + 2.
std::vector<std::uint32_t> stableMortonOrder(const std::vector<Vec3d>& p) {
  pbvo::Box3d box;
  for (const Vec3d& q : p)
    box.expand(q);
  const Vec3d e = box.extent();
  const double extent = std::max({e.x, e.y, e.z});
  const double scale = extent > 0 ? 0x1p21 / extent : 0.0;
  std::vector<std::uint64_t> key(p.size(), 0);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      const double t = (p[i][a] - box.lo[a]) * scale;
      const auto cell = static_cast<std::uint64_t>(std::clamp(std::floor(t), 0.0, 0x1p21 - 1));
      for (int b = 0; b < 21; ++b)
        key[i] |= ((cell >> b) & 1u) << (3 * b + a);
    }
  std::vector<std::uint32_t> order(p.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t x, std::uint32_t y) { return key[x] < key[y]; });
  return order;
}

struct Cloud {
  std::vector<Vec3d> positions;
  std::vector<double> radii, values;
  std::vector<pbvo::Rgb> colors;
};

// Uniform in [lo, hi]^3; with `distinct` > 0 every coordinate is one of that many values, so that
// many points share a cell (ties, which keep the input order).
Cloud randomCloud(std::size_t n, double lo, double hi, int distinct, bool floats, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi), unit(0, 1);
  std::uniform_int_distribution<int> pick(0, std::max(distinct - 1, 0));
  Cloud c;
  for (std::size_t i = 0; i < n; ++i) {
    Vec3d p;
    for (int a = 0; a < 3; ++a) {
      p[a] = distinct > 0 ? lo + (hi - lo) * pick(rng) / distinct : u(rng);
      if (floats) p[a] = static_cast<float>(p[a]);
    }
    c.positions.push_back(p);
    c.radii.push_back(static_cast<float>(0.01 + 0.05 * unit(rng)));
    c.values.push_back(static_cast<float>(unit(rng)));
    c.colors.push_back({static_cast<float>(unit(rng)), static_cast<float>(unit(rng)),
                        static_cast<float>(unit(rng))});
  }
  return c;
}

pbvo::PointSet store(const Cloud& c, const std::string& source = {}) {
  return pbvo::PointSet(c.positions, c.radii, c.values, c.colors, source);
}

// Whole blocks decode (by SSE2 where full, exact blocks copied) to exactly position()'s values.
void expectBlocksDecodeToPositions(const pbvo::PointSet& s) {
  std::size_t mismatches = 0;
  std::array<double, pbvo::kBlockPoints> x, y, z;
  for (std::size_t b = 0; b * pbvo::kBlockPoints < s.size(); ++b) {
    const std::size_t count = s.blockPositions(b, x.data(), y.data(), z.data());
    EXPECT_EQ(count, std::min(pbvo::kBlockPoints, s.size() - b * pbvo::kBlockPoints));
    for (std::size_t j = 0; j < count; ++j)
      mismatches += s.position(b * pbvo::kBlockPoints + j) != Vec3d{x[j], y[j], z[j]};
  }
  EXPECT_EQ(mismatches, 0u);
}

// Sizes from one bucket to 2^15 coarse buckets and 31 chunks of 2^16 points, which construction
// places concurrently: 64 distinct positions in 2 * 10^6 points make their ties visible.
TEST(PointSet, TheOrderIsAStableSortByMortonKey) {
  for (const auto& [n, distinct] : {std::pair<std::size_t, int>{1, 0},
                                    {50, 0},
                                    {5000, 0},
                                    {5000, 3},
                                    {300000, 0},
                                    {300000, 40},
                                    {2000000, 4},
                                    {5000, 1}}) {  // coincident: key 0, the input order
    const Cloud c = randomCloud(n, -3, 5, distinct, false, 7 + n + distinct);
    const pbvo::PointSet s = store(c);
    const std::vector<std::uint32_t> order = stableMortonOrder(c.positions);
    std::size_t mismatches = 0;
    for (std::size_t i = 0; i < n; ++i)
      mismatches += s.inputIndex(i) != order[i];
    EXPECT_EQ(mismatches, 0u) << n << " points, " << distinct << " distinct coordinates";
  }
}

TEST(PointSet, EveryStoredAttributeIsItsInputPoints) {
  const Cloud c = randomCloud(200003, -1e3, 1e3, 0, false, 3);  // a partial last block
  const pbvo::PointSet s = store(c);
  ASSERT_EQ(s.size(), c.positions.size());
  std::vector<bool> seen(s.size(), false);
  double worst = 0;
  pbvo::Box3d domain;
  double minR = INFINITY, maxR = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const std::uint32_t j = s.inputIndex(i);
    ASSERT_LT(j, s.size());
    EXPECT_FALSE(seen[j]) << "input point " << j << " stored twice";
    seen[j] = true;
    const double error = std::sqrt(pbvo::distance2(s.position(i), c.positions[j])) / c.radii[j];
    worst = std::max(worst, error);
    EXPECT_EQ(s.radius(i), c.radii[j]);
    EXPECT_EQ(s.value(i), c.values[j]);
    EXPECT_EQ(s.color(i), c.colors[j]);
    const double r = s.radius(i);
    domain.expand(s.position(i) - Vec3d{r, r, r});
    domain.expand(s.position(i) + Vec3d{r, r, r});
    minR = std::min(minR, r);
    maxR = std::max(maxR, r);
  }
  EXPECT_LE(worst, pbvo::kPositionTolerance);
  EXPECT_LE(worst, s.positionError());
  expectBlocksDecodeToPositions(s);
  EXPECT_EQ(s.domain(), domain);
  EXPECT_EQ(s.minRadius(), minR);
  EXPECT_EQ(s.maxRadius(), maxR);
}

// Ten points 10^5 apart with radii of 10^-6 share one block whose fixed-point quantum (2^-10)
// would be 500 radii: they are kept exactly (with the dense points sharing their blocks, at most
// 64 per far point), and the dense cloud alone is not.
TEST(PointSet, BlocksTooCoarseForTheirRadiiKeepExactPositions) {
  Cloud c = randomCloud(10000, 0, 1, 0, false, 5);
  EXPECT_EQ(store(c).exactPoints(), 0u);
  for (int k = 0; k < 10; ++k) {
    c.positions.push_back({1e5 * (k + 1), 0.25, -7.5});
    c.radii.push_back(1e-6);
    c.values.push_back(1);
    c.colors.push_back({});
  }
  const pbvo::PointSet s = store(c);
  EXPECT_GE(s.exactPoints(), 10u);
  EXPECT_LE(s.exactPoints(), 10 * pbvo::kBlockPoints);
  expectBlocksDecodeToPositions(s);
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.inputIndex(i) >= 10000) {
      EXPECT_EQ(s.position(i), c.positions[s.inputIndex(i)]);
    }
  }
  EXPECT_LE(s.positionError(), pbvo::kPositionTolerance);
}

// A binary little-endian PLY of float x, y, z, radius, value and uchar colours.
void writeFloatPly(const std::filesystem::path& path, const std::vector<std::array<float, 5>>& v,
                   const std::vector<std::array<unsigned char, 3>>& rgb) {
  std::ofstream os(path, std::ios::binary);
  os << "ply\nformat binary_little_endian 1.0\nelement vertex " << v.size()
     << "\nproperty float x\nproperty float y\nproperty float z\nproperty float radius\n"
        "property float value\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
        "end_header\n";
  for (std::size_t i = 0; i < v.size(); ++i) {
    os.write(reinterpret_cast<const char*>(v[i].data()), sizeof(v[i]));
    os.write(reinterpret_cast<const char*>(rgb[i].data()), 3);
  }
}

TEST(PointSet, AFloatPlyFileStoresTheSamePointsAsItsArrays) {
  const std::size_t n = 200000;  // four chunks of the streamed reader
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(1, 2), r(0.001f, 0.01f);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<std::array<float, 5>> v(n);
  std::vector<std::array<unsigned char, 3>> rgb(n);
  pbvo::PointArrays a;
  for (std::size_t i = 0; i < n; ++i) {
    v[i] = {u(rng), u(rng), u(rng), r(rng), u(rng)};
    for (auto& ch : rgb[i])
      ch = static_cast<unsigned char>(byte(rng));
    a.positions.push_back({v[i][0], v[i][1], v[i][2]});
    a.radii.push_back(v[i][3]);
    a.values.push_back(v[i][4]);
    a.colors.push_back({static_cast<float>(rgb[i][0] / 255.0),
                        static_cast<float>(rgb[i][1] / 255.0),
                        static_cast<float>(rgb[i][2] / 255.0)});
  }
  const std::filesystem::path path =
      pbvo::test::scratchDir("PointSet.FloatPly") / "float_cloud.ply";
  writeFloatPly(path, v, rgb);
  const pbvo::PointSet file = pbvo::loadPointSet(path.string(), {});
  const pbvo::PointSet arrays(std::move(a));
  ASSERT_EQ(file.size(), n);
  std::size_t differences = 0, inexact = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t j = file.inputIndex(i);
    differences += j != arrays.inputIndex(i) || file.position(i) != arrays.position(i) ||
                   file.radius(i) != arrays.radius(i) || file.value(i) != arrays.value(i) ||
                   !(file.color(i) == arrays.color(i));
    // Float coordinates in [1, 2], blocks far smaller than 128 times them: stored exactly.
    inexact += file.position(i) != Vec3d{v[j][0], v[j][1], v[j][2]};
  }
  EXPECT_EQ(differences, 0u);
  EXPECT_EQ(inexact, 0u);
  EXPECT_EQ(file.positionError(), 0.0);
}

TEST(PointSet, TheFirstInvalidPointIsNamedWhicheverChunkFindsItFirst) {
  Cloud c = randomCloud(300000, 0, 1, 0, false, 13);
  c.radii[250000] = -1;
  c.values[70001] = NAN;
  try {
    store(c, "cloud.ply");
    ADD_FAILURE() << "no error";
  } catch (const pbvo::Error& e) {
    EXPECT_STREQ(e.what(), "cloud.ply: point 70001: non-finite value nan");
  }

  std::vector<std::array<float, 5>> v(300000, {0.5f, 0.5f, 0.5f, 0.1f, 1});
  v[190000][3] = -2;
  v[90000][3] = 0;
  const std::vector<std::array<unsigned char, 3>> rgb(v.size(), {1, 2, 3});
  const std::filesystem::path path =
      pbvo::test::scratchDir("PointSet.FirstInvalid") / "bad_radius.ply";
  writeFloatPly(path, v, rgb);
  try {
    pbvo::loadPointSet(path.string(), {});
    ADD_FAILURE() << "no error";
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 90000: radius 0"), std::string::npos) << e.what();
  }
}

// A coincident cloud (extent 0) is one block per 64 points, each its own origin: exact.
TEST(PointSet, ACoincidentCloudIsStoredExactlyInInputOrder) {
  const Cloud c = randomCloud(1000, 2.5, 2.5, 1, false, 17);
  const pbvo::PointSet s = store(c);
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(s.inputIndex(i), i);
    EXPECT_EQ(s.position(i), c.positions[i]);
  }
  EXPECT_EQ(s.positionError(), 0.0);
  EXPECT_EQ(s.exactPoints(), 0u);
}

// The store's bytes: 12 per offset, 4 each for radius, value and input index, 12 for a colour,
// and one block frame per kBlockPoints points (about 20.6 bytes per point, 32.6 with colours,
// plus 4 for the input index).
TEST(PointSet, MemoryIsTheCompactStoresArrays) {
  const std::size_t n = 100001;
  Cloud c = randomCloud(n, 0, 1, 0, false, 19);
  const std::size_t blocks = (n + pbvo::kBlockPoints - 1) / pbvo::kBlockPoints;
  const pbvo::PointSet colored = store(c);
  ASSERT_EQ(colored.exactPoints(), 0u);
  EXPECT_EQ(colored.memoryBytes(),
            n * (12 + 4 + 4 + 4 + 12) + blocks * sizeof(pbvo::detail::PointBlock));
  c.colors.clear();
  EXPECT_EQ(store(c).memoryBytes(),
            n * (12 + 4 + 4 + 4) + blocks * sizeof(pbvo::detail::PointBlock));
}

pbvo::PointSetFrame frameOf(const Cloud& c, const pbvo::PointSet& whole) {
  pbvo::PointSetFrame frame;
  for (const Vec3d& p : c.positions)
    frame.positions.expand(p);
  frame.domain = whole.domain();
  frame.minRadius = whole.minRadius();
  return frame;
}

// A part of a cloud (its points in the whole's input order) stored with the whole's frame lists
// them in the whole's stored order and reports the whole's domain and smallest radius; points
// outside the frame's positions are refused.
TEST(PointSet, APartStoredWithItsWholesFrameKeepsTheWholesOrder) {
  const Cloud c = randomCloud(50000, -2, 2, 0, false, 23);
  const pbvo::PointSet whole = store(c);
  const pbvo::PointSetFrame frame = frameOf(c, whole);
  pbvo::PointArrays part;
  std::vector<std::uint32_t> partToWhole;
  for (std::size_t i = 0; i < c.positions.size(); ++i)
    if (c.positions[i].x < 0.5 && c.positions[i].y > -1) {
      partToWhole.push_back(static_cast<std::uint32_t>(i));
      part.positions.push_back(c.positions[i]);
      part.radii.push_back(static_cast<float>(c.radii[i]));
      part.values.push_back(static_cast<float>(c.values[i]));
    }
  std::vector<bool> inPart(c.positions.size(), false);
  for (const std::uint32_t i : partToWhole)
    inPart[i] = true;
  std::vector<std::uint32_t> expected;
  for (std::size_t i = 0; i < whole.size(); ++i)
    if (inPart[whole.inputIndex(i)]) expected.push_back(whole.inputIndex(i));
  const pbvo::PointSet s(part, "part", frame);
  ASSERT_EQ(s.size(), expected.size());
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    mismatches += partToWhole[s.inputIndex(i)] != expected[i];
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(s.domain(), whole.domain());
  EXPECT_EQ(s.minRadius(), whole.minRadius());

  pbvo::PointSetFrame narrow = frame;
  narrow.positions.hi.x = 0;
  try {
    pbvo::PointSet(part, "part", narrow);
    ADD_FAILURE() << "points outside the frame were accepted";
  } catch (const pbvo::Error& e) {
    EXPECT_STREQ(e.what(),
                 "part: the points lie outside the positions of the frame they belong to");
  }
}

// Records (double and float positions) and strided views store exactly what the arrays store.
TEST(PointSet, RecordsAndViewsStoreWhatTheArraysStore) {
  for (const bool floats : {false, true}) {
    const Cloud c = randomCloud(70000, -1, 3, 0, floats, 29);
    const pbvo::PointSet arrays = store(c);
    const pbvo::PointSetFrame frame = frameOf(c, arrays);
    pbvo::PointRecords records;
    records.layout = {floats, true};
    records.bytes.resize(c.positions.size() * records.layout.bytes());
    std::vector<double> colors;
    for (std::size_t i = 0; i < c.positions.size(); ++i) {
      records.layout.pack(c.positions[i], static_cast<float>(c.radii[i]),
                          static_cast<float>(c.values[i]), c.colors[i],
                          records.bytes.data() + i * records.layout.bytes());
      colors.insert(colors.end(), {c.colors[i].r, c.colors[i].g, c.colors[i].b});
    }
    const pbvo::PointSet fromRecords(records, "records", frame);
    pbvo::PointViews views;
    views.size = c.positions.size();
    views.positions = {c.positions.data(), pbvo::StridedAttribute::Type::Float64, sizeof(Vec3d),
                       sizeof(double)};
    views.radii = {c.radii.data(), pbvo::StridedAttribute::Type::Float64, sizeof(double), 0};
    views.values = {c.values.data(), pbvo::StridedAttribute::Type::Float64, sizeof(double), 0};
    views.colors = {colors.data(), pbvo::StridedAttribute::Type::Float64, 3 * sizeof(double),
                    sizeof(double)};
    const pbvo::PointSet fromViews(views, "views");
    for (const pbvo::PointSet* s : {&fromRecords, &fromViews}) {
      SCOPED_TRACE(s->source() + (floats ? ", float positions" : ", double positions"));
      ASSERT_EQ(s->size(), arrays.size());
      std::size_t differences = 0;
      for (std::size_t i = 0; i < s->size(); ++i)
        differences += s->inputIndex(i) != arrays.inputIndex(i) ||
                       s->position(i) != arrays.position(i) || s->radius(i) != arrays.radius(i) ||
                       s->value(i) != arrays.value(i) || !(s->color(i) == arrays.color(i));
      EXPECT_EQ(differences, 0u);
      EXPECT_EQ(s->positionError(), arrays.positionError());
      EXPECT_EQ(s->domain(), arrays.domain());
    }
  }
}

}  // namespace
