// The paper's octree against brute force: identical influence sets (indices and u, bit for bit)
// for >= 10^5 queries on the bunny and on random clouds, including queries exactly on node faces,
// edges and corners; structural invariants; extreme clouds; resource limits.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <memory>

#include "pbvo/pbvo.hpp"
#include "sanitized.hpp"
#include "test_data.hpp"

namespace {

using pbvo::Vec3d;

std::shared_ptr<const pbvo::PointSet> makeSet(std::vector<Vec3d> p, std::vector<double> r) {
  std::vector<double> v(p.size(), 1.0);
  return std::make_shared<const pbvo::PointSet>(std::move(p), std::move(r), std::move(v));
}

std::shared_ptr<const pbvo::PointSet> bunny() {
  pbvo::PointLoadOptions opts;
  opts.radius =
      pbvo::AttributeSource::property("confidence", pbvo::LinearMap::make(0, 1, 0.002, 0.006));
  const std::string path = pbvo::test::bunnyPath();
  if (path.empty()) return nullptr;
  return std::make_shared<const pbvo::PointSet>(pbvo::loadPointSet(path, opts));
}

// Queries: uniform in the domain, near points (inside their balls), exactly at points, and
// exactly on the faces, edges and corners of terminal nodes of `tree`.
std::vector<Vec3d> makeQueries(const pbvo::PointSet& ps, const pbvo::Octree& tree, std::size_t n,
                               std::uint64_t seed) {
  pbvo::UniformRandom rnd(seed);
  std::vector<Vec3d> q;
  q.reserve(n);
  const pbvo::Box3d& d = ps.domain();
  std::vector<pbvo::Box3d> leaves;
  tree.forEachLeaf([&](const pbvo::Box3d& b, int, std::span<const std::uint32_t> items) {
    if (!items.empty()) leaves.push_back(b);
  });
  while (q.size() < n) {
    const double kind = rnd.next();
    if (kind < 0.3) {
      q.push_back({d.lo.x + rnd.next() * (d.hi.x - d.lo.x), d.lo.y + rnd.next() * (d.hi.y - d.lo.y),
                   d.lo.z + rnd.next() * (d.hi.z - d.lo.z)});
    } else if (kind < 0.6) {
      const std::size_t i = static_cast<std::size_t>(rnd.next() * ps.size());
      const double r = ps.radius(i);
      q.push_back(ps.position(i) +
                  Vec3d{rnd.next() - 0.5, rnd.next() - 0.5, rnd.next() - 0.5} * (2.2 * r));
    } else if (kind < 0.65) {
      q.push_back(ps.position(static_cast<std::size_t>(rnd.next() * ps.size())));
    } else {
      // A point on the boundary of a leaf: each axis independently at lo, hi or inside.
      const pbvo::Box3d& b = leaves[static_cast<std::size_t>(rnd.next() * leaves.size())];
      Vec3d x;
      for (int a = 0; a < 3; ++a) {
        const double c = rnd.next();
        x[a] =
            c < 0.35 ? b.lo[a] : (c < 0.7 ? b.hi[a] : b.lo[a] + rnd.next() * (b.hi[a] - b.lo[a]));
      }
      q.push_back(x);
    }
  }
  return q;
}

// Compares every query's result with brute force; returns the number of non-empty results.
std::size_t expectSameAsBruteForce(const pbvo::PointSet& ps,
                                   std::shared_ptr<const pbvo::PointSet> ptr,
                                   const std::vector<Vec3d>& queries,
                                   const std::vector<std::string>& specs) {
  const pbvo::BruteForceIndex brute(ptr);
  std::vector<std::unique_ptr<pbvo::InfluenceIndex>> indexes;
  for (const std::string& s : specs)
    indexes.push_back(pbvo::makeIndex(ptr, s));
  pbvo::QueryContext cb;
  std::vector<pbvo::QueryContext> ctx(indexes.size());
  std::size_t nonEmpty = 0;
  for (std::size_t k = 0; k < queries.size(); ++k) {
    brute.query(queries[k], cb);
    nonEmpty += !cb.result.empty();
    for (std::size_t j = 0; j < indexes.size(); ++j) {
      indexes[j]->query(queries[k], ctx[j]);
      if (ctx[j].result != cb.result) {
        ADD_FAILURE() << specs[j] << " differs from brute force at query " << k << " ("
                      << queries[k].x << ", " << queries[k].y << ", " << queries[k].z
                      << "): " << ctx[j].result.size() << " vs " << cb.result.size() << " points";
        return nonEmpty;
      }
    }
  }
  (void)ps;
  return nonEmpty;
}

TEST(Octree, BunnyIdenticalToBruteForce) {
  auto ps = bunny();
  ASSERT_TRUE(ps);
  const pbvo::Octree tree(ps, {});
  const auto queries = makeQueries(*ps, tree, pbvo::test::sanitizedCount(100000), 1);
  const std::size_t nonEmpty =
      expectSameAsBruteForce(*ps, ps, queries,
                             {"octree", "octree:cache=off", "octree:prune=off",
                              "octree:hmax=4,pmax=100", "octree:hmax=9,pmax=4", "octree:hmax=0"});
  EXPECT_GT(nonEmpty, queries.size() / 2);
}

TEST(Octree, RandomCloudsIdenticalToBruteForce) {
  struct Cloud {
    const char* name;
    std::vector<Vec3d> points;
    double radius;
  };
  std::vector<Cloud> clouds = {{"sphere surface", pbvo::randomPointsOnSphere(10000, 1), 0.14},
                               {"sphere volume", pbvo::randomPointsInBall(10000, 2), 0.14},
                               {"small surface", pbvo::randomPointsOnSphere(100, 3), 0.3}};
  for (Cloud& c : clouds) {
    SCOPED_TRACE(c.name);
    auto ps = makeSet(c.points, std::vector<double>(c.points.size(), c.radius));
    const pbvo::Octree tree(ps, {});
    const auto queries = makeQueries(*ps, tree, pbvo::test::sanitizedCount(100000), 7);
    expectSameAsBruteForce(
        *ps, ps, queries,
        {"octree", "octree:cache=off", "octree:pmax=1000", "octree:prune=off,pmax=30"});
  }
}

// Radii from 1e-8 to 1e-1 in one cloud (log-uniform), in the unit cube.
TEST(Octree, WildlyVaryingRadii) {
  pbvo::UniformRandom rnd(5);
  std::vector<Vec3d> p(20000);
  std::vector<double> r(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    p[i] = {rnd.next(), rnd.next(), rnd.next()};
    r[i] = std::pow(10.0, -8.0 + 7.0 * rnd.next());
  }
  auto ps = makeSet(p, r);
  const auto start = std::chrono::steady_clock::now();
  const pbvo::Octree tree(ps, {});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 60.0);
  auto queries = makeQueries(*ps, tree, pbvo::test::sanitizedCount(60000), 9);
  // Queries inside the tiniest balls, where only exact arithmetic finds them.
  for (std::size_t i = 0; i < pbvo::test::sanitizedCount(40000); ++i) {
    const std::size_t k = i % p.size();
    queries.push_back(p[k] + Vec3d{rnd.next() - 0.5, rnd.next() - 0.5, rnd.next() - 0.5} * r[k]);
  }
  expectSameAsBruteForce(*ps, ps, queries, {"octree", "octree:prune=off", "octree:hmax=5,pmax=50"});
}

