// One orthographic ball's line integrals added to the rays of a rectangle, several rays at a
// time (Highway: the widest vectors this processor has). The hot loop of render mode project
// (project.cpp): a 10^7-particle 512² projection adds 9·10^8 of them. Private.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pbvo::detail {

/// @brief An orthographic ball as the rays of a fine grid see it: ray (x, y) passes at
/// distance² (g00 dx + g01x2 dy) dx + g11 dy² from its centre, dx = x − xc, dy = y − yc, and
/// adds weight · F(distance / h) where that is below h².
struct BallForm {
  double xc, yc, g00, g01x2, g11, h2, invH2, weight;
};

/// @brief Rays [x0, x1] × [y0, y1] of the fine grid (inclusive).
struct RayRect {
  int x0, x1, y0, y1;
};

/// @brief A table F[k] = F(√(k / n)), k = 0 .. n (F in u²), and its steps F[k + 1] − F[k] packed into one
/// 64-bit word per interval, so that a row loop fetches both with one gather (the fetches, not
/// the arithmetic, bound the loop): F[k] / fQuantum + 2^39 in bits 63..24, step[k] / sQuantum +
/// 2^23 in bits 23..0, each rounded to the nearest integer. The quanta are powers of two chosen
/// from the table's largest |F| and |step|, so each packed value is within half a quantum of the
/// double (≤ 2^-40 and ≤ 2^-24 of the largest, respectively) and decodes exactly.
struct PackedLineTable {
  PackedLineTable(const double* F, const double* steps, std::size_t n);
  std::vector<std::uint64_t> words;  // n + 1, the last F = step = 0
  double fQuantum = 0, sQuantum = 0;
  std::size_t n = 0;
};

/// @brief Adds the ball's weight · F(b / h) to every ray of `rect` within it: values[y · stride
/// + x] for the rays, F linearly between the table's F[k] and F[k] + step[k]. Writes no other
/// value. Returns the rays the ball crossed.
std::uint64_t addBallRows(double* values, std::size_t stride, const RayRect& rect,
                          const BallForm& ball, const PackedLineTable& table);

}  // namespace pbvo::detail
