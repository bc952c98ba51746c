#pragma once
// exp(x) near zero without the C library's call: the right-hand side's
// exponentials of small arguments (the air and helium conductivities'
// powers, the sounding's pressure inside a layer).
//
// exp_small: |x| <= 0.2 only (the caller checks), the Taylor series through
// x^11 (remainder below 0.2^12/12! = 8.6e-18, relative), evaluated in
// Estrin's scheme (pairs, then the powers x^2, x^4, x^8): a dependency chain
// of 5 multiply-adds instead of Horner's 11, the same terms. Within 2.5 ulp
// of exp (tests/physics/test_properties.cpp, ExpSmall.*).
// exp_near_zero: exp_small where it holds, std::exp elsewhere.
#include <cmath>

namespace sabat::physics {

inline double exp_small(double x) {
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
  return std::fabs(x) <= 0.2 ? exp_small(x) : std::exp(x);
}

}  // namespace sabat::physics
