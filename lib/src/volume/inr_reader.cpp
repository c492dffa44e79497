// The INR format: INRIMAGE-4 (as in CGAL's data), plain or gzip-compressed. pbvo's own reader
// (through zlib, which reads .inr and .inr.gz alike): CGAL's ImageIO reports failures on stderr
// and allocates whatever a header claims. The header is checked against the allocation limit and
// the file size before allocating.
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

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

// The fields of an INR header that the reader uses, with their defaults.
struct InrHeader {
  std::size_t bytes = 0;  ///< the header's size in the file: whole 256-byte blocks
  std::array<std::int64_t, 3> dims{0, 0, 0};
  std::int64_t vdim = 1;
  std::string type, cpu = "decm";
  int pixsize = 0;
  Vec3d voxel{1, 1, 1}, origin{0, 0, 0}, rotation{0, 0, 0};
};

// The header text up to its "##}" terminator, read in blocks of 256 bytes (at most 64).
std::string readHeaderText(gzFile f, const std::string& path) {
  const FileLoc where{path};
  std::string header;
  constexpr int kMaxBlocks = 64;
  for (int block = 0; block < kMaxBlocks && header.find("##}") == std::string::npos; ++block) {
    char buf[256];
    const int got = gzread(f, buf, sizeof buf);
    if (got != static_cast<int>(sizeof buf)) throw Error(where, "truncated INR header");
    header.append(buf, sizeof buf);
    if (block == 0 && header.rfind("#INRIMAGE-4#{", 0) != 0)
      throw Error(FileLoc{path, 1, 1}, "not an INR file (expected #INRIMAGE-4#{)");
  }
  if (header.find("##}") == std::string::npos)
    throw Error(where, "INR header has no ##} terminator");
  return header;
}

// One KEY=value line of the header into `h`; `at` is where the value starts (for messages).
// Keys the reader does not use are skipped.
void parseHeaderLine(const std::string& key, const std::string& value, const FileLoc& at,
                     InrHeader& h) {
  auto integer = [&](std::int64_t& out) {
    double v = 0;
    if (!parseDouble(value, v) || v != std::floor(v) || std::fabs(v) > 9e15)
      throw Error(at, key + " must be an integer, got '" + value + "'");
    out = static_cast<std::int64_t>(v);
  };
  auto real = [&](double& out) {
    if (!parseDouble(value, out)) throw Error(at, key + " must be a number, got '" + value + "'");
  };
  if (key == "XDIM" || key == "YDIM" || key == "ZDIM")
    integer(h.dims[key[0] - 'X']);
  else if (key == "VDIM")
    integer(h.vdim);
  else if (key == "TYPE")
    h.type = value;
  else if (key == "CPU")
    h.cpu = value;
  else if (key == "VX" || key == "VY" || key == "VZ")
    real(h.voxel[key[1] - 'X']);
  else if (key == "TX" || key == "TY" || key == "TZ")
    real(h.origin[key[1] - 'X']);
  else if (key == "RX" || key == "RY" || key == "RZ")
    real(h.rotation[key[1] - 'X']);
  else if (key == "PIXSIZE") {  // "32 bits": the number before the unit
    double v = 0;
    // A size in bits: an integer of at most 64 (checked before the conversion, which a huge or
    // fractional number would make undefined or wrong; found by fuzz_volume).
    if (!parseDouble(value.substr(0, value.find(' ')), v) || !(v >= 0 && v <= 64) ||
        v != std::floor(v))
      throw Error(at, "bad PIXSIZE '" + value + "'");
    h.pixsize = static_cast<int>(v);
  }
}

// The header's KEY=value lines after the first ("#INRIMAGE-4#{"); comments (#) are skipped.
InrHeader parseHeader(gzFile f, const std::string& path) {
  const std::string text = readHeaderText(f, path);
  InrHeader h;
  h.bytes = text.size();
  std::istringstream lines(text.substr(0, text.find("##}")));
  std::string line;
  int lineNo = 0;
  while (std::getline(lines, line)) {
    ++lineNo;
    const auto eq = line.find('=');
    if (lineNo == 1 || line.empty() || line[0] == '#' || eq == std::string::npos) continue;
    parseHeaderLine(line.substr(0, eq), line.substr(eq + 1),
                    FileLoc{path, lineNo, static_cast<int>(eq) + 2}, h);
  }
  return h;
}

