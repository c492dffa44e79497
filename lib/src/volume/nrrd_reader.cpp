// NRRD volumes (.nrrd, or .nhdr with a detached data file; raw, ascii, gzip or bzip2 encodings)
// through Teem's nrrd library, the format's own: three axes of one scalar each, converted to
// float; the voxel size from the space directions' lengths (or the axis spacings), and for
// frame: file the space directions and origin.
#include <teem/nrrd.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "pbvo/core/error.hpp"
#include "volume/reader_support.hpp"
#include "volume/volume_formats.hpp"
#include "volume/volume_impl.hpp"

namespace pbvo {

namespace {

struct NrrdFree {
  void operator()(Nrrd* n) const { nrrdNuke(n); }
};
using NrrdPtr = std::unique_ptr<Nrrd, NrrdFree>;

// The cause in Teem's error text of the last failed call (its "biff" message: a chain of
// "[nrrd] function: text" lines, the cause last), as one line.
std::string teemError() {
  char* e = biffGetDone(NRRD);
  std::string s = e ? e : "unknown error";
  std::free(e);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())))
    s.pop_back();
  if (const std::size_t last = s.rfind("[nrrd] "); last != std::string::npos) s = s.substr(last + 7);
  if (const std::size_t colon = s.find(": "); colon != std::string::npos) s = s.substr(colon + 2);
  for (char& c : s)
    if (c == '\n') c = ' ';
  return s;
}

// Axis a's step in the world: its space direction, else its spacing along axis a (1 if unset).
Vec3d axisStep(const Nrrd& n, int a) {
  const NrrdAxisInfo& axis = n.axis[a];
  if (n.spaceDim == 3 && std::isfinite(axis.spaceDirection[0]))
    return {axis.spaceDirection[0], axis.spaceDirection[1], axis.spaceDirection[2]};
  Vec3d step{0, 0, 0};
  step[a] = std::isfinite(axis.spacing) ? axis.spacing : 1.0;
  return step;
}

}  // namespace

void readNrrd(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume) {
  NrrdPtr in(nrrdNew());
  NrrdIoState* io = nrrdIoStateNew();
  nrrdIoStateSet(io, nrrdIoStateSkipData, AIR_TRUE);  // the header first: dims before any data
  const bool headerRead = nrrdLoad(in.get(), path.c_str(), io) == 0;
  nrrdIoStateNix(io);
  if (!headerRead) throw Error(FileLoc{path}, "Teem could not read the NRRD header: " + teemError());
  if (in->dim != 3)
    throw Error(FileLoc{path}, "a volume needs 3 axes of scalars, the file has " +
                                   std::to_string(in->dim) + " axes");
  std::array<std::int64_t, 3> dims{};
  for (int a = 0; a < 3; ++a)
    dims[a] = static_cast<std::int64_t>(in->axis[a].size);
  checkDims(path, dims, options);
  if (nrrdLoad(in.get(), path.c_str(), nullptr) != 0)
    throw Error(FileLoc{path}, "Teem could not read the NRRD data: " + teemError());
  NrrdPtr floats(nrrdNew());
  if (nrrdConvert(floats.get(), in.get(), nrrdTypeFloat) != 0)
    throw Error(FileLoc{path}, "Teem could not convert the voxels to float: " + teemError());
  DenseVolume d;
  d.dims = dims;
  const std::size_t n = static_cast<std::size_t>(dims[0] * dims[1] * dims[2]);
  d.values.resize(n);
  std::memcpy(d.values.data(), floats->data, n * sizeof(float));
  Vec3d step[3];
  for (int a = 0; a < 3; ++a)
    step[a] = axisStep(*in, a);
  d.voxelSize = voxelSizeOr(options, {length(step[0]), length(step[1]), length(step[2])});
  storeDense(std::move(d), path, options.nonFinite, volume);
  double m[4][4] = {{0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 1}};
  for (int r = 0; r < 3; ++r) {
    const double origin = in->spaceDim == 3 ? in->spaceOrigin[r] : NAN;
    m[r][3] = std::isfinite(origin) ? origin : 0.0;
    for (int c = 0; c < 3; ++c)
      m[r][c] = step[c][r];
  }
  setFrame(volume, m, "the NRRD space directions and origin");
}

}  // namespace pbvo