TEST(Octree, LeafListsAreExactlyTheIntersectingBalls) {
  auto ps = makeSet(pbvo::randomPointsInBall(3000, 4), std::vector<double>(3000, 0.1));
  const pbvo::Octree tree(ps, {.maxDepth = 5, .maxPoints = 20});
  std::size_t leaves = 0, stored = 0;
  tree.forEachLeaf([&](const pbvo::Box3d& box, int depth, std::span<const std::uint32_t> items) {
    ++leaves;
    stored += items.size();
    std::vector<std::uint32_t> expected;
    for (std::uint32_t i = 0; i < ps->size(); ++i)
      if (pbvo::boxDistance2(ps->position(i), box) < ps->radius(i) * ps->radius(i))
        expected.push_back(i);
    ASSERT_EQ(std::vector<std::uint32_t>(items.begin(), items.end()), expected);
    // Terminal because of h_max, p_max or (prune) a list that every child would receive whole.
    bool inseparable = true;
    for (int c = 0; c < 8; ++c) {
      const pbvo::Box3d child = pbvo::octreeChildBox(box, c);
      for (const std::uint32_t i : items)
        inseparable &=
            pbvo::boxDistance2(ps->position(i), child) < ps->radius(i) * ps->radius(i);
    }
    EXPECT_TRUE(depth == 5 || items.size() < 20 || inseparable);
  });
  const pbvo::IndexStats s = tree.stats();
  EXPECT_EQ(s.terminalNodes, leaves);
  EXPECT_EQ(s.storedIndices, stored);
  EXPECT_EQ(s.nodes, 1 + 8 * ((s.nodes - 1) / 8));
  EXPECT_EQ(s.terminalNodes, s.nodes - (s.nodes - 1) / 8);  // every internal node has 8 children
  // Nodes (16 bytes) and indices (4 bytes) plus the unused tail of the last 4 MiB index block.
  EXPECT_GE(s.bytes, s.nodes * 16 + s.storedIndices * 4);
  EXPECT_LE(s.bytes, s.nodes * 16 + s.storedIndices * 4 + (std::size_t{4} << 20));
  EXPECT_LE(s.height, 5);
  EXPECT_GE(s.minPointsPerLeaf, 1u);
  EXPECT_GE(s.maxPointsPerLeaf, s.minPointsPerLeaf);
}

