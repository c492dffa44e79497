// Attribute sources (point_io.hpp) and the attribute plan that applies them (attribute_plan.hpp).
#include "points/attribute_plan.hpp"

#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>
#include <tuple>
#include <utility>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo {

LinearMap LinearMap::make(double inLo, double inHi, double outLo, double outHi) {
  for (const double v : {inLo, inHi, outLo, outHi})
    if (!std::isfinite(v)) throw Error("map: all four bounds must be finite numbers");
  if (!(inLo < inHi))
    throw Error("map: IN_LO must be < IN_HI, got [" + formatDouble(inLo) + ", " +
                formatDouble(inHi) + "]");
  return LinearMap{inLo, inHi, outLo, outHi};
}

LinearMap LinearMap::parse(std::string_view text, std::string_view what) {
  double v[4];
  std::string_view rest = text;
  for (int i = 0; i < 4; ++i) {
    const auto comma = rest.find(',');
    if ((i < 3) == (comma == std::string_view::npos) || !parseDouble(rest.substr(0, comma), v[i]))
      throw Error(std::string(what) + " '" + std::string(text) +
                  "': expected four finite numbers IN_LO,IN_HI,OUT_LO,OUT_HI");
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
  }
  try {
    return make(v[0], v[1], v[2], v[3]);
  } catch (const Error& e) {
    throw Error(std::string(what) + " '" + std::string(text) + "': " + e.message());
  }
}

ColorSource ColorSource::fromProperty(AttributeSource property,
                                      std::optional<ColorTransferFunction> colormap) {
  if (property.kind() != AttributeSource::Kind::Property)
    throw Error("a mapped colour needs a vertex property");
  ColorSource c;
  c.kind = Kind::Mapped;
  c.mapped = std::move(property);
  c.colormap = std::move(colormap);
  return c;
}

AttributeSource AttributeSource::constant(double v) {
  if (!std::isfinite(v)) throw Error("constant attribute must be finite, got " + formatDouble(v));
  AttributeSource s;
  s.kind_ = Kind::Constant;
  s.constant_ = v;
  return s;
}

AttributeSource AttributeSource::property(std::string name) {
  AttributeSource s;
  s.kind_ = Kind::Property;
  s.property_ = std::move(name);
  return s;
}

AttributeSource AttributeSource::property(std::string name, const LinearMap& map) {
  AttributeSource s = property(std::move(name));
  s.hasMap_ = true;
  s.map_ = map;
  return s;
}

std::string AttributeSource::describe() const {
  switch (kind_) {
    case Kind::Unset:
      return "unset";
    case Kind::Constant:
      return "constant " + formatDouble(constant_);
    case Kind::Property:
      return "property '" + property_ + "'" +
             (hasMap_
                  ? " mapped [" + formatDouble(map_.inLo) + ", " + formatDouble(map_.inHi) +
                        "] -> [" + formatDouble(map_.outLo) + ", " + formatDouble(map_.outHi) + "]"
                  : std::string());
  }
  return {};
}

