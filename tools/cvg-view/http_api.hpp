// cvg-view's HTTP server (cpp-httplib): the page's own files and the API of docs/viewer.md,
// nothing else. No part of a request names a file: the page is compiled into the tool
// (web_assets.hpp) and the scene's data files are named by the scene on the server side.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

#include "viewer.hpp"

namespace pbvo::tools {

/// @brief Where and how the server listens.
struct ServeOptions {
  std::string bind = "127.0.0.1";
  int port = 8080;  ///< 0: any free port
  std::size_t maxBody = std::size_t{1} << 20;  ///< bytes of a request body (PUT /api/scene)
  int connections = 32;  ///< worker threads of the server, one per open connection
};

/// @brief Serves `viewer` until stop() is called; `listening(url)` is called once the socket
/// is bound. @returns false when the address cannot be bound.
class HttpServer {
 public:
  HttpServer(Viewer& viewer, ServeOptions options);
  ~HttpServer();
  bool run(const std::function<void(const std::string& url)>& listening);
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbvo::tools
