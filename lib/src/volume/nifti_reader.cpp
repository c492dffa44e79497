// The NIfTI format: NIfTI-1/2 through the nifti2 library, the header checked against the
// allocation limit before the voxels are loaded.
#include <nifti2_io.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "pbvo/core/error.hpp"
#include "volume/reader_support.hpp"
#include "volume/volume_formats.hpp"

namespace pbvo {

namespace {

// The nifti2 library prints some errors to stderr whatever its debug level; while it runs, file
// descriptor 2 goes to a temporary file (under a mutex: NIfTI reads are serialised), so that the
// tools print one line and the reason ends up in the Error.
class CapturedStderr {
 public:
  CapturedStderr() : lock_(mutex()) {
    std::fflush(stderr);
    file_ = std::tmpfile();
    saved_ = file_ ? ::dup(2) : -1;
    if (saved_ >= 0) ::dup2(::fileno(file_), 2);
  }
  ~CapturedStderr() {
    restore();
    if (file_) std::fclose(file_);
  }
  CapturedStderr(const CapturedStderr&) = delete;
  CapturedStderr& operator=(const CapturedStderr&) = delete;

  /// The first line written, without nifti's "** ERROR: " prefix.
  std::string first() {
    restore();
    if (!file_) return {};
    std::rewind(file_);
    char line[512] = {};
    if (!std::fgets(line, sizeof line, file_)) return {};
    std::string text(line);
    if (!text.empty() && text.back() == '\n') text.pop_back();
    for (const char* prefix : {"** ERROR: ", "** ERROR (", "** "})
      if (text.rfind(prefix, 0) == 0) {
        text.erase(0, std::strlen(prefix));
        break;
      }
    return text;
  }

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  void restore() {
    if (saved_ < 0) return;
    std::fflush(stderr);
    ::dup2(saved_, 2);
    ::close(saved_);
    saved_ = -1;
  }

