// cvg-view's state apart from HTTP: the current scene (its text and the loaded scene), frames
// rendered for a camera exactly as cvg-render renders them, the last frame's stats, and the
// bounds a server exposed to a network needs (pixels, concurrent renders, readable folders).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "pbvo/scene/scene.hpp"
#include "render_options.hpp"

namespace pbvo::tools {

/// @brief What cvg-view serves and the bounds it keeps.
struct ViewerOptions {
  std::string scenePath;
  SceneOptions load;
  std::uint64_t maxPixels = std::uint64_t{4096} * 4096;  ///< width x height of one frame
  int maxRenders = 2;  ///< frames rendered at once; more wait (renderWait), then are refused
  std::chrono::milliseconds renderWait{20000};
};

/// @brief A request for one frame: cvg-render's overrides (size, camera, spp, mode, step, ...),
/// the image format, and the client whose earlier frame in flight it makes stale.
struct FrameRequest {
  RenderOverrides overrides;
  std::string format = "png";  ///< "png" or "exr" (as cvg-render writes), "jpeg" (coarse)
  std::string client;          ///< empty: cancels nothing
  /// The client's count of its frames: a frame whose sequence is below that of one of the
  /// client's frames already seen is stale on arrival (the client's requests come over several
  /// connections, so they may arrive out of order). Equal sequences: the later arrival wins.
  std::uint64_t sequence = 0;
};

/// @brief One encoded frame and what it cost.
struct Frame {
  std::string bytes, mimeType;
  double renderSeconds = 0, encodeSeconds = 0;
  double step = 0;  ///< the lattice step used
  CameraSpec camera;
};

/// @brief A request the server refuses with a 4xx status (the message says why).
class RequestError : public Error {
 public:
  RequestError(int status, const std::string& message) : Error(message), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

/// @brief At most `count` renders at once, granted in the order asked (so that no client starves
/// under load); a waiter whose frame turns stale gives up its place.
class RenderSlots {
 public:
  explicit RenderSlots(int count) : free_(count) {}
  /// @returns true once a slot is held; false when `cancel` was set or `wait` passed first.
  bool acquire(const std::atomic<bool>& cancel, std::chrono::milliseconds wait);
  void release();

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  int free_;
  std::uint64_t nextTicket_ = 0, serving_ = 0;
  std::set<std::uint64_t> abandoned_;  // tickets given up before their turn
};

/// @brief The viewer's state; every member is safe to call from several threads at once.
class Viewer {
 public:
  /// Loads the scene file. @throws ErrorList or Error as Scene::load.
  explicit Viewer(ViewerOptions options);

  /// Renders and encodes a frame of the current scene. @throws RequestError (bad size, busy),
  /// Error (settings the renderer refuses), RenderCancelled (a newer frame of the same client).
  Frame frame(const FrameRequest& request);

  /// The current scene's text (YAML, or JSON as a PUT gave it).
  std::string sceneText() const;
  /// Replaces the scene by `text` (YAML or JSON), loaded like the file it stands for, with data
  /// files only under the first scene's search folders. On error the old scene stays.
  /// @throws ErrorList (line:col per error) or Error.
  void replaceScene(const std::string& text);
  /// A histogram of terminal `object`'s field values (Scene::sampleField on a 48³ lattice) in
  /// `bins` equal bins over their range: {object, lo, hi, samples, counts}.
  /// @throws RequestError (unknown object, bins outside [1, 1024]).
  nlohmann::json histogram(const std::string& object, int bins) const;
  /// The last frame's stats in the layout of docs/stats.md (null before the first frame).
  nlohmann::json lastStats() const;
  /// The folders a replaced scene may read from.
  const std::vector<std::string>& allowedFolders() const { return allowed_; }

 private:
  struct Current {
    std::string text;
    std::shared_ptr<const Scene> scene;
  };
  std::shared_ptr<const Current> current() const;
  std::shared_ptr<std::atomic<bool>> startFrame(const std::string& client, std::uint64_t sequence);
  void endFrame(const std::string& client, const std::shared_ptr<std::atomic<bool>>& cancel);

  ViewerOptions options_;
  std::vector<std::string> allowed_;
  mutable std::mutex mutex_;
  std::shared_ptr<const Current> current_;
  nlohmann::json lastStats_;
  /// Per client: the highest sequence seen, and the cancel flag of its frame in flight.
  struct ClientFrames {
    std::uint64_t latest = 0;
    std::shared_ptr<std::atomic<bool>> inFlight;
  };
  std::map<std::string, ClientFrames> clients_;
  RenderSlots renders_;
};

}  // namespace pbvo::tools
