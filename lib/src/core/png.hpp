// pbvo's PNG encoder for 8-bit RGBA images (what writeImage and cvg-view send): the PNG container
// (RFC 2083: signature, IHDR, one IDAT, IEND) around a zlib stream from libdeflate. OpenImageIO
// writes PNG through libpng and zlib: 36.7 ms for a 512² frame at its defaults, 8.7 ms at zlib's
// level 1 without row filters; libdeflate's level 1 deflates the same unfiltered rows in 3.6 ms
// (zlib's level 1: 7.6 ms, a larger stream), which brings cvg-view's cost of sending a frame
// within its 10 ms (docs/viewer.md). Private to core/.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace pbvo::detail {

/// The PNG file of a width × height image of 8-bit RGBA samples, which fill(rows, stride) writes,
/// row y (top first) at rows + y·stride; every row unfiltered (filter type 0), deflated at
/// libdeflate's level 1.
std::string encodePngRgba8(int width, int height,
                           const std::function<void(unsigned char* rows, std::size_t stride)>& fill);

}  // namespace pbvo::detail
