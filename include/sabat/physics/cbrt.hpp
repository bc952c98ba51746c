#pragma once
// Cube root for the right-hand side (balloon geometry, convection
// correlations), cheaper than the C library's (glibc's cbrt spends ~135
// instructions per call, much of it in frexp/ldexp).
//
// Method: x = m 2^(3q) with m in [1, 8), taken apart with bit operations
// (no frexp/ldexp, and no overflow or underflow in the iterations below):
//  1. a first estimate of m^(1/3) from m's bit pattern divided by 3 plus a
//     constant (exponent and leading mantissa bits divide together); the
//     constant 0x2a9f7 << 44 minimises the estimate's largest relative error
//     over [1, 8), 3.3 % (searched in steps of 2^44);
//  2. two Halley steps t <- t (t^3 + 2m) / (2t^3 + m), each tripling the
//     correct bits: ~5 -> ~15 -> ~45;
//  3. one Newton step written as a small correction, t + (m/t^2 - t)/3: the
//     difference m/t^2 - t is computed almost exactly, so the result's error
//     is the rounding of m/t^2 (about 1 ulp) divided by 3, plus the final
//     rounding of the sum (0.5 ulp);
//  4. the result scaled by 2^q, exactly, and given x's sign.
// Accuracy: below 1 ulp (faithfully rounded) for every finite double; the
// largest error found against the 64-bit-significand long double cbrtl over
// 2e7 random doubles is 0.73 ulp. tests/physics/test_cbrt.cpp checks 0.8 ulp
// over the whole exponent range and where the right-hand side uses it, exact
// cubes, and the special values.
// Exact: cube_root(+-0) = +-0, cube_root(+-inf) = +-inf, NaN -> NaN.
// Cost: ~58 instructions inlined (callgrind), three divisions.

#include <bit>
#include <cstdint>

namespace sabat::physics {

//! x^(1/3) for any double, below 1 ulp (see above). No allocation, no errno.
inline double cube_root(double x) {
  constexpr std::uint64_t kSign = 0x8000000000000000ull;
  constexpr std::uint64_t kFraction = 0x000fffffffffffffull;
  constexpr std::uint64_t kEstimate = 0x2a9f700000000000ull;  // step 1
  const std::uint64_t u = std::bit_cast<std::uint64_t>(x);
  const std::uint64_t sign = u & kSign;
  std::uint64_t a = u ^ sign;  // |x|
  if (a >= 0x7ff0000000000000ull || a == 0) return x + x;  // NaN, +-inf, +-0
  int e = static_cast<int>(a >> 52) - 1023;
  if (e == -1023) {  // subnormal: scale by 2^54 into the normal range
    a = std::bit_cast<std::uint64_t>(std::bit_cast<double>(a) * 0x1p54);
    e = static_cast<int>(a >> 52) - 1023 - 54;
  }
  const int q = (e + 1200) / 3 - 400;  // floor(e / 3), e >= -1128
  const int k = e - 3 * q;             // 0, 1 or 2
  const double m =
      std::bit_cast<double>((a & kFraction) | (static_cast<std::uint64_t>(1023 + k) << 52));
  double t = std::bit_cast<double>(std::bit_cast<std::uint64_t>(m) / 3 + kEstimate);
  for (int i = 0; i < 2; ++i) {  // step 2
    const double t3 = t * t * t;
    t = t * (t3 + 2.0 * m) / (2.0 * t3 + m);
  }
  t = t + (m / (t * t) - t) * (1.0 / 3.0);  // step 3
  const double scale = std::bit_cast<double>(static_cast<std::uint64_t>(1023 + q) << 52);
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(t * scale) | sign);
}

}  // namespace sabat::physics
