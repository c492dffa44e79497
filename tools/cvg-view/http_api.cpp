#include "http_api.hpp"

#include <httplib.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "pbvo/core/format.hpp"
#include "pbvo/field/kernel.hpp"
#include "pbvo/render/render.hpp"
#include "pbvo/scene/cvg.hpp"
#include "web_assets.hpp"

namespace pbvo::tools {

namespace {

nlohmann::json errorJson(const std::string& message) {
  return {{"error", message}};
}

template <class Json = nlohmann::json>
void sendJson(httplib::Response& res, int status, const Json& body) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  // Messages quote the request (a scene's unknown key): bytes that are not UTF-8 become U+FFFD.
  res.set_content(body.dump(2, ' ', false, Json::error_handler_t::replace) + "\n",
                  "application/json");
}

// ----------------------------------------------------------------- query parameters

double number(const std::string& name, const std::string& text) {
  double v = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || ptr != end || !std::isfinite(v))
    throw RequestError(400, "parameter '" + name + "': '" + text + "' is not a finite number");
  return v;
}

int integer(const std::string& name, const std::string& text, int lo, int hi) {
  const double v = number(name, text);
  if (v != std::floor(v) || v < lo || v > hi)
    throw RequestError(400, "parameter '" + name + "': " + text + " is not an integer in [" +
                                std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<int>(v);
}

// A frame's sequence number: an integer in [0, 2^53] (exact in a JavaScript number).
std::uint64_t sequence(const std::string& name, const std::string& text) {
  const double v = number(name, text);
  if (v != std::floor(v) || v < 0 || v > 9007199254740992.0)
    throw RequestError(400, "parameter '" + name + "': " + text +
                                " is not an integer in [0, 2^53]");
  return static_cast<std::uint64_t>(v);
}

std::vector<double> triple(const std::string& name, const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string part; std::getline(ss, part, ',');)
    v.push_back(number(name, part));
  if (v.size() != 3) throw RequestError(400, "parameter '" + name + "' needs x,y,z");
  return v;
}

double inRange(const std::string& name, const std::string& text, double lo, double hi) {
  const double v = number(name, text);
  if (!(v >= lo && v <= hi))
    throw RequestError(400, "parameter '" + name + "': " + text + " is outside [" +
                                formatDouble(lo) + ", " + formatDouble(hi) + "]");
  return v;
}

// GET /api/frame's parameters as cvg-render's options (docs/viewer.md lists them); any other
// parameter is refused, so that a misspelt one cannot pass unnoticed.
FrameRequest frameRequest(const httplib::Request& req) {
  FrameRequest f;
  RenderOverrides& o = f.overrides;
  for (const auto& [key, value] : req.params) {
    if (key == "width") o.width = integer(key, value, 1, 32768);
    else if (key == "height") o.height = integer(key, value, 1, 32768);
    else if (key == "spp") o.spp = integer(key, value, 1, 1024);
    else if (key == "eye") o.eye = triple(key, value);
    else if (key == "at") o.at = triple(key, value);
    else if (key == "up") o.up = triple(key, value);
    else if (key == "fov") o.fov = inRange(key, value, 1e-3, 179.999);
    else if (key == "step") o.step = inRange(key, value, 1e-300, 1e300);
    else if (key == "iso") o.iso = inRange(key, value, 0, 1);
    else if (key == "early_termination") o.earlyTermination = inRange(key, value, 0, 1);
    else if (key == "camera" && value == "auto") o.camera = value;
    else if (key == "mode") {
      if (!parseRenderMode(value))
        throw RequestError(400, "parameter 'mode': '" + value + "' is not a render mode");
      o.mode = value;
    } else if (key == "format") f.format = value;
    else if (key == "client") f.client = value.substr(0, 64);
    else if (key == "seq") f.sequence = sequence(key, value);
    else throw RequestError(400, "unknown parameter '" + key + "'");
  }
  return f;
}

// ----------------------------------------------------------------- the scene as JSON

