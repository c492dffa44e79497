// PBVO_TEST_SANITIZED is defined in builds with AddressSanitizer or ThreadSanitizer, where the
// largest workloads take too long and are left to the unsanitized suite.
#pragma once

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define PBVO_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define PBVO_TEST_SANITIZED 1
#endif
#endif
