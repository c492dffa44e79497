// cvg-view's HTTP API (docs/viewer.md) against a running server: frames byte for byte what
// cvg-render writes for the same scene, camera and size; scene replacement validated like a
// file (400 with line:col, the old scene kept); hostile requests refused with 4xx and the server
// alive after them; a client's newer frame cancelling its older one, in whichever order they
// arrive.
#include <gtest/gtest.h>
#include <httplib.h>
#include <signal.h>
#include <spawn.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "test_data.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream is(p, std::ios::binary);
  std::ostringstream os;
  os << is.rdbuf();
  return os.str();
}

// A cvg-view process on a free port, stopped with SIGINT (as Ctrl-C) at the end.
class ViewServer {
 public:
  explicit ViewServer(const std::string& scene, std::vector<std::string> extra = {}) {
    out_ = pbvo::test::scratchDir("cvg-view") / "stdout.txt";
    std::vector<std::string> args = {PBVO_VIEW_EXE, scene, "--port", "0"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t files;
    posix_spawn_file_actions_init(&files);
    posix_spawn_file_actions_addopen(&files, 1, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    EXPECT_EQ(posix_spawn(&pid_, PBVO_VIEW_EXE, &files, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&files);
    const std::regex url(R"(http://127\.0\.0\.1:(\d+)/)");
    for (int i = 0; i < 600 && port_ == 0; ++i) {
      std::smatch m;
      const std::string text = slurp(out_);
      if (std::regex_search(text, m, url)) port_ = std::stoi(m[1]);
      else std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    EXPECT_NE(port_, 0) << "cvg-view printed no URL: " << slurp(out_);
  }
  ~ViewServer() {
    ::kill(pid_, SIGINT);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "status " << status;
  }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(120, 0);
    return c;
  }
  int port() const { return port_; }

 private:
  pid_t pid_ = 0;
  int port_ = 0;
  fs::path out_;
};

// Sends `bytes` on a fresh TCP connection and returns what comes back before the server closes
// it or 5 s pass.
std::string rawExchange(int port, const std::string& bytes) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string reply;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(bytes.size())) {
    timeval timeout{5, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    char buffer[4096];
    for (ssize_t n; (n = ::recv(fd, buffer, sizeof buffer, 0)) > 0;)
      reply.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return reply;
}

std::string scenePath(const std::string& name) {
  return std::string(PBVO_SOURCE_DIR) + "/scenes/" + name;
}

// cvg-render's image of `scene` with these options, as bytes.
std::string cvgRender(const std::string& scene, const std::string& options) {
  const fs::path out = pbvo::test::scratchDir("cvg-render") / "image.png";
  const std::string cmd = std::string(PBVO_RENDER_EXE) + " '" + scene + "' -o '" + out.string() +
                          "' --quiet " + options;
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return slurp(out);
}

}  // namespace

// GET /api/frame against cvg-render for three scenes: a perspective DVR of Plate II(c) (points,
// a procedural field and a volume under CVG operators), an iso render of the first scene (no
// camera section: framed, 4 samples per pixel) and an orthographic scene seen from elsewhere.
TEST(ViewerApi, FramesAreTheBytesCvgRenderWrites) {
  struct Case {
    std::string scene, query, options;
  };
  const std::vector<Case> cases = {
      {"plate2c.yaml", "width=96&height=80&eye=0.1,0.2,0.4&at=-0.017,0.1,0&up=0,1,0&fov=30",
       "--width 96 --height 80 --eye 0.1,0.2,0.4 --at -0.017,0.1,0 --up 0,1,0 --fov 30"},
      {"first-scene.yaml", "width=64&height=64&mode=iso&iso=0.3&spp=4",
       "--width 64 --height 64 --mode iso --iso 0.3 --spp 4"},
      {"figure3.yaml", "width=72&height=64&eye=0.3,0.25,0.9&at=0,0,0&up=0,1,0&step=0.004",
       "--width 72 --height 64 --eye 0.3,0.25,0.9 --at 0,0,0 --up 0,1,0 --step 0.004"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.scene);
    const ViewServer server(scenePath(c.scene));
    auto client = server.client();
    const auto res = client.Get("/api/frame?" + c.query);
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    EXPECT_EQ(res->get_header_value("Content-Type"), "image/png");
    const std::string expected = cvgRender(scenePath(c.scene), c.options);
    ASSERT_FALSE(expected.empty());
    EXPECT_TRUE(res->body == expected) << res->body.size() << " bytes, cvg-render wrote "
                                       << expected.size();
    const auto stats = nlohmann::json::parse(client.Get("/api/stats")->body);
    EXPECT_EQ(stats["tool"], "cvg-view");
    EXPECT_GT(stats["work"]["samples_evaluated"].get<double>(), 0);
  }
}

// PUT /api/scene: a scene with a misspelt key is refused with its line and column and the old
// scene keeps rendering; a valid one replaces it (GET returns it); a data file outside the first
// scene's folders is refused before it is read, through ".." and by an absolute path alike.
TEST(ViewerApi, ScenesAreValidatedLikeFiles) {
  const ViewServer server(scenePath("first-scene.yaml"));
  auto client = server.client();
  const std::string original = client.Get("/api/scene")->body;
  ASSERT_NE(original.find("cloud:"), std::string::npos);
  std::string bad = original;
  const auto at = bad.find("    opacity:");
  ASSERT_NE(at, std::string::npos);
  bad.replace(at, 12, "    opactiy:");
  const int badLine = static_cast<int>(std::count(bad.begin(), bad.begin() + at, '\n')) + 1;
  const auto refused = client.Put("/api/scene", bad, "application/yaml");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 400);
  const auto errors = nlohmann::json::parse(refused->body);
  ASSERT_FALSE(errors["errors"].empty()) << refused->body;
  EXPECT_EQ(errors["errors"][0]["line"], badLine);
  EXPECT_EQ(errors["errors"][0]["column"], 5);
  EXPECT_NE(errors["errors"][0]["message"].get<std::string>().find("did you mean 'opacity'"),
            std::string::npos);
  EXPECT_EQ(client.Get("/api/scene")->body, original);
  EXPECT_EQ(client.Get("/api/frame?width=16&height=16")->status, 200);

  for (const std::string& file : {std::string("../../../../../../etc/passwd"),
                                  std::string("/etc/passwd")}) {
    std::string outside = original;
    const auto f = outside.find("stanford-bunny/bun_zipper.ply");
    outside.replace(f, std::string("stanford-bunny/bun_zipper.ply").size(), file);
    const auto r = client.Put("/api/scene", outside, "application/yaml");
    EXPECT_EQ(r->status, 400) << file;
    EXPECT_NE(r->body.find("lies outside the folders this scene may read"), std::string::npos)
        << r->body;
  }
  // The histogram of an object's field values: every lattice sample counted once.
  const auto h = nlohmann::json::parse(client.Get("/api/histogram?object=cloud&bins=16")->body);
  ASSERT_EQ(h["counts"].size(), 16u);
  std::uint64_t total = 0;
  for (const auto& c : h["counts"]) total += c.get<std::uint64_t>();
  EXPECT_EQ(total, h["samples"].get<std::uint64_t>());
  EXPECT_EQ(total, 48u * 48 * 48);
  EXPECT_LE(h["lo"].get<double>(), h["hi"].get<double>());
  EXPECT_EQ(client.Get("/api/histogram?object=nothing")->status, 404);
  EXPECT_EQ(client.Get("/api/histogram?object=cloud&bins=0")->status, 400);
  // JSON (what the page sends) replaces the scene, and comes back as YAML.
  auto json = nlohmann::json::parse(client.Get("/api/scene?format=json")->body);
  EXPECT_EQ(json["objects"]["cloud"]["radius"], 0.003);
  json["objects"]["cloud"]["radius"] = 0.004;
  const auto ok = client.Put("/api/scene", json.dump(), "application/json");
  EXPECT_EQ(ok->status, 200) << ok->body;
  EXPECT_NE(client.Get("/api/scene")->body.find("radius: 0.004"), std::string::npos);
}

// Requests no page or API answers, malformed ones and oversized ones: each 4xx with a JSON
// message, and the server still answers afterwards.
TEST(ViewerApi, HostileRequestsAreRefusedAndTheServerStaysUp) {
  const ViewServer server(scenePath("first-scene.yaml"), {"--max-pixels", "65536",
                                                          "--max-body", "4096"});
  auto client = server.client();
  struct Case {
    std::string path;
    int status;
  };
  const std::vector<Case> gets = {
      {"/../../etc/passwd", 404},
      {"/%2e%2e/%2e%2e/etc/passwd", 404},
      {"/..%2f..%2fetc%2fpasswd", 404},
      {"/api/../../etc/passwd", 404},
      {"/viewer.js/../../../etc/passwd", 404},
      {"/api/frame?width=1000&height=1000", 413},
      {"/api/frame?width=-5", 400},
      {"/api/frame?width=1e400", 400},
      {"/api/frame?eye=1,2", 400},
      {"/api/frame?eye=nan,0,0", 400},
      {"/api/frame?mode=xray", 400},
      {"/api/frame?format=bmp", 400},
      {"/api/frame?file=/etc/passwd", 400},
      {"/api/frame?width=16&height=16&eye=0,0,0&at=0,0,0", 400},
  };
  for (const Case& c : gets) {
    const auto r = client.Get(c.path);
    ASSERT_TRUE(r) << c.path;
    EXPECT_EQ(r->status, c.status) << c.path << ": " << r->body;
    EXPECT_TRUE(nlohmann::json::accept(r->body)) << c.path;
  }
  EXPECT_EQ(client.Put("/api/scene", std::string(8192, 'x'), "application/yaml")->status, 413);
  EXPECT_EQ(client.Put("/api/scene", std::string("\x01\xff{[:", 5), "application/yaml")->status,
            400);
  EXPECT_EQ(client.Post("/api/scene", "x", "text/plain")->status, 404);
  // Raw bytes on a socket: a request line that is not HTTP, a 20 kB URI, a negative
  // Content-Length; each answered 400 or closed, and the server keeps serving.
  for (const std::string& garbage :
       {std::string("\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03\r\n\r\n"),
        "GET /" + std::string(20000, 'a') + " HTTP/1.1\r\n\r\n",
        std::string("PUT /api/scene HTTP/1.1\r\nContent-Length: -5\r\n\r\nabc")}) {
    const std::string reply = rawExchange(server.port(), garbage);
    EXPECT_TRUE(reply.empty() || reply.rfind("HTTP/1.1 4", 0) == 0) << reply;
  }
  const auto alive = client.Get("/");
  ASSERT_TRUE(alive);
  EXPECT_EQ(alive->status, 200);
  EXPECT_NE(alive->body.find("<canvas"), std::string::npos);
  EXPECT_EQ(client.Get("/api/frame?width=16&height=16")->status, 200);
}

// The status of GET /api/frame?QUERY on a connection of its own (-1: no answer).
static int frameStatus(const ViewServer& server, const std::string& query) {
  auto c = server.client();
  const auto r = c.Get("/api/frame?" + query);
  return r ? r->status : -1;
}

// Two frames of one client: the newer cancels the older, which answers 409 at once; frames of
// another client are not touched.
TEST(ViewerApi, ANewerFrameOfTheSameClientCancelsTheOlder) {
  const ViewServer server(scenePath("plate2c.yaml"));
  const auto get = [&](const std::string& query) { return frameStatus(server, query); };
  auto slow = std::async(std::launch::async, get, "width=512&height=512&client=a");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(get("width=8&height=8&client=a"), 200);
  EXPECT_EQ(slow.get(), 409);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 3.0);
  EXPECT_EQ(get("width=8&height=8&client=b"), 200);
}

