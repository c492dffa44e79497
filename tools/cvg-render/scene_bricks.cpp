#include "scene_bricks.hpp"

namespace pbvo::tools {

namespace {

// An instance's map from its object's data coordinates (point positions, voxel indices) to the
// world: dataBox onto localBox per axis, then toWorld.
Affine3 dataToWorld(const TerminalInstance& t) {
  Vec3d scale, offset;
  for (int a = 0; a < 3; ++a) {
    const double de = t.dataBox.hi[a] - t.dataBox.lo[a], le = t.localBox.hi[a] - t.localBox.lo[a];
    scale[a] = de > 0 && le > 0 ? le / de : 1.0;
    offset[a] = t.localBox.lo[a] - t.dataBox.lo[a] * scale[a];
  }
  return t.toWorld * Affine3::translation(offset) * Affine3::scaling(scale);
}

// Work is weighed by the bytes a rank holds: a stored point (about 37 bytes with its index) as
// much as kVoxelsPerPoint float voxels.
constexpr double kVoxelsPerPoint = 8;

}  // namespace

std::vector<std::vector<Affine3>> fileInstances(const Scene& plan, const std::string& kind,
                                                std::vector<std::string>* paths) {
  std::map<std::string, std::size_t> fileOf;
  std::size_t k = 0;
  for (const SceneStats::File& f : plan.stats().files) {
    if (f.kind != kind) continue;
    for (const std::string& id : f.objects)
      fileOf[id] = k;
    if (paths) paths->push_back(f.path);
    ++k;
  }
  std::vector<std::vector<Affine3>> out(k);
  for (const TerminalInstance& t : plan.terminalInstances(false, false))
    if (const auto it = fileOf.find(t.object); it != fileOf.end())
      out[it->second].push_back(dataToWorld(t) * t.indexToData);
  return out;
}

std::map<std::string, Box3d> volumeClips(const Scene& plan, const Box3d& brick, double margin) {
  std::vector<std::string> paths;
  const std::vector<std::vector<Affine3>> instances = fileInstances(plan, "volume", &paths);
  std::map<std::string, Box3d> clips;
  Box3d grown = brick;
  grown.lo = grown.lo - Vec3d{margin, margin, margin};
  grown.hi = grown.hi + Vec3d{margin, margin, margin};
  for (std::size_t k = 0; k < paths.size(); ++k) {
    Box3d& c = clips[paths[k]];
    for (const Affine3& m : instances[k]) {
      const Box3d d = m.inverse().applyToBox(grown);
      c.expand(d.lo - Vec3d{1, 1, 1});
      c.expand(d.hi + Vec3d{1, 1, 1});
    }
  }
  return clips;
}

void addVolumeWork(const Scene& plan, WorkGrid& work) {
  std::map<std::string, double> voxels;
  for (const SceneStats::File& f : plan.stats().files)
    if (f.kind == "volume")
      for (const std::string& id : f.objects)
        voxels[id] = static_cast<double>(f.elements);
  for (const TerminalInstance& t : plan.terminalInstances(false, false))
    if (const auto it = voxels.find(t.object); it != voxels.end())
      work.addBox(t.toWorld.applyToBox(t.localBox), it->second / kVoxelsPerPoint);
}

std::uint64_t volumeVoxels(const Scene& scene) {
  std::uint64_t n = 0;
  for (const SceneStats::File& f : scene.stats().files)
    if (f.kind == "volume") n += f.elements;
  return n;
}

}  // namespace pbvo::tools
