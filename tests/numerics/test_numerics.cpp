// The accuracy contracts of include/sabat/numerics/: each routine's largest
// error against the library (long double libm, GeographicLib) over its
// domain, asserted against the contract constant written beside the
// routine, and the domain guards (the fallbacks give the library's result
// outside the domain; with SABAT_FAST_NUMERICS=OFF the physics' names are
// the library calls). The measured errors are printed; SABAT_NUMERICS_SAMPLES
// sets the number of random samples (default 200000, a second;
// scripts/bench-accuracy.sh --numerics runs 2e7).
#include <gtest/gtest.h>
#include <GeographicLib/Geocentric.hpp>

#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "sabat/flight/dynamics.hpp"
#include "sabat/numerics/atan2.hpp"
#include "sabat/numerics/bowring.hpp"
#include "sabat/numerics/cbrt.hpp"
#include "sabat/numerics/exp_small.hpp"

namespace sn = sabat::numerics;

namespace {

long samples() {
  const char* s = std::getenv("SABAT_NUMERICS_SAMPLES");
  const long n = s ? std::atol(s) : 0;
  return n > 0 ? n : 200000;
}

// [ulp] |y - exact| in units of the last place of the exact value rounded to double.
double ulps(double y, long double exact) {
  const double r = std::fabs(static_cast<double>(exact));
  const double ulp =
      r < DBL_MIN ? std::numeric_limits<double>::denorm_min() : std::ldexp(1.0, std::ilogb(r) - 52);
  return static_cast<double>(std::fabs(static_cast<long double>(y) - exact) / ulp);
}

constexpr double kDeg = 0.017453292519943295;

}  // namespace

// Every finite double of either sign: random bit patterns (all exponents,
// subnormals included).
TEST(NumericsContract, CubeRootBelowOneUlpEverywhere) {
  std::mt19937_64 gen(20261221);
  double worst = 0.0, at = 0.0;
  const long n = samples();
  for (long i = 0; i < n; ++i) {
    const double x = std::bit_cast<double>(gen());
    if (!std::isfinite(x) || x == 0.0) continue;
    const double e = ulps(sn::cube_root(x), cbrtl(static_cast<long double>(x)));
    if (e > worst) worst = e, at = x;
  }
  std::printf("cube_root: %.3f ulp the largest against cbrtl over %ld doubles (at %.17g)\n", worst,
              n, at);
  EXPECT_LT(worst, sn::kCubeRootMaxUlp) << at;
  EXPECT_GT(worst, 0.5);  // not correctly rounded: a measurement that found the known error
}

// (y, x) on circles of radius 1e-150..1e150 (every octant) and with
// independent magnitudes 1e-150..1e150 (the ratio stays normal).
TEST(NumericsContract, Atan2FastWithinFourUlp) {
  std::mt19937_64 gen(20261222);
  std::uniform_real_distribution<double> angle(-3.141592653589793, 3.141592653589793),
      mag(-150.0, 150.0), sign(-1.0, 1.0);
  double worst = 0.0, wy = 0.0, wx = 0.0;
  const long n = samples();
  for (long i = 0; i < n; ++i) {
    double y, x;
    if (i % 2 == 0) {
      const double a = angle(gen), r = std::pow(10.0, mag(gen));
      y = r * std::sin(a);
      x = r * std::cos(a);
    } else {
      y = std::copysign(std::pow(10.0, mag(gen)), sign(gen));
      x = std::copysign(std::pow(10.0, mag(gen)), sign(gen));
    }
    const double e = ulps(sn::atan2_fast(y, x),
                          atan2l(static_cast<long double>(y), static_cast<long double>(x)));
    if (e > worst) worst = e, wy = y, wx = x;
  }
  std::printf("atan2_fast: %.3f ulp the largest against atan2l over %ld points (at %.17g, %.17g)\n",
              worst, n, wy, wx);
  EXPECT_LT(worst, sn::kAtan2FastMaxUlp) << wy << " " << wx;
}

// [-0.2, 0.2] uniform, and its ends.
TEST(NumericsContract, ExpSmallWithinItsUlpBound) {
  std::mt19937_64 gen(20261223);
  std::uniform_real_distribution<double> u(-sn::kExpSmallMaxArg, sn::kExpSmallMaxArg);
  double worst = 0.0, at = 0.0;
  const long n = samples();
  for (long i = 0; i < n + 2; ++i) {
    const double x = i == n ? sn::kExpSmallMaxArg : i == n + 1 ? -sn::kExpSmallMaxArg : u(gen);
    const double e = ulps(sn::exp_small(x), expl(static_cast<long double>(x)));
    if (e > worst) worst = e, at = x;
  }
  std::printf(
      "exp_small: %.3f ulp the largest against expl over %ld points of [-0.2, 0.2] (at %.17g)\n",
      worst, n, at);
  EXPECT_LT(worst, sn::kExpSmallMaxUlp) << at;
}

