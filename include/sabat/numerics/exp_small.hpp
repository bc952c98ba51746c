#pragma once
// exp(x) near zero without the C library's call: the right-hand side's
// exponentials of small arguments (the air and helium conductivities'
// powers, the sounding's pressure inside a layer).
//
// exp_small: |x| <= 0.2 only (kExpSmallMaxArg; a debug assertion), the
// Taylor series through x^11 (remainder below 0.2^12/12! = 8.6e-18,
// relative), evaluated in Estrin's scheme (pairs, then the powers x^2, x^4,
// x^8; why: docs/performance.md, "Numerics").
// Contract: below kExpSmallMaxUlp = 2.5 ulp against the long double expl on
// [-0.2, 0.2] (tests/numerics/test_numerics.cpp: 2e5 uniform points and the
// ends; tests/physics/test_properties.cpp, ExpSmall.*).
// exp_near_zero: exp_small inside its domain, std::exp outside (the guard:
// one compare, measured free in the ensemble's time), std::exp everywhere
// with SABAT_FAST_NUMERICS=OFF.
#include <cassert>
#include <cmath>

#include "sabat/numerics/switch.hpp"

namespace sabat::numerics {

//! The domain of exp_small: |x| <= kExpSmallMaxArg.
inline constexpr double kExpSmallMaxArg = 0.2;
//! [ulp] the largest error of exp_small on its domain against the exact exp.
inline constexpr double kExpSmallMaxUlp = 2.5;

inline double exp_small(double x) {
  assert(std::fabs(x) <= kExpSmallMaxArg && "exp_small outside |x| <= 0.2");
  constexpr double c[] = {
      1.0,         1.0,          1.0 / 2.0,     1.0 / 6.0,      1.0 / 24.0,      1.0 / 120.0,
      1.0 / 720.0, 1.0 / 5040.0, 1.0 / 40320.0, 1.0 / 362880.0, 1.0 / 3628800.0, 1.0 / 39916800.0};
  const double x2 = x * x, x4 = x2 * x2, x8 = x4 * x4;
  const double q0 = (c[0] + c[1] * x) + x2 * (c[2] + c[3] * x);
  const double q1 = (c[4] + c[5] * x) + x2 * (c[6] + c[7] * x);
  const double q2 = (c[8] + c[9] * x) + x2 * (c[10] + c[11] * x);
  return (q0 + x4 * q1) + x8 * q2;
}

inline double exp_near_zero(double x) {
  if constexpr (kFastNumerics)
    return std::fabs(x) <= kExpSmallMaxArg ? exp_small(x) : std::exp(x);
  else
    return std::exp(x);
}

}  // namespace sabat::numerics
