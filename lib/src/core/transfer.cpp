#include "pbvo/core/transfer.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo {

namespace {

template <class Value, class Check>
void validate(const std::vector<std::pair<double, Value>>& points, const char* what, Check check) {
  if (points.empty()) throw Error(std::string(what) + ": at least one control point is needed");
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double s = points[i].first;
    // Counted from 1, as a reader counts the points of the list.
    const std::string where = std::string(what) + ": control point " + std::to_string(i + 1) +
                              " of " + std::to_string(points.size());
    if (!std::isfinite(s)) throw Error(where + ": the scalar must be finite");
    if (i > 0 && s < points[i - 1].first)
      throw Error(where + ": scalars must be non-decreasing (" + formatDouble(points[i - 1].first) +
                  " then " + formatDouble(s) + ")");
    check(points[i].second, where);
  }
}

void checkUnit(double v, const std::string& where) {
  if (!(v >= 0.0 && v <= 1.0))
    throw Error(where + ": value " + formatDouble(v) + " outside [0, 1]");
}

// Index of the first control point with s_i > s (the segment's right end), in [0, size].
template <class Points>
std::size_t upper(const Points& points, double s) {
  return static_cast<std::size_t>(
      std::upper_bound(points.begin(), points.end(), s,
                       [](double x, const auto& p) { return x < p.first; }) -
      points.begin());
}

}  // namespace

TransferFunction::TransferFunction(std::vector<std::pair<double, double>> points)
    : points_(std::move(points)) {
  validate(points_, "opacity transfer function", checkUnit);
}

double TransferFunction::operator()(double s) const {
  const std::size_t k = upper(points_, s);
  if (k == 0) return points_.front().second;
  if (k == points_.size()) return points_.back().second;
  const auto& [s0, v0] = points_[k - 1];
  const auto& [s1, v1] = points_[k];
  const double t = (s - s0) / (s1 - s0);  // s1 > s0: s0 <= s < s1
  return std::clamp(v0 + t * (v1 - v0), 0.0, 1.0);
}

double TransferFunction::maxOver(double a, double b) const {
  double m = std::max((*this)(a), (*this)(b));
  for (const auto& [s, o] : points_)
    if (s > a && s < b) m = std::max(m, o);
  return m;
}

double TransferFunction::slope(double s) const {
  const std::size_t k = upper(points_, s);
  if (k == 0 || k == points_.size()) return 0.0;
  const auto& [s0, v0] = points_[k - 1];
  const auto& [s1, v1] = points_[k];
  return (v1 - v0) / (s1 - s0);
}

ColorTransferFunction::ColorTransferFunction(std::vector<std::pair<double, Rgbd>> points)
    : points_(std::move(points)) {
  validate(points_, "colour transfer function", [](const Rgbd& c, const std::string& where) {
    checkUnit(c.r, where);
    checkUnit(c.g, where);
    checkUnit(c.b, where);
  });
}

Rgbd ColorTransferFunction::operator()(double s) const {
  const std::size_t k = upper(points_, s);
  if (k == 0) return points_.front().second;
  if (k == points_.size()) return points_.back().second;
  const auto& [s0, c0] = points_[k - 1];
  const auto& [s1, c1] = points_[k];
  const double t = (s - s0) / (s1 - s0);
  return {std::clamp(c0.r + t * (c1.r - c0.r), 0.0, 1.0),
          std::clamp(c0.g + t * (c1.g - c0.g), 0.0, 1.0),
          std::clamp(c0.b + t * (c1.b - c0.b), 0.0, 1.0)};
}

}  // namespace pbvo
