// Solar position against the NREL SPA test vector and a polar case; the fast
// ephemeris against the reference function.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "sabat/core/constants.hpp"
#include "sabat/core/time.hpp"
#include "sabat/physics/solar.hpp"

namespace sp = sabat::physics;
using sabat::constants::kDegToRad;
using sabat::constants::kRadToDeg;

namespace {
// Geodetic up vector in ECEF.
Eigen::Vector3d up_ecef(double lat_deg, double lon_deg) {
  const double la = lat_deg * kDegToRad, lo = lon_deg * kDegToRad;
  return {std::cos(la) * std::cos(lo), std::cos(la) * std::sin(lo), std::sin(la)};
}
// Small deterministic generator (splitmix64) for reproducible sample times.
double uniform01(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}
}  // namespace

// Reda & Andreas 2004, Table A4.1: 2003-10-17 12:30:30 local (UTC-7),
// 39.742476 N, 105.1786 W, 1830.14 m, 820 mbar, 11 C, Delta T = 67 s:
// topocentric zenith 50.11162 deg, azimuth 194.340241 deg. The required
// accuracy is 0.05 deg; the Meeus low-precision algorithm reaches ~0.01 deg,
// which is the tolerance asserted here.
TEST(Solar, NrelSpaTestVector) {
  const double t = sabat::unix_time(2003, 10, 17, 19, 30, 30.0);
  const sp::SolarPosition s =
      sp::solar_position(t, 39.742476, -105.1786, 1830.14, 820.0, 11.0, 67.0);
  EXPECT_NEAR(s.zenith_deg, 50.11162, 0.01);
  EXPECT_NEAR(s.azimuth_deg, 194.340241, 0.01);
  EXPECT_NEAR(s.elevation_deg, 90.0 - s.zenith_deg, 1e-12);
}

// Ny-Alesund 2020-06-21 12:00 UTC: apparent elevation 34.29, azimuth 192.73
// (references given to 0.01 deg; tolerance 0.01 + rounding).
TEST(Solar, NyAlesundMidsummer) {
  const double t = sabat::unix_time(2020, 6, 21, 12, 0, 0.0);
  const sp::SolarPosition s = sp::solar_position(t, 78.925, 11.922);
  EXPECT_NEAR(s.elevation_deg, 34.29, 0.015);
  EXPECT_NEAR(s.azimuth_deg, 192.73, 0.015);
  // Refraction at 34 deg is ~0.024 deg; without it the elevation is lower.
  const sp::SolarPosition g = sp::solar_position(t, 78.925, 11.922, 0, 1013.25, 10, 69, false);
  EXPECT_NEAR(s.elevation_deg - g.elevation_deg, 0.024, 0.003);
}

// Polar night: at 15 Dec 12 UTC the Sun stays ~12 deg below the horizon,
// more than the dip (5.73 deg) even from 32 km.
TEST(Solar, NyAlesundPolarNightBelowDipAt32km) {
  const double t = sabat::unix_time(2019, 12, 15, 12, 0, 0.0);
  const sp::SolarPosition s = sp::solar_position(t, 78.925, 11.922, 32000.0, 8.9, -45.0, 69.0);
  const double dip_deg = sp::horizon_dip(32000.0) * kRadToDeg;
  EXPECT_NEAR(dip_deg, 5.73062, 1e-5);  // acos(6371/6403)
  EXPECT_LT(s.elevation_deg, -dip_deg - 5.0);
  const sp::SunEphemeris eph(t, t + 36000.0);
  for (double dt = 0; dt <= 36000.0; dt += 1800.0) {
    const double sin_el = up_ecef(78.925, 11.922).dot(eph.sun_ecef(t + dt));
    EXPECT_LT(sin_el, -std::sin(sp::horizon_dip(32000.0))) << dt;
  }
}

TEST(Solar, HorizonDip) {
  EXPECT_EQ(sp::horizon_dip(0.0), 0.0);
  EXPECT_EQ(sp::horizon_dip(-10.0), 0.0);
  EXPECT_NEAR(sp::horizon_dip(10000.0), std::acos(6371000.0 / 6381000.0), 1e-15);
}

// The ephemeris against the reference (geometric, no refraction) at random
// times over 10 h and random sites; tolerance 0.01 deg covers the parallax the
// reference includes (<= 0.0025 deg) and the interpolation (< 1e-6 deg).
TEST(Solar, EphemerisMatchesReferenceOverTenHours) {
  const double t0 = sabat::unix_time(2020, 6, 21, 6, 0, 0.0);
  const sp::SunEphemeris eph(t0, t0 + 36000.0);
  std::uint64_t seed = 12345;
  double worst = 0.0;
  for (int i = 0; i < 400; ++i) {
    const double t = t0 + 36000.0 * uniform01(seed);
    const double lat = -89.0 + 178.0 * uniform01(seed);
    const double lon = -180.0 + 360.0 * uniform01(seed);
    const double el_ref =
        sp::solar_position(t, lat, lon, 0.0, 1013.25, 10.0, 69.0, false).elevation_deg;
    const double el = std::asin(up_ecef(lat, lon).dot(eph.sun_ecef(t))) * kRadToDeg;
    worst = std::max(worst, std::abs(el - el_ref));
  }
  EXPECT_LT(worst, 0.01);
  // Interpolated against direct evaluation: far below the required 0.05 deg.
  for (int i = 0; i < 200; ++i) {
    const double t = t0 + 36000.0 * uniform01(seed);
    const double ang = std::acos(std::min(1.0, eph.sun_ecef(t).dot(sp::sun_direction(t).ecef)));
    EXPECT_LT(ang * kRadToDeg, 1e-5);
  }
}

