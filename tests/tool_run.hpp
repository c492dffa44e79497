// Running a command-line tool from a test: exit status and standard error, with `timeout`
// turning a hang into exit status 124, a failure like any other.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace pbvo::test {

struct ToolRun {
  int status;
  std::string err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream is(p, std::ios::binary);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

/// Runs `exe args` with standard output discarded and standard error kept (in dir/stderr.txt).
inline ToolRun runTool(const std::string& exe, const std::string& args,
                       const std::filesystem::path& dir) {
  const std::filesystem::path err = dir / "stderr.txt";
  const std::string cmd =
      "timeout 120 " + exe + " " + args + " > /dev/null 2> '" + err.string() + "'";
  const int raw = std::system(cmd.c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(err)};
}

}  // namespace pbvo::test
