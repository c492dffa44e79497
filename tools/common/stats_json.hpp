// The --stats JSON of the tools: one layout for cvg-render, pbvo-probe and pbvo-extract
// (docs/stats.md). Each tool fills its sections with these helpers and writes them with
// writeStats, which adds what every tool reports.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pbvo/scene/scene.hpp"

namespace pbvo::tools {

/// @brief The `index` section: {"built": [...]}, one entry per structure built (its IndexStats,
/// the file of its points and the scene objects using it).
nlohmann::json indexSection(const std::vector<SceneStats::Index>& built);

/// @brief The `scene` section: files loaded, reachable and unreachable objects, terminal
/// instances, warnings, bounds.
nlohmann::json sceneSection(const Scene& scene);
/// What a point file states about its points (PointSet::metadata) as a JSON object.
nlohmann::json metadataJson(const PointMetadata& metadata);

/// @brief The timings of loading a scene: parse_seconds, load_seconds, index_build_seconds.
nlohmann::json sceneTimings(const SceneStats& stats);

/// @brief The scene's evaluation counters as `work` entries (the same names in every tool).
nlohmann::json sceneWork(const SceneCounters& counters);

/// @brief The process's peak resident memory so far (getrusage).
std::size_t peakMemoryBytes();

/// @brief `sections` with what every tool reports added: tool, version, threads,
/// peak_memory_bytes and timings.total_seconds.
nlohmann::json withToolStats(const char* tool, nlohmann::json sections);

/// @brief Writes withToolStats(tool, sections) to `path` (atomically).
void writeStats(const std::string& path, const char* tool, nlohmann::json sections);

}  // namespace pbvo::tools
