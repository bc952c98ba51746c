// atan2_fast (numerics/atan2.hpp) against the C library's atan2: every octant,
// the reflections' edges, the table's nodes, tiny and huge ratios, signed
// zeros and the special values it hands on.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "sabat/numerics/atan2.hpp"

using sabat::numerics::atan2_fast;

namespace {

// |a - b| in units in the last place of b (b != 0), 0 when both are equal.
double ulps(double a, double b) {
  if (a == b) return 0.0;
  return std::fabs(a - b) / (std::nextafter(std::fabs(b), INFINITY) - std::fabs(b));
}

}  // namespace

// Bound 4 ulp: the derivation's error budget (the header) with margin; the
// measured worst case over these points is printed on failure.
TEST(Atan2Fast, WithinFourUlpOfTheLibraryEverywhere) {
  std::mt19937_64 rng(20261218);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), logr(-30.0, 30.0);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double a = angle(rng), r = std::pow(10.0, logr(rng));
    const double y = r * std::sin(a), x = r * std::cos(a);
    worst = std::max(worst, ulps(atan2_fast(y, x), std::atan2(y, x)));
  }
  // The table's nodes (t = k/8) and the rounding edges between them, in
  // every octant.
  for (int k = 0; k <= 64; ++k)
    for (double e : {-1e-15, 0.0, 1e-15})
      for (int sx : {-1, 1})
        for (int sy : {-1, 1})
          for (bool steep : {false, true}) {
            const double t = k / 64.0 + e, n = std::max(t, 0.0) * 3.7, d = 3.7;
            const double y = sy * (steep ? d : n), x = sx * (steep ? n : d);
            worst = std::max(worst, ulps(atan2_fast(y, x), std::atan2(y, x)));
          }
  EXPECT_LE(worst, 4.0);
}

TEST(Atan2Fast, AxesZerosAndSpecialValuesAsTheLibrary) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // The axes exactly: 0, +-pi/2, pi, and the signed zeros.
  EXPECT_EQ(atan2_fast(0.0, 1.0), 0.0);
  EXPECT_TRUE(std::signbit(atan2_fast(-0.0, 1.0)));
  EXPECT_EQ(atan2_fast(1.0, 0.0), std::atan2(1.0, 0.0));
  EXPECT_EQ(atan2_fast(-1.0, 0.0), std::atan2(-1.0, 0.0));
  EXPECT_EQ(atan2_fast(1.0, -0.0), std::atan2(1.0, -0.0));
  EXPECT_EQ(atan2_fast(0.0, -1.0), std::atan2(0.0, -1.0));    // pi
  EXPECT_EQ(atan2_fast(-0.0, -1.0), std::atan2(-0.0, -1.0));  // -pi
  EXPECT_EQ(atan2_fast(1.0, 1.0), std::atan2(1.0, 1.0));      // pi/4
  for (double y : {0.0, -0.0, 1.0, inf, -inf, nan})
    for (double x : {0.0, -0.0, -2.0, inf, -inf, nan}) {
      const double a = atan2_fast(y, x), b = std::atan2(y, x);
      if (std::isnan(b)) {
        EXPECT_TRUE(std::isnan(a)) << y << " " << x;
      } else {
        EXPECT_LE(ulps(a, b), 4.0) << y << " " << x;
        EXPECT_EQ(std::signbit(a), std::signbit(b)) << y << " " << x;
      }
    }
}
