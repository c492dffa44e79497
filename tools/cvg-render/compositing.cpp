#include "compositing.hpp"

#include <cstring>

namespace pbvo::tools {

namespace {

// The image's rows split into one band per rank: rank j's rows [start(j), start(j + 1)).
struct Bands {
  int ranks, height;
  int start(int j) const { return static_cast<int>(static_cast<long long>(height) * j / ranks); }
  std::size_t rows(int j) const { return static_cast<std::size_t>(start(j + 1) - start(j)); }
};

// RGBA and, with 5 channels, depth (iso), interleaved per ray or pixel for one message per rank
// pair.
std::vector<float> interleave(const std::vector<float>& rgba, const std::vector<float>& depth,
                              std::size_t count, int channels) {
  std::vector<float> out(count * channels);
  for (std::size_t i = 0; i < count; ++i) {
    std::memcpy(&out[i * channels], &rgba[4 * i], 4 * sizeof(float));
    if (channels == 5) out[i * channels + 4] = depth[i];
  }
  return out;
}

// The inverse of interleave: `count` rays or pixels from `from` into rgba and depth.
void deinterleave(const float* from, std::size_t count, int channels, std::vector<float>& rgba,
                  std::vector<float>& depth) {
  for (std::size_t i = 0; i < count; ++i) {
    std::memcpy(&rgba[4 * i], from + i * channels, 4 * sizeof(float));
    if (channels == 5) depth[i] = from[i * channels + 4];
  }
}

// Every rank's rays of this rank's band, by source rank.
std::vector<float> exchangeRays(Ranks& ranks, const RayImage& mine, const Bands& bands,
                                int channels) {
  const std::size_t perRow = static_cast<std::size_t>(mine.width) * mine.spp;
  const std::size_t myRows = bands.rows(ranks.rank);
  const std::vector<float> send = interleave(mine.rgba, mine.depth, mine.rays(), channels);
  AllToAll counts(ranks.size);
  for (int j = 0; j < ranks.size; ++j) {
    const std::size_t k = static_cast<std::size_t>(j);
    counts.sendCounts[k] = toInt(bands.rows(j) * perRow * channels, "a band");
    counts.sendOffsets[k] =
        toInt(static_cast<std::size_t>(bands.start(j)) * perRow * channels, "a band offset");
    counts.recvCounts[k] = toInt(myRows * perRow * channels, "a band");
    counts.recvOffsets[k] = toInt(k * myRows * perRow * channels, "a band offset");
    if (j != ranks.rank)
      ranks.compositeBytes += static_cast<std::uint64_t>(counts.sendCounts[k]) * sizeof(float);
  }
  std::vector<float> recv(static_cast<std::size_t>(ranks.size) * myRows * perRow * channels);
  counts.run(send.data(), recv.data(), MPI_FLOAT);
  return recv;
}

// The received rays of the band as one RayImage per brick, in `order`.
std::vector<RayImage> bandsInOrder(const std::vector<float>& received,
                                   const std::vector<int>& order, const RayImage& mine, int y0,
                                   std::size_t rows, int channels) {
  const std::size_t perRow = static_cast<std::size_t>(mine.width) * mine.spp;
  std::vector<RayImage> bands;
  for (const int b : order) {
    RayImage r;
    r.width = mine.width;
    r.height = static_cast<int>(rows);
    r.spp = mine.spp;
    r.y0 = y0;
    r.hasDepth = mine.hasDepth;
    r.rgba.resize(4 * r.rays());
    if (r.hasDepth) r.depth.resize(r.rays());
    deinterleave(received.data() + static_cast<std::size_t>(b) * rows * perRow * channels, r.rays(),
                 channels, r.rgba, r.depth);
    bands.push_back(std::move(r));
  }
  return bands;
}

// The resolved bands to rank 0, which returns the image (the others an empty one).
Image gatherBands(Ranks& ranks, const Image& band, const Bands& bands, int channels) {
  const std::size_t width = static_cast<std::size_t>(band.width);
  const std::vector<float> pixels =
      interleave(band.rgba, band.depth, width * bands.rows(ranks.rank), channels);
  std::vector<int> counts(static_cast<std::size_t>(ranks.size)),
      offsets(static_cast<std::size_t>(ranks.size));
  for (int j = 0; j < ranks.size; ++j) {
    counts[static_cast<std::size_t>(j)] = toInt(bands.rows(j) * width * channels, "a band");
    offsets[static_cast<std::size_t>(j)] =
        toInt(static_cast<std::size_t>(bands.start(j)) * width * channels, "a band offset");
  }
  if (ranks.rank != 0) ranks.compositeBytes += pixels.size() * sizeof(float);
  std::vector<float> all(ranks.rank == 0 ? width * bands.height * channels : 0);
  MPI_Gatherv(pixels.data(), toInt(pixels.size(), "a band"), MPI_FLOAT, all.data(), counts.data(),
              offsets.data(), MPI_FLOAT, 0, MPI_COMM_WORLD);
  if (ranks.rank != 0) return {};
  Image image(band.width, bands.height, channels == 5);
  deinterleave(all.data(), all.size() / channels, channels, image.rgba, image.depth);
  return image;
}

}  // namespace

Image compositeOnRanks(Ranks& ranks, const RayImage& mine, const std::vector<int>& order) {
  const Bands bands{ranks.size, mine.height};
  const int channels = mine.hasDepth ? 5 : 4;  // RGBA, and depth in iso
  const std::vector<float> received = exchangeRays(ranks, mine, bands, channels);
  const Image band = resolvePixels(compositeRays(bandsInOrder(
      received, order, mine, bands.start(ranks.rank), bands.rows(ranks.rank), channels)));
  return gatherBands(ranks, band, bands, channels);
}

}  // namespace pbvo::tools
