// libFuzzer harness: point-file loaders; the first byte picks PLY, XYZ, OFF, CSV, PCD or LAS.
#include "fuzz_input.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/points/point_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const char* const kExtensions[] = {".ply", ".xyz", ".off", ".csv", ".pcd", ".las"};
  const std::string path = pbvo::fuzz::writeInput(data + 1, size - 1, kExtensions[data[0] % 6]);
  try {
    pbvo::loadPointSet(path, pbvo::PointLoadOptions{});
  } catch (const pbvo::Error&) {
  }
  return 0;
}
