// VolumeData: sparse OpenVDB FloatGrids, .vdb input/output and trilinear sampling.
#include <openvdb/io/File.h>
#include <openvdb/io/Stream.h>
#include <openvdb/tools/Dense.h>
#include <openvdb/tools/Interpolation.h>

#include <cmath>
#include <filesystem>
#include <mutex>

#include "pbvo/atomic_file.hpp"
#include "pbvo/error.hpp"
#include "pbvo/format.hpp"
#include "volume/volume_impl.hpp"

namespace pbvo {

void initializeOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

namespace {

bool endsWith(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i])
      return false;
  return true;
}

std::unique_ptr<VolumeData::Impl> fromDenseVolume(DenseVolume&& d, std::string source) {
  initializeOpenVdb();
  const FileLoc where{source};
  for (int a = 0; a < 3; ++a)
    if (d.dims[a] < 1) throw Error(where, "volume dimensions must be positive");
  for (int a = 0; a < 3; ++a)
    if (!(std::isfinite(d.voxelSize[a]) && d.voxelSize[a] > 0))
      throw Error(where, "voxel size must be finite and > 0, got " + formatDouble(d.voxelSize[a]));
  const std::size_t n = static_cast<std::size_t>(d.dims[0]) * static_cast<std::size_t>(d.dims[1]) *
                        static_cast<std::size_t>(d.dims[2]);
  if (d.values.size() != n) throw Error(where, "voxel count does not match the dimensions");
  auto impl = std::make_unique<VolumeData::Impl>();
  impl->minValue = std::numeric_limits<double>::infinity();
  impl->maxValue = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const float v = d.values[i];
    if (!std::isfinite(v)) {
      const std::size_t nx = static_cast<std::size_t>(d.dims[0]),
                        ny = static_cast<std::size_t>(d.dims[1]);
      throw Error(where, "voxel (" + std::to_string(i % nx) + ", " + std::to_string((i / nx) % ny) +
                             ", " + std::to_string(i / (nx * ny)) + ") is not finite");
    }
    impl->minValue = std::min<double>(impl->minValue, v);
    impl->maxValue = std::max<double>(impl->maxValue, v);
  }
  const openvdb::CoordBBox bbox(
      openvdb::Coord(0, 0, 0),
      openvdb::Coord(static_cast<int>(d.dims[0] - 1), static_cast<int>(d.dims[1] - 1),
                     static_cast<int>(d.dims[2] - 1)));
  openvdb::tools::Dense<float, openvdb::tools::LayoutXYZ> dense(bbox, d.values.data());
  impl->grid = openvdb::FloatGrid::create(0.0f);
  openvdb::tools::copyFromDense(dense, *impl->grid, 0.0f);  // zeros stay inactive background
  openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(1.0);
  xform->preScale(openvdb::Vec3d(d.voxelSize.x, d.voxelSize.y, d.voxelSize.z));
  impl->grid->setTransform(xform);
  impl->grid->setGridClass(openvdb::GRID_FOG_VOLUME);
  impl->dims = d.dims;
  impl->domain = Box3d{{0, 0, 0},
                       {static_cast<double>(d.dims[0] - 1), static_cast<double>(d.dims[1] - 1),
                        static_cast<double>(d.dims[2] - 1)}};
  impl->voxelSize = d.voxelSize;
  impl->source = std::move(source);
  impl->format = d.format;
  return impl;
}

