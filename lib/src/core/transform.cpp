#include "pbvo/core/transform.hpp"

#include <cmath>
#include <numbers>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"

namespace pbvo {

Affine3 Affine3::translation(const Vec3d& t) {
  if (!isFinite(t)) throw Error("translate: components must be finite");
  Affine3 m;
  m.t_ = t;
  return m;
}

Affine3 Affine3::scaling(const Vec3d& s) {
  for (int i = 0; i < 3; ++i)
    if (!(std::isfinite(s[i]) && s[i] != 0.0))
      throw Error("scale: factors must be finite and non-zero, got " + formatDouble(s[i]));
  Affine3 m;
  for (int i = 0; i < 3; ++i)
    m.a_[i][i] = s[i];
  return m;
}

Affine3 Affine3::rotation(const Vec3d& axis, double degrees) {
  const double len = length(axis);
  if (!(std::isfinite(len) && len > 0.0)) throw Error("rotate: the axis must be a non-zero vector");
  if (!std::isfinite(degrees)) throw Error("rotate: the angle must be finite");
  const Vec3d n = axis * (1.0 / len);
  const double rad = degrees * std::numbers::pi / 180.0;
  const double c = std::cos(rad), s = std::sin(rad), k = 1.0 - c;
  Affine3 m;  // Rodrigues' formula
  m.a_[0][0] = c + n.x * n.x * k;
  m.a_[0][1] = n.x * n.y * k - n.z * s;
  m.a_[0][2] = n.x * n.z * k + n.y * s;
  m.a_[1][0] = n.y * n.x * k + n.z * s;
  m.a_[1][1] = c + n.y * n.y * k;
  m.a_[1][2] = n.y * n.z * k - n.x * s;
  m.a_[2][0] = n.z * n.x * k - n.y * s;
  m.a_[2][1] = n.z * n.y * k + n.x * s;
  m.a_[2][2] = c + n.z * n.z * k;
  return m;
}

Affine3 Affine3::fromMatrix(const double m[4][4]) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      if (!std::isfinite(m[r][c])) throw Error("matrix: entries must be finite");
  if (m[3][0] != 0 || m[3][1] != 0 || m[3][2] != 0 || m[3][3] != 1)
    throw Error("matrix: the last row must be 0 0 0 1 (affine maps only)");
  Affine3 a;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      a.a_[r][c] = m[r][c];
    a.t_[r] = m[r][3];
  }
  return a;
}

Affine3 Affine3::operator*(const Affine3& o) const {
  Affine3 m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      m.a_[r][c] = a_[r][0] * o.a_[0][c] + a_[r][1] * o.a_[1][c] + a_[r][2] * o.a_[2][c];
  m.t_ = apply(o.t_);
  return m;
}

Box3d Affine3::applyToBox(const Box3d& b) const {
  Box3d out;
  if (b.empty()) return out;
  for (int corner = 0; corner < 8; ++corner)
    out.expand(apply({corner & 1 ? b.hi.x : b.lo.x, corner & 2 ? b.hi.y : b.lo.y,
                      corner & 4 ? b.hi.z : b.lo.z}));
  return out;
}

double Affine3::determinant() const {
  return a_[0][0] * (a_[1][1] * a_[2][2] - a_[1][2] * a_[2][1]) -
         a_[0][1] * (a_[1][0] * a_[2][2] - a_[1][2] * a_[2][0]) +
         a_[0][2] * (a_[1][0] * a_[2][1] - a_[1][1] * a_[2][0]);
}

Affine3 Affine3::inverse() const {
  const double det = determinant();
  double rows = 1.0;
  for (int r = 0; r < 3; ++r)
    rows *= std::sqrt(sqr(a_[r][0]) + sqr(a_[r][1]) + sqr(a_[r][2]));
  if (!(std::fabs(det) > 1e-12 * rows))
    throw Error("transform is singular (determinant " + formatDouble(det) + ")");
  Affine3 inv;
  const double d = 1.0 / det;
  inv.a_[0][0] = (a_[1][1] * a_[2][2] - a_[1][2] * a_[2][1]) * d;
  inv.a_[0][1] = (a_[0][2] * a_[2][1] - a_[0][1] * a_[2][2]) * d;
  inv.a_[0][2] = (a_[0][1] * a_[1][2] - a_[0][2] * a_[1][1]) * d;
  inv.a_[1][0] = (a_[1][2] * a_[2][0] - a_[1][0] * a_[2][2]) * d;
  inv.a_[1][1] = (a_[0][0] * a_[2][2] - a_[0][2] * a_[2][0]) * d;
  inv.a_[1][2] = (a_[0][2] * a_[1][0] - a_[0][0] * a_[1][2]) * d;
  inv.a_[2][0] = (a_[1][0] * a_[2][1] - a_[1][1] * a_[2][0]) * d;
  inv.a_[2][1] = (a_[0][1] * a_[2][0] - a_[0][0] * a_[2][1]) * d;
  inv.a_[2][2] = (a_[0][0] * a_[1][1] - a_[0][1] * a_[1][0]) * d;
  inv.t_ = inv.applyLinear(t_) * -1.0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(inv.a_[r][c])) throw Error("transform is singular (inverse overflows)");
  if (!isFinite(inv.t_)) throw Error("transform is singular (inverse overflows)");
  return inv;
}

bool Affine3::isIdentity() const {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if (a_[r][c] != (r == c ? 1.0 : 0.0)) return false;
  return t_ == Vec3d{};
}

}  // namespace pbvo
