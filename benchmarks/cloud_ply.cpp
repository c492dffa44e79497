#include "cloud_ply.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <bit>
#include <ostream>
#include <sstream>

#include "pbvo/core/atomic_file.hpp"
#include "pbvo/core/error.hpp"

namespace pbvo::cloud {

namespace {

// SplitMix64's finaliser: nearby inputs (seed 1 and 2, chunk 7 and 8) give unrelated outputs,
// which mt19937_64's own seeding does not promise.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Bytes in the order of PLY's binary_little_endian whatever the host's order.
char* putFloat(char* at, double v) {
  const auto bits = std::bit_cast<std::uint32_t>(static_cast<float>(v));
  for (int k = 0; k < 4; ++k)
    *at++ = static_cast<char>(bits >> (8 * k));
  return at;
}

constexpr std::size_t kRecordBytes = 5 * 4 + 3;

std::string plyHeader(std::uint64_t n, const std::vector<std::string>& comments) {
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\n";
  for (const std::string& c : comments)
    h << "comment " << c << "\n";
  h << "element vertex " << n << "\n";
  for (const char* p : {"x", "y", "z", "radius", "value"})
    h << "property float " << p << "\n";
  for (const char* p : {"red", "green", "blue"})
    h << "property uchar " << p << "\n";
  h << "end_header\n";
  return h.str();
}

std::string packChunk(std::span<const CloudPoint> points) {
  std::string bytes(points.size() * kRecordBytes, '\0');
  char* at = bytes.data();
  for (const CloudPoint& p : points) {
    at = putFloat(at, p.position.x);
    at = putFloat(at, p.position.y);
    at = putFloat(at, p.position.z);
    at = putFloat(at, p.radius);
    at = putFloat(at, p.value);
    for (const std::uint8_t c : p.colour)
      *at++ = static_cast<char>(c);
  }
  return bytes;
}

}  // namespace

UniformRandom chunkRandom(std::uint64_t seed, std::uint64_t chunk) {
  return UniformRandom(mix(mix(seed) + chunk));
}

void writeCloudPly(const std::string& path, std::uint64_t n,
                   const std::vector<std::string>& comments, const ChunkSampler& sample) {
  const std::uint64_t chunks = (n + kChunkPoints - 1) / kChunkPoints;
  writeFileAtomically(
      path,
      [&](std::ostream& os) {
        os << plyHeader(n, comments);
        std::uint64_t next = 0;
        tbb::enumerable_thread_specific<std::vector<CloudPoint>> buffers;
        // The tokens bound the chunks in flight, hence the memory (about 4.5 MB per chunk):
        // enough to keep every worker sampling while one writes.
        const auto tokens = static_cast<std::size_t>(2 * tbb::this_task_arena::max_concurrency());
        tbb::parallel_pipeline(
            tokens,
            tbb::make_filter<void, std::uint64_t>(tbb::filter_mode::serial_in_order,
                                                  [&](tbb::flow_control& fc) -> std::uint64_t {
                                                    if (next == chunks) fc.stop();
                                                    return next++;
                                                  }) &
                tbb::make_filter<std::uint64_t, std::string>(
                    tbb::filter_mode::parallel,
                    [&](std::uint64_t chunk) {
                      const std::uint64_t first = chunk * kChunkPoints;
                      // One buffer per worker: a fresh 3 MB one per chunk cost page faults.
                      std::vector<CloudPoint>& points = buffers.local();
                      points.resize(static_cast<std::size_t>(
                          std::min<std::uint64_t>(kChunkPoints, n - first)));
                      sample(chunk, points);
                      return packChunk(points);
                    }) &
                tbb::make_filter<std::string, void>(
                    tbb::filter_mode::serial_in_order, [&](const std::string& bytes) {
                      os.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
                      // Stop at the first failure (disk full) rather than sample the rest.
                      if (!os) throw Error(FileLoc{path}, "write failed (disk full?)");
                    }));
      },
      true);
}

}  // namespace pbvo::cloud
