#include "core/png.hpp"

#include <libdeflate.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "pbvo/core/error.hpp"

namespace pbvo::detail {

namespace {

constexpr std::size_t kKeptBytes = std::size_t{8} << 20;  // a 1448² frame's rows

void putBigEndian(std::string& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8)
    out.push_back(static_cast<char>((v >> shift) & 0xffu));
}

// A chunk: length, type, data, and the CRC-32 of type and data (the same CRC as gzip's).
void putChunk(std::string& out, const char (&type)[5], const void* data, std::size_t size) {
  putBigEndian(out, static_cast<std::uint32_t>(size));
  const std::size_t typeAt = out.size();
  out.append(type, 4);
  if (size > 0) out.append(static_cast<const char*>(data), size);
  putBigEndian(out, static_cast<std::uint32_t>(
                        libdeflate_crc32(0, out.data() + typeAt, size + 4)));
}

// The rows, the compressed stream and the compressor of one encoding. They are kept for the
// next (up to kKeptBytes each): fresh megabytes cost a page fault per 4 KiB on first touch, and
// in this project's VMs a 512² frame took 14.6 ms to encode with fresh buffers, 4.9 ms with kept
// ones. A pool rather than per thread: cvg-view encodes on whichever of its threads serves.
struct PngScratch {
  std::vector<unsigned char> rows, z;
  std::unique_ptr<libdeflate_compressor, decltype(&libdeflate_free_compressor)> compressor{
      libdeflate_alloc_compressor(1), &libdeflate_free_compressor};
};

class ScratchPool {
 public:
  std::unique_ptr<PngScratch> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (free_.empty()) return std::make_unique<PngScratch>();
    auto s = std::move(free_.back());
    free_.pop_back();
    return s;
  }
  void give(std::unique_ptr<PngScratch> s) {
    if (s->rows.capacity() > kKeptBytes || s->z.capacity() > kKeptBytes) return;
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(std::move(s));
  }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<PngScratch>> free_;
};

}  // namespace

std::string encodePngRgba8(int width, int height,
                           const std::function<void(unsigned char* rows, std::size_t stride)>& fill) {
  static ScratchPool pool;
  std::unique_ptr<PngScratch> s = pool.take();
  if (!s->compressor) throw Error("PNG: libdeflate could not allocate a compressor");
  const auto w = static_cast<std::size_t>(width), h = static_cast<std::size_t>(height);
  const std::size_t stride = 4 * w + 1;  // each row after its filter-type byte 0
  s->rows.resize(stride * h);
  for (std::size_t y = 0; y < h; ++y)
    s->rows[y * stride] = 0;
  fill(s->rows.data() + 1, stride);
  s->z.resize(libdeflate_zlib_compress_bound(s->compressor.get(), s->rows.size()));
  const std::size_t zSize = libdeflate_zlib_compress(s->compressor.get(), s->rows.data(),
                                                     s->rows.size(), s->z.data(), s->z.size());
  if (zSize == 0) throw Error("PNG: libdeflate could not compress the image");
  std::string out("\x89PNG\r\n\x1a\n", 8);
  out.reserve(out.size() + 25 + 12 + zSize + 12);
  std::string header;
  putBigEndian(header, static_cast<std::uint32_t>(width));
  putBigEndian(header, static_cast<std::uint32_t>(height));
  header += std::string("\x08\x06\x00\x00\x00", 5);  // 8 bits, RGBA, deflate, no filter set, no interlace
  putChunk(out, "IHDR", header.data(), header.size());
  putChunk(out, "IDAT", s->z.data(), zSize);
  putChunk(out, "IEND", nullptr, 0);
  pool.give(std::move(s));
  return out;
}

}  // namespace pbvo::detail
