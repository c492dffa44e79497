// Support shared by the command-line tools: error reporting, statistics as JSON, timing.
#pragma once

#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pbvo/influence.hpp"
#include "pbvo/scene.hpp"

namespace pbvo::tools {

using Clock = std::chrono::steady_clock;
inline double secondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

/// Runs `body`; a pbvo::Error (or any exception) becomes "TOOL: error: ..." lines on stderr (one
/// per error of an ErrorList) and exit status 2.
int guardedMain(const char* tool, const std::function<int()>& body);

/// Prints "TOOL: warning: ..." lines unless quiet.
void printWarnings(const char* tool, const std::vector<std::string>& warnings, bool quiet);

/// Peak resident memory of this process in bytes (getrusage).
std::size_t peakMemoryBytes();

nlohmann::json toJson(const IndexStats& s);
nlohmann::json toJson(const SceneStats& s);
nlohmann::json toJson(const SceneCounters& c);

}  // namespace pbvo::tools
