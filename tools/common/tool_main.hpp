// What every command-line tool does around its own work: parsing the command line, reporting
// errors, limiting the worker threads, printing warnings, timing its phases.
#pragma once

#include <tbb/global_control.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace pbvo::tools {

using Clock = std::chrono::steady_clock;
/// @brief Seconds elapsed since `t`.
inline double secondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

/// @brief Seconds since the tool started (the process's static initialisation).
double secondsSinceStart();

/// @brief Parses the command line and runs `body`. --help prints the help and returns 0; a bad
/// option becomes "TOOL: error: ... (see --help)" and 2; an exception thrown by `body` becomes
/// "TOOL: error: ..." lines (one per error of an ErrorList) and 2.
int toolMain(const char* tool, CLI::App& app, int argc, char** argv,
             const std::function<int()>& body);

/// @brief Adds --threads N (1 to 1024; default: all cores) to `app`.
void addThreadsOption(CLI::App& app, int& threads);

/// @brief Adds --stats FILE (the run's statistics as JSON, docs/stats.md) to `app`.
void addStatsOption(CLI::App& app, std::string& path);

/// @brief Limits TBB to `threads` worker threads while it lives; 0 leaves all cores.
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads);

 private:
  std::optional<tbb::global_control> control_;
};

/// @brief The number of worker threads TBB may use now (the limit in force, else all cores).
int activeThreads();

/// @brief Prints "TOOL: warning: ..." lines unless quiet.
void printWarnings(const char* tool, const std::vector<std::string>& warnings, bool quiet);

}  // namespace pbvo::tools