namespace detail {

namespace {

std::string availableProperties(const PropertyCatalog& c) {
  std::string list = "x, y, z";
  for (const auto& [name, max] : c)
    list += ", " + name;
  return list;
}

void requireProperty(const PropertyCatalog& c, const std::string& path, const std::string& name,
                     const char* role) {
  if (!c.count(name))
    throw Error(FileLoc{path}, std::string("no vertex property '") + name + "' for the " + role +
                                   " (available: " + availableProperties(c) + ")");
}

// Unset attributes take the property names pbvo-extract (and Houdini) write, if present.
AttributeSource withDefault(const PropertyCatalog& c, const AttributeSource& src,
                            std::initializer_list<const char*> names, bool constantOne) {
  if (src.kind() != AttributeSource::Kind::Unset) return src;
  for (const char* n : names)
    if (c.count(n)) return AttributeSource::property(n);
  return constantOne ? AttributeSource::constant(1.0) : src;
}

}  // namespace

AttributePlan::AttributePlan(const PropertyCatalog& c, const std::string& file,
                             const PointLoadOptions& o)
    : path(file) {
  radius = withDefault(c, o.radius, {"pscale", "radius"}, false);
  if (radius.kind() == AttributeSource::Kind::Unset && o.radiusFromSpacing) {
    radius = AttributeSource::constant(1.0);  // replaced by useSpacing
    spacingPending_ = true;
  }
  value = withDefault(c, o.value, {"value"}, true);
  for (auto [src, role, slot] :
       {std::tuple{&radius, "radius", &radiusSlot}, std::tuple{&value, "value", &valueSlot}}) {
    if (src->kind() == AttributeSource::Kind::Unset)
      throw Error(FileLoc{path}, std::string("no ") + role +
                                     " given: use a constant or a vertex property (available: " +
                                     availableProperties(c) + ")");
    if (src->kind() == AttributeSource::Kind::Property) {
      requireProperty(c, path, src->propertyName(), role);
      *slot = static_cast<int>(properties.size());
      properties.push_back(src->propertyName());
    }
  }
  if (!(std::isfinite(o.supportScale) && o.supportScale > 0))
    throw Error(FileLoc{path}, "the support scale (the smoothing-length convention) must be "
                               "finite and > 0, got " + formatDouble(o.supportScale));
  supportScale = o.supportScale;
  if (o.particleWeights) planWeights(c, o);
  using K = ColorSource::Kind;
  const ColorSource& cs = o.color;
  if (cs.kind == K::Constant) {
    colors = Colors::Constant;
    constantColor = cs.constant;
  } else if (cs.kind == K::Mapped) {
    if (cs.mapped.kind() != AttributeSource::Kind::Property)
      throw Error(FileLoc{path}, "a mapped colour needs a vertex property");
    requireProperty(c, path, cs.mapped.propertyName(), "colour");
    colors = Colors::Mapped;
    mapped = cs.mapped;
    if (cs.colormap) colormap = *cs.colormap;
    colorSlot = static_cast<int>(properties.size());
    properties.push_back(cs.mapped.propertyName());
  } else if (cs.kind == K::Properties ||
             (cs.kind == K::Auto && c.count(cs.red) && c.count(cs.green) && c.count(cs.blue))) {
    colors = Colors::Properties;
    colorSlot = static_cast<int>(properties.size());
    int k = 0;
    for (const std::string* name : {&cs.red, &cs.green, &cs.blue}) {
      requireProperty(c, path, *name, "colour");
      channelMax[k++] = c.at(*name);
      properties.push_back(*name);
    }
  }
}

void AttributePlan::planWeights(const PropertyCatalog& c, const PointLoadOptions& o) {
  weights = true;
  mass = withDefault(c, o.mass, {"Masses", "mass"}, false);
  density = withDefault(c, o.density, {"Density", "Densities", "density"}, false);
  for (auto [src, role, slot, names] :
       {std::tuple{&mass, "particle mass", &massSlot, "Masses or mass"},
        std::tuple{&density, "particle density", &densitySlot, "Density, Densities or density"}}) {
    if (src->kind() == AttributeSource::Kind::Unset)
      throw Error(FileLoc{path}, std::string("the sph blends need a ") + role + ": no " + names +
                                     " (available: " + availableProperties(c) + ")");
    if (src->kind() == AttributeSource::Kind::Property) {
      requireProperty(c, path, src->propertyName(), role);
      *slot = static_cast<int>(properties.size());
      properties.push_back(src->propertyName());
    }
  }
}

float AttributePlan::particleWeight(std::size_t i, double r, const double* raw) const {
  const double m = attribute(mass, massSlot, raw, i), rho = attribute(density, densitySlot, raw, i);
  for (auto [v, src] : {std::pair{m, &mass}, std::pair{rho, &density}})
    if (!(v > 0))
      throw Error(FileLoc{path}, "vertex " + std::to_string(i) + ": " + src->describe() + " is " +
                                     formatDouble(v) + ", must be > 0");
  const double w = m / rho / (r * r * r);
  if (!(w >= std::numeric_limits<float>::min() && w <= std::numeric_limits<float>::max()))
    throw Error(FileLoc{path}, "vertex " + std::to_string(i) + ": the particle weight m / (rho H^3) = " +
                                   formatDouble(w) + " is outside float's normal range");
  return static_cast<float>(w);
}

}  // namespace detail

}  // namespace pbvo
