// ASPRS LAS 1.0-1.4 point clouds (uncompressed), point data record formats 0-10: X, Y, Z scaled and
// offset by the public header; the properties intensity, classification, return_number,
// number_of_returns, point_source_id, gps_time (formats with it) and red, green, blue (formats
// 2, 3, 5, 7, 8, 10; 16-bit). LAZ (LASzip-compressed) files are refused by name: Debian 12 has
// no LASzip library. The header is checked before any data: signature, sizes, a point count the
// file can hold.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "pbvo/core/error.hpp"
#include "points/point_table.hpp"

namespace pbvo::detail {

namespace {

template <class T>
T at(const std::vector<unsigned char>& b, std::size_t offset) {
  T v;
  std::memcpy(&v, b.data() + offset, sizeof(T));  // LAS is little-endian, as this host
  return v;
}

struct LasHeader {
  int major = 0, minor = 0, format = 0;
  std::uint32_t dataOffset = 0;
  std::uint16_t recordLength = 0;
  std::uint64_t points = 0;
  double scale[3] = {1, 1, 1}, offset[3] = {0, 0, 0};
};

// The smallest record of each point data record format, bytes (LAS 1.4 R15 table 8 onwards).
constexpr std::uint16_t kRecordBytes[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};

LasHeader readHeader(std::ifstream& is, const std::string& path, std::uint64_t fileBytes) {
  std::vector<unsigned char> b(375, 0);
  is.read(reinterpret_cast<char*>(b.data()), 375);
  const auto got = static_cast<std::size_t>(is.gcount());
  if (got < 227 || std::memcmp(b.data(), "LASF", 4) != 0)
    throw Error(FileLoc{path}, "not a LAS file (no LASF signature)");
  LasHeader h;
  h.major = b[24];
  h.minor = b[25];
  if (h.major != 1 || h.minor > 4)
    throw Error(FileLoc{path}, "LAS version " + std::to_string(h.major) + "." +
                                   std::to_string(h.minor) + " is not read (1.0 to 1.4 are)");
  h.dataOffset = at<std::uint32_t>(b, 96);
  const int format = b[104];
  if (format & 0xc0)
    throw Error(FileLoc{path}, "a LAZ (LASzip-compressed) file: not read, Debian 12 has no "
                               "LASzip library; decompress it first (laszip or pdal translate)");
  h.format = format;
  if (h.format > 10)
    throw Error(FileLoc{path}, "point data record format " + std::to_string(h.format) +
                                   " is not defined (0 to 10 are)");
  h.recordLength = at<std::uint16_t>(b, 105);
  if (h.recordLength < kRecordBytes[h.format])
    throw Error(FileLoc{path}, "point records of " + std::to_string(h.recordLength) +
                                   " bytes are too short for format " + std::to_string(h.format) +
                                   " (" + std::to_string(kRecordBytes[h.format]) + ")");
  h.points = at<std::uint32_t>(b, 107);
  if (h.minor >= 4 && got >= 255 && h.points == 0) h.points = at<std::uint64_t>(b, 247);
  for (int a = 0; a < 3; ++a) {
    h.scale[a] = at<double>(b, 131 + 8 * a);
    h.offset[a] = at<double>(b, 155 + 8 * a);
    if (!(std::isfinite(h.scale[a]) && h.scale[a] != 0 && std::isfinite(h.offset[a])))
      throw Error(FileLoc{path}, "the header's scale and offset must be finite, scale non-zero");
  }
  if (h.dataOffset > fileBytes ||
      (fileBytes - h.dataOffset) / h.recordLength < h.points)
    throw Error(FileLoc{path}, "truncated: " + std::to_string(h.points) + " points of " +
                                   std::to_string(h.recordLength) + " bytes after offset " +
                                   std::to_string(h.dataOffset) + ", the file has " +
                                   std::to_string(fileBytes) + " bytes");
  return h;
}

// Byte offsets of the fields after X, Y, Z and intensity, by record format.
struct Layout {
  std::size_t classification, returns, source, gps, rgb;  // gps, rgb 0: absent
  bool extended;  // formats 6-10: returns in a byte of 4 + 4 bits
};

Layout layoutOf(int format) {
  if (format >= 6) {
    const std::size_t rgb = format == 7 || format == 8 || format == 10 ? 30 : 0;
    return {16, 14, 20, 22, rgb, true};
  }
  const std::size_t gps = format == 1 || format == 3 || format == 4 || format == 5 ? 20 : 0;
  const std::size_t rgb = format == 2 ? 20 : format == 3 || format == 5 ? 28 : 0;
  return {15, 14, 18, gps, rgb, false};
}

}  // namespace

PointTable readLasPoints(const std::string& path) {
  std::ifstream is(path, std::ios::binary | std::ios::ate);
  if (!is) throw Error(FileLoc{path}, "cannot open the file for reading");
  const auto fileBytes = static_cast<std::uint64_t>(is.tellg());
  is.seekg(0);
  const LasHeader h = readHeader(is, path, fileBytes);
  const Layout l = layoutOf(h.format);
  PointTable t;
  t.positions.reserve(h.points);
  auto& intensity = t.properties["intensity"];
  auto& classification = t.properties["classification"];
  auto& returnNumber = t.properties["return_number"];
  auto& returns = t.properties["number_of_returns"];
  auto& source = t.properties["point_source_id"];
  intensity.integerMax = 65535;
  std::vector<double>* gps = l.gps ? &t.properties["gps_time"].values : nullptr;
  std::vector<double>* rgb[3] = {nullptr, nullptr, nullptr};
  if (l.rgb)
    for (int c = 0; c < 3; ++c) {
      RawProperty& p = t.properties[c == 0 ? "red" : c == 1 ? "green" : "blue"];
      p.integerMax = 65535;
      rgb[c] = &p.values;
    }
  is.seekg(h.dataOffset);
  std::vector<unsigned char> r(h.recordLength);
  for (std::uint64_t i = 0; i < h.points; ++i) {
    is.read(reinterpret_cast<char*>(r.data()), h.recordLength);
    if (!is) throw Error(FileLoc{path}, "read error at point " + std::to_string(i));
    Vec3d p;
    for (int a = 0; a < 3; ++a)
      p[a] = h.offset[a] + h.scale[a] * at<std::int32_t>(r, 4 * static_cast<std::size_t>(a));
    t.positions.push_back(p);
    intensity.values.push_back(at<std::uint16_t>(r, 12));
    const std::uint8_t ret = r[l.returns];
    returnNumber.values.push_back(l.extended ? ret & 0x0f : ret & 0x07);
    returns.values.push_back(l.extended ? ret >> 4 : (ret >> 3) & 0x07);
    classification.values.push_back(l.extended ? r[l.classification] : r[l.classification] & 0x1f);
    source.values.push_back(at<std::uint16_t>(r, l.source));
    if (gps) gps->push_back(at<double>(r, l.gps));
    for (int c = 0; c < 3 && l.rgb; ++c)
      rgb[c]->push_back(at<std::uint16_t>(r, l.rgb + 2 * static_cast<std::size_t>(c)));
  }
  return t;
}

}  // namespace pbvo::detail