std::unique_ptr<VolumeData::Impl> readVdb(const std::string& path,
                                          const VolumeLoadOptions& options) {
  initializeOpenVdb();
  const FileLoc where{path};
  openvdb::GridBase::Ptr base;
  std::string available;
  try {
    openvdb::io::File file(path);
    file.open(false);
    for (auto it = file.beginName(); it != file.endName(); ++it) {
      const openvdb::GridBase::Ptr meta = file.readGridMetadata(it.gridName());
      available += (available.empty() ? "" : ", ") + it.gridName() + " (" + meta->valueType() + ")";
      if (base) continue;
      if (options.grid.empty() ? meta->isType<openvdb::FloatGrid>() : it.gridName() == options.grid)
        base = file.readGrid(it.gridName());
    }
    file.close();
  } catch (const openvdb::Exception& e) {
    throw Error(where, std::string("cannot read the OpenVDB file: ") + e.what());
  }
  if (!base)
    throw Error(where, (options.grid.empty() ? std::string("no float grid")
                                             : "no grid named '" + options.grid + "'") +
                           " (grids: " + (available.empty() ? "none" : available) + ")");
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
  if (!grid)
    throw Error(where,
                "grid '" + base->getName() + "' is not a float grid (grids: " + available + ")");
  const openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
  if (box.empty()) throw Error(where, "grid '" + grid->getName() + "' has no active voxels");
  const openvdb::Index64 voxels = box.volume();
  if (voxels > options.maxVoxels)
    throw Error(where, "the active bounding box holds " + std::to_string(voxels) +
                           " voxels, more than the limit of " + std::to_string(options.maxVoxels));
  auto impl = std::make_unique<VolumeData::Impl>();
  const openvdb::Vec3d vs = grid->voxelSize();
  impl->voxelSize = options.voxelSize ? *options.voxelSize : Vec3d{vs.x(), vs.y(), vs.z()};
  impl->domain = Box3d{{double(box.min().x()), double(box.min().y()), double(box.min().z())},
                       {double(box.max().x()), double(box.max().y()), double(box.max().z())}};
  for (int a = 0; a < 3; ++a)
    impl->dims[a] = box.dim()[a];
  impl->minValue = std::numeric_limits<double>::infinity();
  impl->maxValue = -std::numeric_limits<double>::infinity();
  if (grid->activeVoxelCount() < voxels) impl->minValue = impl->maxValue = grid->background();
  for (auto it = grid->cbeginValueOn(); it; ++it) {
    const float v = *it;
    if (!std::isfinite(v))
      throw Error(where, "grid '" + grid->getName() + "' holds a non-finite value");
    impl->minValue = std::min<double>(impl->minValue, v);
    impl->maxValue = std::max<double>(impl->maxValue, v);
  }
  impl->grid = grid;
  impl->source = path;
  impl->format = "vdb";
  return impl;
}

}  // namespace

VoxelType parseVoxelType(const std::string& name) {
  if (name == "uint8" || name == "uchar") return VoxelType::UInt8;
  if (name == "int8" || name == "char") return VoxelType::Int8;
  if (name == "uint16" || name == "ushort") return VoxelType::UInt16;
  if (name == "int16" || name == "short") return VoxelType::Int16;
  if (name == "uint32" || name == "uint") return VoxelType::UInt32;
  if (name == "int32" || name == "int") return VoxelType::Int32;
  if (name == "float32" || name == "float") return VoxelType::Float32;
  if (name == "float64" || name == "double") return VoxelType::Float64;
  throw Error("unknown voxel type '" + name +
              "' (expected uint8, int8, uint16, int16, uint32, int32, float32 or float64)");
}

VolumeData::VolumeData(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
VolumeData::~VolumeData() = default;

std::shared_ptr<const VolumeData> VolumeData::load(const std::string& path,
                                                   const VolumeLoadOptions& options) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(FileLoc{path},
                std::filesystem::exists(path, ec) ? "not a regular file" : "no such file");
  std::unique_ptr<Impl> impl;
  if (options.raw) {
    impl = fromDenseVolume(readRaw(path, *options.raw, options), path);
  } else if (endsWith(path, ".vdb")) {
    impl = readVdb(path, options);
  } else if (endsWith(path, ".nii") || endsWith(path, ".nii.gz")) {
    impl = fromDenseVolume(readNifti(path, options), path);
  } else if (endsWith(path, ".inr") || endsWith(path, ".inr.gz")) {
    impl = fromDenseVolume(readInr(path, options), path);
  } else {
    throw Error(
        FileLoc{path},
        "unknown volume format (expected .vdb, .nii, .nii.gz, .inr, .inr.gz, or a raw layout)");
  }
  return std::shared_ptr<const VolumeData>(new VolumeData(std::move(impl)));
}

