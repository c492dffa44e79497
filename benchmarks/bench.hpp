/// @file bench.hpp
/// @brief What the sections of pbvo-bench share: the run's mode, the workloads, the camera-ray
/// query set, scenes written for a workload with their timed renders, and the JSON the sections
/// return (their rows, written under their names into bench.json).
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pbvo/core/image.hpp"
#include "pbvo/core/math.hpp"
#include "pbvo/points/point_set.hpp"
#include "pbvo/render/render.hpp"
#include "pbvo/scene/scene.hpp"

namespace pbvo::bench {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

/// @brief Seconds from `t` to now.
double since(Clock::time_point t);

/// @brief The sizes of one run (--mode quick, standard or full).
struct Mode {
  std::string name;
  std::size_t queries;        // query set size
  int renderSize, bruteSize;  // render sizes (brute force at the smaller one when they differ)
  std::vector<std::size_t> scaling;
  bool table1;  // all of n = 10 .. 10^4
  std::vector<int> pmax;
  int errorSize;
};

/// @brief The mode called `name`; any name but "quick" and "full" is the standard run.
Mode modeFor(const std::string& name);

/// @brief Every registered structure, brute force first (the speedups divide by its time); not
/// `auto`, which only stands for one of the others.
const std::vector<std::string>& structures();

/// @brief A point cloud measured by the sections, with the file and radius a scene loads it by.
struct Workload {
  std::string name, file, radiusYaml;  // file as a scene would load it
  std::shared_ptr<const PointSet> points;
  std::string note;
};

/// @brief The peers' workload: one radius of influence for every point, and VTK's Gaussian
/// kernel of sharpness s, which equals Blinn's with beta = s^2 (benchmarks/vtk_peer.py).
inline constexpr double kPeerRadius = 0.004, kPeerSharpness = 2.0,
                        kPeerBeta = kPeerSharpness * kPeerSharpness;

/// @brief Every workload of a run.
struct Workloads {
  std::vector<Workload> table1;   // Table 1's clouds, sphere and ball per n
  std::vector<Workload> scaling;  // balls of constant density, n = Mode::scaling
  Workload bunny, skull, wild, peer;
  const Workload& sphere() const { return table1[table1.size() - 2]; }  // the largest of each
  const Workload& ball() const { return table1.back(); }
};

/// @brief Generates (seeded) or loads every workload; the generated ones and the skull's points
/// are written to `work` for the scenes to load. `data` is the project's data folder.
Workloads prepareWorkloads(const Mode& m, const std::string& data, const fs::path& work);

/// @brief Lattice samples (step r_min / 2) of 64 x 64 orthographic rays along -z through the
/// domain, `count` of them evenly in ray order (coherent, as a renderer queries).
std::vector<Vec3d> cameraSamples(const PointSet& ps, std::size_t count);

/// @brief A perspective camera looking along -z at the domain of `ps`, `size` pixels square.
std::string cameraYaml(const PointSet& ps, int size);

/// @brief Writes and loads dir/bench-scene.yaml: the workload's points with index `index` (empty:
/// no index key, as for field: delaunay in `extraObject`), rendered in `mode` at `size`²;
/// `extraObject` and `extraRender` are appended to the object's and the render's keys.
std::unique_ptr<Scene> sceneFor(const fs::path& dir, const Workload& w, const std::string& index,
                                const std::string& mode, int size,
                                const std::string& extraObject = "",
                                const std::string& extraRender = "");

/// @brief A render with its statistics and the scene's index build time.
struct Timed {
  Image image;
  RenderStats stats;
  double indexSeconds = 0;
};

/// @brief Renders `scene` with its own settings, changed by `adjust` if given.
Timed renderScene(const Scene& scene, const std::function<void(RenderSettings&)>& adjust = {});

/// @brief The brute-force render of (workload, mode, size), rendered once per run: these renders
/// dominate the run time, and the renders, Table 1 and Table 2 sections need the same ones.
const Timed& bruteRender(const fs::path& dir, const Workload& w, const std::string& mode, int size);

/// @brief {rmse, psnr, max_abs} of `im` against `ref` over every RGBA channel.
json imageError(const Image& ref, const Image& im);

/// @brief What every section gets: the mode, the output folder and the workloads.
struct Run {
  const Mode& mode;
  fs::path dir;  // the output folder
  const Workloads& w;
};

/// @brief The sections (bench.cpp lists them with what they measure): each returns its rows.
json indexesSection(const Run& r);
json rendersSection(const Run& r);
json table1Section(const Run& r);
json table2Section(const Run& r);
json errorSection(const Run& r);
json stiffSection(const Run& r);
json atlasSection(const Run& r);
json peersSection(const Run& r);
json delaunaySection(const Run& r);

}  // namespace pbvo::bench
