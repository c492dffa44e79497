// PBVO_TEST_SANITIZED is defined in builds with AddressSanitizer or ThreadSanitizer, where the
// largest workloads take too long and are left to the unsanitized suite.
#pragma once

#include <algorithm>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define PBVO_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define PBVO_TEST_SANITIZED 1
#endif
#endif

namespace pbvo::test {

#ifdef PBVO_TEST_SANITIZED
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

/// The number of queries (or pixels) a brute-force comparison runs: `n` in the unsanitized suite,
/// a tenth under sanitizers (5-20 times slower there). The same code paths and the same
/// assertions on fewer inputs: the sanitizers look for memory errors and undefined behaviour,
/// which a tenth of the queries already exercises; exactness at full size is the unsanitized
/// suite's.
constexpr std::size_t sanitizedCount(std::size_t n) {
  return kSanitized ? std::max<std::size_t>(n / 10, 1) : n;
}

}  // namespace pbvo::test
