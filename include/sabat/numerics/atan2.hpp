#pragma once
// atan2 for the geodetic angles a gridded-weather flight needs on every
// right-hand-side evaluation (flight/dynamics.hpp, GeoConverter), at a
// half the C library's instructions (docs/performance.md, "Numerics").
//
// Derivation: with n = min(|y|, |x|), d = max(|y|, |x|) and t = n / d in
// [0, 1], atan(t) = atan(c) + atan(v), c = k/8 the nearest eighth (k = 0..8)
// and v = (t - c) / (1 + t c) = (n - c d) / (d + c n), so |v| <= 1/16; atan(v)
// = v (1 - v^2/3 + v^4/5 - ... - v^14/15) (the next term is below 4e-21 of
// v; evaluated in Estrin's scheme), atan(c) from a table of the nine values
// (correctly rounded, computed to 40 digits). Then the octant: pi/2 - r when
// |y| > |x|, pi - r for x < 0 (or x = -0), the sign of y. Error: the
// table's half ulp, ~2 ulp of v in the small term, one rounding per
// reflection.
// Contract: below kAtan2FastMaxUlp = 4 ulp of the result against the long
// double atan2l, for every finite (y, x) not both 0; measured on (y, x)
// uniform on the circle (every octant) and over 1e-300..1e300 in each
// coordinate (tests/numerics/test_numerics.cpp; tests/physics/test_atan2.cpp
// against std::atan2). Domain guard: zeros, infinities and NaN go to
// std::atan2 (one compare on the path, already there).
#include <cmath>

#include "sabat/numerics/switch.hpp"

namespace sabat::numerics {

//! [ulp] the largest error of atan2_fast against the exact atan2.
inline constexpr double kAtan2FastMaxUlp = 4.0;

inline double atan2_fast(double y, double x) {
  constexpr double kPi = 3.141592653589793;
  constexpr double kHalfPi = 1.5707963267948966;
  constexpr double kAtanEighths[9] = {0.0,
                                      0.12435499454676144,
                                      0.24497866312686414,
                                      0.35877067027057225,
                                      0.4636476090008061,
                                      0.5585993153435624,
                                      0.6435011087932844,
                                      0.7188299996216245,
                                      0.7853981633974483};
  const double ax = std::fabs(x), ay = std::fabs(y);
  const bool steep = ay > ax;
  const double n = steep ? ax : ay, d = steep ? ay : ax;
  // Zeros, infinities and NaN (n >= 0 is false for NaN) to the library.
  if (!(d > 0.0 && d <= 1.7976931348623157e308 && n >= 0.0)) return std::atan2(y, x);
  const int k = static_cast<int>(8.0 * (n / d) + 0.5);
  const double c = 0.125 * static_cast<double>(k);
  const double v = (n - c * d) / (d + c * n);
  const double v2 = v * v, v4 = v2 * v2, v8 = v4 * v4;
  const double q0 = (1.0 - v2 * (1.0 / 3.0)) + v4 * (1.0 / 5.0 - v2 * (1.0 / 7.0));
  const double q1 = (1.0 / 9.0 - v2 * (1.0 / 11.0)) + v4 * (1.0 / 13.0 - v2 * (1.0 / 15.0));
  double r = kAtanEighths[k] + v * (q0 + v8 * q1);
  if (steep) r = kHalfPi - r;
  if (std::signbit(x)) r = kPi - r;
  return std::signbit(y) ? -r : r;
}

//! The physics' atan2: atan2_fast, or std::atan2 with SABAT_FAST_NUMERICS=OFF.
inline double atan2(double y, double x) {
  if constexpr (kFastNumerics)
    return atan2_fast(y, x);
  else
    return std::atan2(y, x);
}

}  // namespace sabat::numerics
