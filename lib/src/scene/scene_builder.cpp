// SceneBuilder and Scene::load, which is its client: YAML -> the builder's objects and terms
// (parse_*.cpp, located) or the public calls (checked by spec_checks.cpp) -> validated
// (validate.cpp) -> data files found (resolve_files.cpp) -> reachable data loaded once
// (load_sources.cpp) -> the node DAG (build_graph.cpp). Every phase collects all its errors
// before the load stops.
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>

#include "pbvo/core/format.hpp"
#include "scene/builder_impl.hpp"
#include "scene/load_phases.hpp"
#include "scene/scene_parse.hpp"
#include "scene/spec_checks.hpp"

namespace pbvo {

namespace {

void checkOptions(const SceneOptions& options) {
  if (options.maxNesting < 1 || options.maxNesting > kMaxNestingLimit)
    throw Error("SceneOptions::maxNesting must be in [1, " + std::to_string(kMaxNestingLimit) +
                "], got " + std::to_string(options.maxNesting));
  const RenderJob& job = options.job;
  for (const auto& [name, v] :
       {std::pair{"width", job.width}, std::pair{"height", job.height}, std::pair{"spp", job.spp}})
    if (v && *v < 1)
      throw Error("SceneOptions::job." + std::string(name) + " must be >= 1, got " +
                  std::to_string(*v));
  if (options.frame < 0)
    throw Error("SceneOptions::frame must be >= 0, got " + std::to_string(options.frame));
  if (job.step && !(std::isfinite(*job.step) && *job.step > 0))
    throw Error("SceneOptions::job.step must be finite and > 0, got " + formatDouble(*job.step));
  if (job.queries && !(std::isfinite(*job.queries) && *job.queries >= 0))
    throw Error("SceneOptions::job.queries must be finite and >= 0, got " +
                formatDouble(*job.queries));
}

std::string objectWhat(const std::string& id) {
  return "object '" + id + "'";
}

// A scene file (`read` parses its YAML) read into a builder through the parse phase.
std::unique_ptr<Scene> loadYaml(const std::function<YAML::Node()>& read, const std::string& name,
                                const SceneOptions& options) {
  YAML::Node root;
  try {
    root = read();
  } catch (const YAML::ParserException& e) {
    throw Error(FileLoc{name, e.mark.line + 1, e.mark.column + 1}, e.msg);
  } catch (const YAML::Exception& e) {
    throw Error(FileLoc{name}, e.what());
  }
  SceneBuilder builder(options);
  SceneBuilder::Impl& b = builder.impl();
  b.path = name;
  detail::YamlReader r(name);
  b.d = &r;
  detail::parseSceneFile(r, root, b);
  return b.build();
}

}  // namespace

bool SceneBuilder::Impl::acceptId(const std::string& id, const FileLoc& at) {
  if (!detail::isObjectId(id)) {
    d->error(at, "object id '" + id +
                     "' must start with a letter or '_', contain only letters, digits, '_', '-', "
                     "'.', and not be an operator name");
    return false;
  }
  if (spec.objects.count(id)) {
    d->error(at, "object id '" + id + "' defined twice");
    return false;
  }
  return true;
}

void SceneBuilder::Impl::add(detail::ObjectSpec o) {
  spec.order.push_back(o.id);
  const std::string id = o.id;
  spec.objects.emplace(id, std::move(o));
}

detail::Term SceneBuilder::Impl::term(const std::string& text, const FileLoc& start,
                                      const std::string& what) {
  try {
    return detail::parseTerm(text, start, options.maxNesting);
  } catch (const Error& e) {
    d->error(e.where(), what + ": " + e.message());
    return {};
  }
}

std::unique_ptr<Scene> SceneBuilder::Impl::build() const {
  using namespace detail;
  checkOptions(options);
  const auto start = Clock::now();
  Diagnostics diag = *d;
  SceneSpec s = spec;  // file resolution fills in resolvedFile
  if (!rootGiven && !diag.failed())
    diag.error({}, "the scene has no root term (SceneBuilder::scene, the file's 'scene')");
  std::vector<std::string> reachable;
  if (!diag.failed()) reachable = validateScene(s, options.maxNesting, diag);
  diag.throwIfFailed();
  std::vector<std::string> dataFolders = resolveFiles(s, reachable, path, options, diag);
  diag.throwIfFailed();
  const double parseSeconds = secondsSince(start);

  auto impl = std::make_unique<Scene::Impl>();
  impl->path = path;
  impl->camera = s.camera;
  impl->render = s.render;
  impl->animation = s.animation;
  SceneStats& st = impl->stats;
  st.parseSeconds = parseSeconds;
  st.reachable = reachable;
  st.dataFolders = std::move(dataFolders);
  const std::set<std::string> loaded(reachable.begin(), reachable.end());
  for (const std::string& id : s.order)
    if (!loaded.count(id)) {
      st.unreachable.push_back(id);
      st.warnings.push_back((path.empty() ? std::string() : path + ": ") + "object '" + id +
                            "' is not reachable from 'scene' and was not loaded");
    }
  const std::map<std::string, const Source*> sources =
      loadSources(s, reachable, path, options, *impl, diag);
  diag.throwIfFailed();
  buildGraph(s, sources, *impl);
  impl->timeSeries = s.timeSeries;
  impl->frame = options.frame;
  if (s.timeSeries) {
    auto again = std::make_shared<SceneBuilder::Impl>(*this);
    again->own = *d;  // not the file's reader, which is gone after the load
    again->d = &again->own;
    impl->source = std::move(again);
  }
  return std::unique_ptr<Scene>(new Scene(std::move(impl)));
}

SceneBuilder::SceneBuilder(SceneOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
}
SceneBuilder::~SceneBuilder() = default;
SceneBuilder::SceneBuilder(SceneBuilder&&) noexcept = default;
SceneBuilder& SceneBuilder::operator=(SceneBuilder&&) noexcept = default;

SceneBuilder& SceneBuilder::dataPath(std::vector<std::string> folders) {
  impl_->spec.dataPath = std::move(folders);
  return *this;
}

SceneBuilder& SceneBuilder::points(const std::string& id, PointObject object, ObjectCommon common) {
  if (!impl_->acceptId(id, {})) return *this;
  const std::string what = objectWhat(id);
  detail::checkPoints(object, common, what, {}, *impl_->d);
  detail::checkCommon(common, what, true, {}, *impl_->d);
  detail::ObjectSpec o;
  o.id = id;
  o.type = "points";
  o.common = std::move(common);
  o.spec = detail::PointsSpec{std::move(object), {}, {}};
  impl_->add(std::move(o));
  return *this;
}

SceneBuilder& SceneBuilder::volume(const std::string& id, VolumeObject object,
                                   ObjectCommon common) {
  if (!impl_->acceptId(id, {})) return *this;
  const std::string what = objectWhat(id);
  detail::checkVolume(object, what, {}, *impl_->d);
  detail::checkCommon(common, what, false, {}, *impl_->d);
  object.load.maxVoxels = impl_->options.maxVoxels;
  detail::ObjectSpec o;
  o.id = id;
  o.type = "volume";
  o.common = std::move(common);
  o.spec = detail::VolumeSpec{std::move(object), {}};
  impl_->add(std::move(o));
  return *this;
}

SceneBuilder& SceneBuilder::procedural(const std::string& id, ProceduralField field,
                                       ObjectCommon common) {
  if (!impl_->acceptId(id, {})) return *this;
  detail::checkCommon(common, objectWhat(id), false, {}, *impl_->d);
  detail::ObjectSpec o;
  o.id = id;
  o.type = "procedural";
  o.common = std::move(common);
  o.spec = detail::ProceduralSpec{std::move(field)};
  impl_->add(std::move(o));
  return *this;
}

SceneBuilder& SceneBuilder::cvg(const std::string& id, const std::string& term,
                                std::optional<Affine3> transform) {
  if (!impl_->acceptId(id, {})) return *this;
  const std::string what = objectWhat(id);
  detail::ObjectSpec o;
  o.id = id;
  o.type = "cvg";
  o.common.transform = std::move(transform);
  o.spec = detail::CvgSpec{impl_->term(term, FileLoc{what + " term", 1, 1}, what + ": term")};
  impl_->add(std::move(o));
  return *this;
}

SceneBuilder& SceneBuilder::scene(const std::string& term) {
  impl_->spec.root = impl_->term(term, FileLoc{"scene term", 1, 1}, "scene");
  impl_->rootGiven = true;
  return *this;
}

SceneBuilder& SceneBuilder::camera(const CameraSpec& camera) {
  detail::checkCamera(camera, {}, *impl_->d);
  impl_->spec.camera = camera;
  impl_->spec.camera.given = true;
  return *this;
}

SceneBuilder& SceneBuilder::render(const RenderSpec& render) {
  detail::checkRender(render, {}, *impl_->d);
  impl_->spec.render = render;
  return *this;
}

SceneBuilder& SceneBuilder::animation(const AnimationSpec& animation) {
  detail::checkAnimation(animation, {}, *impl_->d);
  impl_->spec.animation = animation;
  return *this;
}

std::unique_ptr<Scene> SceneBuilder::build() const {
  return impl_->build();
}

std::unique_ptr<Scene> Scene::load(const std::string& path, const SceneOptions& options) {
  namespace fs = std::filesystem;
  checkOptions(options);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw Error(FileLoc{path}, fs::exists(path, ec) ? "not a regular file" : "no such file");
  return loadYaml([&] { return YAML::LoadFile(path); }, path, options);
}

std::unique_ptr<Scene> Scene::fromYaml(const std::string& text, const std::string& name,
                                       const SceneOptions& options) {
  checkOptions(options);
  return loadYaml([&] { return YAML::Load(text); }, name, options);
}

std::unique_ptr<Scene> Scene::loadFrame(int frame) const {
  if (!impl_->source)
    throw Error((impl_->path.empty() ? std::string() : impl_->path + ": ") +
                "the scene is no time series (no object's file names a frame)");
  SceneBuilder::Impl again = *impl_->source;
  again.d = &again.own;
  again.options.frame = frame;
  return again.build();
}

// The thread of a background load and whether its waiter asked for normal priority: set under
// the mutex, so that a wait before the thread lowered itself leaves it at normal priority.
struct SceneLoad::State {
  std::mutex mutex;
  std::optional<pthread_t> thread;
  id_t tid = 0;
  bool waited = false, niced = false;
  std::future<std::unique_ptr<Scene>> future;

