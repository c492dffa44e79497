// The volume formats' readers and the choice of one for a file: VolumeData::load dispatches
// through the registry volumeFormats() (volume.hpp, rows in volume_formats.cpp). Private: a reader
// fills a VolumeData::Impl.
#pragma once

#include <string>

#include "pbvo/volume/volume.hpp"

namespace pbvo {

/// The row that reads `path`: the raw row (the one without endings) when options.raw is set, else
/// the first row with an ending of `path` (ignoring case).
/// @throws Error naming the file and listing the registered endings.
const VolumeFormat& volumeFormatFor(const std::string& path, const VolumeLoadOptions& options);

// The readers (VolumeFormat::read), one file each (inr_reader.cpp, nifti_reader.cpp,
// vdb_reader.cpp, raw_reader.cpp).
void readInr(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume);
void readNifti(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume);
void readVdb(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume);
/// Reads the layout in options.raw.
void readRaw(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume);
/// .nrrd/.nhdr through Teem (nrrd_reader.cpp).
void readNrrd(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume);
/// A multi-page TIFF through the image codec module (tiff_reader.cpp).
void readTiffStack(const std::string& path, const VolumeLoadOptions& options,
                   VolumeData::Impl& volume);
/// .vti, .vtk, .mha/.mhd through the VTK reader module (vtk_reader.cpp).
void readVtkVolume(const std::string& path, const VolumeLoadOptions& options,
                   VolumeData::Impl& volume);

}  // namespace pbvo
