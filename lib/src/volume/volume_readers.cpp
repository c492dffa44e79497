// Dense volume readers: NIfTI (nifti2 library), INRIMAGE-4 and raw. Each checks the header against
// the allocation limit and the file size before allocating. The INR reader is pbvo's own (through
// zlib, which reads .inr and .inr.gz alike): CGAL's ImageIO reports failures on stderr and
// allocates whatever a header claims.
#include <nifti2_io.h>
#include <unistd.h>
#include <zlib.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>

#include "pbvo/error.hpp"
#include "pbvo/format.hpp"
#include "volume/volume_impl.hpp"

namespace pbvo {

namespace {

std::size_t voxelBytes(VoxelType t) {
  switch (t) {
    case VoxelType::UInt8:
    case VoxelType::Int8:
      return 1;
    case VoxelType::UInt16:
    case VoxelType::Int16:
      return 2;
    case VoxelType::UInt32:
    case VoxelType::Int32:
    case VoxelType::Float32:
      return 4;
    case VoxelType::Float64:
      return 8;
  }
  return 0;
}

// Checks dims > 0 and their product against the limit; returns the voxel count.
std::uint64_t checkDims(const std::string& path, const std::array<std::int64_t, 3>& dims,
                        const VolumeLoadOptions& options) {
  long double n = 1;
  for (int a = 0; a < 3; ++a) {
    if (dims[a] < 1)
      throw Error(FileLoc{path}, "volume dimensions must be positive, got " +
                                     std::to_string(dims[0]) + " x " + std::to_string(dims[1]) +
                                     " x " + std::to_string(dims[2]));
    n *= static_cast<long double>(dims[a]);
  }
  if (n > static_cast<long double>(options.maxVoxels))
    throw Error(FileLoc{path}, "volume of " + std::to_string(dims[0]) + " x " +
                                   std::to_string(dims[1]) + " x " + std::to_string(dims[2]) +
                                   " voxels exceeds the limit of " +
                                   std::to_string(options.maxVoxels) + " voxels");
  return static_cast<std::uint64_t>(n);
}

template <class T>
void convert(const unsigned char* bytes, std::size_t n, bool swap, std::vector<float>& out) {
  out.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, bytes + i * sizeof(T), sizeof(T));
    if (swap) std::reverse(b, b + sizeof(T));
    T v;
    std::memcpy(&v, b, sizeof(T));
    out[i] = static_cast<float>(v);
  }
}

void convertVoxels(const unsigned char* bytes, std::size_t n, VoxelType type, bool bigEndian,
                   std::vector<float>& out) {
  const bool swap = bigEndian != (std::endian::native == std::endian::big);
  switch (type) {
    case VoxelType::UInt8:
      return convert<std::uint8_t>(bytes, n, swap, out);
    case VoxelType::Int8:
      return convert<std::int8_t>(bytes, n, swap, out);
    case VoxelType::UInt16:
      return convert<std::uint16_t>(bytes, n, swap, out);
    case VoxelType::Int16:
      return convert<std::int16_t>(bytes, n, swap, out);
    case VoxelType::UInt32:
      return convert<std::uint32_t>(bytes, n, swap, out);
    case VoxelType::Int32:
      return convert<std::int32_t>(bytes, n, swap, out);
    case VoxelType::Float32:
      return convert<float>(bytes, n, swap, out);
    case VoxelType::Float64:
      return convert<double>(bytes, n, swap, out);
  }
}

Vec3d voxelSizeOr(const VolumeLoadOptions& options, const Vec3d& fromFile) {
  return options.voxelSize ? *options.voxelSize : fromFile;
}

struct GzCloser {
  void operator()(gzFile f) const { gzclose(f); }
};
using GzFile = std::unique_ptr<std::remove_pointer_t<gzFile>, GzCloser>;

bool isGzip(const std::string& path) {
  std::ifstream is(path, std::ios::binary);
  unsigned char magic[2] = {0, 0};
  is.read(reinterpret_cast<char*>(magic), 2);
  return is && magic[0] == 0x1f && magic[1] == 0x8b;
}

}  // namespace

