// libFuzzer harness: volume headers and data (INR, NIfTI, .vdb, raw); the first byte picks one.
#include "fuzz_input.hpp"
#include "pbvo/error.hpp"
#include "pbvo/volume.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 6) return 0;
  static const char* const kExtensions[] = {".inr", ".nii", ".vdb", ".raw", ".inr.gz", ".nii.gz"};
  const int kind = data[0] % 6;
  pbvo::VolumeLoadOptions options;
  options.maxVoxels = std::uint64_t{1} << 22;
  if (kind == 3) {  // raw: the next bytes give the layout
    pbvo::RawLayout raw;
    raw.dims = {data[1] % 17, data[2] % 17, data[3] % 17};
    raw.type = static_cast<pbvo::VoxelType>(data[4] % 8);
    raw.bigEndian = data[5] & 1;
    raw.offset = data[5] >> 1;
    options.raw = raw;
  }
  const std::string path = pbvo::fuzz::writeInput(data + 6, size - 6, kExtensions[kind]);
  try {
    pbvo::VolumeData::load(path, options);
  } catch (const pbvo::Error&) {
  }
  return 0;
}
