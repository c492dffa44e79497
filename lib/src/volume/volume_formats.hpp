// The volume format registry with its readers: VolumeData::load dispatches through it and
// volumeFormats() (volume.hpp) lists it. Private: a reader fills a VolumeData::Impl.
#pragma once

#include <string>
#include <vector>

#include "pbvo/volume/volume.hpp"

namespace pbvo {

/// Reads `path` into `volume`: grid, domain, dims, voxel size and value range (VolumeData::load
/// sets the source and the format name). @throws Error naming the file.
using VolumeReader = void (*)(const std::string& path, const VolumeLoadOptions& options,
                              VolumeData::Impl& volume);

/// One row of the registry: a format and the function that reads it.
struct VolumeFormatReader {
  VolumeFormat format;
  VolumeReader read;
};

/// The registry (volume_formats.cpp), in the order of volumeFormats().
const std::vector<VolumeFormatReader>& volumeFormatReaders();

/// The row that reads `path`: the raw row (the one without endings) when options.raw is set, else
/// the first row with an ending of `path` (ignoring case).
/// @throws Error naming the file and listing the registered endings.
const VolumeFormatReader& volumeFormatFor(const std::string& path,
                                          const VolumeLoadOptions& options);

// The readers, one file each (inr_reader.cpp, nifti_reader.cpp, vdb_reader.cpp, raw_reader.cpp).
void readInr(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume);
void readNifti(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume);
void readVdb(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume);
/// Reads the layout in options.raw.
void readRaw(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume);

}  // namespace pbvo
