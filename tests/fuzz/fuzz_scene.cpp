// libFuzzer harness: scene files (YAML/JSON reader, object specs, references, nesting).
#include "fuzz_input.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/scene/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = pbvo::fuzz::writeInput(data, size, ".yaml");
  pbvo::SceneOptions options;
  options.maxVoxels = std::uint64_t{1} << 22;  // keep procedural rasters and volumes small
  options.indexMemoryLimit = std::size_t{64} << 20;
  try {
    pbvo::Scene::load(path, options);
  } catch (const pbvo::Error&) {
  }
  return 0;
}
