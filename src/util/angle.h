// The angle between two vectors from its sine and cosine parts, in double,
// without libm's atan2.
//
// Why: the contour form factor (transport/form_factor.cpp) sums one angle
// per edge of the emitter for every quadrature point, and glibc's atan2
// (correctly rounded, with slow paths) was 40% of a default solve of the SH
// hall (perf, 2026-12-23). This is one division and a degree-9 polynomial.
#pragma once

#include <cmath>
#include <numbers>

namespace hrad {

// atan2(y, x) for y >= 0: the angle in [0, pi] between a vector and another
// at |cross| = y, dot = x. Relative error within 5e-16 (2.5 units in the
// last place; libm's is half a unit) over finite inputs (test AngleTest).
// Returns 0 for y = x = 0 and NaN where an input is NaN.
//
// Range reduction: phi = atan(lo / hi) with lo = min(y, |x|), hi = max, so
// phi is in [0, pi/4]; beyond tan(pi/8) it is pi/4 + atan((lo - hi) / (lo +
// hi)), so the polynomial's argument u has |u| <= tan(pi/8) either way, from
// one division. atan(u) = u + u^3 P(u^2), P the Chebyshev fit of degree 9 on
// [0, tan^2(pi/8)] (mpmath.chebyfit, 50 digits), evaluated by Horner's rule.
inline double AngleFromSinCos(double y, double x) {
  constexpr double kTanPiOver8 = 0.41421356237309503;  // tan(pi / 8)
  const double ax = std::abs(x);
  const bool steep = y > ax;  // NaN: false, and then lo or hi is NaN
  const double lo = steep ? ax : y, hi = steep ? y : ax;
  if (hi == 0.0) return 0.0;
  const bool upper = lo > kTanPiOver8 * hi;
  const double u = upper ? (lo - hi) / (lo + hi) : lo / hi;
  const double s = u * u;
  double p = 0.02275052699336167;
  p = p * s - 0.04483334622272886;
  p = p * s + 0.05736332165907643;
  p = p * s - 0.06649613695291669;
  p = p * s + 0.0769105515839315;
  p = p * s - 0.09090852557176049;
  p = p * s + 0.11111109636534361;
  p = p * s - 0.1428571426609662;
  p = p * s + 0.19999999999898407;
  p = p * s - 0.3333333333333325;
  double phi = u + u * s * p;
  if (upper) phi += 0.25 * std::numbers::pi;
  if (steep) phi = 0.5 * std::numbers::pi - phi;
  return x < 0.0 ? std::numbers::pi - phi : phi;
}

}  // namespace hrad
