// Transport properties against external references.
#include <gtest/gtest.h>

#include "sabat/physics/properties.hpp"

namespace sp = sabat::physics;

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
