// cvg-render over MPI: sort-last, data-parallel rendering of one scene by N ranks.
//
// 1. Plan. Every rank reads its slice of each point file (readPointSlice: a binary PLY only
//    there) and loads the scene with each point file standing as one point that carries the
//    whole cloud's frame (PointSetFrame, from every slice by MPI_Allreduce), so that the scene's
//    bounds, lattice step and terminal instances are those of the whole scene.
// 2. Bricks. The scene's bounds are split into N k-d bricks (KdBricks) balanced by a 64³ work
//    grid: each slice point at every instance's world position, and each volume's voxels spread
//    over its instances' boxes, summed over the ranks.
// 3. Exchange. Every slice point goes to each rank whose brick, grown by the ghost margin 2Δ, the
//    world box of its ball reaches under some instance (MPI_Alltoallv, in rounds). Points arrive
//    in rank order, which is the file's order, so each rank stores its points in the whole
//    cloud's Morton order and sums a sample's influences in the single process's order.
// 4. The scene again, each point file now the rank's points (volumes and procedural fields whole).
// 5. The rank renders its brick's lattice samples of every ray (RenderSettings::part).
// 6. Direct-send compositing: rank j receives rows [jH/N, (j+1)H/N) of every rank's rays
//    (MPI_Alltoallv), composites them front to back (compositeRays), resolves its pixels and
//    sends them to rank 0 (MPI_Gatherv), which writes the image and the stats.
//
// Errors. Each step ends in an agreement (MPI_Allreduce of the lowest failing rank, whose message
// it then broadcasts), and every other collective follows one, so a rank that fails makes every
// rank stop at the same step: rank 0 prints the message once, every rank exits with 2, and no
// file is written. MPI errors themselves abort the job (MPI's default handler).
#include "distributed.hpp"

#include <mpi.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <memory>
#include <new>
#include <sstream>
#include <string>
#include <vector>

#include "pbvo/core/error.hpp"
#include "pbvo/points/point_io.hpp"
#include "stats_json.hpp"
#include "tool_main.hpp"

namespace pbvo::tools {

bool launchedByMpirun() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMI_SIZE") != nullptr;
}

namespace {

// An error of some rank that every rank has been told of, at the same step.
class AgreedFailure : public Error {
 public:
  explicit AgreedFailure(const std::string& message) : Error(message) {}
};

std::string describe(const std::exception_ptr& e) {
  try {
    std::rethrow_exception(e);
  } catch (const std::bad_alloc&) {
    return "out of memory";
  } catch (const std::exception& x) {
    return x.what();
  } catch (...) {
    return "unknown error";
  }
}

// The ranks, their agreements and the bytes this rank sent.
class Ranks {
 public:
  Ranks() {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
  }
  int rank = 0, size = 1;
  std::uint64_t exchangeBytes = 0, compositeBytes = 0;

  // Every rank calls agree at the same points, with the error of its step or none. If any rank
  // failed, the lowest failing rank's message reaches every rank, which throws it; the message
  // names that rank unless every rank failed (an error of the scene, or one agreed before).
  void agree(const std::exception_ptr& error) const {
    const int mine = error ? rank : size, failed = error ? 1 : 0;
    int first = size, failures = 0;
    MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (first == size) return;
    MPI_Allreduce(&failed, &failures, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    std::string message;
    if (rank == first) {
      message = describe(error);
      if (failures < size)
        message += "\n(on rank " + std::to_string(first) + " of " + std::to_string(size) + ")";
    }
    int length = static_cast<int>(message.size());
    MPI_Bcast(&length, 1, MPI_INT, first, MPI_COMM_WORLD);
    message.resize(static_cast<std::size_t>(length));
    MPI_Bcast(message.data(), length, MPI_CHAR, first, MPI_COMM_WORLD);
    throw AgreedFailure(message);
  }

  // Runs one step of every rank, then agrees on it.
  template <class F>
  void step(F&& f) const {
    std::exception_ptr error;
    try {
      f();
    } catch (const AgreedFailure&) {
      throw;
    } catch (...) {
      error = std::current_exception();
    }
    agree(error);
  }

  // min over the ranks, element by element (max as min of the negated values).
  void allMin(std::vector<double>& v) const {
    MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_DOUBLE, MPI_MIN,
                  MPI_COMM_WORLD);
  }
};

int toInt(std::size_t n, const char* what) {
  if (n > static_cast<std::size_t>(INT_MAX))
    throw Error(std::string("distributed render: ") + what + " of " + std::to_string(n) +
                " exceeds MPI's int count");
  return static_cast<int>(n);
}

// The world box of the ball (p, r) under `m`: |A| r around A p + t.
Box3d worldBallBox(const Affine3& m, const Vec3d& p, double r) {
  const Vec3d c = m.apply(p);
  Vec3d h;
  for (int a = 0; a < 3; ++a)
    h[a] = r * (std::fabs(m.linear(a, 0)) + std::fabs(m.linear(a, 1)) + std::fabs(m.linear(a, 2)));
  return {c - h, c + h};
}

// The point files of the scene, read in slices and shared out by brick. A rank's slice is read
// in rounds of at most kRound points, each time it is needed (the file stays in the page cache),
// so that no rank holds more than a round of it: its points arrive straight in their places.
class DistributedPoints {
 public:
  explicit DistributedPoints(Ranks& ranks) : ranks_(ranks) {}

