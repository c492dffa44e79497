// Points delivered in chunks, from which PointSet builds its Morton-ordered store without a
// full copy of the cloud in input order: a loader streams a file through it (several times), the
// PointArrays constructor hands out slices of its arrays. Private to points/.
#pragma once

#include <tbb/parallel_for.h>

#include <cstddef>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include "pbvo/core/color.hpp"
#include "pbvo/core/math.hpp"

namespace pbvo::detail {

/// Points first .. first + count - 1 of a source, in input order.
struct PointChunk {
  std::size_t first = 0, count = 0;
  const Vec3d* positions = nullptr;
  const float* radii = nullptr;
  const float* values = nullptr;
  const Rgb* colors = nullptr;  ///< null when the source has no colours
  const float* weights = nullptr;  ///< null when the source has no particle weights
};

/// @brief A point cloud readable any number of times in chunks. Every call delivers the same
/// chunks with the same contents; PointSet validates them.
class PointSource {
 public:
  virtual ~PointSource() = default;
  virtual std::size_t size() const = 0;
  virtual bool hasColors() const = 0;
  /// Particle weights (PointSet::weight), which only array sources carry.
  virtual bool hasWeights() const { return false; }
  /// Calls `consume` once for each chunk of a partition of [0, size()), chunks concurrently.
  /// Of the errors thrown (by reading or by consume), the one of the earliest chunk is rethrown,
  /// so that a message names the same point a sequential scan would.
  virtual void forEachChunk(const std::function<void(const PointChunk&)>& consume) const = 0;
};

/// Throws an Error naming `source` and the chunk's first invalid point (by its input index):
/// a non-finite coordinate, radius or value, a radius <= 0, a colour component outside [0, 1], a
/// particle weight not finite and > 0.
void checkChunk(const PointChunk& c, const std::string& source);

/// Points per chunk of the library's sources: 2^16 points' buffers (a few MB) stay per thread.
inline constexpr std::size_t kChunkPoints = std::size_t{1} << 16;

/// Runs work(c) for c in [0, chunks) in parallel and rethrows the earliest chunk's error.
template <class Work>
void forEachChunkInOrder(std::size_t chunks, const Work& work) {
  std::vector<std::exception_ptr> errors(chunks);
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
    try {
      work(c);
    } catch (...) {
      errors[c] = std::current_exception();
    }
  });
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace pbvo::detail
