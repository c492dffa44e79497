#include "viewer.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "pbvo/core/image.hpp"
#include "pbvo/render/render.hpp"
#include "stats_json.hpp"
#include "tool_main.hpp"

namespace pbvo::tools {

namespace {

namespace fs = std::filesystem;

std::string readFile(const std::string& path) {
  std::ifstream is(path, std::ios::binary);
  if (!is) throw Error(FileLoc{path}, "cannot read the file");
  std::ostringstream os;
  os << is.rdbuf();
  return os.str();
}

std::vector<std::string> absoluteFolders(const std::vector<std::string>& folders) {
  std::vector<std::string> out;
  for (const std::string& f : folders)
    out.push_back(fs::absolute(f).lexically_normal().string());
  return out;
}

}  // namespace

bool RenderSlots::acquire(const std::atomic<bool>& cancel, std::chrono::milliseconds wait) {
  std::unique_lock<std::mutex> lock(mutex_);
  const std::uint64_t ticket = nextTicket_++;
  const auto deadline = std::chrono::steady_clock::now() + wait;
  const auto skipAbandoned = [&] {
    while (abandoned_.erase(serving_)) ++serving_;
  };
  // Polled every 20 ms for `cancel`, which the client's newer frame sets without this lock.
  while (!(serving_ == ticket && free_ > 0)) {
    if (cancel.load() || std::chrono::steady_clock::now() >= deadline) {
      abandoned_.insert(ticket);
      skipAbandoned();
      changed_.notify_all();
      return false;
    }
    changed_.wait_for(lock, std::chrono::milliseconds(20));
  }
  --free_;
  ++serving_;
  skipAbandoned();
  changed_.notify_all();
  return true;
}

void RenderSlots::release() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++free_;
  }
  changed_.notify_all();
}

Viewer::Viewer(ViewerOptions options)
    : options_(std::move(options)), renders_(std::max(1, options_.maxRenders)) {
  auto first = std::make_shared<Current>();
  first->text = readFile(options_.scenePath);
  first->scene = Scene::load(options_.scenePath, options_.load);
  allowed_ = absoluteFolders(first->scene->stats().dataFolders);
  current_ = std::move(first);
  loadImageCodec();  // now, not in the first frame's encoding time (0.3 s: OpenImageIO's libraries)
}

std::shared_ptr<const Viewer::Current> Viewer::current() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return current_;
}

std::string Viewer::sceneText() const {
  return current()->text;
}

nlohmann::json Viewer::lastStats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lastStats_;
}

nlohmann::json Viewer::histogram(const std::string& object, int bins) const {
  if (bins < 1 || bins > 1024) throw RequestError(400, "bins must be in [1, 1024]");
  std::vector<double> values;
  try {
    values = current()->scene->sampleField(object, 48);
  } catch (const Error& e) {
    throw RequestError(404, e.what());
  }
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  const double a = values.empty() ? 0 : *lo, b = values.empty() ? 0 : *hi;
  std::vector<std::uint64_t> counts(static_cast<std::size_t>(bins), 0);
  for (const double v : values) {
    const double f = b > a ? (v - a) / (b - a) : 0;
    ++counts[std::min(counts.size() - 1, static_cast<std::size_t>(f * bins))];
  }
  return {{"object", object}, {"lo", a}, {"hi", b}, {"samples", values.size()}, {"counts", counts}};
}

void Viewer::replaceScene(const std::string& text) {
  SceneOptions load = options_.load;
  load.allowedFolders = allowed_;
  auto next = std::make_shared<Current>();
  next->text = text;
  // Named as the first scene's file, so that its relative data files resolve as they did.
  next->scene = Scene::fromYaml(text, options_.scenePath, load);
  std::lock_guard<std::mutex> lock(mutex_);
  current_ = std::move(next);
}

