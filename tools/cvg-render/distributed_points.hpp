// The point files of a distributed render: each rank's slice of them, the frame of the whole
// cloud that the plan scene stands on (step 1 in distributed.cpp), the exchange of the slices'
// points by brick (3) and each rank's points for its scene (4).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pbvo/core/transform.hpp"
#include "pbvo/points/point_io.hpp"
#include "pbvo/points/point_set.hpp"
#include "pbvo/render/bricks.hpp"
#include "ranks.hpp"

namespace pbvo::tools {

/// @brief The scene's point files, read in slices and shared out by brick. A rank's slice is
/// read in rounds of at most kRound points, each time it is needed (the file stays in the page
/// cache), so that no rank holds more than a round of it: its points arrive straight in their
/// places.
class DistributedPoints {
 public:
  explicit DistributedPoints(Ranks& ranks) : ranks_(ranks) {}

  /// SceneOptions::pointLoader of the plan: reads this rank's slice and stands for the whole
  /// cloud with one point in the whole's frame.
  std::shared_ptr<const PointSet> plan(const std::string& path, const PointLoadOptions& options);

  /// SceneOptions::pointLoader of the render: this rank's points of the file, in the whole's
  /// frame (the files come in the plan's order: the same scene, the same loads).
  std::shared_ptr<const PointSet> final(const std::string& path, const PointLoadOptions&);

  /// Adds every slice point at each of its instances' world positions to `work`.
  void addWork(const std::vector<std::vector<Affine3>>& instances, WorkGrid& work) const;

  /// Sends every slice point to the ranks whose grown brick its ball reaches under an instance:
  /// a pass that counts (one MPI_Alltoall of every round's counts), then one MPI_Alltoallv per
  /// round straight into each source's place in the rank's records, which are so in the file's
  /// order (by source rank, then round, then slice order).
  void exchange(const std::vector<std::vector<Affine3>>& instances, const KdBricks& bricks,
                double margin);

  /// What one rank holds of each file: points whose centre (under the first instance) lies in
  /// its brick, and ghosts; 1 stand-in point when none.
  struct Held {
    std::uint64_t own = 0, ghost = 0, standIns = 0;
  };
  Held held() const;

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
  struct Router;  // which ranks a point goes to
  struct Routes;  // how many records go where in each round

  std::vector<double> sliceBounds(File& f, PointArrays& vertex0) const;
  void shareVertex0(File& f, const PointArrays& vertex0) const;
  Routes countRoutes(const File& f, const Router& route) const;
  void receiveRounds(File& f, const Router& route, const Routes& routes);
  void countOwn(File& f, const std::vector<Affine3>& instances, const KdBricks& bricks) const;
  // Reads the rank's slice of f round by round: piece rank·rounds + r of size·rounds, which
  // together are the rank's slice of size parts, in order.
  template <class Each>
  void forEachRound(const File& f, const Each& each) const;

  Ranks& ranks_;
  std::vector<File> files_;
  std::size_t next_ = 0;
};

}  // namespace pbvo::tools
