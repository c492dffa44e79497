// Large arrays backed by transparent huge pages. Filling a fresh array of 10^8 points faults in
// each 4 KiB page separately, and on this project's virtual machines those faults cost as much as
// the work itself (perf: half of a 10^7-point load); with 2 MiB pages there are 512 times fewer.
// Where THP is "madvise" (Debian's default) only advised ranges get them. Private.
#pragma once

#include <sys/mman.h>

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

/// v.resize(n), with the new storage advised before anything touches it.
template <class T>
void resizeHuge(std::vector<T>& v, std::size_t n) {
  if (n > v.capacity()) {
    v.reserve(n);
    adviseHugePages(v.data(), v.capacity() * sizeof(T));
  }
  v.resize(n);
}

}  // namespace pbvo::detail
