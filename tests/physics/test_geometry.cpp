// Balloon geometry: the paper's balloon and the V^(2/3) scaling of areas.
#include <gtest/gtest.h>

#include <cmath>

#include "sabat/core/constants.hpp"
#include "sabat/physics/geometry.hpp"

namespace sp = sabat::physics;

// 340 000 m^3: A_top = 1.086 * 340000^(2/3) = 5290.326 m^2 (an area, not the
// paper's misprinted length 1.086 V^(1/3) = 75.5 m).
TEST(Geometry, PaperBalloonTopArea) {
  const sp::Geometry g = sp::balloon_geometry(340000.0);
  EXPECT_NEAR(g.A_top, 5290.326, 1e-3);
  EXPECT_NEAR(g.d, std::sqrt(4.0 * g.A_top / sabat::constants::kPi), 1e-12);
  EXPECT_NEAR(g.d, 82.0722, 1e-3);
  EXPECT_NEAR(g.S, 4.84 / 1.086 * g.A_top, 1e-9);
  EXPECT_DOUBLE_EQ(g.V, 340000.0);
}

TEST(Geometry, AreasScaleAsVolumeToTwoThirds) {
  const sp::Geometry a = sp::balloon_geometry(1234.5);
  const sp::Geometry b = sp::balloon_geometry(8.0 * 1234.5);
  EXPECT_NEAR(b.A_top / a.A_top, 4.0, 1e-13);
  EXPECT_NEAR(b.S / a.S, 4.0, 1e-13);
  EXPECT_NEAR(b.d / a.d, 2.0, 1e-13);
}

TEST(Geometry, ParametersAreUsed) {
  const sp::Geometry g = sp::balloon_geometry(1000.0, {1.5, 5.0});
  EXPECT_NEAR(g.A_top, 150.0, 1e-10);
  EXPECT_NEAR(g.S, 500.0, 1e-10);
}
