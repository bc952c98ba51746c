#pragma once
// Cube root for the right-hand side (balloon geometry, convection
// correlations), cheaper than the C library's.
//
// Algorithm (FreeBSD msun s_cbrt.c, as in musl; notice below): a first
// estimate t of x^(1/3) from the exponent bits (integer division of the high
// word by 3) to about 5 bits; a polynomial in r = t^3 / x for 1/cbrt that
// takes it to 23 bits; t rounded to 22 significant bits (so that t*t is exact);
// one Newton step in the form t + t (x/t^2 - t) / (2t + x/t^2), whose rounding
// errors add to at most 0.667 ulp.
//
// Accuracy: |cube_root(x) - x^(1/3)| <= 0.667 ulp for every finite double
// (normal and subnormal, either sign); tests/physics/test_cbrt.cpp checks it
// against the 64-bit-mantissa long-double cbrtl over the whole exponent range
// (bound checked there: 0.7 ulp) and against std::cbrt (within 4 ulp: glibc's
// cbrt is itself up to 3.2 ulp off). Exact cubes give exact roots.
// Exact: cube_root(+-0) = +-0, cube_root(+-inf) = +-inf, NaN -> NaN.
// Cost: ~60 instructions inlined (callgrind, in the right-hand side), against
// ~135 for glibc's cbrt with its frexp/ldexp calls.
//
// ====================================================
// Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
//
// Developed at SunPro, a Sun Microsystems, Inc. business.
// Permission to use, copy, modify, and distribute this
// software is freely granted, provided that this notice
// is preserved.
// ====================================================
// Optimized by Bruce D. Evans (FreeBSD).

#include <bit>
#include <cstdint>

namespace sabat::physics {

//! x^(1/3) for any double, within 0.667 ulp (see above). No allocation, no errno.
inline double cube_root(double x) {
  // B1 = (1023 - 1023/3 - 0.03306235651) 2^20; B2 = B1 - (54/3) 2^20 (subnormals, scaled by 2^54).
  constexpr std::uint32_t kB1 = 715094163u;
  constexpr std::uint32_t kB2 = 696219795u;
  // |1/cbrt(x) - p(x)| < 2^-23.5 on the range of r.
  constexpr double kP0 = 1.87595182427177009643;
  constexpr double kP1 = -1.88497979543377169875;
  constexpr double kP2 = 1.621429720105354466140;
  constexpr double kP3 = -0.758397934778766047437;
  constexpr double kP4 = 0.145996192886612446982;

  std::uint64_t u = std::bit_cast<std::uint64_t>(x);
  std::uint32_t hx = static_cast<std::uint32_t>(u >> 32) & 0x7fffffffu;
  if (hx >= 0x7ff00000u) return x + x;  // NaN, +-inf
  if (hx < 0x00100000u) {               // zero or subnormal
    u = std::bit_cast<std::uint64_t>(x * 0x1p54);
    hx = static_cast<std::uint32_t>(u >> 32) & 0x7fffffffu;
    if (hx == 0) return x;  // +-0
    hx = hx / 3 + kB2;
  } else {
    hx = hx / 3 + kB1;
  }
  u &= std::uint64_t{1} << 63;
  u |= static_cast<std::uint64_t>(hx) << 32;
  double t = std::bit_cast<double>(u);

  // 23-bit estimate.
  double r = (t * t) * (t / x);
  t = t * ((kP0 + r * (kP1 + r * kP2)) + ((r * r) * r) * (kP3 + r * kP4));

  // Round t away from zero to 22 bits (t*t exact below).
  u = std::bit_cast<std::uint64_t>(t);
  u = (u + 0x80000000u) & 0xffffffffc0000000ull;
  t = std::bit_cast<double>(u);

  // One Newton step to 53 bits.
  const double s = t * t;  // exact
  r = x / s;               // error <= 0.5 ulp; |r| < |t|
  const double w = t + t;  // exact
  r = (r - t) / (w + r);   // r - t exact; w + r ~ 3t
  return t + t * r;        // error <= 0.5 + 0.5/3 + epsilon ulp
}

}  // namespace sabat::physics
