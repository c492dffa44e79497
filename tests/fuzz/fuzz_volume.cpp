// libFuzzer harness: volume headers and data in every registered format that pbvo parses itself
// (VolumeFormat::library empty: VTK's and Teem's parsers are theirs). The first byte picks the
// format (byte % formats) and, for a format with several endings, the ending ((byte / formats) %
// endings): with the rows inr, nifti, vdb, raw, the selectors 0-5 mean what they meant
// before the registry (0 .inr, 1 .nii, 2 .vdb, 3 raw, 4 .inr.gz, 5 .nii.gz), as the seeds of
// scripts/fuzz expect; a new row moves the selectors from 4 up (its seeds' first bytes then need
// the new values). For raw, the next five bytes give the layout; for the other formats the
// second byte's low bit picks non_finite: background, and the file's frame is asked for.
#include "fuzz_input.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/volume/volume.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 6) return 0;
  static const std::vector<pbvo::VolumeFormat> formats = [] {
    std::vector<pbvo::VolumeFormat> own;
    for (const pbvo::VolumeFormat& f : pbvo::volumeFormats())
      if (f.library.empty()) own.push_back(f);
    return own;
  }();
  const pbvo::VolumeFormat& format = formats[data[0] % formats.size()];
  pbvo::VolumeLoadOptions options;
  options.maxVoxels = std::uint64_t{1} << 22;
  std::string ending = ".raw";
  if (format.endings.empty()) {
    pbvo::RawLayout raw;
    raw.dims = {data[1] % 17, data[2] % 17, data[3] % 17};
    raw.type = static_cast<pbvo::VoxelType>(data[4] % 8);
    raw.bigEndian = data[5] & 1;
    raw.offset = data[5] >> 1;
    options.raw = raw;
  } else {
    ending = format.endings[(data[0] / formats.size()) % format.endings.size()];
    options.nonFinite = (data[1] & 1) ? pbvo::NonFinite::Background : pbvo::NonFinite::Refuse;
  }
  const std::string path = pbvo::fuzz::writeInput(data + 6, size - 6, ending);
  try {
    (void)pbvo::VolumeData::load(path, options)->fileFrame();  // an Error when not affine
  } catch (const pbvo::Error&) {
  }
  return 0;
}
