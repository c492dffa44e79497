// Voxel extraction near an iso-surface, in parallel over the OpenVDB leaf nodes.
#include "pbvo/field/extract.hpp"

#include <openvdb/tree/LeafManager.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "volume/volume_impl.hpp"

namespace pbvo {

namespace {

struct Voxel {
  openvdb::Coord ijk;
  float value;
};

// The median value of the voxels on the six faces of the index domain.
double boundaryMedian(const openvdb::FloatGrid& grid, const openvdb::CoordBBox& box) {
  auto acc = grid.getConstAccessor();
  std::vector<float> values;
  const openvdb::Coord lo = box.min(), hi = box.max();
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const bool face =
            x == lo.x() || x == hi.x() || y == lo.y() || y == hi.y() || z == lo.z() || z == hi.z();
        if (!face) {
          x = hi.x() - 1;  // skip the interior of this row
          continue;
        }
        values.push_back(acc.getValue(openvdb::Coord(x, y, z)));
      }
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

}  // namespace

std::pair<double, bool> parseNumberOrPercent(const std::string& text, const std::string& what) {
  std::string s = text;
  const bool percent = !s.empty() && s.back() == '%';
  if (percent) s.pop_back();
  double v = 0;
  if (!parseDouble(s, v))
    throw Error(what + " must be a number or a percentage such as 40%, got '" + text + "'");
  return {v, percent};
}

ExtractOptions::Direction parseExtractDirection(const std::string& text, const std::string& what) {
  if (text == "above") return ExtractOptions::Direction::Above;
  if (text == "below") return ExtractOptions::Direction::Below;
  if (text == "auto") return ExtractOptions::Direction::Auto;
  throw Error(what + " must be above, below or auto, got '" + text + "'");
}

ExtractResult extractPoints(const VolumeData& volume, const ExtractOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const FileLoc where{volume.source()};
  if (!std::isfinite(o.iso)) throw Error("extract: iso must be finite");
  if (o.world && o.fileFrame) throw Error("extract: world and fileFrame exclude each other");
  if (o.isoPercent && !(o.iso >= 0 && o.iso <= 100))
    throw Error("extract: an iso percentage must be in [0%, 100%]");
  if (!(o.epsilonPercent >= 0 && o.epsilonPercent <= 100))
    throw Error("extract: epsilon must be in [0%, 100%], got " + formatDouble(o.epsilonPercent) +
                "%");
  if (o.radius && !(std::isfinite(*o.radius) && *o.radius > 0))
    throw Error("extract: radius must be a finite number of voxels > 0");
  const openvdb::FloatGrid& grid = *volume.impl().grid;
  const Box3d& d = volume.indexDomain();
  const openvdb::CoordBBox domain(
      openvdb::Coord(static_cast<int>(d.lo.x), static_cast<int>(d.lo.y), static_cast<int>(d.lo.z)),
      openvdb::Coord(static_cast<int>(d.hi.x), static_cast<int>(d.hi.y), static_cast<int>(d.hi.z)));
  const double vmin = volume.minValue(), vmax = volume.maxValue(), range = vmax - vmin;

  ExtractResult r{PointSet({{0, 0, 0}}, {1}, {0})};
  r.tau = o.isoPercent ? vmin + o.iso / 100.0 * range : o.iso;
  r.epsilon = o.epsilonPercent / 100.0 * range;
  r.direction = o.direction;
  if (o.direction == ExtractOptions::Direction::Auto) {
    r.directionAutomatic = true;
    r.boundaryMedian = boundaryMedian(grid, domain);
    r.direction = r.boundaryMedian < r.tau ? ExtractOptions::Direction::Above
                                           : ExtractOptions::Direction::Below;
  }
  const bool above = r.direction == ExtractOptions::Direction::Above;
  r.lo = above ? r.tau : r.tau - r.epsilon;
  r.hi = above ? r.tau + r.epsilon : r.tau;
  auto selected = [&](float v) { return v >= r.lo && v <= r.hi; };

  // Collect in a deterministic order: leaf by leaf (then active tiles), or slice by slice.
  std::vector<std::vector<Voxel>> parts;
  const float background = grid.background();
  if (!selected(background)) {
    openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(grid.tree());
    parts.resize(leaves.leafCount() + 1);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.leafCount()),
                      [&](const tbb::blocked_range<std::size_t>& rg) {
                        for (std::size_t i = rg.begin(); i != rg.end(); ++i)
                          for (auto it = leaves.leaf(i).cbeginValueOn(); it; ++it)
                            if (selected(*it)) parts[i].push_back({it.getCoord(), *it});
                      });
    for (auto it = grid.tree().cbeginValueOn(); it; ++it) {
      if (!it.isTileValue() || !selected(*it)) continue;
      openvdb::CoordBBox b = it.getBoundingBox();
      b.intersect(domain);
      for (auto c = b.begin(); c; ++c)
        parts.back().push_back({*c, *it});
    }
    r.voxelsVisited = grid.activeVoxelCount();
  } else {  // the background is selected: every voxel of the domain counts
    const int z0 = domain.min().z(), nz = domain.dim().z();
    parts.resize(static_cast<std::size_t>(nz));
    tbb::parallel_for(0, nz, [&](int k) {
      auto acc = grid.getConstAccessor();
      for (int y = domain.min().y(); y <= domain.max().y(); ++y)
        for (int x = domain.min().x(); x <= domain.max().x(); ++x) {
          const openvdb::Coord c(x, y, z0 + k);
          const float v = acc.getValue(c);
          if (selected(v)) parts[static_cast<std::size_t>(k)].push_back({c, v});
        }
    });
    r.voxelsVisited = domain.volume();
  }
  std::size_t n = 0;
  for (const auto& p : parts)
    n += p.size();
  if (n == 0)
    throw Error(where, "no voxel has a value in [" + formatDouble(r.lo) + ", " +
                           formatDouble(r.hi) + "] (the volume's values span [" +
                           formatDouble(vmin) + ", " + formatDouble(vmax) + "])");

  openvdb::CoordBBox extent;
  for (const auto& p : parts)
    for (const Voxel& v : p)
      extent.expand(v.ijk);
  if (o.radius) {
    r.radiusVoxels = *o.radius;
  } else {
    r.radiusAutomatic = true;
    r.spacingVoxels = std::cbrt(static_cast<double>(extent.volume()) / static_cast<double>(n));
    r.radiusVoxels = std::max(4.0, 2.0 * r.spacingVoxels);
  }
  const Vec3d vs = volume.voxelSize();
  // index -> output positions; a ball of radiusVoxels voxels keeps its volume through it.
  const Affine3 place = o.fileFrame ? volume.fileFrame()
                        : o.world   ? Affine3::scaling(vs)
                                    : Affine3();
  const double radius = r.radiusVoxels * (o.fileFrame ? std::cbrt(std::fabs(place.determinant()))
                                          : o.world   ? std::cbrt(vs.x * vs.y * vs.z)
                                                      : 1.0);
  std::vector<Vec3d> positions;
  std::vector<double> values;
  positions.reserve(n);
  values.reserve(n);
  for (const auto& p : parts)
    for (const Voxel& v : p) {
      positions.push_back(
          place.apply(Vec3d{double(v.ijk.x()), double(v.ijk.y()), double(v.ijk.z())}));
      values.push_back(o.normalizedValue ? (range > 0 ? (v.value - vmin) / range : 0.0) : v.value);
    }
  r.points = PointSet(std::move(positions), std::vector<double>(n, radius), std::move(values), {},
                      volume.source());
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace pbvo
