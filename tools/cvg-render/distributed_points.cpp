#include "distributed_points.hpp"

#include <algorithm>
#include <cmath>

namespace pbvo::tools {

namespace {

// The world box of the ball (p, r) under `m`: |A| r around A p + t.
Box3d worldBallBox(const Affine3& m, const Vec3d& p, double r) {
  const Vec3d c = m.apply(p);
  Vec3d h;
  for (int a = 0; a < 3; ++a)
    h[a] = r * (std::fabs(m.linear(a, 0)) + std::fabs(m.linear(a, 1)) + std::fabs(m.linear(a, 2)));
  return {c - h, c + h};
}

void pack(const PointArrays& a, std::size_t i, const PointRecordLayout& layout,
          unsigned char* out) {
  layout.pack(a.positions[i], a.radii[i], a.values[i], a.colors.empty() ? Rgb{} : a.colors[i], out);
}

}  // namespace

// Which ranks a point goes to: every brick its ball's world box, grown by the margin, reaches
// under some instance, each once.
struct DistributedPoints::Router {
  const std::vector<Affine3>& instances;
  const KdBricks& bricks;
  double margin;

  template <class Each>
  void destinations(const Vec3d& p, double r, std::vector<int>& dest, const Each& each) const {
    dest.clear();
    for (const Affine3& m : instances) {
      Box3d b = worldBallBox(m, p, r);
      b.lo = b.lo - Vec3d{margin, margin, margin};
      b.hi = b.hi + Vec3d{margin, margin, margin};
      bricks.overlapping(b, dest);
    }
    std::sort(dest.begin(), dest.end());
    dest.erase(std::unique(dest.begin(), dest.end()), dest.end());
    for (const int d : dest)
      each(d);
  }
  template <class Each>
  void count(const PointArrays& a, const Each& each) const {
    std::vector<int> dest;
    for (std::size_t i = 0; i < a.positions.size(); ++i)
      destinations(a.positions[i], a.radii[i], dest, each);
  }
  template <class Place>
  void pack(const PointArrays& a, const PointRecordLayout& layout, const Place& place) const {
    std::vector<int> dest;
    for (std::size_t i = 0; i < a.positions.size(); ++i)
      destinations(a.positions[i], a.radii[i], dest,
                   [&](int d) { tools::pack(a, i, layout, place(d)); });
  }
};

// The records of one file in each round: sent[d * rounds + r] for rank d, received[s * rounds +
// r] from rank s, and place[s * rounds + r], the first of them in the rank's records.
struct DistributedPoints::Routes {
  std::vector<int> sent, received;
  std::vector<std::size_t> place;
  std::size_t total = 0;
};

template <class Each>
void DistributedPoints::forEachRound(const File& f, const Each& each) const {
  for (std::uint64_t r = 0; r < f.rounds; ++r)
    each(readPointSlice(f.path, f.options, static_cast<std::uint64_t>(ranks_.rank) * f.rounds + r,
                        static_cast<std::uint64_t>(ranks_.size) * f.rounds));
}

std::shared_ptr<const PointSet> DistributedPoints::plan(const std::string& path,
                                                        const PointLoadOptions& options) {
  File& f = files_.emplace_back();
  f.path = path;
  f.options = options;
  PointArrays vertex0;
  std::vector<double> v = sliceBounds(f, vertex0);
  ranks_.allMin(v);
  for (int k = 0; k < 3; ++k) {
    f.frame.positions.lo[k] = v[k];
    f.frame.positions.hi[k] = -v[3 + k];
    f.frame.domain.lo[k] = v[6 + k];
    f.frame.domain.hi[k] = -v[9 + k];
  }
  f.frame.minRadius = v[12];
  f.layout.colors = -v[13] > 0;  // every slice has colours, or none (one file, one plan)
  f.layout.floatPositions = v[15] == 0;
  shareVertex0(f, vertex0);
  return std::make_shared<const PointSet>(f.vertex0, path, f.frame);
}

// The rank's slice of f, reduced to the mins of: the positions' lo, -hi; the domain's lo, -hi;
// the radius; -(colours present); (colours present); -(a coordinate is not a float). Sets the
// rounds of f and, on the rank whose slice starts the file, vertex0 to its first point.
std::vector<double> DistributedPoints::sliceBounds(File& f, PointArrays& vertex0) const {
  std::vector<double> v(16, INFINITY);
  v[15] = 0;
  ranks_.step([&] {
    const std::uint64_t total = countPoints(f.path, f.options);
    f.rounds = std::max<std::uint64_t>(1, (total / ranks_.size + kRound) / kRound);
    forEachRound(f, [&](const PointSlice& s) {
      const PointArrays& a = s.points;
      for (std::size_t i = 0; i < a.positions.size(); ++i) {
        const Vec3d& p = a.positions[i];
        const double r = a.radii[i];
        for (int k = 0; k < 3; ++k) {
          v[k] = std::min(v[k], p[k]);
          v[3 + k] = std::min(v[3 + k], -p[k]);
          v[6 + k] = std::min(v[6 + k], p[k] - r);
          v[9 + k] = std::min(v[9 + k], -(p[k] + r));
          if (static_cast<double>(static_cast<float>(p[k])) != p[k]) v[15] = -1;
        }
        v[12] = std::min(v[12], r);
      }
      if (!a.positions.empty()) {
        v[13] = a.colors.empty() ? 0.0 : -1.0;
        v[14] = a.colors.empty() ? 0.0 : 1.0;
        if (s.first == 0) {
          vertex0.positions = {a.positions[0]};
          vertex0.radii = {a.radii[0]};
          vertex0.values = {a.values[0]};
          if (!a.colors.empty()) vertex0.colors = {a.colors[0]};
        }
      }
    });
  });
  return v;
}

// The file's vertex 0, from the rank whose slice starts with it: the stand-in of a rank whose
// brick no point reaches (it reaches no such brick either).
void DistributedPoints::shareVertex0(File& f, const PointArrays& vertex0) const {
  const int holder = ranks_.lowestWhere(!vertex0.positions.empty());
  f.vertex0.layout = f.layout;
  f.vertex0.bytes.resize(f.layout.bytes());
  if (ranks_.rank == holder) tools::pack(vertex0, 0, f.layout, f.vertex0.bytes.data());
  MPI_Bcast(f.vertex0.bytes.data(), toInt(f.vertex0.bytes.size(), "a record"), MPI_BYTE, holder,
            MPI_COMM_WORLD);
}

std::shared_ptr<const PointSet> DistributedPoints::final(const std::string& path,
                                                         const PointLoadOptions&) {
  File& f = files_.at(next_++);
  if (f.path != path)
    throw Error("distributed render: point file " + path + " was not loaded by the plan");
  PointRecords mine = std::move(f.mine);
  if (mine.size() == 0) {
    mine = f.vertex0;
    f.standIn = true;
  }
  return std::make_shared<const PointSet>(mine, path, f.frame);
}

void DistributedPoints::addWork(const std::vector<std::vector<Affine3>>& instances,
                                WorkGrid& work) const {
  for (std::size_t k = 0; k < files_.size(); ++k)
    forEachRound(files_[k], [&](const PointSlice& s) {
      for (const Affine3& m : instances[k])
        for (const Vec3d& p : s.points.positions)
          work.add(m.apply(p));
    });
}

void DistributedPoints::exchange(const std::vector<std::vector<Affine3>>& instances,
                                 const KdBricks& bricks, double margin) {
  for (std::size_t k = 0; k < files_.size(); ++k) {
    const Router route{instances[k], bricks, margin};
    const Routes routes = countRoutes(files_[k], route);
    receiveRounds(files_[k], route, routes);
    countOwn(files_[k], instances[k], bricks);
  }
}

// The counting pass: every rank's records of each round for every rank, and where what it
// receives goes.
DistributedPoints::Routes DistributedPoints::countRoutes(const File& f, const Router& route) const {
  const std::size_t n = static_cast<std::size_t>(ranks_.size), rounds = f.rounds;
  Routes routes;
  routes.sent.assign(n * rounds, 0);
  routes.received.assign(n * rounds, 0);
  std::size_t round = 0;
  forEachRound(f, [&](const PointSlice& s) {
    route.count(s.points,
                [&](int d) { ++routes.sent[static_cast<std::size_t>(d) * rounds + round]; });
    ++round;
  });
  MPI_Alltoall(routes.sent.data(), toInt(rounds, "rounds"), MPI_INT, routes.received.data(),
               toInt(rounds, "rounds"), MPI_INT, MPI_COMM_WORLD);
  routes.place.resize(n * rounds);
  for (std::size_t i = 0; i < n * rounds; ++i) {
    routes.place[i] = routes.total;
    routes.total += static_cast<std::size_t>(routes.received[i]);
  }
  return routes;
}

// One MPI_Alltoallv per round, each source's records straight into their place in f.mine.
void DistributedPoints::receiveRounds(File& f, const Router& route, const Routes& routes) {
  const std::size_t n = static_cast<std::size_t>(ranks_.size), rounds = f.rounds;
  const std::size_t record = f.layout.bytes();
  f.mine.layout = f.layout;
  f.mine.bytes.resize(routes.total * record);
  const RecordType type(record);
  std::size_t round = 0;
  std::vector<unsigned char> send;
  forEachRound(f, [&](const PointSlice& s) {
    AllToAll counts(ranks_.size);
    std::size_t at = 0;
    for (std::size_t d = 0; d < n; ++d) {
      counts.sendCounts[d] = routes.sent[d * rounds + round];
      counts.sendOffsets[d] = toInt(at, "a send offset");
      at += static_cast<std::size_t>(counts.sendCounts[d]);
      if (static_cast<int>(d) != ranks_.rank)
        ranks_.exchangeBytes += static_cast<std::uint64_t>(counts.sendCounts[d]) * record;
      counts.recvCounts[d] = routes.received[d * rounds + round];
      counts.recvOffsets[d] = toInt(routes.place[d * rounds + round], "a receive offset");
    }
    send.resize(at * record);
    std::vector<std::size_t> next(counts.sendOffsets.begin(), counts.sendOffsets.end());
    route.pack(s.points, f.layout,
               [&](int d) { return send.data() + record * next[static_cast<std::size_t>(d)]++; });
    counts.run(send.data(), f.mine.bytes.data(), type.get());
    ++round;
  });
}

// Own points: centre (under the first instance) in the rank's brick; the others are ghosts.
void DistributedPoints::countOwn(File& f, const std::vector<Affine3>& instances,
                                 const KdBricks& bricks) const {
  const std::size_t record = f.layout.bytes();
  Vec3d p;
  float r, v;
  Rgb c;
  for (std::size_t i = 0; i < f.mine.size(); ++i) {
    f.layout.unpack(f.mine.bytes.data() + i * record, p, r, v, c);
    const bool own =
        !instances.empty() && bricks.brickOf(instances.front().apply(p)) == ranks_.rank;
    (own ? f.own : f.ghost) += 1;
  }
}

DistributedPoints::Held DistributedPoints::held() const {
  Held h;
  for (const File& f : files_) {
    h.own += f.own;
    h.ghost += f.ghost;
    h.standIns += f.standIn;
  }
  return h;
}

}  // namespace pbvo::tools