  // SceneOptions::pointLoader of the plan: reads this rank's slice and stands for the whole
  // cloud with one point in the whole's frame.
  std::shared_ptr<const PointSet> plan(const std::string& path, const PointLoadOptions& options) {
    File& f = files_.emplace_back();
    f.path = path;
    f.options = options;
    // Mins of: the positions' lo, -hi; the domain's lo, -hi; the radius; -(colours present);
    // (colours present); -(a coordinate is not a float).
    std::vector<double> v(16, INFINITY);
    v[15] = 0;
    PointArrays vertex0;
    ranks_.step([&] {
      const std::uint64_t total = countPoints(path, options);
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
    // The file's vertex 0, from the rank whose slice starts with it: the stand-in of a rank whose
    // brick no point reaches (it reaches no such brick either).
    const int mine = !vertex0.positions.empty() ? ranks_.rank : ranks_.size;
    int holder = ranks_.size;
    MPI_Allreduce(&mine, &holder, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    f.vertex0.layout = f.layout;
    f.vertex0.bytes.resize(f.layout.bytes());
    if (ranks_.rank == holder) pack(vertex0, 0, f.layout, f.vertex0.bytes.data());
    MPI_Bcast(f.vertex0.bytes.data(), toInt(f.vertex0.bytes.size(), "a record"), MPI_BYTE, holder,
              MPI_COMM_WORLD);
    return std::make_shared<const PointSet>(f.vertex0, path, f.frame);
  }

  // SceneOptions::pointLoader of the render: this rank's points of the file, in the whole's
  // frame (the files come in the plan's order: the same scene, the same loads).
  std::shared_ptr<const PointSet> final(const std::string& path, const PointLoadOptions&) {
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

  // Adds every slice point at each of its instances' world positions to `work`.
  void addWork(const std::vector<std::vector<Affine3>>& instances, WorkGrid& work) const {
    for (std::size_t k = 0; k < files_.size(); ++k)
      forEachRound(files_[k], [&](const PointSlice& s) {
        for (const Affine3& m : instances[k])
          for (const Vec3d& p : s.points.positions)
            work.add(m.apply(p));
      });
  }

  // Sends every slice point to the ranks whose grown brick its ball reaches under an instance:
  // a pass that counts (one MPI_Alltoall of every round's counts), then one MPI_Alltoallv per
  // round straight into each source's place in the rank's records, which are so in the file's
  // order (by source rank, then round, then slice order).
  void exchange(const std::vector<std::vector<Affine3>>& instances, const KdBricks& bricks,
                double margin) {
    const std::size_t n = static_cast<std::size_t>(ranks_.size);
    for (std::size_t k = 0; k < files_.size(); ++k) {
      File& f = files_[k];
      const std::size_t record = f.layout.bytes(), rounds = f.rounds;
      const Router route{instances[k], bricks, margin};
      // counts[d * rounds + r]: records of round r for rank d; received[s * rounds + r] likewise.
      std::vector<int> counts(n * rounds, 0), received(n * rounds, 0);
      std::size_t round = 0;
      forEachRound(f, [&](const PointSlice& s) {
        route.count(s.points,
                    [&](int d) { ++counts[static_cast<std::size_t>(d) * rounds + round]; });
        ++round;
      });
      MPI_Alltoall(counts.data(), toInt(rounds, "rounds"), MPI_INT, received.data(),
                   toInt(rounds, "rounds"), MPI_INT, MPI_COMM_WORLD);
      std::vector<std::size_t> place(n * rounds);  // first record of (source, round)
      std::size_t total = 0;
      for (std::size_t i = 0; i < n * rounds; ++i) {
        place[i] = total;
        total += static_cast<std::size_t>(received[i]);
      }
      f.mine.layout = f.layout;
      f.mine.bytes.resize(total * record);
      MPI_Datatype type;
      MPI_Type_contiguous(toInt(record, "a record"), MPI_BYTE, &type);
      MPI_Type_commit(&type);
      round = 0;
      std::vector<unsigned char> send;
      forEachRound(f, [&](const PointSlice& s) {
        std::vector<int> sendCounts(n), sendOffsets(n), recvCounts(n), recvOffsets(n);
        std::size_t at = 0;
        for (std::size_t d = 0; d < n; ++d) {
          sendCounts[d] = counts[d * rounds + round];
          sendOffsets[d] = toInt(at, "a send offset");
          at += static_cast<std::size_t>(sendCounts[d]);
          if (static_cast<int>(d) != ranks_.rank)
            ranks_.exchangeBytes += static_cast<std::uint64_t>(sendCounts[d]) * record;
          recvCounts[d] = received[d * rounds + round];
          recvOffsets[d] = toInt(place[d * rounds + round], "a receive offset");
        }
        send.resize(at * record);
        std::vector<std::size_t> next(sendOffsets.begin(), sendOffsets.end());
        route.pack(s.points, f.layout, [&](int d) {
          return send.data() + record * next[static_cast<std::size_t>(d)]++;
        });
        MPI_Alltoallv(send.data(), sendCounts.data(), sendOffsets.data(), type, f.mine.bytes.data(),
                      recvCounts.data(), recvOffsets.data(), type, MPI_COMM_WORLD);
        ++round;
      });
      MPI_Type_free(&type);
      // Own points: centre (under the first instance) in the rank's brick; the others are ghosts.
      Vec3d p;
      float r, v;
      Rgb c;
      for (std::size_t i = 0; i < f.mine.size(); ++i) {
        f.layout.unpack(f.mine.bytes.data() + i * record, p, r, v, c);
        const bool own =
            !instances[k].empty() && bricks.brickOf(instances[k].front().apply(p)) == ranks_.rank;
        (own ? f.own : f.ghost) += 1;
      }
    }
  }

  // What one rank holds of each file: points whose centre (under the first instance) lies in
  // its brick, and ghosts; 1 stand-in point when none.
  struct Held {
    std::uint64_t own = 0, ghost = 0, standIns = 0;
  };
  Held held() const {
    Held h;
    for (const File& f : files_) {
      h.own += f.own;
      h.ghost += f.ghost;
      h.standIns += f.standIn;
    }
    return h;
  }

 private:
  // Points per round at most: a few MB of buffers; the bunny (35947 points) takes two rounds on
  // each of two ranks, so the tests cover the order of several sources and rounds.
  static constexpr std::uint64_t kRound = std::uint64_t{1} << 14;

  struct File {
    std::string path;
    PointLoadOptions options;
    std::uint64_t rounds = 1;  ///< per rank, the same on every rank
    PointSetFrame frame;
    PointRecordLayout layout;
    PointRecords vertex0, mine;
    std::uint64_t own = 0, ghost = 0;
    bool standIn = false;
  };

  // Which ranks a point goes to: every brick its ball's world box, grown by the margin, reaches
  // under some instance, each once.
  struct Router {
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
                     [&](int d) { DistributedPoints::pack(a, i, layout, place(d)); });
    }
  };

  static void pack(const PointArrays& a, std::size_t i, const PointRecordLayout& layout,
                   unsigned char* out) {
    layout.pack(a.positions[i], a.radii[i], a.values[i], a.colors.empty() ? Rgb{} : a.colors[i],
                out);
  }

  // Reads the rank's slice of f round by round: piece rank·rounds + r of size·rounds, which
  // together are the rank's slice of size parts, in order.
  template <class Each>
  void forEachRound(const File& f, const Each& each) const {
    for (std::uint64_t r = 0; r < f.rounds; ++r)
      each(readPointSlice(f.path, f.options, static_cast<std::uint64_t>(ranks_.rank) * f.rounds + r,
                          static_cast<std::uint64_t>(ranks_.size) * f.rounds));
  }

  Ranks& ranks_;
  std::vector<File> files_;
  std::size_t next_ = 0;
};

// An instance's map from its object's data coordinates (point positions, voxel indices) to the
// world: dataBox onto localBox per axis, then toWorld.
Affine3 dataToWorld(const TerminalInstance& t) {
  Vec3d scale, offset;
  for (int a = 0; a < 3; ++a) {
    const double de = t.dataBox.hi[a] - t.dataBox.lo[a], le = t.localBox.hi[a] - t.localBox.lo[a];
    scale[a] = de > 0 && le > 0 ? le / de : 1.0;
    offset[a] = t.localBox.lo[a] - t.dataBox.lo[a] * scale[a];
  }
  return t.toWorld * Affine3::translation(offset) * Affine3::scaling(scale);
}

// The data-to-world maps of every instance of each file of `kind`, by file (in load order); for
// volumes from voxel index coordinates (through a file's frame: the clips are index boxes).
std::vector<std::vector<Affine3>> fileInstances(const Scene& plan, const std::string& kind,
                                                std::vector<std::string>* paths = nullptr) {
  std::map<std::string, std::size_t> fileOf;
  std::size_t k = 0;
  for (const SceneStats::File& f : plan.stats().files) {
    if (f.kind != kind) continue;
    for (const std::string& id : f.objects)
      fileOf[id] = k;
    if (paths) paths->push_back(f.path);
    ++k;
  }
  std::vector<std::vector<Affine3>> out(k);
  for (const TerminalInstance& t : plan.terminalInstances(false, false))
    if (const auto it = fileOf.find(t.object); it != fileOf.end())
      out[it->second].push_back(dataToWorld(t) * t.indexToData);
  return out;
}

// Each volume file's voxels a rank needs: the brick grown by the margin, in the voxel index
// coordinates of every instance, and one voxel more for the trilinear interpolant's neighbours.
std::map<std::string, Box3d> volumeClips(const Scene& plan, const Box3d& brick, double margin) {
  std::vector<std::string> paths;
  const std::vector<std::vector<Affine3>> instances = fileInstances(plan, "volume", &paths);
  std::map<std::string, Box3d> clips;
  Box3d grown = brick;
  grown.lo = grown.lo - Vec3d{margin, margin, margin};
  grown.hi = grown.hi + Vec3d{margin, margin, margin};
  for (std::size_t k = 0; k < paths.size(); ++k) {
    Box3d& c = clips[paths[k]];
    for (const Affine3& m : instances[k]) {
      const Box3d d = m.inverse().applyToBox(grown);
      c.expand(d.lo - Vec3d{1, 1, 1});
      c.expand(d.hi + Vec3d{1, 1, 1});
    }
  }
  return clips;
}

// Work is weighed by the bytes a rank holds: a stored point (about 37 bytes with its index) as
// much as kVoxelsPerPoint float voxels.
constexpr double kVoxelsPerPoint = 8;

// Volumes' voxels over their instances' world boxes.
void addVolumeWork(const Scene& plan, WorkGrid& work) {
  std::map<std::string, double> voxels;
  for (const SceneStats::File& f : plan.stats().files)
    if (f.kind == "volume")
      for (const std::string& id : f.objects)
        voxels[id] = static_cast<double>(f.elements);
  for (const TerminalInstance& t : plan.terminalInstances(false, false))
    if (const auto it = voxels.find(t.object); it != voxels.end())
      work.addBox(t.toWorld.applyToBox(t.localBox), it->second / kVoxelsPerPoint);
}

std::uint64_t volumeVoxels(const Scene& scene) {
  std::uint64_t n = 0;
  for (const SceneStats::File& f : scene.stats().files)
    if (f.kind == "volume") n += f.elements;
  return n;
}

// Direct send: the rows of rank j's band from every rank, composited front to back, resolved,
// then every band to rank 0. Returns the image on rank 0 (empty elsewhere).
Image compositeOnRanks(Ranks& ranks, const RayImage& mine, const std::vector<int>& order) {
  const int n = ranks.size, h = mine.height;
  const auto bandStart = [&](int j) { return static_cast<int>(static_cast<long long>(h) * j / n); };
  const std::size_t perRow = static_cast<std::size_t>(mine.width) * mine.spp;
  const int channels = mine.hasDepth ? 5 : 4;  // RGBA, and depth in iso
  // Rays of each band, interleaved as RGBA(+depth) per ray for one message per rank pair.
  std::vector<int> sendCounts(static_cast<std::size_t>(n)),
      sendOffsets(static_cast<std::size_t>(n)), recvCounts(static_cast<std::size_t>(n)),
      recvOffsets(static_cast<std::size_t>(n));
  std::vector<float> send(mine.rays() * static_cast<std::size_t>(channels));
  for (std::size_t i = 0; i < mine.rays(); ++i) {
    std::memcpy(&send[i * channels], &mine.rgba[4 * i], 4 * sizeof(float));
    if (mine.hasDepth) send[i * channels + 4] = mine.depth[i];
  }
  const int myStart = bandStart(ranks.rank), myRows = bandStart(ranks.rank + 1) - myStart;
  for (int j = 0; j < n; ++j) {
    const std::size_t rows = static_cast<std::size_t>(bandStart(j + 1) - bandStart(j));
    sendCounts[static_cast<std::size_t>(j)] = toInt(rows * perRow * channels, "a band");
    sendOffsets[static_cast<std::size_t>(j)] =
        toInt(static_cast<std::size_t>(bandStart(j)) * perRow * channels, "a band offset");
    recvCounts[static_cast<std::size_t>(j)] =
        toInt(static_cast<std::size_t>(myRows) * perRow * channels, "a band");
    recvOffsets[static_cast<std::size_t>(j)] =
        toInt(static_cast<std::size_t>(j) * myRows * perRow * channels, "a band offset");
    if (j != ranks.rank)
      ranks.compositeBytes +=
          static_cast<std::uint64_t>(sendCounts[static_cast<std::size_t>(j)]) * sizeof(float);
  }
  std::vector<float> recv(static_cast<std::size_t>(n) * myRows * perRow * channels);
  MPI_Alltoallv(send.data(), sendCounts.data(), sendOffsets.data(), MPI_FLOAT, recv.data(),
                recvCounts.data(), recvOffsets.data(), MPI_FLOAT, MPI_COMM_WORLD);
  std::vector<float>().swap(send);
  std::vector<RayImage> bands;
  for (const int b : order) {
    RayImage r;
    r.width = mine.width;
    r.height = myRows;
    r.spp = mine.spp;
    r.y0 = myStart;
    r.hasDepth = mine.hasDepth;
    r.rgba.resize(4 * r.rays());
    if (r.hasDepth) r.depth.resize(r.rays());
    const float* from = recv.data() + static_cast<std::size_t>(b) * myRows * perRow * channels;
    for (std::size_t i = 0; i < r.rays(); ++i) {
      std::memcpy(&r.rgba[4 * i], from + i * channels, 4 * sizeof(float));
      if (r.hasDepth) r.depth[i] = from[i * channels + 4];
    }
    bands.push_back(std::move(r));
  }
  const Image band = resolvePixels(compositeRays(bands));
  // The resolved bands to rank 0.
  std::vector<float> pixels(static_cast<std::size_t>(mine.width) * myRows * channels);
  for (std::size_t i = 0; i < pixels.size() / channels; ++i) {
    std::memcpy(&pixels[i * channels], &band.rgba[4 * i], 4 * sizeof(float));
    if (mine.hasDepth) pixels[i * channels + 4] = band.depth[i];
  }
  std::vector<int> counts(static_cast<std::size_t>(n)), offsets(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    counts[static_cast<std::size_t>(j)] =
        toInt(static_cast<std::size_t>(bandStart(j + 1) - bandStart(j)) * mine.width * channels,
              "a band");
    offsets[static_cast<std::size_t>(j)] =
        toInt(static_cast<std::size_t>(bandStart(j)) * mine.width * channels, "a band offset");
  }
  if (ranks.rank != 0) ranks.compositeBytes += pixels.size() * sizeof(float);
  std::vector<float> all(ranks.rank == 0 ? static_cast<std::size_t>(mine.width) * h * channels : 0);
  MPI_Gatherv(pixels.data(), toInt(pixels.size(), "a band"), MPI_FLOAT, all.data(), counts.data(),
              offsets.data(), MPI_FLOAT, 0, MPI_COMM_WORLD);
  if (ranks.rank != 0) return {};
  Image image(mine.width, h, mine.hasDepth);
  for (std::size_t i = 0; i < all.size() / channels; ++i) {
    std::memcpy(&image.rgba[4 * i], &all[i * channels], 4 * sizeof(float));
    if (mine.hasDepth) image.depth[i] = all[i * channels + 4];
  }
  return image;
}

// What each rank reports for the stats, gathered on rank 0.
enum RankField {
  kPointsOwn,
  kPointsGhost,
  kStandIns,
  kVoxels,
  kPeakRss,
  kPlanSeconds,
  kExchangeSeconds,
  kLoadSeconds,
  kRenderSeconds,
  kCompositeSeconds,
  kExchangeBytes,
  kCompositeBytes,
  kSamples,
  kRankFields
};
constexpr const char* kRankFieldNames[kRankFields] = {
    "points_own",        "points_ghost",      "stand_in_points",     "voxels",
    "peak_memory_bytes", "plan_seconds",      "exchange_seconds",    "load_seconds",
    "render_seconds",    "composite_seconds", "exchange_bytes_sent", "composite_bytes_sent",
    "samples_evaluated"};

int runDistributed(const RenderOptions& o, Ranks& ranks) {
  const ThreadLimit threads(o.threads);
  const auto start = Clock::now();
  DistributedPoints points(ranks);
  std::vector<double> me(kRankFields, 0.0);

  // 1. The plan.
  SceneOptions load = sceneOptions(o);
  load.pointLoader = [&](const std::string& f, const PointLoadOptions& p) {
    return points.plan(f, p);
  };
  std::unique_ptr<Scene> plan;
  ranks.step([&] { plan = Scene::load(o.scene, load); });
  RenderSettings s = renderSettings(o, *plan, ranks.rank == 0);
  double step = 0;
  ranks.step([&] {
    step = renderStep(*plan, s.render);
    if (!(std::isfinite(step) && step > 0) || plan->bounds().empty())
      throw Error("distributed render: the scene has no finite bounds and step to split");
  });
  me[kPlanSeconds] = secondsSince(start);

  // 2. Bricks, 3. exchange.
  const auto exchangeStart = Clock::now();
  const std::vector<std::vector<Affine3>> instances = fileInstances(*plan, "points");
  WorkGrid work(plan->bounds(), 64);
  ranks.step([&] { points.addWork(instances, work); });
  if (ranks.rank == 0) addVolumeWork(*plan, work);  // the same on every rank: counted once
  MPI_Allreduce(MPI_IN_PLACE, work.cells().data(), toInt(work.cells().size(), "the work grid"),
                MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  const auto bricks = std::make_shared<const KdBricks>(plan->bounds(), ranks.size, work);
  // Samples of a brick's rays, their refinement neighbours, bisections and central differences
  // lie within 1.5 Δ of the brick (render.hpp); 2 Δ leaves room for rounding.
  const double margin = 2 * step;
  const Box3d sceneBounds = plan->bounds();
  const std::map<std::string, Box3d> clips = volumeClips(*plan, bricks->box(ranks.rank), margin);
  plan.reset();
  ranks.step([&] { points.exchange(instances, *bricks, margin); });
  me[kExchangeSeconds] = secondsSince(exchangeStart);

  // 4. The rank's scene.
  const auto loadStart = Clock::now();
  load.pointLoader = [&](const std::string& f, const PointLoadOptions& p) {
    return points.final(f, p);
  };
  load.volumeClip = [&](const std::string& f) -> std::optional<Box3d> {
    const auto it = clips.find(f);
    return it == clips.end() ? std::nullopt : std::optional<Box3d>(it->second);
  };
  std::unique_ptr<Scene> scene;
  ranks.step([&] {
    scene = Scene::load(o.scene, load);
    if (!(scene->bounds() == sceneBounds))
      throw Error("distributed render: the rank's scene bounds differ from the plan's");
  });
  me[kLoadSeconds] = secondsSince(loadStart);
  if (ranks.rank == 0) printWarnings("cvg-render", scene->stats().warnings, o.quiet);

  // 5. The brick's rays.
  s = renderSettings(o, *scene, ranks.rank == 0);
  s.part = BrickPart{bricks, ranks.rank};
  RenderStats rs;
  RayImage rays;
  ranks.step([&] { rays = renderRays(*scene, s, &rs); });
  me[kRenderSeconds] = rs.seconds;

  // 6. Compositing.
  const auto compositeStart = Clock::now();
  const std::vector<int> order = s.camera.type == CameraSpec::Type::Perspective
                                     ? bricks->frontToBack(s.camera.eye)
                                     : bricks->frontToBackAlong(s.camera.at - s.camera.eye);
  Image image;
  ranks.step([&] { image = compositeOnRanks(ranks, rays, order); });
  me[kCompositeSeconds] = secondsSince(compositeStart);
  RayImage().rgba.swap(rays.rgba);

  const DistributedPoints::Held held = points.held();
  me[kPointsOwn] = static_cast<double>(held.own);
  me[kPointsGhost] = static_cast<double>(held.ghost);
  me[kStandIns] = static_cast<double>(held.standIns);
  me[kVoxels] = static_cast<double>(volumeVoxels(*scene));
  me[kExchangeBytes] = static_cast<double>(ranks.exchangeBytes);
  me[kCompositeBytes] = static_cast<double>(ranks.compositeBytes);
  me[kSamples] = static_cast<double>(rs.samples);
  me[kPeakRss] = static_cast<double>(peakMemoryBytes());
  std::vector<double> all(ranks.rank == 0 ? me.size() * static_cast<std::size_t>(ranks.size) : 0);
  MPI_Gather(me.data(), kRankFields, MPI_DOUBLE, all.data(), kRankFields, MPI_DOUBLE, 0,
             MPI_COMM_WORLD);

  // Rank 0 writes; every rank learns whether it could. The scene goes first: the image codec's
  // libraries (about 0.4 s and 50 MB) would otherwise add to the rank's peak.
  ranks.step([&] {
    if (ranks.rank != 0) return;
    nlohmann::json sections;
    if (!o.stats.empty()) sections = renderStatsSections(o, *scene, s, rs, 0.0);
    scene.reset();
    const auto writeStart = Clock::now();
    writeImage(o.out, image, s.render.background);
    const double writeSeconds = secondsSince(writeStart);
    printSummary(o, s, rs);
    if (o.stats.empty()) return;
    sections["timings"]["write_seconds"] = writeSeconds;
    nlohmann::json perRank = nlohmann::json::array();
    double maxRender = 0, sumRender = 0;
    for (int r = 0; r < ranks.size; ++r) {
      nlohmann::json j;
      j["rank"] = r;
      const Box3d& b = bricks->box(r);
      j["brick"] = {{b.lo.x, b.lo.y, b.lo.z}, {b.hi.x, b.hi.y, b.hi.z}};
      for (int k = 0; k < kRankFields; ++k)
        j[kRankFieldNames[k]] = all[static_cast<std::size_t>(r) * kRankFields + k];
      const double render = all[static_cast<std::size_t>(r) * kRankFields + kRenderSeconds];
      maxRender = std::max(maxRender, render);
      sumRender += render;
      perRank.push_back(j);
    }
    sections["distributed"] = {
        {"ranks", ranks.size},
        {"compositing", "direct-send"},
        {"ghost_margin", margin},
        {"render_imbalance", sumRender > 0 ? maxRender / (sumRender / ranks.size) : 1.0},
        {"per_rank", perRank}};
    writeStats(o.stats, "cvg-render", sections);
  });
  return 0;
}

}  // namespace

int distributedMain(CLI::App& app, int argc, char** argv, RenderOptions& o) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  Ranks ranks;
  int status = 0;
  {
    // Every rank parses the command line; only rank 0 reports.
    std::ostringstream quiet;
    std::streambuf* cerr = ranks.rank == 0 ? nullptr : std::cerr.rdbuf(quiet.rdbuf());
    try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
      status = ranks.rank == 0 ? app.exit(e) : 0;
      status = status == 0 ? -1 : status;
    } catch (const CLI::ParseError& e) {
      std::cerr << "cvg-render: error: " << e.what() << " (see --help)\n";
      status = 2;
    }
    if (cerr) std::cerr.rdbuf(cerr);
  }
  if (status == 0) {
    try {
      status = runDistributed(o, ranks);
    } catch (const AgreedFailure& e) {
      if (ranks.rank == 0) {
        std::istringstream lines(e.what());
        std::string line;
        while (std::getline(lines, line))
          std::cerr << "cvg-render: error: " << line << "\n";
      }
      status = 2;
    }
  }
  MPI_Finalize();
  return status < 0 ? 0 : status;
}

}  // namespace pbvo::tools