std::shared_ptr<std::atomic<bool>> Viewer::startFrame(const std::string& client,
                                                      std::uint64_t sequence) {
  auto cancel = std::make_shared<std::atomic<bool>>(false);
  if (client.empty()) return cancel;
  std::lock_guard<std::mutex> lock(mutex_);
  // Clients are remembered after their frames end (a stale frame may still arrive); bounded by
  // forgetting the idle ones when there are many.
  constexpr std::size_t kRememberedClients = 4096;
  if (clients_.size() >= kRememberedClients && !clients_.count(client))
    for (auto it = clients_.begin(); it != clients_.end();)
      it = it->second.inFlight ? std::next(it) : clients_.erase(it);
  ClientFrames& c = clients_[client];
  if (sequence < c.latest) {  // a newer frame of this client arrived first
    cancel->store(true);
    return cancel;
  }
  c.latest = sequence;
  if (c.inFlight) c.inFlight->store(true);  // the client's older frame is stale
  c.inFlight = cancel;
  return cancel;
}

void Viewer::endFrame(const std::string& client, const std::shared_ptr<std::atomic<bool>>& cancel) {
  if (client.empty()) return;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = clients_.find(client);
  if (it != clients_.end() && it->second.inFlight == cancel) it->second.inFlight.reset();
}

namespace {

// The image formats of GET /api/frame: the file ending writeImage takes and the MIME type.
struct FrameFormat {
  const char* name;
  const char* ending;
  const char* mimeType;
};
constexpr FrameFormat kFrameFormats[] = {
    {"png", ".png", "image/png"}, {"jpeg", ".jpg", "image/jpeg"}, {"exr", ".exr", "image/x-exr"}};

const FrameFormat& frameFormat(const std::string& name) {
  for (const FrameFormat& f : kFrameFormats)
    if (name == f.name) return f;
  throw RequestError(400, "format must be png, jpeg or exr, not '" + name + "'");
}

}  // namespace

Frame Viewer::frame(const FrameRequest& request) {
  const FrameFormat& format = frameFormat(request.format);
  const std::shared_ptr<const Current> now = current();
  RenderOptions o;
  o.scene = options_.scenePath;
  o.render = request.overrides;
  o.quiet = true;
  RenderSettings s = renderSettings(o, *now->scene, false);
  const auto pixels = static_cast<std::uint64_t>(s.camera.width) * s.camera.height;
  if (pixels > options_.maxPixels)
    throw RequestError(413, std::to_string(s.camera.width) + "x" +
                                std::to_string(s.camera.height) + " is more than the " +
                                std::to_string(options_.maxPixels) +
                                " pixels this server renders (cvg-view --max-pixels)");
  const std::shared_ptr<std::atomic<bool>> cancel = startFrame(request.client, request.sequence);
  struct EndFrame {
    Viewer* v;
    const std::string& client;
    const std::shared_ptr<std::atomic<bool>>& cancel;
    ~EndFrame() { v->endFrame(client, cancel); }
  } end{this, request.client, cancel};
  if (!renders_.acquire(*cancel, options_.renderWait)) {
    if (cancel->load()) throw RenderCancelled();
    throw RequestError(503, "every render slot was busy for " +
                                std::to_string(options_.renderWait.count() / 1000) +
                                " s (cvg-view --max-renders)");
  }
  struct Release {
    RenderSlots& s;
    ~Release() { s.release(); }
  } release{renders_};
  s.cancel = cancel.get();
  RenderStats rs;
  Frame f;
  const auto start = Clock::now();
  const Image image = render(*now->scene, s, &rs);
  f.renderSeconds = secondsSince(start);
  f.camera = rs.camera;
  f.step = rs.step;
  const auto encodeStart = Clock::now();
  // PNG by pbvo's encoder, JPEG and EXR by OpenImageIO's writers, all of them into memory.
  std::optional<std::string> bytes = encodeImage(format.ending, image, s.render.background);
  if (!bytes) throw Error("cvg-view: " + request.format + " frames cannot be encoded in memory");
  f.bytes = std::move(*bytes);
  f.encodeSeconds = secondsSince(encodeStart);
  f.mimeType = format.mimeType;
  o.out = "(GET /api/frame)";
  nlohmann::json stats = renderStatsSections(o, *now->scene, s, rs, f.encodeSeconds);
  stats = withToolStats("cvg-view", std::move(stats));
  std::lock_guard<std::mutex> lock(mutex_);
  lastStats_ = std::move(stats);
  return f;
}

}  // namespace pbvo::tools