namespace {
struct BowringError {
  double lat_rad = 0, h_m = 0;
};
// Bowring's largest latitude and height errors at the heights [h0, h1] on a
// grid of latitudes (every 0.25 deg, both hemispheres, poles included) and
// of heights (every 250 m), the points made by GeographicLib's Forward.
BowringError bowring_error(double h0, double h1) {
  const GeographicLib::Geocentric& e = GeographicLib::Geocentric::WGS84();
  const double a = e.EquatorialRadius(), f = e.Flattening(), b = a * (1.0 - f);
  const double e2 = f * (2.0 - f), ep2 = e2 / ((1.0 - f) * (1.0 - f));
  BowringError worst;
  for (double h = h0; h <= h1; h += 250.0)
    for (int i = -360; i <= 360; ++i) {
      const double lat = 0.25 * i, lon = 0.7 * i;
      double x = 0, y = 0, z = 0;
      e.Forward(lat, lon, h, x, y, z);
      const double p2 = x * x + y * y;
      const sn::Bowring bw = sn::bowring_geodetic(p2, z, a, b, e2, ep2);
      const double lat_b = std::atan2(bw.sin_lat, std::sqrt(p2) * bw.c * bw.inv_R);
      worst.lat_rad = std::max(worst.lat_rad, std::fabs(lat_b - lat * kDeg));
      worst.h_m = std::max(worst.h_m, std::fabs(bw.h - h));
    }
  return worst;
}
}  // namespace

TEST(NumericsContract, BowringWithinContractOnItsDomain) {
  const BowringError in = bowring_error(sn::kBowringMinHeight, sn::kBowringMaxHeight);
  const BowringError above = bowring_error(100000.0, 100000.0);
  std::printf(
      "bowring_geodetic: %.3g rad, %.3g m the largest from %.0f to %.0f m; %.3g rad at 100 km\n",
      in.lat_rad, in.h_m, sn::kBowringMinHeight, sn::kBowringMaxHeight, above.lat_rad);
  EXPECT_LT(in.lat_rad, sn::kBowringMaxLatErrorRad);
  EXPECT_LT(in.h_m, 1e-8);
  // The domain's edge is where the contract ends: above it the error grows
  // past the bound (so the guard is not decoration).
  EXPECT_GT(above.lat_rad, sn::kBowringMaxLatErrorRad);
}

// Outside Bowring's domain the converter is GeographicLib's, to the bit; inside
// it, with the fast numerics, within the contract.
TEST(NumericsGuard, GeoConverterFallsBackOutsideBowringsDomain) {
  const GeographicLib::Geocentric& e = GeographicLib::Geocentric::WGS84();
  const sabat::flight::GeoConverter geo;
  for (double h : {-20000.0, 61000.0, 100000.0, 400000.0, 30000.0})
    for (double lat : {-89.9, -45.0, 0.0, 33.3, 78.9}) {
      double x = 0, y = 0, z = 0, lat_r = 0, lon_r = 0, h_r = 0;
      e.Forward(lat, 15.0, h, x, y, z);
      e.Reverse(x, y, z, lat_r, lon_r, h_r);
      const sabat::flight::Geo g = geo(Eigen::Vector3d(x, y, z));
      const bool exact =
          !sn::kFastNumerics || h < sn::kBowringMinHeight || h > sn::kBowringMaxHeight;
      if (exact) {
        EXPECT_EQ(g.lat_deg, lat_r) << lat << " " << h;
        EXPECT_EQ(g.lon_deg, lon_r) << lat << " " << h;
        EXPECT_EQ(g.h, h_r) << lat << " " << h;
      } else {
        EXPECT_NEAR(g.lat_deg, lat_r, sn::kBowringMaxLatErrorRad / kDeg) << lat << " " << h;
        EXPECT_NEAR(g.h, h_r, 1e-8) << lat << " " << h;
      }
      EXPECT_NEAR(g.M(2, 2), std::sin(lat * kDeg), 1e-12);  // the up column's z
      EXPECT_NEAR(g.aW,
                  e.EquatorialRadius() * std::sqrt(1.0 - e.Flattening() * (2.0 - e.Flattening()) *
                                                             std::pow(std::sin(lat * kDeg), 2)),
                  1e-6);
    }
}

// exp_near_zero outside |x| <= 0.2 is std::exp; the physics' names are the
// kernels in the default build and the library calls with
// SABAT_FAST_NUMERICS=OFF.
TEST(NumericsGuard, SwitchAndFallbacks) {
  for (double x : {0.2000000000000001, -0.25, 1.0, -30.0, 700.0})
    EXPECT_EQ(sn::exp_near_zero(x), std::exp(x)) << x;
  for (double x : {0.1, -0.2, 1e-9, 0.0}) {
    EXPECT_EQ(sn::exp_near_zero(x), sn::kFastNumerics ? sn::exp_small(x) : std::exp(x)) << x;
    EXPECT_EQ(sn::cbrt(x + 3.7), sn::kFastNumerics ? sn::cube_root(x + 3.7) : std::cbrt(x + 3.7));
    EXPECT_EQ(sn::atan2(x, 0.3), sn::kFastNumerics ? sn::atan2_fast(x, 0.3) : std::atan2(x, 0.3));
  }
  // atan2_fast's own guard: zeros, infinities and NaN are std::atan2's.
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (double y : {0.0, -0.0, kInf, -kInf, 1.0})
    for (double x : {0.0, -0.0, kInf, -kInf})
      EXPECT_EQ(sn::atan2_fast(y, x), std::atan2(y, x)) << y << " " << x;
  EXPECT_TRUE(std::isnan(sn::atan2_fast(std::nan(""), 1.0)));
}