// How the voxels are stored: their type and byte order.
struct InrLayout {
  VoxelType type;
  bool bigEndian;
};

// The layout the header declares. @throws Error for vector images and unsupported TYPE, PIXSIZE
// or CPU values.
InrLayout checkLayout(const InrHeader& h, const std::string& path) {
  const FileLoc where{path};
  if (h.vdim != 1)
    throw Error(where,
                "only scalar INR images are supported (VDIM=" + std::to_string(h.vdim) + ")");
  const auto stored = std::find_if(std::begin(kInrTypes), std::end(kInrTypes), [&](const auto& t) {
    return t.type == h.type && t.pixsize == h.pixsize;
  });
  if (stored == std::end(kInrTypes))
    throw Error(where, "unsupported INR voxel type '" + h.type + "' with PIXSIZE " +
                           std::to_string(h.pixsize));
  if (h.cpu == "decm" || h.cpu == "alpha" || h.cpu == "pc") return {stored->voxelType, false};
  if (h.cpu == "sun" || h.cpu == "sgi") return {stored->voxelType, true};
  throw Error(where, "unknown INR CPU '" + h.cpu + "' (expected decm, alpha, pc, sun or sgi)");
}

// The `bytes` bytes of n voxels after the header. A plain file is checked against its size
// before allocating; a gzip-compressed one can only be read to its end.
std::vector<unsigned char> readVoxelBytes(gzFile f, const std::string& path,
                                          std::size_t headerBytes, std::uint64_t n,
                                          std::uint64_t bytes) {
  const FileLoc where{path};
  if (!isGzip(path)) {
    const std::uintmax_t size = std::filesystem::file_size(path);
    if (size < headerBytes + bytes)
      throw Error(where, "truncated INR file: " + std::to_string(n) + " voxels need " +
                             std::to_string(bytes) + " bytes after the header, the file has " +
                             std::to_string(size - headerBytes));
  }
  std::vector<unsigned char> buffer(bytes);
  std::uint64_t done = 0;
  while (done < bytes) {
    const unsigned chunk = static_cast<unsigned>(std::min<std::uint64_t>(bytes - done, 1u << 30));
    const int got = gzread(f, buffer.data() + done, chunk);
    if (got <= 0) break;
    done += static_cast<std::uint64_t>(got);
  }
  if (done < bytes)
    throw Error(where, "truncated INR data: expected " + std::to_string(bytes) + " bytes, got " +
                           std::to_string(done));
  return buffer;
}

// The file's placement: diag(VX, VY, VZ) and the origin TX/TY/TZ; a rotation is not applied.
void setInrFrame(const InrHeader& h, VolumeData::Impl& volume) {
  if (h.rotation != Vec3d{0, 0, 0}) {
    setFrameIssue(volume,
                  "the rotation RX/RY/RZ of the INR header is not applied: frame: file needs a "
                  "file without one");
    return;
  }
  const double m[4][4] = {{h.voxel.x, 0, 0, h.origin.x},
                          {0, h.voxel.y, 0, h.origin.y},
                          {0, 0, h.voxel.z, h.origin.z},
                          {0, 0, 0, 1}};
  setFrame(volume, m, "the INR voxel size and origin");
}

}  // namespace

void readInr(const std::string& path, const VolumeLoadOptions& options, VolumeData::Impl& volume) {
  GzFile f(gzopen(path.c_str(), "rb"));
  if (!f) throw Error(FileLoc{path}, "cannot open the file");
  const InrHeader header = parseHeader(f.get(), path);
  const InrLayout layout = checkLayout(header, path);
  const std::uint64_t n = checkDims(path, header.dims, options);
  const std::vector<unsigned char> bytes =
      readVoxelBytes(f.get(), path, header.bytes, n, n * voxelBytes(layout.type));
  DenseVolume d;
  d.dims = header.dims;
  d.voxelSize = voxelSizeOr(options, header.voxel);
  convertVoxels(bytes.data(), n, layout.type, layout.bigEndian, d.values);
  storeDense(std::move(d), path, options.nonFinite, volume);
  setInrFrame(header, volume);
}

}  // namespace pbvo
