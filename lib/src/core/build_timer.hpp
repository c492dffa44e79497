// The build time every structure reports in IndexStats::buildSeconds. Private.
#pragma once

#include <chrono>

namespace pbvo::detail {

/// Seconds since construction.
class BuildTimer {
 public:
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace pbvo::detail
