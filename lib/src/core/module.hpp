// Modules beside libpbvo, loaded on first use: the image codec (image_codec.hpp) and the VTK
// readers (vtk_module.hpp), each linking a library too heavy for every process to load. Private.
#pragma once

#include <string>

namespace pbvo::detail {

/// The address of the export `symbol` of `module`, a file in libpbvo's own folder, loaded with
/// dlopen (once per process: dlopen counts); null and `error` set when either is missing.
void* moduleSymbol(const char* module, const char* symbol, std::string& error);

}  // namespace pbvo::detail