// A YAML scalar as JSON: numbers, booleans and null by their plain spelling, anything quoted
// or else a string.
nlohmann::ordered_json scalarJson(const YAML::Node& n) {
  const std::string& s = n.Scalar();
  if (n.Tag() != "!") {
    if (s == "true") return true;
    if (s == "false") return false;
    if (s == "null" || s == "~") return nullptr;
    double v = 0;
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (!s.empty() && ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(v))
      return v;
  }
  return s;
}

// In the file's order of keys (the page sends them back, and GET writes them out, in that order).
nlohmann::ordered_json yamlJson(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Sequence: {
      nlohmann::ordered_json a = nlohmann::ordered_json::array();
      for (const YAML::Node& e : n)
        a.push_back(yamlJson(e));
      return a;
    }
    case YAML::NodeType::Map: {
      nlohmann::ordered_json m = nlohmann::ordered_json::object();
      for (const auto& kv : n)
        m[kv.first.Scalar()] = yamlJson(kv.second);
      return m;
    }
    case YAML::NodeType::Scalar:
      return scalarJson(n);
    default:
      return nullptr;
  }
}

// Block style for maps and for lists holding maps, flow style for lists of scalars and of such
// lists (points, transfer functions): the layout of the project's scene files.
bool flowStyle(YAML::Node n) {
  const bool flow = n.IsScalar() || (n.IsSequence() && std::all_of(n.begin(), n.end(), flowStyle));
  if (n.IsMap() || n.IsSequence()) n.SetStyle(flow ? YAML::EmitterStyle::Flow : YAML::EmitterStyle::Block);
  if (n.IsMap())
    for (auto kv : n)
      flowStyle(kv.second);
  if (n.IsSequence() && !flow)
    for (YAML::Node e : n)
      flowStyle(e);
  return flow;
}

// The scene's text as YAML: as given, or (a JSON text from the page) re-emitted as YAML.
std::string sceneYaml(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || text[first] != '{') return text;
  YAML::Node root = YAML::Load(text);
  flowStyle(root);
  YAML::Emitter out;
  out << root;
  return std::string(out.c_str()) + "\n";
}

nlohmann::json sceneErrors(const Error& e) {
  nlohmann::json list = nlohmann::json::array();
  const auto add = [&](const Error& one) {
    list.push_back({{"line", one.where().line},
                    {"column", one.where().column},
                    {"message", one.message()},
                    {"text", one.what()}});
  };
  if (const auto* many = dynamic_cast<const ErrorList*>(&e))
    for (const Error& one : many->errors())
      add(one);
  else
    add(e);
  return {{"error", e.what()}, {"errors", list}};
}

template <class Row>
nlohmann::json names(const Registry<Row>& registry) {
  nlohmann::json a = nlohmann::json::array();
  for (const Row& row : registry)
    a.push_back({{"name", row.name}, {"synopsis", row.synopsis}});
  return a;
}

}  // namespace

struct HttpServer::Impl {
  Viewer& viewer;
  ServeOptions options;
  httplib::Server server;

  void routes();
  void frame(const httplib::Request& req, httplib::Response& res);
};

void HttpServer::Impl::frame(const httplib::Request& req, httplib::Response& res) {
  const Frame f = viewer.frame(frameRequest(req));
  res.set_header("Cache-Control", "no-store");
  res.set_header("X-Render-Seconds", formatDouble(f.renderSeconds));
  res.set_header("X-Encode-Seconds", formatDouble(f.encodeSeconds));
  res.set_header("X-Step", formatDouble(f.step));
  const CameraSpec& c = f.camera;
  res.set_header("X-Camera", nlohmann::json({{"eye", {c.eye.x, c.eye.y, c.eye.z}},
                                             {"at", {c.at.x, c.at.y, c.at.z}},
                                             {"up", {c.up.x, c.up.y, c.up.z}},
                                             {"fov", c.fov},
                                             {"width", c.width},
                                             {"height", c.height}})
                                 .dump());
  res.set_content(f.bytes, f.mimeType);
}

