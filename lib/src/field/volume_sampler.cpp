// VolumeSampler: the trilinear interpolant of a VolumeData's grid, through one accessor per thread.
#include "pbvo/field/volume_sampler.hpp"

#include <openvdb/tools/Interpolation.h>

#include <cmath>

#include "volume/volume_impl.hpp"

namespace pbvo {

struct VolumeSampler::Impl {
  explicit Impl(const openvdb::FloatGrid& g) : accessor(g.getConstAccessor()) {}
  openvdb::FloatGrid::ConstAccessor accessor;
};

VolumeSampler::VolumeSampler(const VolumeData& volume)
    : impl_(std::make_unique<Impl>(*volume.impl().grid)) {}
VolumeSampler::~VolumeSampler() = default;

namespace {

// The eight voxels around p in double, so that the interpolation rounds to double, not to float
// at each of its seven lerps (BoxSampler's arithmetic in the grid's value type).
openvdb::Vec3R voxelsAround(const Vec3d& p, openvdb::FloatGrid::ConstAccessor& accessor,
                            double (&d)[2][2][2]) {
  const openvdb::Vec3i i0(static_cast<int>(std::floor(p.x)), static_cast<int>(std::floor(p.y)),
                          static_cast<int>(std::floor(p.z)));
  float f[2][2][2];
  openvdb::tools::BoxSampler::getValues(f, accessor, openvdb::Coord(i0));
  for (int x = 0; x < 2; ++x)
    for (int y = 0; y < 2; ++y)
      for (int z = 0; z < 2; ++z)
        d[x][y][z] = f[x][y][z];
  return openvdb::Vec3R(p.x, p.y, p.z) - openvdb::Vec3R(i0);
}

}  // namespace

double VolumeSampler::sample(const Vec3d& index) {
  double d[2][2][2];
  const openvdb::Vec3R uvw = voxelsAround(index, impl_->accessor, d);
  return openvdb::tools::BoxSampler::trilinearInterpolation(d, uvw);
}

ValueGradient VolumeSampler::sampleGradient(const Vec3d& index) {
  double d[2][2][2];
  const openvdb::Vec3R uvw = voxelsAround(index, impl_->accessor, d);
  ValueGradient r;
  r.value = openvdb::tools::BoxSampler::trilinearInterpolation(d, uvw);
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
