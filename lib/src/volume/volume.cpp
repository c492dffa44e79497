// VolumeData: sparse OpenVDB FloatGrids loaded through the format registry, dense arrays made
// sparse, .vdb output.
#include <openvdb/io/Stream.h>
#include <openvdb/tools/Dense.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <mutex>

#include "pbvo/core/atomic_file.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "volume/reader_support.hpp"
#include "volume/volume_formats.hpp"
#include "volume/volume_impl.hpp"

namespace pbvo {

std::string nonFiniteMessage(const std::string& where) {
  return where +
         " is not finite (non_finite: background, pbvo-extract --non-finite background, loads NaN "
         "and inf voxels as background)";
}

void storeDense(DenseVolume&& d, const std::string& source, NonFinite nonFinite,
                VolumeData::Impl& volume) {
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
  volume.minValue = std::numeric_limits<double>::infinity();
  volume.maxValue = -std::numeric_limits<double>::infinity();
  volume.nonFiniteVoxels = 0;
  for (std::size_t i = 0; i < n; ++i) {
    float& v = d.values[i];
    if (!std::isfinite(v)) {
      if (nonFinite == NonFinite::Background) {
        v = 0.0f;  // copyFromDense leaves it inactive background
        ++volume.nonFiniteVoxels;
        continue;
      }
      const std::size_t nx = static_cast<std::size_t>(d.dims[0]),
                        ny = static_cast<std::size_t>(d.dims[1]);
      throw Error(where, nonFiniteMessage("voxel (" + std::to_string(i % nx) + ", " +
                                          std::to_string((i / nx) % ny) + ", " +
                                          std::to_string(i / (nx * ny)) + ")"));
    }
    volume.minValue = std::min<double>(volume.minValue, v);
    volume.maxValue = std::max<double>(volume.maxValue, v);
  }
  if (volume.nonFiniteVoxels > 0) {  // the background 0 is a value of the domain
    volume.minValue = std::min(volume.minValue, 0.0);
    volume.maxValue = std::max(volume.maxValue, 0.0);
  }
  const openvdb::CoordBBox bbox(
      openvdb::Coord(0, 0, 0),
      openvdb::Coord(static_cast<int>(d.dims[0] - 1), static_cast<int>(d.dims[1] - 1),
                     static_cast<int>(d.dims[2] - 1)));
  openvdb::tools::Dense<float, openvdb::tools::LayoutXYZ> dense(bbox, d.values.data());
  volume.grid = openvdb::FloatGrid::create(0.0f);
  openvdb::tools::copyFromDense(dense, *volume.grid, 0.0f);  // zeros stay inactive background
  openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(1.0);
  xform->preScale(openvdb::Vec3d(d.voxelSize.x, d.voxelSize.y, d.voxelSize.z));
  volume.grid->setTransform(xform);
  volume.grid->setGridClass(openvdb::GRID_FOG_VOLUME);
  volume.dims = d.dims;
  volume.domain = Box3d{{0, 0, 0},
                        {static_cast<double>(d.dims[0] - 1), static_cast<double>(d.dims[1] - 1),
                         static_cast<double>(d.dims[2] - 1)}};
  volume.voxelSize = d.voxelSize;
  volume.frame = Affine3::scaling(d.voxelSize);
}

void setFrame(VolumeData::Impl& volume, const double m[4][4], const std::string& what) {
  try {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        if (!std::isfinite(m[r][c])) throw Error("it is not finite");
    const Affine3 frame = Affine3::fromMatrix(m);
    (void)frame.inverse();  // throws for a singular map
    volume.frame = frame;
    volume.frameIssue.clear();
  } catch (const Error& e) {
    volume.frameIssue = what + " cannot place the voxels: " + e.message();
  }
}

void setFrameIssue(VolumeData::Impl& volume, std::string why) {
  volume.frameIssue = std::move(why);
}

VolumeData::VolumeData(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
VolumeData::~VolumeData() = default;

std::shared_ptr<const VolumeData> VolumeData::load(const std::string& path,
                                                   const VolumeLoadOptions& options) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(FileLoc{path},
                std::filesystem::exists(path, ec) ? "not a regular file" : "no such file");
  const VolumeFormat& format = volumeFormatFor(path, options);
  auto impl = std::make_unique<Impl>();
  format.read(path, options, *impl);
  if (options.clip && !options.clip->empty()) {
    const Box3d& c = *options.clip;
    const auto at = [](double v) { return static_cast<openvdb::Int32>(std::clamp(v, -1e9, 1e9)); };
    impl->grid->clip(openvdb::CoordBBox(
        openvdb::Coord(at(std::floor(c.lo.x)), at(std::floor(c.lo.y)), at(std::floor(c.lo.z))),
        openvdb::Coord(at(std::ceil(c.hi.x)), at(std::ceil(c.hi.y)), at(std::ceil(c.hi.z)))));
    impl->grid->pruneGrid();
  } else if (options.clip) {
    impl->grid->clear();
  }
  impl->source = path;
  impl->format = format.name;
  return std::shared_ptr<const VolumeData>(new VolumeData(std::move(impl)));
}

std::shared_ptr<const VolumeData> VolumeData::fromDense(const std::array<std::int64_t, 3>& dims,
                                                        const std::vector<float>& values,
                                                        const Vec3d& voxelSize,
                                                        std::string source) {
  auto impl = std::make_unique<Impl>();
  storeDense(DenseVolume{dims, values, voxelSize}, source, NonFinite::Refuse, *impl);
  impl->source = std::move(source);
  impl->format = "dense";
  return std::shared_ptr<const VolumeData>(new VolumeData(std::move(impl)));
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
std::size_t VolumeData::nonFiniteVoxels() const {
  return impl_->nonFiniteVoxels;
}
const Affine3& VolumeData::fileFrame() const {
  if (!impl_->frameIssue.empty()) throw Error(FileLoc{impl_->source}, impl_->frameIssue);
  return impl_->frame;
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

std::vector<float> VolumeData::dense() const {
  const std::array<std::int64_t, 3> n = impl_->dims;
  const Box3d& d = impl_->domain;
  const openvdb::Coord lo(static_cast<int>(d.lo.x), static_cast<int>(d.lo.y),
                          static_cast<int>(d.lo.z));
  std::vector<float> out(static_cast<std::size_t>(n[0] * n[1] * n[2]));
  auto acc = impl_->grid->getConstAccessor();
  std::size_t o = 0;
  for (std::int64_t k = 0; k < n[2]; ++k)
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t i = 0; i < n[0]; ++i)
        out[o++] = acc.getValue(lo + openvdb::Coord(static_cast<int>(i), static_cast<int>(j),
                                                    static_cast<int>(k)));
  return out;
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

}  // namespace pbvo

namespace pbvo {

std::vector<std::pair<double, double>> interpolantRanges(const VolumeData& v, const Box3d& box,
                                                         int n, const Affine3* indexToBox) {
  const auto& grid = *v.impl().grid;
  const std::size_t cells = static_cast<std::size_t>(n) * n * n;
  std::vector<std::pair<double, double>> r(cells, {0.0, 0.0});  // the background is in every cell
  Vec3d per;
  int reach[3];
  for (int a = 0; a < 3; ++a) {
    const double c = (box.hi[a] - box.lo[a]) / n;  // cell edge in voxels (or box units)
    per[a] = 1.0 / c;
    // A sample reads the voxels within one voxel of it: they lie within ceil(1 / c) cells, plus
    // the rounding margin of one cell. Through `indexToBox` the one-voxel reach is in each
    // voxel's own box below, and only the margin is left.
    reach[a] = indexToBox ? 1 : 1 + static_cast<int>(std::ceil(1.0 / c));
  }
  const auto cellOf = [&](double x, int a) {
    return std::clamp(static_cast<int>(std::floor((x - box.lo[a]) * per[a])), 0, n - 1);
  };
  const auto include = [&](int i, int j, int k, double value) {
    auto& [lo, hi] = r[(static_cast<std::size_t>(k) * n + j) * n + i];
    lo = std::min(lo, value);
    hi = std::max(hi, value);
  };
  for (auto it = grid.cbeginValueOn(); it; ++it) {
    const double value = *it;
    const openvdb::CoordBBox b = it.getBoundingBox();
    Box3d cover{{double(b.min().x()), double(b.min().y()), double(b.min().z())},
                {double(b.max().x()), double(b.max().y()), double(b.max().z())}};
    if (indexToBox)  // the samples this value reaches: within one voxel, in box coordinates
      cover = indexToBox->applyToBox(Box3d{cover.lo - Vec3d{1, 1, 1}, cover.hi + Vec3d{1, 1, 1}});
    const int i0 = cellOf(cover.lo.x, 0), i1 = cellOf(cover.hi.x, 0);
    const int j0 = cellOf(cover.lo.y, 1), j1 = cellOf(cover.hi.y, 1);
    const int k0 = cellOf(cover.lo.z, 2), k1 = cellOf(cover.hi.z, 2);
    for (int k = k0; k <= k1; ++k)
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i)
          include(i, j, k, value);
  }
  // Widen each cell's range to the cells within reach, one axis at a time (a separable min/max).
  for (int a = 0; a < 3; ++a) {
    std::vector<std::pair<double, double>> out(r);
    const std::size_t stride = a == 0   ? 1
                               : a == 1 ? static_cast<std::size_t>(n)
                                        : static_cast<std::size_t>(n) * n;
    for (std::size_t c = 0; c < cells; ++c) {
      const int coord = static_cast<int>((c / stride) % static_cast<std::size_t>(n));
      for (int d = -reach[a]; d <= reach[a]; ++d) {
        const int m = coord + d;
        if (m < 0 || m >= n || d == 0) continue;
        const auto& [lo, hi] = r[c + static_cast<std::size_t>(m - coord) * stride];
        out[c].first = std::min(out[c].first, lo);
        out[c].second = std::max(out[c].second, hi);
      }
    }
    r.swap(out);
  }
  for (auto& [lo, hi] : r) {
    lo -= std::fabs(lo) * 0x1p-40;
    hi += std::fabs(hi) * 0x1p-40;
  }
  return r;
}

}  // namespace pbvo