TEST(Solar, EphemerisIsContinuousAndSafeOutsideItsSpan) {
  const double t0 = sabat::unix_time(2020, 3, 1, 0, 0, 0.0);
  const sp::SunEphemeris eph(t0, t0 + 7200.0);
  // Across a node and across the ends of the node span.
  for (double tn : {t0, t0 - sp::SunEphemeris::kMargin, t0 + 7200.0 + sp::SunEphemeris::kMargin}) {
    const double jump = (eph.sun_ecef(tn + 1e-3) - eph.sun_ecef(tn - 1e-3)).norm();
    EXPECT_LT(jump, 1e-6) << tn - t0;  // Earth rotation moves it 7.3e-8 in 2 ms
    EXPECT_NEAR(eph.sun_ecef(tn).norm(), 1.0, 1e-14);
  }
  const double far = t0 + 86400.0 * 30;
  EXPECT_LT((eph.sun_ecef(far) - sp::sun_direction(far).ecef).norm(), 1e-12);
  EXPECT_TRUE(std::isfinite(eph.distance_factor(far)));
}

// I_sun0/I0 = 1 + 1/2(((1+e)/(1-e))^2 - 1) cos(nu): +3.4 % at perihelion
// (early January), -3.4 % at aphelion (early July).
TEST(Solar, DistanceFactor) {
  const double e = 0.016708;
  const double amp = 0.5 * (std::pow((1 + e) / (1 - e), 2) - 1);
  EXPECT_NEAR(sp::distance_factor(0.0), 1 + amp, 1e-15);
  const sp::SunEphemeris jan(sabat::unix_time(2020, 1, 4), sabat::unix_time(2020, 1, 5));
  const sp::SunEphemeris jul(sabat::unix_time(2020, 7, 4), sabat::unix_time(2020, 7, 5));
  EXPECT_NEAR(jan.distance_factor(sabat::unix_time(2020, 1, 4, 12)), 1 + amp, 1e-4);
  EXPECT_NEAR(jul.distance_factor(sabat::unix_time(2020, 7, 4, 12)), 1 - amp, 1e-4);
  EXPECT_NEAR(sp::sun_direction(sabat::unix_time(2020, 1, 4, 12)).distance_au, 0.98325, 1e-4);
}

// max_sin_elevation bounds dot(up, sun_ecef) at every time of the node span,
// any latitude and longitude (summer and winter spans); it is tight (within
// the declination's change over the span, < 0.4 deg per day, at the
// latitude under the Sun); it proves the Sun below the dip from 40 km over
// Ny-Alesund in December; outside the span it is 1.
TEST(Solar, MaxSinElevationBoundsTheEphemeris) {
  std::uint64_t seed = 99;
  for (const double t0 :
       {sabat::unix_time(2020, 6, 21, 6, 0, 0.0), sabat::unix_time(2019, 12, 15, 12, 0, 0.0)}) {
    const sp::SunEphemeris eph(t0, t0 + 36000.0);
    for (int i = 0; i < 2000; ++i) {
      const double t = t0 - 3600.0 + 43200.0 * uniform01(seed);
      const double lat = -90.0 + 180.0 * uniform01(seed);
      const double lon = -180.0 + 360.0 * uniform01(seed);
      const double la = lat * kDegToRad;
      const double bound = eph.max_sin_elevation(t, std::cos(la), std::sin(la));
      ASSERT_GE(bound, up_ecef(lat, lon).dot(eph.sun_ecef(t)))
          << t - t0 << " " << lat << " " << lon;
      ASSERT_LE(bound, 1.0 + 2e-9);
    }
    // Tight: under the Sun (latitude = declination) some longitude has it at
    // the zenith, and the bound is within the declination's drift of 1.
    const Eigen::Vector3d s = eph.sun_ecef(t0);
    const double cos_dec = std::hypot(s.x(), s.y());
    EXPECT_GT(eph.max_sin_elevation(t0, cos_dec, s.z()), 1.0 - 1e-4);
    EXPECT_EQ(eph.max_sin_elevation(t0 - 86400.0, cos_dec, s.z()), 1.0);
  }
  const double t0 = sabat::unix_time(2019, 12, 15, 12, 0, 0.0);
  const sp::SunEphemeris eph(t0, t0 + 36000.0);
  const double la = 78.925 * kDegToRad;
  const double bound = eph.max_sin_elevation(t0 + 18000.0, std::cos(la), std::sin(la));
  // 90 - (lat - dec) with dec = -23.25 deg on 15 December 2019.
  EXPECT_NEAR(std::asin(bound) * kRadToDeg, 90.0 - (78.925 + 23.25), 0.05);
  EXPECT_LT(bound, -std::sin(sp::horizon_dip(40000.0)));
}
