#include "tool_main.hpp"

#include <iostream>
#include <new>
#include <sstream>

#include "pbvo/core/error.hpp"

namespace pbvo::tools {

namespace {

const Clock::time_point toolStart = Clock::now();

int guarded(const char* tool, const std::function<int()>& body) {
  auto report = [&](const std::string& what) {
    std::istringstream lines(what);
    std::string line;
    while (std::getline(lines, line))
      std::cerr << tool << ": error: " << line << "\n";
  };
  try {
    return body();
  } catch (const Error& e) {
    report(e.what());
  } catch (const std::bad_alloc&) {
    report("out of memory");
  } catch (const std::exception& e) {
    report(e.what());
  }
  return 2;
}

}  // namespace

double secondsSinceStart() {
  return secondsSince(toolStart);
}

int toolMain(const char* tool, CLI::App& app, int argc, char** argv,
             const std::function<int()>& body) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << tool << ": error: " << e.what() << " (see --help)\n";
    return 2;
  }
  return guarded(tool, body);
}

void addThreadsOption(CLI::App& app, int& threads) {
  app.add_option("--threads", threads, "Worker threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
}

void addStatsOption(CLI::App& app, std::string& path) {
  app.add_option("--stats", path,
                 "Write the run's statistics (inputs, timings, counters, memory) as JSON; "
                 "layout: docs/stats.md");
}

ThreadLimit::ThreadLimit(int threads) {
  if (threads > 0) control_.emplace(tbb::global_control::max_allowed_parallelism, threads);
}

int activeThreads() {
  return static_cast<int>(
      tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
}

void printWarnings(const char* tool, const std::vector<std::string>& warnings, bool quiet) {
  if (quiet) return;
  for (const std::string& w : warnings)
    std::cerr << tool << ": warning: " << w << "\n";
}

}  // namespace pbvo::tools