DenseVolume readRaw(const std::string& path, const RawLayout& layout,
                    const VolumeLoadOptions& options) {
  const std::uint64_t n = checkDims(path, layout.dims, options);
  const std::uint64_t bytes = n * voxelBytes(layout.type);
  const std::uintmax_t size = std::filesystem::file_size(path);
  if (size < layout.offset || size - layout.offset < bytes)
    throw Error(FileLoc{path},
                "truncated raw volume: " + std::to_string(layout.dims[0]) + " x " +
                    std::to_string(layout.dims[1]) + " x " + std::to_string(layout.dims[2]) +
                    " voxels need " + std::to_string(bytes) + " bytes after offset " +
                    std::to_string(layout.offset) + ", the file has " + std::to_string(size));
  std::ifstream is(path, std::ios::binary);
  is.seekg(static_cast<std::streamoff>(layout.offset));
  std::vector<unsigned char> buffer(bytes);
  is.read(reinterpret_cast<char*>(buffer.data()), static_cast<std::streamsize>(bytes));
  if (!is) throw Error(FileLoc{path}, "read error");
  DenseVolume d;
  d.dims = layout.dims;
  d.format = "raw";
  d.voxelSize = voxelSizeOr(options, {1, 1, 1});
  convertVoxels(buffer.data(), n, layout.type, layout.bigEndian, d.values);
  return d;
}

