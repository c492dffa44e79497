// Voxel types and the checks shared by the volume format readers (reader_support.hpp).
#include "volume/reader_support.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <string>
#include <vector>

#include "pbvo/core/error.hpp"
#include "pbvo/core/registry.hpp"

namespace pbvo {

namespace {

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

// A voxel type: its names in raw layouts (the name, listed in messages, and a C-style alias),
// its size and its conversion to float.
struct StoredType {
  std::string name;
  std::string synopsis;
  std::string alias;
  VoxelType type;
  std::size_t bytes;
  void (*convert)(const unsigned char* bytes, std::size_t n, bool swap, std::vector<float>& out);
};

template <class T>
StoredType stored(VoxelType type, const char* name, const char* alias, const char* synopsis) {
  return {name, synopsis, alias, type, sizeof(T), &convert<T>};
}

// Every VoxelType, once.
const Registry<StoredType>& storedTypes() {
  static const Registry<StoredType> registry(
      "voxel type",
      {stored<std::uint8_t>(VoxelType::UInt8, "uint8", "uchar", "unsigned 8-bit integer"),
       stored<std::int8_t>(VoxelType::Int8, "int8", "char", "signed 8-bit integer"),
       stored<std::uint16_t>(VoxelType::UInt16, "uint16", "ushort", "unsigned 16-bit integer"),
       stored<std::int16_t>(VoxelType::Int16, "int16", "short", "signed 16-bit integer"),
       stored<std::uint32_t>(VoxelType::UInt32, "uint32", "uint", "unsigned 32-bit integer"),
       stored<std::int32_t>(VoxelType::Int32, "int32", "int", "signed 32-bit integer"),
       stored<float>(VoxelType::Float32, "float32", "float", "IEEE 754 single precision"),
       stored<double>(VoxelType::Float64, "float64", "double", "IEEE 754 double precision")});
  return registry;
}

const StoredType& storedType(VoxelType type) {
  return *std::find_if(storedTypes().begin(), storedTypes().end(),
                       [&](const StoredType& s) { return s.type == type; });
}

}  // namespace

VoxelType parseVoxelType(const std::string& name) {
  for (const StoredType& s : storedTypes())
    if (name == s.alias) return s.type;
  return storedTypes().at(name).type;
}

std::size_t voxelBytes(VoxelType type) {
  return storedType(type).bytes;
}

const std::string& voxelTypeName(VoxelType type) {
  return storedType(type).name;
}

std::vector<VoxelType> voxelTypes() {
  std::vector<VoxelType> types;
  for (const StoredType& s : storedTypes())
    types.push_back(s.type);
  return types;
}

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

void convertVoxels(const unsigned char* bytes, std::size_t n, VoxelType type, bool bigEndian,
                   std::vector<float>& out) {
  const bool swap = bigEndian != (std::endian::native == std::endian::big);
  storedType(type).convert(bytes, n, swap, out);
}

Vec3d voxelSizeOr(const VolumeLoadOptions& options, const Vec3d& fromFile) {
  return options.voxelSize ? *options.voxelSize : fromFile;
}

}  // namespace pbvo
