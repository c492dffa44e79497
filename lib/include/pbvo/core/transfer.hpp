/// @file transfer.hpp
/// @brief Piecewise-linear transfer functions: scalar -> opacity and scalar -> colour.
///
/// Control points (s_i, value_i) with non-decreasing s_i; between two points the value is linear
/// in s; below the first and above the last point it is clamped to that point's value. Two points
/// with the same s make a step (the value right of the step is the second one).
///
/// Thread safety: immutable value types.
#pragma once

#include <utility>
#include <vector>

#include "pbvo/core/color.hpp"

namespace pbvo {

/// @brief Scalar -> opacity in [0, 1].
class TransferFunction {
 public:
  /// @throws Error if empty, if s is not non-decreasing or not finite, or an opacity is outside
  ///         [0, 1]; the message names the offending control point (0-based).
  explicit TransferFunction(std::vector<std::pair<double, double>> points);

  double operator()(double s) const;
  /// dO/ds: the slope of the segment containing s (0 outside the control points and on steps).
  double slope(double s) const;
  const std::vector<std::pair<double, double>>& points() const { return points_; }
  /// @brief The largest opacity over [a, b] (a <= b): at a, at b or at a control point between,
  /// since the function is linear between control points.
  double maxOver(double a, double b) const;

 private:
  std::vector<std::pair<double, double>> points_;
};

/// @brief Scalar -> colour with components in [0, 1].
class ColorTransferFunction {
 public:
  /// @throws Error as TransferFunction, for colour components outside [0, 1].
  explicit ColorTransferFunction(std::vector<std::pair<double, Rgbd>> points);

  Rgbd operator()(double s) const;
  const std::vector<std::pair<double, Rgbd>>& points() const { return points_; }

 private:
  std::vector<std::pair<double, Rgbd>> points_;
};

}  // namespace pbvo
