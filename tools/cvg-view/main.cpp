// cvg-view: serves a page that explores a CVG scene in the browser (docs/viewer.md): progressive
// frames for an orbit camera, the scene's graph and transfer functions edited live, and the
// HTTP API the page uses.
#include <signal.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <thread>

#include "http_api.hpp"
#include "tool_main.hpp"
#include "viewer.hpp"

namespace {

struct Options {
  pbvo::tools::ViewerOptions viewer;
  pbvo::tools::ServeOptions serve;
  int threads = 0;
  bool quiet = false;
};

bool loopback(const std::string& host) {
  return host == "127.0.0.1" || host == "::1" || host == "localhost";
}

// Ctrl-C and SIGTERM stop the server from a thread of their own (sigwait), not from a signal
// handler, where stopping it would not be safe. main() blocks them before any thread starts, so
// that every thread (TBB's workers too) inherits the mask and only the waiter takes them.
sigset_t stopSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

class StopOnSignal {
 public:
  explicit StopOnSignal(pbvo::tools::HttpServer& server) : set_(stopSignals()) {
    waiter_ = std::thread([this, &server] {
      int signal = 0;
      sigwait(&set_, &signal);
      if (!done_) server.stop();
    });
  }
  ~StopOnSignal() {
    done_ = true;
    pthread_kill(waiter_.native_handle(), SIGTERM);
    waiter_.join();
  }

 private:
  sigset_t set_;
  std::atomic<bool> done_{false};
  std::thread waiter_;
};

int run(Options& o) {
  const pbvo::tools::ThreadLimit threads(o.threads);
  pbvo::tools::Viewer viewer(o.viewer);
  pbvo::tools::HttpServer server(viewer, o.serve);
  StopOnSignal stop(server);
  const bool served = server.run([&](const std::string& url) {
    if (!loopback(o.serve.bind))
      std::cerr << "cvg-view: warning: listening on " << o.serve.bind
                << ", not only this machine: anyone who reaches it can view and change the "
                   "scene, and read the data under "
                << viewer.allowedFolders().front() << "\n";
    std::cout << "cvg-view: " << o.viewer.scenePath << " at " << url << " (Ctrl-C stops)"
              << std::endl;
  });
  if (!served)
    throw pbvo::Error("cvg-view: cannot listen on " + o.serve.bind + ":" +
                      std::to_string(o.serve.port) + " (in use, or not an address of this "
                      "machine): choose another with --port or --bind");
  if (!o.quiet) std::cerr << "cvg-view: stopped\n";
  return 0;
}

void addOptions(CLI::App& app, Options& o) {
  app.add_option("scene", o.viewer.scenePath, "Scene file (.yaml or .json)")->required();
  app.add_option("--port", o.serve.port, "TCP port (0: any free port, printed)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  app.add_option("--bind", o.serve.bind,
                 "Address to listen on; other than 127.0.0.1 or ::1 lets other machines in")
      ->capture_default_str();
  pbvo::tools::addThreadsOption(app, o.threads);
  app.add_option("--max-pixels", o.viewer.maxPixels, "Largest frame, width x height")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1} << 30))
      ->capture_default_str();
  app.add_option("--max-renders", o.viewer.maxRenders, "Frames rendered at once (more wait)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--max-body", o.serve.maxBody, "Largest request body in bytes (a PUT scene)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 30))
      ->capture_default_str();
  app.add_option("--max-nesting", o.viewer.load.maxNesting,
                 "Refuse scene graphs nested deeper than this many operator levels")
      ->check(CLI::Range(std::size_t{1}, pbvo::kMaxNestingLimit))
      ->capture_default_str();
  app.add_flag("--quiet", o.quiet, "No message when stopping");
}

}  // namespace

int main(int argc, char** argv) {
  const sigset_t stop = stopSignals();
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);
  Options o;
  CLI::App app{
      "cvg-view: explore a CVG scene in the browser: an orbit camera with progressive frames, "
      "the scene graph, transfer functions and render settings edited live, and an HTTP API "
      "(docs/viewer.md)."};
  app.footer(
      "Example:\n"
      "  cvg-view scenes/plate2c.yaml        then open the printed URL\n"
      "  curl -o f.png 'http://127.0.0.1:8080/api/frame?width=512&height=512'\n"
      "Exit status: 0 when stopped (Ctrl-C), 2 on bad options or a bad scene.");
  addOptions(app, o);
  return pbvo::tools::toolMain("cvg-view", app, argc, argv, [&] { return run(o); });
}