TEST(Octree, PaperRuleTerminalWhenFewerThanPmax) {
  auto ps = makeSet(pbvo::randomPointsOnSphere(5000, 8), std::vector<double>(5000, 0.05));
  const pbvo::Octree tree(ps, {.maxDepth = 7, .maxPoints = 50, .prune = false});
  tree.forEachLeaf([&](const pbvo::Box3d&, int depth, std::span<const std::uint32_t> items) {
    EXPECT_TRUE(depth == 7 || items.size() < 50) << depth << " " << items.size();
  });
  EXPECT_LE(tree.stats().height, 7);
}

TEST(Octree, CoincidentPointsStayBounded) {
  const std::size_t n = 100000;
  auto ps = makeSet(std::vector<Vec3d>(n, Vec3d{0.3, -0.2, 0.7}), std::vector<double>(n, 0.01));
  const auto start = std::chrono::steady_clock::now();
  const pbvo::Octree tree(ps, {});  // prune: one terminal node, not h_max levels of copies
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10.0);
  EXPECT_EQ(tree.stats().storedIndices, n);
  pbvo::QueryContext ctx;
  tree.query({0.3, -0.2, 0.7}, ctx);
  EXPECT_EQ(ctx.result.size(), n);
  tree.query({0.3, -0.2, 0.7 + 0.00999}, ctx);
  EXPECT_EQ(ctx.result.size(), n);
  tree.query({0.3, -0.2, 0.7 + 0.01}, ctx);
  EXPECT_EQ(ctx.result.size(), 0u);
  const pbvo::PointField field(std::make_shared<pbvo::Octree>(ps, pbvo::OctreeParams{}),
                               pbvo::ChenKernel{});
  const double v = field.value({0.3, -0.2, 0.705}, ctx);
  EXPECT_TRUE(std::isfinite(v));
  EXPECT_DOUBLE_EQ(v, 1.0);  // w_sum >> 1: the mean of v_i = 1
}

