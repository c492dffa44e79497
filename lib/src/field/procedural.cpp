#include "pbvo/field/procedural.hpp"

#include <cmath>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "pbvo/core/generators.hpp"

namespace pbvo {

ProceduralField ProceduralField::random(const RandomFieldParams& p) {
  if (p.resolution < 2 || p.resolution > 512)
    throw Error("random field: resolution must be in [2, 512], got " +
                std::to_string(p.resolution));
  if (p.octaves < 1 || p.octaves > 16)
    throw Error("random field: octaves must be in [1, 16], got " + std::to_string(p.octaves));
  if (!(std::isfinite(p.lacunarity) && p.lacunarity > 0))
    throw Error("random field: lacunarity must be > 0, got " + formatDouble(p.lacunarity));
  if (!(p.gain > 0 && p.gain <= 1))
    throw Error("random field: gain must be in (0, 1], got " + formatDouble(p.gain));
  ProceduralField f(Kind::Random);
  f.random_ = p;
  const std::size_t n = static_cast<std::size_t>(p.resolution);
  auto values = std::make_shared<std::vector<float>>(n * n * n);
  UniformRandom rnd(p.seed);
  for (float& v : *values)
    v = static_cast<float>(rnd.next());
  f.lattice_ = std::move(values);
  return f;
}

const std::vector<std::string>& ProceduralField::names() {
  static const std::vector<std::string> n{"sphere",     "cylinder", "parabolic",
                                          "hyperbolic", "random",   "constant"};
  return n;
}

ProceduralField ProceduralField::named(std::string_view name, const RandomFieldParams& random,
                                       std::optional<double> value) {
  if (name == "sphere") return sphere();
  if (name == "cylinder") return cylinder();
  if (name == "parabolic") return parabolic();
  if (name == "hyperbolic") return hyperbolic();
  if (name == "random") return ProceduralField::random(random);
  if (name == "constant") {
    if (!value) throw Error("the constant field needs 'value'");
    return constant(*value);
  }
  throw Error("unknown field '" + std::string(name) + "' (expected " + oneOf(names()) + ")");
}

ProceduralField ProceduralField::constant(double value) {
  if (!std::isfinite(value)) throw Error("constant field: value must be finite");
  ProceduralField f(Kind::Constant);
  f.constant_ = value;
  return f;
}

std::string ProceduralField::name() const {
  switch (kind_) {
    case Kind::Sphere:
      return "sphere";
    case Kind::Cylinder:
      return "cylinder";
    case Kind::Parabolic:
      return "parabolic";
    case Kind::Hyperbolic:
      return "hyperbolic";
    case Kind::Random:
      return "random";
    case Kind::Constant:
      return "constant";
  }
  return {};
}

double ProceduralField::value(const Vec3d& x) const {
  switch (kind_) {
    case Kind::Sphere:
      return std::max(0.0, 1.0 - 2.0 * length(x - Vec3d{0.5, 0.5, 0.5}));
    case Kind::Cylinder:
      return std::max(0.0, 1.0 - 2.0 * std::hypot(x.x - 0.5, x.y - 0.5));
    case Kind::Parabolic:
      return clamp01(x.z - 4.0 * (sqr(x.x - 0.5) + sqr(x.y - 0.5)));
    case Kind::Hyperbolic:
      return clamp01(1.0 - 4.0 * std::fabs(sqr(x.x - 0.5) + sqr(x.y - 0.5) - sqr(x.z - 0.5)));
    case Kind::Constant:
      return constant_;
    case Kind::Random:
      return valueGradient(x).value;
  }
  return 0.0;
}

ValueGradient ProceduralField::lattice(const Vec3d& p) const {
  const int n = random_.resolution;
  const std::vector<float>& L = *lattice_;
  int i0[3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    const double fl = std::floor(p[a]);
    f[a] = p[a] - fl;
    const double wrapped = std::fmod(fl, static_cast<double>(n));
    i0[a] = static_cast<int>(wrapped < 0 ? wrapped + n : wrapped);
  }
  auto at = [&](int dx, int dy, int dz) {
    const std::size_t i = static_cast<std::size_t>((i0[0] + dx) % n);
    const std::size_t j = static_cast<std::size_t>((i0[1] + dy) % n);
    const std::size_t k = static_cast<std::size_t>((i0[2] + dz) % n);
    return static_cast<double>(
        L[(k * static_cast<std::size_t>(n) + j) * static_cast<std::size_t>(n) + i]);
  };
  const double c000 = at(0, 0, 0), c100 = at(1, 0, 0), c010 = at(0, 1, 0), c110 = at(1, 1, 0);
  const double c001 = at(0, 0, 1), c101 = at(1, 0, 1), c011 = at(0, 1, 1), c111 = at(1, 1, 1);
  const double fx = f[0], fy = f[1], fz = f[2];
  const double x00 = c000 + fx * (c100 - c000), x10 = c010 + fx * (c110 - c010);
  const double x01 = c001 + fx * (c101 - c001), x11 = c011 + fx * (c111 - c011);
  const double y0 = x00 + fy * (x10 - x00), y1 = x01 + fy * (x11 - x01);
  ValueGradient r;
  r.value = y0 + fz * (y1 - y0);
  const double dx0 = (c100 - c000) + fy * ((c110 - c010) - (c100 - c000));
  const double dx1 = (c101 - c001) + fy * ((c111 - c011) - (c101 - c001));
  r.gradient = {dx0 + fz * (dx1 - dx0), (x10 - x00) + fz * ((x11 - x01) - (x10 - x00)), y1 - y0};
  return r;
}

ValueGradient ProceduralField::valueGradient(const Vec3d& x) const {
  const Vec3d c{0.5, 0.5, 0.5};
  ValueGradient r;
  if (kind_ != Kind::Random) r.value = value(x);
  switch (kind_) {
    case Kind::Sphere: {
      const double d = length(x - c);
      if (r.value > 0 && d > 0) r.gradient = (x - c) * (-2.0 / d);
      break;
    }
    case Kind::Cylinder: {
      const double d = std::hypot(x.x - 0.5, x.y - 0.5);
      if (r.value > 0 && d > 0) r.gradient = Vec3d{x.x - 0.5, x.y - 0.5, 0} * (-2.0 / d);
      break;
    }
    case Kind::Parabolic:
      if (r.value > 0 && r.value < 1) r.gradient = {-8.0 * (x.x - 0.5), -8.0 * (x.y - 0.5), 1.0};
      break;
    case Kind::Hyperbolic: {
      const double q = sqr(x.x - 0.5) + sqr(x.y - 0.5) - sqr(x.z - 0.5);
      if (r.value > 0 && r.value < 1 && q != 0) {
        const double s = q > 0 ? -4.0 : 4.0;  // d/dx of -4|q|
        r.gradient = {s * 2.0 * (x.x - 0.5), s * 2.0 * (x.y - 0.5), -s * 2.0 * (x.z - 0.5)};
      }
      break;
    }
    case Kind::Constant:
      break;
    case Kind::Random: {
      const double scale0 = static_cast<double>(random_.resolution - 1);
      double amplitude = 1.0, frequency = scale0, norm = 0.0;
      for (int o = 0; o < random_.octaves; ++o) {
        // Octave shifts decorrelate the octaves that share one lattice.
        const double shift = 17.31 * o;
        const ValueGradient l = lattice(x * frequency + Vec3d{shift, 1.37 * shift, 2.11 * shift});
        r.value += amplitude * l.value;
        r.gradient += l.gradient * (amplitude * frequency);
        norm += amplitude;
        amplitude *= random_.gain;
        frequency *= random_.lacunarity;
      }
      r.value = clamp01(r.value / norm);
      r.gradient = r.gradient * (1.0 / norm);
      break;
    }
  }
  return r;
}

}  // namespace pbvo