  std::lock_guard<std::mutex> lock_;
  std::FILE* file_ = nullptr;
  int saved_ = -1;
};

// The NIfTI datatypes read, and their voxel types.
constexpr std::pair<int, VoxelType> kNiftiTypes[] = {
    {DT_UINT8, VoxelType::UInt8},     {DT_INT8, VoxelType::Int8},
    {DT_UINT16, VoxelType::UInt16},   {DT_INT16, VoxelType::Int16},
    {DT_UINT32, VoxelType::UInt32},   {DT_INT32, VoxelType::Int32},
    {DT_FLOAT32, VoxelType::Float32}, {DT_FLOAT64, VoxelType::Float64}};

struct NiftiFree {
  void operator()(nifti_image* p) const { nifti_image_free(p); }
};
using NiftiImage = std::unique_ptr<nifti_image, NiftiFree>;

// The header, read by nifti2 while `nifti` captures what it prints (the reason of a failure).
NiftiImage readHeader(const std::string& path, CapturedStderr& nifti) {
  NiftiImage nim(nifti_image_read(path.c_str(), 0));
  if (!nim) {
    const std::string reason = nifti.first();
    throw Error(FileLoc{path}, "not a readable NIfTI file (bad or truncated header" +
                                   (reason.empty() ? std::string() : ": " + reason) + ")");
  }
  return nim;
}

VoxelType voxelTypeOf(const nifti_image& nim, const std::string& path) {
  const auto type = std::find_if(std::begin(kNiftiTypes), std::end(kNiftiTypes),
                                 [&](const auto& t) { return t.first == nim.datatype; });
  if (type == std::end(kNiftiTypes))
    throw Error(FileLoc{path},
                std::string("unsupported NIfTI datatype ") + nifti_datatype_string(nim.datatype));
  return type->second;
}

// The first `bytes` bytes of voxel data. Read here, not with nifti_image_load: that sets NaN and
// inf float voxels to 0 without a word (nifti_read_buffer), which would hide them from
// VolumeLoadOptions::nonFinite.
std::vector<unsigned char> readVoxelBytes(const nifti_image& nim, const std::string& path,
                                          std::uint64_t bytes) {
  std::vector<unsigned char> buffer(bytes);
  std::uint64_t done = 0;
  if (znzFile fp = znzopen(nim.iname, "rb", nifti_is_gzfile(nim.iname)); !znz_isnull(fp)) {
    if (znzseek(fp, static_cast<znz_off_t>(nim.iname_offset), SEEK_SET) >= 0)
      while (done < bytes) {
        const std::size_t got =
            znzread(buffer.data() + done, 1, std::min<std::uint64_t>(bytes - done, 1u << 30), fp);
        if (got == 0) break;
        done += got;
      }
    znzclose(fp);
  }
  if (done < bytes)
    throw Error(FileLoc{path}, "truncated or unreadable NIfTI voxel data: expected " +
                                   std::to_string(bytes) + " bytes, read " + std::to_string(done));
  return buffer;
}

// scl_slope and scl_inter applied, unless they are the identity or unusable.
void applyScaling(const nifti_image& nim, std::vector<float>& values) {
  if (nim.scl_slope != 0 && std::isfinite(nim.scl_slope) && std::isfinite(nim.scl_inter) &&
      !(nim.scl_slope == 1 && nim.scl_inter == 0))
    for (float& v : values)
      v = static_cast<float>(v * nim.scl_slope + nim.scl_inter);
}

// The file's placement by the NIfTI rules: the sform when its code is set, else the qform (which
// nifti2 has turned into qto_xyz from the quaternion, pixdim and qfac), else method 1,
// diag(pixdim).
void setNiftiFrame(const nifti_image& nim, const Vec3d& pixdim, VolumeData::Impl& volume) {
  double m[4][4] = {{pixdim.x, 0, 0, 0}, {0, pixdim.y, 0, 0}, {0, 0, pixdim.z, 0}, {0, 0, 0, 1}};
  if (nim.sform_code > 0 || nim.qform_code > 0) {
    const nifti_dmat44& x = nim.sform_code > 0 ? nim.sto_xyz : nim.qto_xyz;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        m[r][c] = x.m[r][c];
  }
  setFrame(volume, m,
           nim.sform_code > 0   ? "the sform"
           : nim.qform_code > 0 ? "the qform"
                                : "pixdim");
}

}  // namespace

void readNifti(const std::string& path, const VolumeLoadOptions& options,
               VolumeData::Impl& volume) {
  nifti_set_debug_level(0);
  CapturedStderr nifti;
  const NiftiImage nim = readHeader(path, nifti);
  const std::array<std::int64_t, 3> dims{nim->nx, nim->ny, std::max<std::int64_t>(nim->nz, 1)};
  const std::uint64_t n = checkDims(path, dims, options);
  const VoxelType vt = voxelTypeOf(*nim, path);
  const std::vector<unsigned char> buffer = readVoxelBytes(*nim, path, n * voxelBytes(vt));
  DenseVolume d;
  d.dims = dims;
  // The first 3D volume, in the file's byte order (nifti2 found it from the header's sizeof_hdr).
  const bool nativeOrder = nim->byteorder == nifti_short_order();
  convertVoxels(buffer.data(), n, vt, nativeOrder == (std::endian::native == std::endian::big),
                d.values);
  applyScaling(*nim, d.values);
  auto spacing = [](double v) { return std::isfinite(v) && v > 0 ? v : 1.0; };
  const Vec3d pixdim{spacing(std::fabs(nim->dx)), spacing(std::fabs(nim->dy)),
                     spacing(std::fabs(nim->dz))};
  d.voxelSize = voxelSizeOr(options, pixdim);
  storeDense(std::move(d), path, options.nonFinite, volume);
  setNiftiFrame(*nim, pixdim, volume);
}

}  // namespace pbvo
