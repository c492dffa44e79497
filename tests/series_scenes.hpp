// Test support: a time series of small point clouds (CSV snapshots of a deforming sphere) and
// the scene that renders it, for the movie tests of one process and of MPI ranks.
#pragma once

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

namespace pbvo::test {

// Snapshot k of a deforming cloud: 300 points on a sphere of radius 0.4 + 0.05 k, stretched in x
// by 1 + 0.2 k.
inline void writeSnapshot(const std::filesystem::path& path, int k) {
  std::ofstream os(path);
  os << "x,y,z\n";
  const int n = 300;
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z), phi = 2.399963 * i;
    const double radius = 0.4 + 0.05 * k;
    os << radius * r * std::cos(phi) * (1 + 0.2 * k) << "," << radius * r * std::sin(phi) << ","
       << radius * z << "\n";
  }
}

// A scene of one points object whose file is `file` (a name, a {frame} pattern or a YAML list),
// with an animation of `frames` frames (none for 0) and a still camera.
inline std::string seriesScene(const std::string& file, int frames) {
  const std::string quoted = file[0] == '[' ? file : "'" + file + "'";  // {frame} in flow YAML
  return "objects:\n  gas: {type: points, file: " + quoted +
         ", radius: 0.12, opacity: [[0, 0], [1, 0.4]], color: [0.9, 0.6, 0.3]}\n"
         "scene: gas\n"
         "camera: {eye: [0, 0.3, 3], at: [0, 0, 0], up: [0, 1, 0], fov: 40, width: 32, height: 24}\n"
         "render: {step: 0.02}\n" +
         (frames > 0 ? "animation: {frames: " + std::to_string(frames) + "}\n" : std::string());
}

}  // namespace pbvo::test