  // Linux schedules threads one by one: these change the loading thread alone, not the process.
  void lower() {
    const std::lock_guard lock(mutex);
    thread = ::pthread_self();
    tid = static_cast<id_t>(::syscall(SYS_gettid));
    if (waited) return;
    const sched_param none{};
    if (::pthread_setschedparam(*thread, SCHED_IDLE, &none) != 0)
      niced = ::setpriority(PRIO_PROCESS, tid, 19) == 0;
  }
  // Best effort: undoing nice 19 needs the right to raise a priority (RLIMIT_NICE or root).
  void raise() {
    const std::lock_guard lock(mutex);
    waited = true;
    if (!thread) return;
    const sched_param none{};
    ::pthread_setschedparam(*thread, SCHED_OTHER, &none);
    if (niced) ::setpriority(PRIO_PROCESS, tid, 0);
  }
};

SceneLoad::SceneLoad() = default;
SceneLoad::~SceneLoad() {
  if (valid()) state_->future.wait();
}
SceneLoad::SceneLoad(SceneLoad&&) noexcept = default;
SceneLoad& SceneLoad::operator=(SceneLoad&& o) noexcept {
  if (this != &o) {
    if (valid()) state_->future.wait();
    state_ = std::move(o.state_);
  }
  return *this;
}

bool SceneLoad::valid() const {
  return state_ && state_->future.valid();
}

std::unique_ptr<Scene> SceneLoad::get() {
  if (!valid()) throw Error("SceneLoad::get: no load under way (or it was taken)");
  state_->raise();
  return state_->future.get();
}

SceneLoad Scene::loadFrameInBackground(int frame) const {
  SceneLoad load;
  load.state_ = std::make_shared<SceneLoad::State>();
  load.state_->future = std::async(std::launch::async, [this, frame, state = load.state_.get()] {
    state->lower();
    tbb::task_arena arena(tbb::task_arena::automatic, 1, tbb::task_arena::priority::low);
    return arena.execute([&] { return loadFrame(frame); });
  });
  return load;
}

}  // namespace pbvo
