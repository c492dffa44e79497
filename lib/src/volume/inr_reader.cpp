// The INR format: INRIMAGE-4 (as in CGAL's data), plain or gzip-compressed. pbvo's own reader
// (through zlib, which reads .inr and .inr.gz alike): CGAL's ImageIO reports failures on stderr
// and allocates whatever a header claims. The header is checked against the allocation limit and
// the file size before allocating.
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string_view>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "volume/reader_support.hpp"
#include "volume/volume_formats.hpp"

namespace pbvo {

namespace {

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

// The INR voxel types read: TYPE= and PIXSIZE= (bits).
struct InrType {
  std::string_view type;
  int pixsize;
  VoxelType voxelType;
};
constexpr InrType kInrTypes[] = {
    {"float", 32, VoxelType::Float32},         {"float", 64, VoxelType::Float64},
    {"unsigned fixed", 8, VoxelType::UInt8},   {"unsigned fixed", 16, VoxelType::UInt16},
    {"unsigned fixed", 32, VoxelType::UInt32}, {"signed fixed", 8, VoxelType::Int8},
    {"signed fixed", 16, VoxelType::Int16},    {"signed fixed", 32, VoxelType::Int32}};

}  // namespace

void readInr(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume) {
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
  Vec3d voxel{1, 1, 1}, origin{0, 0, 0}, rotation{0, 0, 0};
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
    else if (key == "TX" || key == "TY" || key == "TZ")
      real(origin[key[1] - 'X']);
    else if (key == "RX" || key == "RY" || key == "RZ")
      real(rotation[key[1] - 'X']);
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
  const auto stored = std::find_if(std::begin(kInrTypes), std::end(kInrTypes), [&](const auto& t) {
    return t.type == type && t.pixsize == pixsize;
  });
  if (stored == std::end(kInrTypes))
    throw Error(
        where, "unsupported INR voxel type '" + type + "' with PIXSIZE " + std::to_string(pixsize));
  const VoxelType vt = stored->voxelType;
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
  d.voxelSize = voxelSizeOr(options, voxel);
  convertVoxels(buffer.data(), n, vt, bigEndian, d.values);
  storeDense(std::move(d), path, options.nonFinite, volume);
  if (rotation != Vec3d{0, 0, 0}) {
    setFrameIssue(volume,
                  "the rotation RX/RY/RZ of the INR header is not applied: frame: file needs a "
                  "file without one");
  } else {
    const double m[4][4] = {{voxel.x, 0, 0, origin.x},
                            {0, voxel.y, 0, origin.y},
                            {0, 0, voxel.z, origin.z},
                            {0, 0, 0, 1}};
    setFrame(volume, m, "the INR voxel size and origin");
  }
}

}  // namespace pbvo