DenseVolume readInr(const std::string& path, const VolumeLoadOptions& options) {
  const FileLoc where{path};
  GzFile f(gzopen(path.c_str(), "rb"));
  if (!f) throw Error(where, "cannot open the file");
  // The header is text in blocks of 256 bytes ending with "##}\n".
  std::string header;
  constexpr int kMaxBlocks = 64;
  for (int block = 0; block < kMaxBlocks && header.find("##}") == std::string::npos; ++block) {
    char buf[256];
    const int got = gzread(f.get(), buf, sizeof buf);
    if (got != static_cast<int>(sizeof buf)) throw Error(where, "truncated INR header");
    header.append(buf, sizeof buf);
    if (block == 0 && header.rfind("#INRIMAGE-4#{", 0) != 0)
      throw Error(FileLoc{path, 1, 1}, "not an INR file (expected #INRIMAGE-4#{)");
  }
  if (header.find("##}") == std::string::npos)
    throw Error(where, "INR header has no ##} terminator");
  std::array<std::int64_t, 3> dims{0, 0, 0};
  std::int64_t vdim = 1;
  std::string type, cpu = "decm";
  int pixsize = 0;
  Vec3d voxel{1, 1, 1};
  std::istringstream lines(header.substr(0, header.find("##}")));
  std::string line;
  int lineNo = 0;
  while (std::getline(lines, line)) {
    ++lineNo;
    const auto eq = line.find('=');
    if (lineNo == 1 || line.empty() || line[0] == '#' || eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    auto integer = [&](std::int64_t& out) {
      double v = 0;
      if (!parseDouble(value, v) || v != std::floor(v) || std::fabs(v) > 9e15)
        throw Error(FileLoc{path, lineNo, static_cast<int>(eq) + 2},
                    key + " must be an integer, got '" + value + "'");
      out = static_cast<std::int64_t>(v);
    };
    auto real = [&](double& out) {
      if (!parseDouble(value, out))
        throw Error(FileLoc{path, lineNo, static_cast<int>(eq) + 2},
                    key + " must be a number, got '" + value + "'");
    };
    if (key == "XDIM")
      integer(dims[0]);
    else if (key == "YDIM")
      integer(dims[1]);
    else if (key == "ZDIM")
      integer(dims[2]);
    else if (key == "VDIM")
      integer(vdim);
    else if (key == "TYPE")
      type = value;
    else if (key == "CPU")
      cpu = value;
    else if (key == "VX")
      real(voxel.x);
    else if (key == "VY")
      real(voxel.y);
    else if (key == "VZ")
      real(voxel.z);
    else if (key == "PIXSIZE") {
      std::int64_t bits = 0;
      const std::string number = value.substr(0, value.find(' '));
      double v = 0;
      if (!parseDouble(number, v))
        throw Error(FileLoc{path, lineNo, static_cast<int>(eq) + 2}, "bad PIXSIZE '" + value + "'");
      bits = static_cast<std::int64_t>(v);
      pixsize = static_cast<int>(bits);
    }
  }
  if (vdim != 1)
    throw Error(where, "only scalar INR images are supported (VDIM=" + std::to_string(vdim) + ")");
  VoxelType vt;
  if (type == "float" && pixsize == 32)
    vt = VoxelType::Float32;
  else if (type == "float" && pixsize == 64)
    vt = VoxelType::Float64;
  else if (type == "unsigned fixed" && pixsize == 8)
    vt = VoxelType::UInt8;
  else if (type == "unsigned fixed" && pixsize == 16)
    vt = VoxelType::UInt16;
  else if (type == "unsigned fixed" && pixsize == 32)
    vt = VoxelType::UInt32;
  else if (type == "signed fixed" && pixsize == 8)
    vt = VoxelType::Int8;
  else if (type == "signed fixed" && pixsize == 16)
    vt = VoxelType::Int16;
  else if (type == "signed fixed" && pixsize == 32)
    vt = VoxelType::Int32;
  else
    throw Error(
        where, "unsupported INR voxel type '" + type + "' with PIXSIZE " + std::to_string(pixsize));
  bool bigEndian;
  if (cpu == "decm" || cpu == "alpha" || cpu == "pc")
    bigEndian = false;
  else if (cpu == "sun" || cpu == "sgi")
    bigEndian = true;
  else
    throw Error(where, "unknown INR CPU '" + cpu + "' (expected decm, alpha, pc, sun or sgi)");
  const std::uint64_t n = checkDims(path, dims, options);
  const std::uint64_t bytes = n * voxelBytes(vt);
  if (!isGzip(path)) {
    const std::uintmax_t size = std::filesystem::file_size(path);
    if (size < header.size() + bytes)
      throw Error(where, "truncated INR file: " + std::to_string(n) + " voxels need " +
                             std::to_string(bytes) + " bytes after the header, the file has " +
                             std::to_string(size - header.size()));
  }
  std::vector<unsigned char> buffer(bytes);
  std::uint64_t done = 0;
  while (done < bytes) {
    const unsigned chunk = static_cast<unsigned>(std::min<std::uint64_t>(bytes - done, 1u << 30));
    const int got = gzread(f.get(), buffer.data() + done, chunk);
    if (got <= 0) break;
    done += static_cast<std::uint64_t>(got);
  }
  if (done < bytes)
    throw Error(where, "truncated INR data: expected " + std::to_string(bytes) + " bytes, got " +
                           std::to_string(done));
  DenseVolume d;
  d.dims = dims;
  d.format = "inr";
  d.voxelSize = voxelSizeOr(options, voxel);
  convertVoxels(buffer.data(), n, vt, bigEndian, d.values);
  return d;
}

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

DenseVolume readNifti(const std::string& path, const VolumeLoadOptions& options) {
  const FileLoc where{path};
  nifti_set_debug_level(0);
  struct Free {
    void operator()(nifti_image* p) const { nifti_image_free(p); }
  };
  CapturedStderr nifti;
  std::unique_ptr<nifti_image, Free> nim(nifti_image_read(path.c_str(), 0));
  if (!nim) {
    const std::string reason = nifti.first();
    throw Error(where, "not a readable NIfTI file (bad or truncated header" +
                           (reason.empty() ? std::string() : ": " + reason) + ")");
  }
  const std::array<std::int64_t, 3> dims{nim->nx, nim->ny, std::max<std::int64_t>(nim->nz, 1)};
  const std::uint64_t n = checkDims(path, dims, options);
  VoxelType vt;
  switch (nim->datatype) {
    case DT_UINT8:
      vt = VoxelType::UInt8;
      break;
    case DT_INT8:
      vt = VoxelType::Int8;
      break;
    case DT_UINT16:
      vt = VoxelType::UInt16;
      break;
    case DT_INT16:
      vt = VoxelType::Int16;
      break;
    case DT_UINT32:
      vt = VoxelType::UInt32;
      break;
    case DT_INT32:
      vt = VoxelType::Int32;
      break;
    case DT_FLOAT32:
      vt = VoxelType::Float32;
      break;
    case DT_FLOAT64:
      vt = VoxelType::Float64;
      break;
    default:
      throw Error(
          where, std::string("unsupported NIfTI datatype ") + nifti_datatype_string(nim->datatype));
  }
  if (nifti_image_load(nim.get()) != 0 || !nim->data) {
    const std::string reason = nifti.first();
    throw Error(where, "truncated or unreadable NIfTI voxel data" +
                           (reason.empty() ? std::string() : " (" + reason + ")"));
  }
  DenseVolume d;
  d.dims = dims;
  d.format = "nifti";
  // The first 3D volume; nifti2 has already swapped the bytes to the native order.
  convertVoxels(static_cast<const unsigned char*>(nim->data), n, vt,
                std::endian::native == std::endian::big, d.values);
  if (nim->scl_slope != 0 && std::isfinite(nim->scl_slope) && std::isfinite(nim->scl_inter) &&
      !(nim->scl_slope == 1 && nim->scl_inter == 0))
    for (float& v : d.values)
      v = static_cast<float>(v * nim->scl_slope + nim->scl_inter);
  auto spacing = [](double v) { return std::isfinite(v) && v > 0 ? v : 1.0; };
  d.voxelSize = voxelSizeOr(options, {spacing(std::fabs(nim->dx)), spacing(std::fabs(nim->dy)),
                                      spacing(std::fabs(nim->dz))});
  return d;
}

}  // namespace pbvo
