// The point set as OpenVDB's particle array, shared by the ParticleAtlas and PointIndexGrid
// structures. Private; includes OpenVDB, so only those two translation units include it.
#pragma once

#include <openvdb/openvdb.h>

#include <cmath>

#include "pbvo/points/point_set.hpp"

namespace pbvo::detail {

/// The particle/point array interface of OpenVDB's tools over a PointSet, scaled by a power of
/// two (exactly) so that the largest radius is about 1: OpenVDB refuses transforms with voxels
/// below ~1e-5, which tiny radii would otherwise need.
class VdbParticles {
 public:
  using PosType = openvdb::Vec3R;
  using ScalarType = double;
  using value_type = openvdb::Vec3R;
  explicit VdbParticles(const PointSet& ps)
      : ps_(ps), scale_(std::exp2(std::round(-std::log2(ps.maxRadius())))) {}
  std::size_t size() const { return ps_.size(); }
  void getPos(std::size_t n, openvdb::Vec3R& xyz) const { xyz = scaled(ps_.position(n)); }
  void getRadius(std::size_t n, double& r) const { r = ps_.radius(n) * scale_; }
  openvdb::Vec3d scaled(const Vec3d& p) const {
    return openvdb::Vec3d(p.x * scale_, p.y * scale_, p.z * scale_);
  }
  double scale() const { return scale_; }

 private:
  const PointSet& ps_;
  double scale_;
};

/// Search radii are inflated by this relative margin so that OpenVDB's own distance arithmetic
/// never drops a point that the shared predicate keeps; the exact filter removes the extras.
inline constexpr double kVdbSearchMargin = 1e-9;

}  // namespace pbvo::detail
