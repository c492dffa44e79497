// Point Cloud Library PCD files (v0.7, as pcl::io::savePCDFile writes them): DATA ascii or
// binary (binary_compressed, LZF, is refused by name). Fields x, y, z are the position; every
// other field of COUNT 1 is a property by its name, a packed `rgb`/`rgba` field becomes the
// properties red, green, blue (0-255); fields of COUNT > 1 are skipped. The header is checked
// before any data: sizes and types that agree, a POINTS count the file can hold.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "points/point_table.hpp"

namespace pbvo::detail {

namespace {

struct PcdField {
  std::string name;
  int size = 0, count = 1;
  char type = 'F';  // F float, I signed, U unsigned
  std::size_t offset = 0;  // bytes into a binary record
};

struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t points = 0;
  std::string data;
  std::size_t recordBytes = 0;
  int dataLine = 0;
};

std::vector<std::string> words(const std::string& line) {
  std::istringstream ss(line);
  std::vector<std::string> w;
  for (std::string s; ss >> s;)
    w.push_back(s);
  return w;
}

// A non-negative integer of the header, at most 2^40 (no file holds more of anything).
std::uint64_t count(const std::string& path, int line, const std::string& w) {
  double v = 0;
  if (!parseDouble(w, v) || !(v >= 0 && v <= 0x1p40) || v != std::floor(v))
    throw Error(FileLoc{path, line, 1}, "'" + w + "' is not a count");
  return static_cast<std::uint64_t>(v);
}

// The header up to and including DATA; `is` is left at the first byte of the data.
PcdHeader readHeader(std::istream& is, const std::string& path) {
  PcdHeader h;
  std::vector<std::string> sizes, types, counts;
  std::string line;
  int lineNo = 0;
  while (std::getline(is, line)) {
    ++lineNo;
    const std::vector<std::string> w = words(line);
    if (w.empty() || w[0][0] == '#') continue;
    const std::string& key = w[0];
    const std::vector<std::string> rest(w.begin() + 1, w.end());
    if (key == "FIELDS") {
      for (const std::string& n : rest)
        h.fields.push_back({n});
    } else if (key == "SIZE") {
      sizes = rest;
    } else if (key == "TYPE") {
      types = rest;
    } else if (key == "COUNT") {
      counts = rest;
    } else if (key == "POINTS") {
      if (rest.size() != 1) throw Error(FileLoc{path, lineNo, 1}, "POINTS takes one count");
      h.points = count(path, lineNo, rest[0]);
    } else if (key == "DATA") {
      h.data = rest.empty() ? "" : rest[0];
      h.dataLine = lineNo;
      break;
    } else if (key != "VERSION" && key != "WIDTH" && key != "HEIGHT" && key != "VIEWPOINT") {
      throw Error(FileLoc{path, lineNo, 1}, "unknown PCD header keyword '" + key + "'");
    }
  }
  if (h.dataLine == 0) throw Error(FileLoc{path}, "no DATA line: not a PCD file");
  if (h.data == "binary_compressed")
    throw Error(FileLoc{path, h.dataLine, 6},
                "DATA binary_compressed (LZF) is not read: save as ascii or binary "
                "(pcl_convert_pcd_ascii_binary)");
  if (h.data != "ascii" && h.data != "binary")
    throw Error(FileLoc{path, h.dataLine, 6}, "DATA must be ascii or binary, got '" + h.data + "'");
  const std::size_t n = h.fields.size();
  if (n == 0 || sizes.size() != n || types.size() != n || (!counts.empty() && counts.size() != n))
    throw Error(FileLoc{path}, "FIELDS, SIZE, TYPE and COUNT must list the same number of fields");
  for (std::size_t k = 0; k < n; ++k) {
    PcdField& f = h.fields[k];
    f.size = static_cast<int>(count(path, 0, sizes[k]));
    f.type = types[k].size() == 1 ? types[k][0] : '?';
    f.count = counts.empty() ? 1 : static_cast<int>(count(path, 0, counts[k]));
    const bool ok = (f.type == 'F' && (f.size == 4 || f.size == 8)) ||
                    ((f.type == 'I' || f.type == 'U') &&
                     (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8));
    if (!ok || f.count < 1 || f.count > 4096)
      throw Error(FileLoc{path}, "field '" + f.name + "': unsupported TYPE " + types[k] +
                                     " SIZE " + sizes[k] + " COUNT " + std::to_string(f.count));
    f.offset = h.recordBytes;
    h.recordBytes += static_cast<std::size_t>(f.size) * f.count;
  }
  return h;
}

// One little-endian binary scalar of field f at p.
double scalar(const PcdField& f, const unsigned char* p) {
  unsigned char b[8];
  std::memcpy(b, p, static_cast<std::size_t>(f.size));
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + f.size);
  if (f.type == 'F') {
    if (f.size == 4) {
      float v;
      std::memcpy(&v, b, 4);
      return v;
    }
    double v;
    std::memcpy(&v, b, 8);
    return v;
  }
  std::uint64_t u = 0;
  std::memcpy(&u, b, static_cast<std::size_t>(f.size));
  if (f.type == 'U') return static_cast<double>(u);
  const int shift = 64 - 8 * f.size;  // sign-extend
  return static_cast<double>(static_cast<std::int64_t>(u << shift) >> shift);
}

