#pragma once
// Position of the Sun seen from a point on or above the Earth.
//
// Algorithm: the low-precision solar coordinates of Meeus, "Astronomical
// Algorithms" (2nd ed., 1998), ch. 25 (the algorithm of the NOAA solar
// calculator): geometric mean longitude and anomaly, equation of centre,
// apparent longitude corrected for nutation (main term) and aberration; true
// obliquity; apparent sidereal time from the IAU 1982 GMST (Meeus Eq. 12.4)
// with the equation of the equinoxes; hour angle; topocentric elevation with
// the solar parallax (8.794"/R); atmospheric refraction of the NREL SPA
// (Reda & Andreas 2004, Eq. 42: Bennett's formula scaled by p and T).
//
// Accuracy: apparent solar longitude about 0.01 deg (Meeus) for 1950-2050,
// hence zenith and azimuth to about 0.01 deg (azimuth degrades as
// 1/sin(zenith) near the zenith); checked against the NREL SPA test vector
// (0.05 deg required). Refraction is a mean-atmosphere model: near the
// horizon (elevation < 2 deg) its error is a few tenths of a degree.
//
// Frames: azimuth from north, eastward; latitudes geodetic (WGS84), so the
// elevation is measured from the ellipsoid's horizontal plane. The ECEF
// unit vector of SunEphemeris is geocentric (parallax neglected, <= 0.0025 deg).
//
// Time: t_unix is UTC seconds since 1970 (POSIX, UT1 - UTC < 0.9 s neglected);
// delta_t_s = TT - UT (about 69 s in 2020).

#include <cstddef>
#include <memory>
#include <vector>

#include <Eigen/Core>

namespace sabat::physics {

struct SolarPosition {
  double zenith_deg;     //!< [deg] topocentric zenith angle (refracted if requested)
  double azimuth_deg;    //!< [deg] from north, eastward, [0, 360)
  double elevation_deg;  //!< [deg] 90 - zenith
};

//! Accurate reference position. h_m [m] observer height (parallax only);
//! p_hPa [hPa], T_C [deg C] for refraction; refraction applied when the
//! geometric elevation is above -(0.26667 + 0.5667) deg, as in the SPA.
SolarPosition solar_position(double t_unix, double lat_deg, double lon_deg, double h_m = 0,
                             double p_hPa = 1013.25, double T_C = 10.0, double delta_t_s = 69.0,
                             bool refraction = true);

//! Geocentric apparent direction of the Sun at t_unix.
struct SunDirection {
  Eigen::Vector3d
      ecef;  //!< [-] unit vector to the Sun, Earth-fixed (x: lon 0 on the equator, z: north)
  double distance_au;   //!< [AU] Earth-Sun distance
  double true_anomaly;  //!< [rad] the Earth's true anomaly (perihelion = 0)
};
//! Direct (slow) evaluation; what SunEphemeris interpolates.
SunDirection sun_direction(double t_unix, double delta_t_s = 69.0);

//! I_sun0 / I0 = 1 + 1/2 (((1+e)/(1-e))^2 - 1) cos(nu) (Farley 2005 Eq. 21, physics.md §5).
double distance_factor(double true_anomaly_rad, double eccentricity = 0.016708);

//! Fast ephemeris for one flight. The constructor evaluates sun_direction()
//! at nodes every 10 min over [t_begin - 1 h, t_end + 1 h], or takes the
//! nodes of the same span from the last tables built on its thread (Table);
//! sun_ecef()
//! interpolates with cubic Hermite polynomials (values and derivatives at the
//! nodes), so the result is C1-continuous in t; its error against
//! sun_direction() is below 1e-6 deg. Outside the node span it evaluates
//! sun_direction() directly (continuous, slower). Immutable, thread-safe.
class SunEphemeris {
 public:
  SunEphemeris(double t_begin_unix, double t_end_unix, double eccentricity = 0.016708,
               double delta_t_s = 69.0);
  //! Unit vector to the Sun in ECEF; sin(elevation) = dot(up_ecef, sun_ecef)
  //! for the geodetic up vector. No allocation.
  Eigen::Vector3d sun_ecef(double t_unix) const;
  //! [-] I_sun0 / I0 with the ephemeris' true anomaly (continuous in t).
  double distance_factor(double t_unix) const;
  //! [-] Upper bound of sin(elevation) = dot(up, sun_ecef(t_unix)) for the
  //! up vector (cos_lat cos lon, cos_lat sin lon, sin_lat) at any longitude
  //! (cos_lat >= 0, cos_lat^2 + sin_lat^2 = 1). From |up_xy . s_xy| <=
  //! cos_lat sqrt(1 - s_z^2): cos(lat - dec), largest over the Sun's z
  //! components s_z = sin(dec) of the node span (widened by 1e-6) where s_z is
  //! nearest sin_lat; plus 1e-9 for rounding. 1 outside the node span. Cheaper
  //! than sun_ecef (no interpolation, one sqrt): what lets the caller skip the
  //! Sun in the polar night.
  double max_sin_elevation(double t_unix, double cos_lat, double sin_lat) const;

  static constexpr double kNodeSpacing = 600.0;  //!< [s] node spacing
  static constexpr double kMargin = 3600.0;      //!< [s] nodes beyond each end of the span

 private:
  struct Node {
    Eigen::Vector3d s;   //!< [-] unit vector at the node
    Eigen::Vector3d ds;  //!< [1/s] its time derivative
    double cos_nu;       //!< [-] cosine of the true anomaly
  };
  //! The nodes of one span, shared by every ephemeris of the same span and
  //! TT - UT (the members of an ensemble launched at one time): each thread
  //! keeps the last kCached tables it built, so a member reuses its date's
  //! table instead of evaluating sun_direction() 3 times per node. The
  //! values depend only on the span, so they are the same bits either way.
  struct Table {
    std::vector<Node> nodes;
    double z_min;  //!< [-] smallest z component of the nodes' Sun vectors, less 1e-6
    double z_max;  //!< [-] largest, plus 1e-6
  };
  static constexpr std::size_t kCached = 32;
  static std::shared_ptr<const Table> build(double tb, std::size_t n, double delta_t_s);

  double t0_;       //!< [s] first node
  double t_last_;   //!< [s] last node
  double e_;        //!< [-] orbital eccentricity for distance_factor
  double delta_t_;  //!< [s] TT - UT
  double z_min_;    //!< [-] Table::z_min
  double z_max_;    //!< [-] Table::z_max
  std::shared_ptr<const Table> table_;
  const Node* nodes_;    //!< table_->nodes.data()
  std::size_t n_nodes_;  //!< table_->nodes.size()
};

//! [rad] dip of the horizon from altitude h_m [m]: acos(R/(R+h)), R = 6371000 m (mean Earth
//! radius). The Sun is visible while its elevation > -dip.
double horizon_dip(double h_m);

}  // namespace sabat::physics