std::shared_ptr<const VolumeData> VolumeData::fromDense(const std::array<std::int64_t, 3>& dims,
                                                        const std::vector<float>& values,
                                                        const Vec3d& voxelSize,
                                                        std::string source) {
  DenseVolume d{dims, values, voxelSize, "dense"};
  return std::shared_ptr<const VolumeData>(
      new VolumeData(fromDenseVolume(std::move(d), std::move(source))));
}

const Box3d& VolumeData::indexDomain() const {
  return impl_->domain;
}
std::array<std::int64_t, 3> VolumeData::dims() const {
  return impl_->dims;
}
Vec3d VolumeData::voxelSize() const {
  return impl_->voxelSize;
}
double VolumeData::minValue() const {
  return impl_->minValue;
}
double VolumeData::maxValue() const {
  return impl_->maxValue;
}
std::size_t VolumeData::activeVoxels() const {
  return impl_->grid->activeVoxelCount();
}
std::size_t VolumeData::memoryBytes() const {
  return impl_->grid->memUsage();
}
const std::string& VolumeData::source() const {
  return impl_->source;
}
const std::string& VolumeData::format() const {
  return impl_->format;
}

void VolumeData::writeVdb(const std::string& path, const std::string& gridName) const {
  openvdb::FloatGrid::Ptr copy = impl_->grid->deepCopy();
  copy->setName(gridName);
  writeFileAtomically(
      path,
      [&](std::ostream& os) {
        openvdb::GridPtrVec grids{copy};
        openvdb::io::Stream(os).write(grids);
      },
      true);
}

struct VolumeSampler::Impl {
  explicit Impl(const openvdb::FloatGrid& g) : accessor(g.getConstAccessor()) {}
  openvdb::FloatGrid::ConstAccessor accessor;
};

VolumeSampler::VolumeSampler(const VolumeData& volume)
    : impl_(std::make_unique<Impl>(*volume.impl().grid)) {}
VolumeSampler::~VolumeSampler() = default;

double VolumeSampler::sample(const Vec3d& index) {
  return openvdb::tools::BoxSampler::sample(impl_->accessor,
                                            openvdb::Vec3R(index.x, index.y, index.z));
}

ValueGradient VolumeSampler::sampleGradient(const Vec3d& index) {
  using openvdb::tools::BoxSampler;
  const openvdb::Vec3R p(index.x, index.y, index.z);
  const openvdb::Vec3i i0(static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y())),
                          static_cast<int>(std::floor(p.z())));
  const openvdb::Vec3R uvw = p - openvdb::Vec3R(i0);
  float d[2][2][2];
  BoxSampler::getValues(d, impl_->accessor, openvdb::Coord(i0));
  ValueGradient r;
  r.value = BoxSampler::trilinearInterpolation(d, uvw);
  const double u = uvw.x(), v = uvw.y(), w = uvw.z();
  auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  // d[x][y][z]: derivative along each axis of the trilinear interpolant.
  r.gradient.x = lerp(lerp(d[1][0][0] - d[0][0][0], d[1][0][1] - d[0][0][1], w),
                      lerp(d[1][1][0] - d[0][1][0], d[1][1][1] - d[0][1][1], w), v);
  r.gradient.y = lerp(lerp(d[0][1][0] - d[0][0][0], d[0][1][1] - d[0][0][1], w),
                      lerp(d[1][1][0] - d[1][0][0], d[1][1][1] - d[1][0][1], w), u);
  r.gradient.z = lerp(lerp(d[0][0][1] - d[0][0][0], d[0][1][1] - d[0][1][0], v),
                      lerp(d[1][0][1] - d[1][0][0], d[1][1][1] - d[1][1][0], v), u);
  return r;
}

}  // namespace pbvo