// A packed rgb/rgba value (PCL stores 0x00RRGGBB in the bits of a float or uint32).
void addPackedColour(PointTable& t, std::uint32_t bits) {
  t.properties["red"].values.push_back((bits >> 16) & 0xff);
  t.properties["green"].values.push_back((bits >> 8) & 0xff);
  t.properties["blue"].values.push_back(bits & 0xff);
}

bool isColour(const PcdField& f) {
  return (f.name == "rgb" || f.name == "rgba") && f.size == 4 && f.count == 1;
}

}  // namespace

PointTable readPcdPoints(const std::string& path) {
  std::ifstream is(path, std::ios::binary);
  if (!is) throw Error(FileLoc{path}, "cannot open the file for reading");
  const PcdHeader h = readHeader(is, path);
  int axis[3] = {-1, -1, -1};
  for (std::size_t k = 0; k < h.fields.size(); ++k)
    for (int a = 0; a < 3; ++a)
      if (h.fields[k].name == std::string(1, static_cast<char>('x' + a)) && h.fields[k].count == 1)
        axis[a] = static_cast<int>(k);
  for (int a = 0; a < 3; ++a)
    if (axis[a] < 0)
      throw Error(FileLoc{path}, std::string("no field '") + static_cast<char>('x' + a) + "'");
  PointTable t;
  for (const PcdField& f : h.fields)
    if (isColour(f)) {
      for (const char* c : {"red", "green", "blue"})
        t.properties[c].integerMax = 255;
    }
  const auto take = [&](std::size_t k, double v, std::uint32_t bits, Vec3d& p) {
    const PcdField& f = h.fields[k];
    for (int a = 0; a < 3; ++a)
      if (static_cast<int>(k) == axis[a]) p[a] = v;
    if (isColour(f))
      addPackedColour(t, bits);
    else if (f.count == 1 && f.name != "x" && f.name != "y" && f.name != "z")
      t.properties[f.name].values.push_back(v);
  };
  if (h.data == "binary") {
    const std::streampos start = is.tellg();
    is.seekg(0, std::ios::end);
    const auto bytes = static_cast<std::uint64_t>(is.tellg() - start);
    if (h.points > bytes / h.recordBytes)
      throw Error(FileLoc{path}, "truncated: " + std::to_string(h.points) + " points of " +
                                     std::to_string(h.recordBytes) + " bytes need " +
                                     std::to_string(h.recordBytes) + " x " +
                                     std::to_string(h.points) +
                                     " bytes of data, the file has " + std::to_string(bytes));
    is.seekg(start);
    std::vector<unsigned char> record(h.recordBytes);
    for (std::uint64_t i = 0; i < h.points; ++i) {
      is.read(reinterpret_cast<char*>(record.data()), static_cast<std::streamsize>(record.size()));
      Vec3d p;
      for (std::size_t k = 0; k < h.fields.size(); ++k) {
        const unsigned char* at = record.data() + h.fields[k].offset;
        std::uint32_t bits = 0;
        if (isColour(h.fields[k])) std::memcpy(&bits, at, 4);  // the packed colour's bits
        take(k, scalar(h.fields[k], at), bits, p);
      }
      t.positions.push_back(p);
    }
    return t;
  }
  std::string line;
  int lineNo = h.dataLine;
  while (t.positions.size() < h.points && std::getline(is, line)) {
    ++lineNo;
    const std::vector<std::string> w = words(line);
    if (w.empty()) continue;
    std::size_t word = 0;
    Vec3d p;
    for (std::size_t k = 0; k < h.fields.size(); ++k) {
      const PcdField& f = h.fields[k];
      if (word + f.count > w.size())
        throw Error(FileLoc{path, lineNo, 1}, "point " + std::to_string(t.positions.size()) +
                                                  ": " + std::to_string(w.size()) +
                                                  " values, the fields need more");
      double v = 0;
      if (!parseDouble(w[word], v))
        throw Error(FileLoc{path, lineNo, 1}, "'" + w[word] + "' is not a finite number (field '" +
                                                  f.name + "')");
      const std::uint32_t bits = f.type == 'F' ? std::bit_cast<std::uint32_t>(static_cast<float>(v))
                                               : static_cast<std::uint32_t>(v);
      take(k, v, bits, p);
      word += static_cast<std::size_t>(f.count);
    }
    t.positions.push_back(p);
  }
  if (t.positions.size() != h.points)
    throw Error(FileLoc{path}, "truncated: POINTS says " + std::to_string(h.points) + ", the data holds " +
                                   std::to_string(t.positions.size()));
  return t;
}

}  // namespace pbvo::detail
