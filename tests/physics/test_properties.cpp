// Transport properties against external references.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sabat/numerics/exp_small.hpp"
#include "sabat/physics/properties.hpp"

namespace sp = sabat::physics;
namespace sn = sabat::numerics;

// USSA-1976 Table: sea level (288.15 K) mu = 1.7894e-5 Pa s, k = 2.5326e-2
// W/(m K); the table is printed to 5 digits -> relative tolerance 5e-5.
TEST(Properties, AirMatchesUS76SeaLevel) {
  EXPECT_NEAR(sp::air_viscosity(288.15), 1.7894e-5, 1.7894e-5 * 5e-5);
  EXPECT_NEAR(sp::air_conductivity(288.15), 2.5326e-2, 2.5326e-2 * 5e-5);
}

// Helium at 300 K (NIST Chemistry WebBook, 1 bar): mu = 19.9 uPa s,
// k = 0.155 W/(m K). The power laws are fits good to ~2 %.
TEST(Properties, HeliumMatchesNistWithinFitAccuracy) {
  EXPECT_NEAR(sp::helium_viscosity(300.0), 1.99e-5, 1.99e-5 * 0.02);
  EXPECT_NEAR(sp::helium_conductivity(300.0), 0.155, 0.155 * 0.02);
}

TEST(Properties, CombinedFunctionsAgreeWithSingleOnes) {
  for (double T : {180.0, 216.65, 250.0, 288.15, 320.0}) {
    const sp::TransportProperties a = sp::air_properties(T);
    const sp::TransportProperties h = sp::helium_properties(T);
    EXPECT_NEAR(a.mu, sp::air_viscosity(T), 1e-14 * a.mu);
    EXPECT_NEAR(a.k, sp::air_conductivity(T), 1e-14 * a.k);
    EXPECT_NEAR(h.mu, sp::helium_viscosity(T), 1e-13 * h.mu);
    EXPECT_NEAR(h.k, sp::helium_conductivity(T), 1e-13 * h.k);
  }
}

// The series exponentials (10^(-12/T) of the air, T^0.01 of the helium)
// over 120-1200 K (across the air's 138 K switch to std::exp): the air's
// conductivity within 2.5 ulp (5.6e-16 relative) of the same formula with
// std::exp; the helium's within 1.5e-15 of 2.682e-3 T^0.71 in long double
// (the shared log(T) alone leaves 1.1e-15: exp(0.71 log T) did the same).
TEST(Properties, SeriesExponentialsAgreeWithTheLibrary) {
  double worst_air = 0.0, worst_he = 0.0;
  for (double T = 120.0; T < 1200.0; T += 0.37) {
    const double k_air =
        2.64638e-3 * T * std::sqrt(T) / (T + 245.4 * std::exp(-12.0 * std::log(10.0) / T));
    const long double k_he = 2.682e-3L * powl(static_cast<long double>(T), 0.71L);
    worst_air = std::max(worst_air, std::abs(sp::air_properties(T).k / k_air - 1.0));
    worst_air = std::max(worst_air, std::abs(sp::air_conductivity(T) / k_air - 1.0));
    worst_he =
        std::max(worst_he, static_cast<double>(fabsl(sp::helium_properties(T).k / k_he - 1.0L)));
  }
  EXPECT_LE(worst_air, 5.6e-16);
  EXPECT_LE(worst_he, 1.5e-15);
}

// exp_small against the long-double exp over its range [-0.2, 0.2] (2.5 ulp,
// exp_small.hpp), and exp_near_zero on both sides of the switch to std::exp.
TEST(ExpSmall, WithinTwoAndAHalfUlp) {
  double worst = 0.0;
  for (int i = -200000; i <= 200000; ++i) {
    const double x = 0.2 * i / 200000.0;
    const long double ref = expl(static_cast<long double>(x));
    const double y = sn::exp_small(x);
    const double ulp = std::nextafter(static_cast<double>(ref), 1e300) - static_cast<double>(ref);
    worst = std::max(worst, static_cast<double>(fabsl(y - ref)) / ulp);
  }
  EXPECT_LE(worst, 2.5);
  for (const double x : {-0.2, -0.2000001, 0.2, 0.2000001, -3.0, 0.7}) {
    const double ref = std::exp(x);
    EXPECT_NEAR(sn::exp_near_zero(x), ref, 3e-16 * ref) << x;
  }
}
