/// @file atlas_particles.hpp
/// @brief The particle list OpenVDB's ParticleAtlas is built from, over a pbvo point set; apart
/// from bench.hpp so that only the sections that measure the atlas include OpenVDB.
#pragma once

#include <openvdb/openvdb.h>

#include "pbvo/points/point_set.hpp"

namespace pbvo::bench {

/// @brief OpenVDB's ParticleAtlas needs a particle list with positions and radii.
struct AtlasParticles {
  using PosType [[maybe_unused]] = openvdb::Vec3R;
  using ScalarType [[maybe_unused]] = double;
  const pbvo::PointSet* ps;
  std::size_t size() const { return ps->size(); }
  void getPos(std::size_t n, openvdb::Vec3R& x) const {
    const Vec3d& p = ps->position(n);
    x = openvdb::Vec3R(p.x, p.y, p.z);
  }
  void getRadius(std::size_t n, double& r) const { r = ps->radius(n); }
};

}  // namespace pbvo::bench
