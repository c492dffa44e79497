// Attribute mapping, the same for every point file format: a plan resolved against the file's
// property names, then applied vertex by vertex (by the table readers and by the parallel binary
// PLY reader alike). Private to points/.
#pragma once

#include <cassert>
#include <cmath>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "core/huge_pages.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "pbvo/points/point_io.hpp"

namespace pbvo::detail {

/// A file's vertex properties besides x, y, z: name -> the integer type's maximum (0 for float
/// types), for colour scaling.
using PropertyCatalog = std::map<std::string, double>;

/// What every vertex's radius, value and colour come from; `properties` lists the file
/// properties the plan reads, in the order apply() takes their raw values.
struct AttributePlan {
  AttributeSource radius, value;
  double supportScale = 1;
  bool weights = false;  ///< particle weights m / (ρ H³) from mass and density
  AttributeSource mass, density;
  enum class Colors { None, Constant, Properties, Mapped } colors = Colors::None;
  Rgb constantColor;
  AttributeSource mapped;
  ColorTransferFunction colormap{{{0.0, Rgbd{0, 0, 0}}, {1.0, Rgbd{1, 1, 1}}}};
  double channelMax[3] = {0, 0, 0};
  std::vector<std::string> properties;
  int radiusSlot = -1, valueSlot = -1, colorSlot = -1;  // indices into `properties`
  int massSlot = -1, densitySlot = -1;
  std::string path;

  /// Resolves the options against the file's properties (unset ones take the names pbvo-extract
  /// writes). @throws Error naming `file`: no radius or value, a property it lacks, a mapped
  /// colour without a property.
  AttributePlan(const PropertyCatalog& c, const std::string& file, const PointLoadOptions& o);

  /// The radius is the points' mean spacing (PointLoadOptions::radiusFromSpacing, no radius
  /// given or in the file): call useSpacing with the cloud's bounds before apply().
  bool needsSpacing() const { return spacingPending_; }
  void useSpacing(const Box3d& bounds, std::size_t n) {
    radius = AttributeSource::constant(pointSpacing(bounds, n));
    spacingPending_ = false;
  }

  double attribute(const AttributeSource& src, int slot, const double* raw, std::size_t i) const {
    assert(!spacingPending_);
    if (src.kind() == AttributeSource::Kind::Constant) return src.constantValue();
    const double v = raw[slot];
    if (!std::isfinite(v))
      throw Error(FileLoc{path}, "vertex " + std::to_string(i) + ": property '" +
                                     src.propertyName() + "' is " + formatDouble(v));
    return src.hasMap() ? src.map()(v) : v;
  }

  /// Stores vertex i (position p, raw values of `properties`) at entry `at` of a, which has room
  /// for it.
  void apply(std::size_t i, std::size_t at, const Vec3d& p, const double* raw,
             PointArrays& a) const {
    if (!isFinite(p))
      throw Error(FileLoc{path}, "vertex " + std::to_string(i) + ": non-finite coordinate");
    a.positions[at] = p;
    const double r = supportScale * attribute(radius, radiusSlot, raw, i);
    if (!(r > 0))
      throw Error(FileLoc{path}, "vertex " + std::to_string(i) + ": radius " + formatDouble(r) +
                                     " (" + radius.describe() + ") must be > 0");
    a.radii[at] = static_cast<float>(r);
    a.values[at] = static_cast<float>(attribute(value, valueSlot, raw, i));
    if (weights) a.weights[at] = particleWeight(i, a.radii[at], raw);  // the stored H
    if (colors == Colors::Constant) a.colors[at] = constantColor;
    if (colors == Colors::Mapped) {
      const Rgbd m = colormap(attribute(mapped, colorSlot, raw, i));
      a.colors[at] = Rgb{static_cast<float>(m.r), static_cast<float>(m.g), static_cast<float>(m.b)};
    }
    if (colors != Colors::Properties) return;
    float ch[3];
    for (int k = 0; k < 3; ++k) {
      const double x = raw[colorSlot + k];
      const double v = channelMax[k] > 0 ? x / channelMax[k] : x;
      if (!(v >= 0.0 && v <= 1.0))
        throw Error(FileLoc{path}, "vertex " + std::to_string(i) + ": colour component " +
                                       formatDouble(v) + " outside [0, 1]");
      ch[k] = static_cast<float>(v);
    }
    a.colors[at] = Rgb{ch[0], ch[1], ch[2]};
  }

  /// m / (ρ r³) of vertex i, checked: m and ρ finite and > 0, the weight in float's normal range.
  float particleWeight(std::size_t i, double r, const double* raw) const;

  /// Room for n vertices in `a` (kept when it has it already).
  void allocate(std::size_t n, PointArrays& a) const {
    resizeHuge(a.positions, n);
    resizeHuge(a.radii, n);
    resizeHuge(a.values, n);
    if (colors != Colors::None) resizeHuge(a.colors, n);
    if (weights) resizeHuge(a.weights, n);
  }

 private:
  void planWeights(const PropertyCatalog& c, const PointLoadOptions& o);
  bool spacingPending_ = false;
};

}  // namespace pbvo::detail
