// cube_root: error against the long-double cube root over the whole double
// range, exact cubes, the special values, and agreement with std::cbrt.
#include <gtest/gtest.h>

#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "sabat/numerics/cbrt.hpp"

namespace sn = sabat::numerics;

namespace {

// Error of y in units of the last place of the double nearest the exact cube
// root of x; the reference is cbrtl (x86-64 long double: 64-bit significand,
// so its own error is ~2^-11 double ulp). The ulp is that of |ref|'s binade
// (2^-1074 below the normal range).
double ulp_error(double y, double x) {
  const long double ref = cbrtl(static_cast<long double>(x));
  int e = 0;
  std::frexp(static_cast<double>(ref), &e);
  const long double ulp = std::ldexp(1.0L, std::max(e - 53, -1074));
  return static_cast<double>(std::fabs(static_cast<long double>(y) - ref) / ulp);
}

double ulp_distance(double a, double b) {
  const auto ia = std::bit_cast<std::int64_t>(a), ib = std::bit_cast<std::int64_t>(b);
  return static_cast<double>(ia > ib ? ia - ib : ib - ia);  // same sign here
}

}  // namespace

// Uniform random bit patterns of positive finite doubles: every binade (and
// the subnormals) equally often. Bound: 1 ulp (cbrt.hpp: the rounding of
// t^3 in the last correction moves the result by up to ~0.5 ulp, its final
// rounding by 0.5 ulp; 0.96 ulp is the largest error found over 2e7 random
// doubles). glibc's cbrt is less accurate (3.24 ulp against cbrtl on these
// samples, at x = 6.8e251), so the agreement with std::cbrt is checked
// within 1 + 3.3 < 5 ulp.
TEST(CubeRoot, FaithfulOverTheWholeRange) {
  std::mt19937_64 gen(20261218);
  double worst = 0.0, worst_x = 0.0, worst_std = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const std::uint64_t bits = gen() & 0x7fffffffffffffffull;
    const double x = std::bit_cast<double>(bits);
    if (!std::isfinite(x)) continue;
    const double y = sn::cube_root(x);
    const double e = ulp_error(y, x);
    if (e > worst) worst = e, worst_x = x;
    worst_std = std::max(worst_std, ulp_distance(y, std::cbrt(x)));
    ASSERT_EQ(sn::cube_root(-x), -y) << x;  // odd
  }
  EXPECT_LT(worst, 1.0) << "at x = " << worst_x;
  EXPECT_LE(worst_std, 5.0);
}

// The values the right-hand side takes: volumes 1e-2..1e7 m^3, Prandtl
// numbers 0.5..1, Rayleigh numbers up to 1e20: log-uniform, denser.
TEST(CubeRoot, FaithfulWhereTheRightHandSideUsesIt) {
  std::mt19937_64 gen(7);
  double worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    // 2^-7 .. 2^67 from the top 53 bits of a draw.
    const double u = static_cast<double>(gen() >> 11) * 0x1p-53;
    const double x = std::exp2(-7.0 + 74.0 * u);
    worst = std::max(worst, ulp_error(sn::cube_root(x), x));
  }
  EXPECT_LT(worst, 1.0);
}

// k^3 < 2^53 is exact, and an error below 1 ulp leaves no room for a
// neighbour of k: the result must be k exactly.
TEST(CubeRoot, ExactCubesGiveExactRoots) {
  for (std::int64_t k = 1; k < (1 << 17); k += 7) {
    const double x = static_cast<double>(k * k * k);
    ASSERT_EQ(sn::cube_root(x), static_cast<double>(k)) << k;
    // Scaled by powers of 8: the root scales by powers of 2 exactly.
    ASSERT_EQ(sn::cube_root(x * 0x1p-600), static_cast<double>(k) * 0x1p-200) << k;
    ASSERT_EQ(sn::cube_root(x * 0x1p600), static_cast<double>(k) * 0x1p200) << k;
  }
  EXPECT_EQ(sn::cube_root(0.125), 0.5);
  EXPECT_EQ(sn::cube_root(-27.0), -3.0);
}

TEST(CubeRoot, SpecialValues) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(sn::cube_root(0.0), 0.0);
  EXPECT_FALSE(std::signbit(sn::cube_root(0.0)));
  EXPECT_TRUE(std::signbit(sn::cube_root(-0.0)));
  EXPECT_EQ(sn::cube_root(kInf), kInf);
  EXPECT_EQ(sn::cube_root(-kInf), -kInf);
  EXPECT_TRUE(std::isnan(sn::cube_root(std::numeric_limits<double>::quiet_NaN())));
  // Smallest subnormal 2^-1074 (cube root ~1.7e-108), largest subnormal,
  // smallest normal, largest finite.
  const double edge[] = {std::numeric_limits<double>::denorm_min(),
                         std::bit_cast<double>(std::uint64_t{0x000fffffffffffff}),
                         DBL_MIN,
                         DBL_MAX,
                         1.0,
                         2.0,
                         4.0};
  for (double x : edge) {
    EXPECT_LE(ulp_error(sn::cube_root(x), x), 0.8) << x;
    EXPECT_LE(ulp_error(-sn::cube_root(-x), x), 0.8) << x;
  }
}
