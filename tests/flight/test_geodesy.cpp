// The flight's ECEF -> geodetic conversion (Bowring's closed form,
// dynamics.hpp) against GeographicLib's exact Geocentric::Reverse
// (Vermeille's closed form), over the globe and at the awkward places: the
// poles, on the axis, the antimeridian, the equator, deep below and high
// above the ellipsoid.
#include <gtest/gtest.h>

#include <GeographicLib/Geocentric.hpp>

#include <cmath>
#include <vector>

#include "sabat/flight/dynamics.hpp"

using namespace sabat::flight;

namespace {

struct Ref {
  double lat, lon, h;
  Eigen::Matrix3d M;
};

Ref reference(const Eigen::Vector3d& r) {
  Ref g;
  std::vector<double> m(9);
  GeographicLib::Geocentric::WGS84().Reverse(r.x(), r.y(), r.z(), g.lat, g.lon, g.h, m);
  if (g.lon <= -180.0) g.lon += 360.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) g.M(i, j) = m[static_cast<std::size_t>(3 * i + j)];
  return g;
}

// Tolerances: 1e-8 m in height (rounding: one rounding of |r| ~ 6.4e6 m is
// 9e-10 m; both conversions carry a few; the height is stationary in the
// latitude error), 5e-10 deg in the latitude (Bowring's one-pass error:
// 7e-11 deg at 45 deg and 30 km, 2.8e-10 deg at 60 km, the highest height
// here; 0.05 mm on the ground), 1e-12 deg in the longitude (exact: atan2 of
// x, y), 1e-11 in the ENU frame's components (the latitude error, in
// radians, with margin).
void expect_matches(const GeoConverter& conv, const Eigen::Vector3d& r, bool check_lon = true) {
  const Geo g = conv(r);
  const Ref e = reference(r);
  EXPECT_NEAR(g.h, e.h, 1e-8) << r.transpose();
  EXPECT_NEAR(g.lat_deg, e.lat, 5e-10) << r.transpose();
  if (check_lon) {
    EXPECT_NEAR(g.lon_deg, e.lon, 1e-12) << r.transpose();
    EXPECT_LT(std::fabs((g.M - e.M).maxCoeff()), 1e-11);
    EXPECT_LT(std::fabs((g.M - e.M).minCoeff()), 1e-11);
  }
  EXPECT_GT(g.lon_deg, -180.0);
  EXPECT_LE(g.lon_deg, 180.0);
  // The frame is a rotation whatever the point.
  EXPECT_LT((g.M.transpose() * g.M - Eigen::Matrix3d::Identity()).norm(), 1e-14);
}

}  // namespace

TEST(Geodesy, MatchesGeographicLibOverTheGlobe) {
  const GeoConverter conv;
  for (double lat = -90.0; lat <= 90.0; lat += 7.5)
    for (double lon = -180.0; lon <= 180.0; lon += 22.5)
      for (double h : {-500.0, 0.0, 15.5, 10000.0, 32000.0, 60000.0}) {
        const Eigen::Vector3d r = conv.forward(lat, lon, h);
        // At the poles the longitude is not defined: compare latitude and height only.
        expect_matches(conv, r, std::fabs(lat) < 90.0);
      }
}

TEST(Geodesy, PolesAntimeridianAndEquator) {
  const GeoConverter conv;
  constexpr double b = 6356752.314245179;  // WGS84 polar semi-axis [m]
  // On the axis: latitude +-90, height |z| - b, longitude 0, frame of longitude 0.
  for (double h : {0.0, 30000.0}) {
    const Geo n = conv(Eigen::Vector3d(0.0, 0.0, b + h));
    EXPECT_DOUBLE_EQ(n.lat_deg, 90.0);
    EXPECT_NEAR(n.h, h, 1e-8);
    EXPECT_EQ(n.lon_deg, 0.0);
    EXPECT_NEAR((n.M.col(2) - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, 1e-15);  // up = +z
    const Geo s = conv(Eigen::Vector3d(0.0, 0.0, -(b + h)));
    EXPECT_DOUBLE_EQ(s.lat_deg, -90.0);
    EXPECT_NEAR(s.h, h, 1e-8);
  }
  // 0.5 km from the North Pole (the polar flight test) and 1 mm from the axis.
  for (double d : {500.0, 1e-3})
    for (double az = 0.0; az < 360.0; az += 45.0) {
      const double a = az * M_PI / 180.0;
      expect_matches(conv, Eigen::Vector3d(d * std::cos(a), d * std::sin(a), b + 30000.0));
    }
  // The antimeridian from both sides: longitudes stay in (-180, 180].
  const Eigen::Vector3d w = conv.forward(-17.0, 180.0, 30000.0);
  EXPECT_NEAR(conv(w).lon_deg, 180.0, 1e-12);
  expect_matches(conv, conv.forward(-17.0, -179.9999999, 30000.0));
  expect_matches(conv, conv.forward(-17.0, 179.9999999, 30000.0));
  const Geo m = conv(Eigen::Vector3d(-6378137.0 - 1000.0, -0.0, 0.0));
  EXPECT_EQ(m.lon_deg, 180.0);
  // The equator.
  const Geo e = conv(Eigen::Vector3d(6378137.0 + 32000.0, 0.0, 0.0));
  EXPECT_EQ(e.lat_deg, 0.0);
  EXPECT_NEAR(e.h, 32000.0, 1e-8);
}