void HttpServer::Impl::routes() {
  for (const WebAsset& a : webAssets())
    server.Get(a.route, [&a](const httplib::Request&, httplib::Response& res) {
      res.set_content(std::string(a.content), a.mimeType);
    });
  // Browsers ask for an icon of their own accord: none, without a 404 in their console.
  server.Get("/favicon.ico", [](const httplib::Request&, httplib::Response& res) {
    res.status = 204;
  });
  server.Get("/api/frame",
             [this](const httplib::Request& req, httplib::Response& res) { frame(req, res); });
  server.Get("/api/scene", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string text = viewer.sceneText();
    if (req.get_param_value("format") == "json") {
      sendJson(res, 200, yamlJson(YAML::Load(text)));
      return;
    }
    res.set_header("Cache-Control", "no-store");
    res.set_content(sceneYaml(text), "application/yaml");
  });
  server.Put("/api/scene", [this](const httplib::Request& req, httplib::Response& res) {
    try {
      viewer.replaceScene(req.body);
    } catch (const Error& e) {
      sendJson(res, 400, sceneErrors(e));
      return;
    }
    sendJson(res, 200, {{"ok", true}});
  });
  server.Get("/api/stats", [this](const httplib::Request&, httplib::Response& res) {
    sendJson(res, 200, viewer.lastStats());
  });
  server.Get("/api/histogram", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string bins = req.has_param("bins") ? req.get_param_value("bins") : "64";
    sendJson(res, 200, viewer.histogram(req.get_param_value("object"), integer("bins", bins, 1, 1024)));
  });
  server.Get("/api/registries", [](const httplib::Request&, httplib::Response& res) {
    sendJson(res, 200,
             {{"operators", names(cvgOperators())},
              {"modes", names(renderModes())},
              {"kernels", names(kernels())}});
  });
}

HttpServer::HttpServer(Viewer& viewer, ServeOptions options)
    : impl_(new Impl{viewer, std::move(options), {}}) {
  httplib::Server& s = impl_->server;
  const int threads = impl_->options.connections;
  s.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  s.set_payload_max_length(impl_->options.maxBody);
  // A client that stops reading or writing holds its connection's thread this long at most.
  s.set_read_timeout(5, 0);
  s.set_write_timeout(5, 0);
  s.set_keep_alive_timeout(5);
  s.set_exception_handler([](const httplib::Request&, httplib::Response& res,
                             std::exception_ptr ep) {
    try {
      std::rethrow_exception(ep);
    } catch (const RequestError& e) {
      sendJson(res, e.status(), errorJson(e.what()));
    } catch (const RenderCancelled& e) {
      sendJson(res, 409, errorJson("the frame was cancelled by a newer one of the same client"));
    } catch (const Error& e) {
      sendJson(res, 400, errorJson(e.what()));
    } catch (const std::exception& e) {
      sendJson(res, 500, errorJson(e.what()));
    }
  });
  // httplib's own refusals (no route, a body over the limit, a malformed request) as JSON too.
  s.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    const std::string why = res.status == 404   ? "no such page or API: " + req.path
                            : res.status == 413 ? "the request body is too large"
                                                : "bad request";
    sendJson(res, res.status, errorJson(why));
  });
  impl_->routes();
}

HttpServer::~HttpServer() = default;

bool HttpServer::run(const std::function<void(const std::string& url)>& listening) {
  httplib::Server& s = impl_->server;
  const ServeOptions& o = impl_->options;
  const int port = o.port == 0 ? s.bind_to_any_port(o.bind) : o.port;
  if (o.port != 0 && !s.bind_to_port(o.bind, o.port)) return false;
  if (port < 0) return false;
  const bool v6 = o.bind.find(':') != std::string::npos;
  listening("http://" + (v6 ? "[" + o.bind + "]" : o.bind) + ":" + std::to_string(port) + "/");
  return s.listen_after_bind();
}

void HttpServer::stop() {
  impl_->server.stop();
}

}  // namespace pbvo::tools
