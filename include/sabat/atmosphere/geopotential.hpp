#pragma once
// Geopotential height -> geometric height, with latitude-dependent gravity
// and Earth radius.
//
// Purpose: weather models and radiosondes report heights as geopotential
// (gpm, Z = Phi / g0). The flight integrates in geometric metres. USSA-1976
// converts with one radius and g0 (us76.hpp, valid at 45 deg); at 79 deg N
// gravity is 0.4 % stronger, so a 10 hPa surface at 31 km gpm lies about
// 130 m lower in geometric height than the 45 deg conversion says.
//
// Equations (List, R. J., 1968: Smithsonian Meteorological Tables, 6th ed.,
// Smithsonian Institution, pp. 217-218; the same formulas as Mahoney,
// "A discussion of various measures of altitude", 2008):
//   normal gravity at sea level  g(phi) = 9.80616 (1 - 0.0026373 cos 2phi
//                                                 + 0.0000059 cos^2 2phi)
//   effective radius             R(phi) = 2 g(phi) / (3.085462e-6
//                                      + 2.27e-9 cos 2phi - 2e-12 cos 4phi)
//   geometric height             h = R Z / (g(phi) R / g0 - Z)
// with g0 = 9.80665 m/s^2 (the WMO definition of the geopotential metre).
//
// Accuracy: the formulas fit the normal gravity field to about 1e-5; over
// 0-40 km the height error is below 1 m.
//
// This is the one conversion of the code: soundings (profile.hpp) and
// gridded fields (grid.hpp) both use it. A sounding without a station
// latitude falls back to the USSA-1976 mean-radius formula (us76.hpp).
//
// Validity: |phi| <= 90 deg, Z below a few hundred km. No allocation, no
// throw; inline.

#include <cmath>

#include "sabat/core/constants.hpp"

namespace sabat::atmosphere {

//! [m/s^2] normal gravity at sea level at geodetic latitude lat_rad (List 1968).
inline double sea_level_gravity(double lat_rad) {
  const double c2 = std::cos(2.0 * lat_rad);
  return 9.80616 * (1.0 - 0.0026373 * c2 + 0.0000059 * c2 * c2);
}

//! [m] effective Earth radius of the geopotential conversion at lat_rad (List 1968).
inline double effective_earth_radius(double lat_rad) {
  return 2.0 * sea_level_gravity(lat_rad) /
         (3.085462e-6 + 2.27e-9 * std::cos(2.0 * lat_rad) - 2e-12 * std::cos(4.0 * lat_rad));
}

//! The conversion at one latitude, with g(phi) and R(phi) computed once (a
//! sounding converts at its station latitude in every right-hand side).
struct GeopotentialConversion {
  double g;  //!< [m/s^2] sea-level normal gravity g(phi)
  double R;  //!< [m] effective radius R(phi)
  explicit GeopotentialConversion(double lat_rad)
      : g(sea_level_gravity(lat_rad)), R(effective_earth_radius(lat_rad)) {}
  //! [m] geometric height of Z_gpm [gpm]: h = R Z / (g R / g0 - Z).
  double geometric(double Z_gpm) const { return R * Z_gpm / (g * R / constants::kG0 - Z_gpm); }
  //! [gpm] geopotential height of h_m [m] (the inverse): Z = g R h / (g0 (R + h)).
  double geopotential(double h_m) const { return g / constants::kG0 * R * h_m / (R + h_m); }
  //! [m/s^2] gravity at h_m consistent with the conversion (g dh = g0 dZ): g (R / (R + h))^2.
  double gravity(double h_m) const {
    const double x = R / (R + h_m);
    return g * x * x;
  }
};

//! [m] geometric height of geopotential height Z_gpm [gpm] at latitude lat_rad.
inline double geometric_height(double Z_gpm, double lat_rad) {
  return GeopotentialConversion(lat_rad).geometric(Z_gpm);
}

//! [gpm] geopotential height of geometric height h_m [m] at lat_rad (the inverse).
inline double geopotential_height(double h_m, double lat_rad) {
  return GeopotentialConversion(lat_rad).geopotential(h_m);
}

}  // namespace sabat::atmosphere
