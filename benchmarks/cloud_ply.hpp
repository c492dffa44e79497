/// @file cloud_ply.hpp
/// @brief Streaming output of generated clouds: chunks of points are sampled in parallel and
/// written in order to a binary PLY file, so memory does not grow with the number of points.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "pbvo/core/generators.hpp"
#include "pbvo/core/math.hpp"

namespace pbvo::cloud {

/// @brief One generated point; written as float x y z radius value, uchar red green blue.
struct CloudPoint {
  Vec3d position;
  double radius = 0;
  double value = 1;
  std::array<std::uint8_t, 3> colour{};
};

/// @brief Points per chunk. Fixed rather than derived from the thread count: each chunk draws
/// from its own random stream (chunkRandom), so the file depends on the seed alone.
inline constexpr std::size_t kChunkPoints = std::size_t{1} << 16;

/// @brief Fills `points` with chunk `chunk` of the cloud (its points start at
/// chunk * kChunkPoints; only the last chunk is shorter). Called concurrently for different
/// chunks.
using ChunkSampler = std::function<void(std::uint64_t chunk, std::span<CloudPoint> points)>;

/// @brief The random stream of chunk `chunk` of the cloud seeded with `seed`.
UniformRandom chunkRandom(std::uint64_t seed, std::uint64_t chunk);

/// @brief Writes the `n` points `sample` yields to `path` as binary little-endian PLY with one
/// "comment" header line per entry of `comments`, atomically (pbvo::writeFileAtomically).
void writeCloudPly(const std::string& path, std::uint64_t n,
                   const std::vector<std::string>& comments, const ChunkSampler& sample);

}  // namespace pbvo::cloud
