#include "pbvo/point_set.hpp"

#include <cmath>
#include <cstdint>
#include <limits>

#include "pbvo/error.hpp"
#include "pbvo/format.hpp"

namespace pbvo {

namespace {

[[noreturn]] void fail(const std::string& source, std::size_t i, const std::string& what) {
  throw Error(FileLoc{source}, "point " + std::to_string(i) + ": " + what);
}

}  // namespace

PointSet::PointSet(std::vector<Vec3d> positions, std::vector<double> radii,
                   std::vector<double> values, std::vector<Rgb> colors, std::string source)
    : positions_(std::move(positions)),
      radii_(std::move(radii)),
      values_(std::move(values)),
      colors_(std::move(colors)),
      source_(std::move(source)) {
  const FileLoc where{source_};
  const std::size_t n = positions_.size();
  if (n == 0) throw Error(where, "the point set is empty");
  if (n >= std::numeric_limits<std::uint32_t>::max())
    throw Error(where, std::to_string(n) + " points exceed the limit of 2^32 - 2");
  if (radii_.size() != n || values_.size() != n || (!colors_.empty() && colors_.size() != n))
    throw Error(where, "attribute arrays differ in length");
  minRadius_ = std::numeric_limits<double>::infinity();
  maxRadius_ = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3d& p = positions_[i];
    const double r = radii_[i];
    if (!isFinite(p))
      fail(source_, i,
           "non-finite coordinate (" + formatDouble(p.x) + ", " + formatDouble(p.y) + ", " +
               formatDouble(p.z) + ")");
    if (!(std::isfinite(r) && r > 0))
      fail(source_, i, "radius of influence must be finite and > 0, got " + formatDouble(r));
    if (!std::isfinite(values_[i]))
      fail(source_, i, "non-finite value " + formatDouble(values_[i]));
    if (!colors_.empty()) {
      const Rgb& c = colors_[i];
      for (const float ch : {c.r, c.g, c.b})
        if (!(ch >= 0.0f && ch <= 1.0f))
          fail(source_, i, "colour component " + formatDouble(ch) + " outside [0, 1]");
    }
    minRadius_ = std::min(minRadius_, r);
    maxRadius_ = std::max(maxRadius_, r);
    domain_.expand(p - Vec3d{r, r, r});
    domain_.expand(p + Vec3d{r, r, r});
  }
  if (!isFinite(domain_.lo) || !isFinite(domain_.hi))
    throw Error(where, "the data domain [min(p - r), max(p + r)] overflows");
}

std::size_t PointSet::memoryBytes() const {
  return positions_.capacity() * sizeof(Vec3d) + radii_.capacity() * sizeof(double) +
         values_.capacity() * sizeof(double) + colors_.capacity() * sizeof(Rgb);
}

}  // namespace pbvo
