/// @file procedural.hpp
/// @brief Built-in scalar fields of the normalised coordinate x in [0, 1]³ (Chen 2005 section 4.1).
///
/// With c = (½, ½, ½):
/// - sphere:     F = max(0, 1 - 2|x - c|)
/// - cylinder:   F = max(0, 1 - 2|(x, y) - (½, ½)|)          (axis z)
/// - parabolic:  F = clamp01(z - 4((x - ½)² + (y - ½)²))
/// - hyperbolic: F = clamp01(1 - 4 |(x - ½)² + (y - ½)² - (z - ½)²|)
/// - random:     a seeded R³ lattice of uniform [0, 1) values, trilinearly interpolated with the
///               lattice spanning [0, 1]³ (point (i, j, k) at x = (i, j, k) / (R - 1)); with more
///               than one octave, fractal Brownian motion: Σ_o gᵒ L(x·λᵒ + δ_o) / Σ_o gᵒ, the
///               lattice repeating periodically and each octave shifted by δ_o, so F stays in [0,
///               1]
/// - constant:   F = value
/// Gradients are analytic (0 where F is clamped, and at the apex of sphere and cylinder).
///
/// Thread safety: immutable; evaluation is reentrant.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pbvo/field/blend.hpp"
#include "pbvo/core/math.hpp"

namespace pbvo {

/// @brief Parameters of the `random` field.
struct RandomFieldParams {
  int resolution = 16;  ///< lattice points per axis, in [2, 512]
  std::uint64_t seed = 1;
  int octaves = 1;        ///< in [1, 16]
  double lacunarity = 2;  ///< frequency factor per octave, > 0
  double gain = 0.5;      ///< amplitude factor per octave, in (0, 1]
};

/// @brief One of the built-in fields (see the file comment).
class ProceduralField {
 public:
  enum class Kind { Sphere, Cylinder, Parabolic, Hyperbolic, Random, Constant };

  static ProceduralField sphere() { return ProceduralField(Kind::Sphere); }
  static ProceduralField cylinder() { return ProceduralField(Kind::Cylinder); }
  static ProceduralField parabolic() { return ProceduralField(Kind::Parabolic); }
  static ProceduralField hyperbolic() { return ProceduralField(Kind::Hyperbolic); }
  /// @throws Error naming the parameter outside its range.
  static ProceduralField random(const RandomFieldParams& params = {});
  /// @throws Error unless value is finite.
  static ProceduralField constant(double value);
  /// @brief The names a scene's `field` takes: sphere, cylinder, parabolic, hyperbolic, random,
  /// constant.
  static const std::vector<std::string>& names();
  /// @brief The field called `name`: `random` with `random`'s parameters, `constant` with `value`
  /// (required), the others without parameters.
  /// @throws Error for an unknown name (listing names()), a constant without a value, or a
  ///         parameter out of range.
  static ProceduralField named(std::string_view name, const RandomFieldParams& random = {},
                               std::optional<double> value = {});

  Kind kind() const { return kind_; }
  /// The `random` field's parameters (the defaults for the other kinds).
  const RandomFieldParams& randomParams() const { return random_; }
  /// "sphere", "cylinder", ..., the names scene files use.
  std::string name() const;
  double value(const Vec3d& x) const;
  /// F and ∇F with respect to x.
  ValueGradient valueGradient(const Vec3d& x) const;

 private:
  explicit ProceduralField(Kind k) : kind_(k) {}
  ValueGradient lattice(const Vec3d& p) const;  // one periodic trilinear lattice lookup

  Kind kind_;
  double constant_ = 0;
  RandomFieldParams random_;
  std::shared_ptr<const std::vector<float>> lattice_;
};

}  // namespace pbvo