// A client's frames numbered by `seq` may arrive out of order (separate connections): one that
// arrives after a higher-numbered frame is stale at once and cancels nothing; an unnumbered
// client and another client are not affected.
TEST(ViewerApi, AFrameArrivingAfterANewerOneOfItsClientIsStale) {
  const ViewServer server(scenePath("plate2c.yaml"));
  const auto get = [&](const std::string& query) {
    return frameStatus(server, "width=8&height=8&" + query);
  };
  EXPECT_EQ(get("client=a&seq=5"), 200);
  EXPECT_EQ(get("client=a&seq=3"), 409);
  EXPECT_EQ(get("client=a&seq=5"), 200);
  EXPECT_EQ(get("client=a&seq=6"), 200);
  EXPECT_EQ(get("client=b&seq=1"), 200);
  EXPECT_EQ(get("client=c"), 200);
  // A newer frame arriving while an older-numbered one renders still cancels it.
  auto slow = std::async(std::launch::async, frameStatus, std::cref(server),
                         "width=512&height=512&client=d&seq=10");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(get("client=d&seq=11"), 200);
  EXPECT_EQ(slow.get(), 409);
  EXPECT_EQ(get("client=d&seq=10"), 409);
  for (const char* bad : {"seq=-1", "seq=1.5", "seq=1e300", "seq=x"})
    EXPECT_EQ(get(std::string("client=e&") + bad), 400) << bad;
}