TEST(Octree, MemoryLimitIsAClearError) {
  const std::size_t n = 100000;
  auto ps = makeSet(std::vector<Vec3d>(n, Vec3d{0, 0, 0}), std::vector<double>(n, 1.0));
  try {
    // The paper's rule copies all 10^5 indices into every node near the point, down to h_max.
    const pbvo::Octree tree(ps, {.prune = false, .memoryLimit = std::size_t{64} << 20});
    ADD_FAILURE() << "no error";
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("exceed the memory limit of 67108864 bytes"),
              std::string::npos)
        << e.what();
  }
  try {
    pbvo::makeIndex(ps, "octree:prune=off,memory=1M");
    ADD_FAILURE() << "no error";
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("memory limit of 1048576 bytes"), std::string::npos)
        << e.what();
  }
}

TEST(Octree, QueriesOutsideTheDomainAreEmpty) {
  auto ps = makeSet({{0, 0, 0}, {1, 1, 1}}, {0.5, 0.5});
  const pbvo::Octree tree(ps, {});
  pbvo::QueryContext ctx;
  for (const Vec3d& q :
       {Vec3d{-0.5, 0, 0}, Vec3d{2, 2, 2}, Vec3d{1e300, 0, 0}, Vec3d{std::nan(""), 0, 0}}) {
    tree.query(q, ctx);
    EXPECT_TRUE(ctx.result.empty());
  }
  // The domain's outer faces are exact: p - r itself is outside the open ball.
  tree.query({-0.5, 0, 0}, ctx);
  EXPECT_TRUE(ctx.result.empty());
  tree.query({std::nextafter(-0.5, 0.0), 0, 0}, ctx);
  EXPECT_EQ(ctx.result.size(), 1u);
}

TEST(Octree, LastOctantCacheHitsAlongARay) {
  auto ps = bunny();
  ASSERT_TRUE(ps);
  const pbvo::Octree on(ps, {}), off(ps, {.lastLeafCache = false});
  pbvo::QueryContext c1, c2;
  const pbvo::Box3d& d = ps->domain();
  std::size_t steps = 0;
  for (double t = 0; t <= 1.0; t += 1e-4, ++steps) {
    const Vec3d q = d.lo + (d.hi - d.lo) * t;
    on.query(q, c1);
    off.query(q, c2);
    ASSERT_EQ(c1.result, c2.result);
  }
  EXPECT_GT(c1.cacheHits, steps / 2);
  EXPECT_EQ(c2.cacheHits, 0u);
}

TEST(Octree, ParametersValidated) {
  auto ps = makeSet({{0, 0, 0}}, {1});
  for (const char* bad :
       {"octree:hmax=21", "octree:hmax=-1", "octree:hmax=2.5", "octree:pmax=0", "octree:pmax=abc",
        "octree:cache=maybe", "octree:depth=3", "quadtree", "octree:memory=-5"}) {
    EXPECT_THROW(pbvo::makeIndex(ps, bad), pbvo::Error) << bad;
  }
  try {
    pbvo::makeIndex(ps, "octree:depth=3");
  } catch (const pbvo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown parameter(s) depth"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("accepted: hmax, pmax, cache, prune, memory"),
              std::string::npos);
  }
  EXPECT_THROW(pbvo::Octree(ps, {.maxDepth = 30}), pbvo::Error);
}

TEST(Octree, SinglePointAndCollinearClouds) {
  auto single = makeSet({{5, 5, 5}}, {0.1});
  std::vector<Vec3d> line;
  for (int i = 0; i < 5000; ++i)
    line.push_back({i * 1e-3, 0, 0});
  auto collinear = makeSet(line, std::vector<double>(line.size(), 3e-3));
  for (auto ps : {single, collinear}) {
    const pbvo::Octree tree(ps, {});
    const auto queries = makeQueries(*ps, tree, 20000, 3);
    expectSameAsBruteForce(*ps, ps, queries, {"octree", "octree:prune=off"});
  }
}

}  // namespace
