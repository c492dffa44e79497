// The helpers every section of pbvo-bench uses (bench.hpp): the mode, the structures compared,
// the camera-ray query set, the scenes written for a workload and their timed renders.
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "bench.hpp"
#include "pbvo/index/influence.hpp"

namespace pbvo::bench {

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

Mode modeFor(const std::string& m) {
  if (m == "quick") return {"quick", 20000, 48, 24, {100000}, false, {1000, 100, 10}, 48};
  if (m == "full")
    return {"full",
            100000,
            256,
            256,
            {100000, 1000000, 10000000},
            true,
            {1000, 500, 100, 50, 40, 30, 20, 10},
            256};
  return {
      "standard", 100000, 128, 128, {100000, 1000000}, true, {1000, 500, 100, 50, 40, 30, 20, 10},
      128};
}

const std::vector<std::string>& structures() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> list = {"brute"};
    for (const pbvo::IndexType& t : pbvo::indexTypes())
      if (t.name != "brute" && t.name != "auto") list.push_back(t.name);
    return list;
  }();
  return names;
}

namespace {

// Orthographic view along -z of the workload's domain.
struct View {
  Vec3d centre;
  double extent;
};
View viewOf(const pbvo::PointSet& ps) {
  const pbvo::Box3d& d = ps.domain();
  return {(d.lo + d.hi) * 0.5, std::max({d.hi.x - d.lo.x, d.hi.y - d.lo.y, d.hi.z - d.lo.z})};
}

}  // namespace

std::vector<Vec3d> cameraSamples(const pbvo::PointSet& ps, std::size_t count) {
  const pbvo::Box3d& d = ps.domain();
  const double step = 0.5 * ps.minRadius();
  const int rays = 64;
  std::vector<Vec3d> all;
  for (int j = 0; j < rays; ++j)
    for (int i = 0; i < rays; ++i) {
      const double x = d.lo.x + (i + 0.5) / rays * (d.hi.x - d.lo.x),
                   y = d.lo.y + (j + 0.5) / rays * (d.hi.y - d.lo.y);
      for (double z = d.hi.z - 0.5 * step; z > d.lo.z; z -= step)
        all.push_back({x, y, z});
    }
  // A deterministic subsample of `count` samples, in ray order (coherent, as a renderer queries).
  std::vector<Vec3d> out;
  const double stride = std::max(1.0, static_cast<double>(all.size()) / static_cast<double>(count));
  for (double k = 0; k < static_cast<double>(all.size()) && out.size() < count; k += stride)
    out.push_back(all[static_cast<std::size_t>(k)]);
  return out;
}

std::string cameraYaml(const pbvo::PointSet& ps, int size) {
  const View v = viewOf(ps);
  std::ostringstream os;
  os.precision(17);
  os << "{type: perspective, eye: [" << v.centre.x << ", " << v.centre.y << ", "
     << v.centre.z + 2.2 * v.extent << "], at: [" << v.centre.x << ", " << v.centre.y << ", "
     << v.centre.z << "], up: [0, 1, 0], fov: 28, width: " << size << ", height: " << size << "}";
  return os.str();
}

std::unique_ptr<pbvo::Scene> sceneFor(const fs::path& dir, const Workload& w,
                                      const std::string& index, const std::string& mode, int size,
                                      const std::string& extraObject,
                                      const std::string& extraRender) {
  const std::string body = "objects:\n  p: {type: points, file: \"" + w.file +
                           "\", radius: " + w.radiusYaml +
                           (index.empty() ? "" : ", index: \"" + index + "\"") +
                           ", opacity: [[0, 0], [1, 0.5]], color: [0.9, 0.8, 0.7]" + extraObject +
                           "}\nscene: p\ncamera: " + cameraYaml(*w.points, size) +
                           "\nrender: {mode: " + mode + ", iso: 0.5" + extraRender + "}\n";
  const fs::path path = dir / "bench-scene.yaml";
  std::ofstream(path) << body;
  return pbvo::Scene::load(path.string());
}

Timed renderScene(const pbvo::Scene& scene,
                  const std::function<void(pbvo::RenderSettings&)>& adjust) {
  pbvo::RenderSettings s = pbvo::RenderSettings::from(scene);
  if (adjust) adjust(s);
  Timed t;
  t.image = pbvo::render(scene, s, &t.stats);
  t.indexSeconds = scene.stats().indexSeconds;
  return t;
}

const Timed& bruteRender(const fs::path& dir, const Workload& w, const std::string& mode,
                         int size) {
  static std::map<std::string, Timed> cache;
  const std::string key = w.name + "/" + mode + "/" + std::to_string(size);
  auto it = cache.find(key);
  if (it == cache.end())
    it = cache.emplace(key, renderScene(*sceneFor(dir, w, "brute", mode, size))).first;
  return it->second;
}

json imageError(const pbvo::Image& ref, const pbvo::Image& im) {
  double sum = 0, maxAbs = 0;
  for (std::size_t i = 0; i < ref.rgba.size(); ++i) {
    const double d = static_cast<double>(ref.rgba[i]) - im.rgba[i];
    sum += d * d;
    maxAbs = std::max(maxAbs, std::fabs(d));
  }
  const double rmse = std::sqrt(sum / static_cast<double>(ref.rgba.size()));
  return {
      {"rmse", rmse}, {"psnr", rmse > 0 ? 20 * std::log10(1 / rmse) : 999.0}, {"max_abs", maxAbs}};
}

}  // namespace pbvo::bench
