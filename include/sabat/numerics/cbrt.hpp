#pragma once
// Cube root for the right-hand side (balloon geometry, convection
// correlations), without a division (why: docs/performance.md, "Numerics").
//
// Method: x = m 2^(3q) with m in [1, 8), taken apart with bit operations
// (no frexp/ldexp, and no overflow or underflow below):
//  1. r0 ~ m^(-1/3) from a table of 3 x 64 values, one per 1/64 of each
//     octave [2^k, 2^(k+1)) of m, at its centre (so |r0 m^(1/3) - 1| <=
//     1/384); the table is computed at compile time by bisection;
//  2. r1 = r0 (1 - d)^(-1/3) with d = 1 - m r0^3 (|d| <= 1/128), the binomial
//     series to d^5: 1 + d/3 + 2d^2/9 + 14d^3/81 + 35d^4/243 + 91d^5/729; the
//     first term left out, 728 d^6 / 6561, is below 3e-14;
//  3. t = m r1^2 ~ m^(1/3), and one Newton step for t^3 = m written as a
//     small correction with r1^2 in place of 1/t^2 (equal to 3e-14):
//     t + (m - t^3) r1^2 / 3, error ~1e-27 before rounding; the rounding of
//     t^3 (about 1 ulp of m) moves the result by ~1/3 ulp, the final sum by
//     0.5 ulp;
//  4. the result scaled by 2^q, exactly, and given x's sign.
// Contract: below 1 ulp (kCubeRootMaxUlp) for every double, measured
// against the 64-bit-significand long double cbrtl: 0.96 ulp the largest
// over 2e7 random doubles of every exponent (scripts/bench-accuracy.sh
// --numerics), 1 ulp asserted over 2e5 of them in the test
// (tests/numerics/test_numerics.cpp, tests/physics/test_cbrt.cpp: exact
// cubes, special values). Domain: every double, so no guard; exact
// cube_root(+-0) = +-0, cube_root(+-inf) = +-inf, NaN -> NaN.
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>

#include "sabat/numerics/switch.hpp"

namespace sabat::numerics {

//! [ulp] the largest error of cube_root against the exact cube root.
inline constexpr double kCubeRootMaxUlp = 1.0;

namespace detail {
inline constexpr int kCbrtTableBits = 6;  // 64 intervals per octave of m

// m^(-1/3) at the centre of each interval, by bisection of r^3 m = 1 on
// [0.4, 1.01] (the root lies in [0.5, 1] for m in [1, 8)) to the last bit.
constexpr std::array<double, (3 << kCbrtTableBits)> make_inverse_cbrt_table() {
  std::array<double, (3 << kCbrtTableBits)> t{};
  constexpr int n = 1 << kCbrtTableBits;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < n; ++j) {
      const double c = static_cast<double>(1 << k) * (1.0 + (j + 0.5) / n);
      double lo = 0.4, hi = 1.01;
      for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (mid * mid * mid * c > 1.0)
          hi = mid;
        else
          lo = mid;
      }
      t[static_cast<std::size_t>(k * n + j)] = 0.5 * (lo + hi);
    }
  return t;
}
inline constexpr std::array<double, (3 << kCbrtTableBits)> kInverseCbrt = make_inverse_cbrt_table();
}  // namespace detail

//! x^(1/3) for any double, below 1 ulp (see above). No allocation, no errno.
inline double cube_root(double x) {
  constexpr std::uint64_t kSign = 0x8000000000000000ull;
  constexpr std::uint64_t kFraction = 0x000fffffffffffffull;
  const std::uint64_t u = std::bit_cast<std::uint64_t>(x);
  const std::uint64_t sign = u & kSign;
  std::uint64_t a = u ^ sign;                              // |x|
  if (a >= 0x7ff0000000000000ull || a == 0) return x + x;  // NaN, +-inf, +-0
  int e = static_cast<int>(a >> 52) - 1023;
  if (e == -1023) {  // subnormal: scale by 2^54 into the normal range
    a = std::bit_cast<std::uint64_t>(std::bit_cast<double>(a) * 0x1p54);
    e = static_cast<int>(a >> 52) - 1023 - 54;
  }
  const int q = (e + 1200) / 3 - 400;  // floor(e / 3), e >= -1128
  const int k = e - 3 * q;             // 0, 1 or 2
  const std::uint64_t f = a & kFraction;
  const double m = std::bit_cast<double>(f | (static_cast<std::uint64_t>(1023 + k) << 52));
  const double r0 =
      detail::kInverseCbrt[(static_cast<std::size_t>(k) << detail::kCbrtTableBits) |
                           static_cast<std::size_t>(f >> (52 - detail::kCbrtTableBits))];
  const double d = 1.0 - m * (r0 * r0 * r0);  // step 2
  const double d2 = d * d;
  const double s = (1.0 / 3.0 + (2.0 / 9.0) * d) +
                   d2 * ((14.0 / 81.0 + (35.0 / 243.0) * d) + d2 * (91.0 / 729.0));
  const double r1 = r0 + r0 * (d * s);
  const double r2 = r1 * r1;
  double t = m * r2;  // step 3
  t = t + (m - t * t * t) * (r2 * (1.0 / 3.0));
  const double scale = std::bit_cast<double>(static_cast<std::uint64_t>(1023 + q) << 52);
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(t * scale) | sign);
}

//! The physics' cube root: cube_root, or std::cbrt with SABAT_FAST_NUMERICS=OFF.
inline double cbrt(double x) {
  if constexpr (kFastNumerics)
    return cube_root(x);
  else
    return std::cbrt(x);
}

}  // namespace sabat::numerics
