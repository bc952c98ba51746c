#pragma once
// ECEF -> geodetic latitude and height in one pass, without trigonometric
// functions: Bowring's closed-form latitude (Bowring 1976, "Transformation
// from spatial to geographical coordinates", Survey Review 23), the
// right-hand side's conversion on every evaluation (flight/dynamics.hpp,
// GeoConverter; what it buys: docs/performance.md, "Numerics").
//
// Method: the parametric latitude beta of tan(beta) = a z / (b p), then
// tan(phi) = (z + e'^2 b sin^3 beta) / (p - e^2 a cos^3 beta), here with
// both terms times w^3 (w = |(a z, b p)|, sin beta = a z / w) and the second
// divided by p: sn = z w^3 + e'^2 b (a z)^3, cs = p c with c = w^3 - e^2 a
// b^3 p^2; neither needs p itself, only p^2. With R = |(sn, p c)|: sin phi
// = sn / R, cos phi = p c / R, and the height p cos + z sin - a W, W =
// sqrt(1 - e^2 sin^2), is (p^2 c + z sn - a sqrt(R^2 - e^2 sn^2)) / R. The
// height is stationary in the latitude at the foot point (its derivative,
// -(p sin - z cos - e^2 N sin cos), vanishes there), so it moves by the
// square of the latitude's error: below rounding.
//
// Contract (WGS84): latitude within kBowringMaxLatErrorRad = 5e-12 rad
// (3e-10 deg, 0.03 mm on the ground) and height within 1e-8 m of
// GeographicLib::Geocentric::Reverse for heights in [kBowringMinHeight,
// kBowringMaxHeight] = [-11 km, 60 km] at every latitude (the error grows
// with the height: 2e-12 rad at 40 km); measured on a latitude x height
// grid by tests/numerics/test_numerics.cpp (and tests/flight/test_geodesy.cpp
// in the flight's frame). Domain guard: GeoConverter (flight/dynamics.cpp)
// takes GeographicLib's exact conversion for a height outside that range
// or not finite (one compare on the height, measured free).
#include "sabat/numerics/switch.hpp"

#include <cmath>

namespace sabat::numerics {

inline constexpr double kBowringMinHeight = -11000.0;    //!< [m] the domain's lowest height
inline constexpr double kBowringMaxHeight = 60000.0;     //!< [m] the domain's highest height
inline constexpr double kBowringMaxLatErrorRad = 5e-12;  //!< [rad] on the domain

//! Bowring's latitude and height of an ECEF point (x, y, z) [m] off the
//! axis or on it, with p2 = x^2 + y^2.
struct Bowring {
  double h;        //!< [m] height above the ellipsoid
  double aW;       //!< [m] a sqrt(1 - e^2 sin^2 phi)
  double sin_lat;  //!< sin of the geodetic latitude
  double c;        //!< c above: cos phi = sqrt(p2) c inv_R
  double inv_R;    //!< 1 / R
  //! True inside the contract's domain (false for NaN).
  bool in_domain() const { return h >= kBowringMinHeight && h <= kBowringMaxHeight; }
};

//! a, b the semi-axes [m], e2, ep2 the first and second eccentricity squared.
inline Bowring bowring_geodetic(double p2, double z, double a, double b, double e2, double ep2) {
  const double u = a * z, q = u * u + b * b * p2, w3 = q * std::sqrt(q);
  const double sn = z * w3 + ep2 * b * (u * u * u);
  const double cc = w3 - e2 * a * (b * b * b) * p2;
  const double R2 = sn * sn + p2 * (cc * cc);
  const double in = 1.0 / std::sqrt(R2);
  const double aW = a * std::sqrt(R2 - e2 * (sn * sn));
  return {(p2 * cc + z * sn - aW) * in, aW * in, sn * in, cc, in};
}

}  // namespace sabat::numerics
