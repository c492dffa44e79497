// Large arrays backed by transparent huge pages. Filling a fresh array of 10^8 points faults in
// each 4 KiB page separately, and on this project's virtual machines those faults cost as much as
// the work itself (perf: half of a 10^7-point load); with 2 MiB pages there are 512 times fewer.
// Where THP is "madvise" (Debian's default) only advised ranges get them.
//
// Fresh memory is touched in parallel before it is filled: on this project's virtual machines a
// first touch costs 1.5-2.4 s per GiB even with huge pages (the hypervisor backs the page then;
// freed memory goes back to it within seconds), two threads halve that, and a serial
// std::vector::resize of the 3.2 GB of a 10^8-point load took 5 s of it. Private.
#pragma once

#include <sys/mman.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pbvo::detail {

/// Advises the kernel to back the whole 2 MiB pages inside [p, p + bytes) with huge pages; a
/// no-op for small ranges and where the kernel refuses.
inline void adviseHugePages(void* p, std::size_t bytes) {
  constexpr std::uintptr_t kHuge = std::uintptr_t{1} << 21;
  const auto lo = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  const auto hi = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHuge - 1);
  if (hi > lo) ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
}

/// Writes one byte of every 4 KiB page of [p, p + bytes) (uninitialised storage), in parallel.
inline void touchPages(void* p, std::size_t bytes) {
  constexpr std::size_t kPage = 4096, kPagesPerTask = 512;  // a task faults one 2 MiB page
  auto* bytesOf = static_cast<volatile unsigned char*>(p);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, bytes, kPage * kPagesPerTask),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t at = r.begin(); at < r.end(); at += kPage)
                        bytesOf[at] = 0;
                    });
}

/// v.resize(n), with the new storage advised and touched in parallel before it is filled.
template <class T>
void resizeHuge(std::vector<T>& v, std::size_t n) {
  if (n > v.capacity()) {
    v.reserve(n);
    adviseHugePages(v.data(), v.capacity() * sizeof(T));
    constexpr std::size_t kParallelBytes = std::size_t{1} << 24;
    const std::size_t fresh = (v.capacity() - v.size()) * sizeof(T);
    if (fresh >= kParallelBytes) touchPages(v.data() + v.size(), fresh);
  }
  v.resize(n);
}

}  // namespace pbvo::detail
