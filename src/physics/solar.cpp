#include "sabat/physics/solar.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "sabat/core/constants.hpp"

namespace sabat::physics {

namespace {

using constants::kDegToRad;
using constants::kPi;
using constants::kRadToDeg;

constexpr double kJdUnixEpoch = 2440587.5;  //!< [d] Julian date of 1970-01-01T00:00Z
constexpr double kJ2000 = 2451545.0;        //!< [d] Julian date of J2000.0
constexpr double kArcsec = 1.0 / 3600.0;    //!< [deg per arcsec]

double norm_deg(double x) {
  x = std::fmod(x, 360.0);
  return x < 0 ? x + 360.0 : x;
}

// Apparent geocentric equatorial coordinates of the Sun (Meeus ch. 25, with
// the main nutation terms of Meeus ch. 22) and the apparent sidereal time.
struct Apparent {
  double ra;    //!< [rad] apparent right ascension (true equator and equinox of date)
  double dec;   //!< [rad] apparent declination
  double gast;  //!< [rad] Greenwich apparent sidereal time
  double R;     //!< [AU] Earth-Sun distance
  double nu;    //!< [rad] true anomaly
};

Apparent apparent_sun(double t_unix, double delta_t_s) {
  const double jd = t_unix / 86400.0 + kJdUnixEpoch;  // UT
  const double jde = jd + delta_t_s / 86400.0;        // TT
  const double T = (jde - kJ2000) / 36525.0;          // Julian centuries TT
  const double Tu = (jd - kJ2000) / 36525.0;          // Julian centuries UT

  const double L0 = 280.46646 + T * (36000.76983 + T * 0.0003032);
  const double M = 357.52911 + T * (35999.05029 - T * 0.0001537);
  const double e = 0.016708634 - T * (0.000042037 + T * 0.0000001267);
  const double Mr = norm_deg(M) * kDegToRad;
  const double C = (1.914602 - T * (0.004817 + T * 0.000014)) * std::sin(Mr) +
                   (0.019993 - T * 0.000101) * std::sin(2 * Mr) + 0.000289 * std::sin(3 * Mr);
  const double theta = L0 + C;  // true geometric longitude, mean equinox of date
  const double nu = (M + C) * kDegToRad;
  const double R = 1.000001018 * (1 - e * e) / (1 + e * std::cos(nu));

  // Nutation, main terms (Meeus ch. 22, accuracy 0.5" in psi, 0.1" in eps).
  const double Om = norm_deg(125.04452 - T * 1934.136261) * kDegToRad;
  const double Ls = norm_deg(280.4665 + 36000.7698 * T) * kDegToRad;
  const double Lm = norm_deg(218.3165 + 481267.8813 * T) * kDegToRad;
  const double dpsi = (-17.20 * std::sin(Om) - 1.32 * std::sin(2 * Ls) - 0.23 * std::sin(2 * Lm) +
                       0.21 * std::sin(2 * Om)) *
                      kArcsec;
  const double deps = (9.20 * std::cos(Om) + 0.57 * std::cos(2 * Ls) + 0.10 * std::cos(2 * Lm) -
                       0.09 * std::cos(2 * Om)) *
                      kArcsec;
  // Mean obliquity (Meeus Eq. 22.2) and true obliquity.
  const double eps0 =
      23.0 + 26.0 / 60.0 + (21.448 - T * (46.8150 + T * (0.00059 - T * 0.001813))) * kArcsec;
  const double eps = (eps0 + deps) * kDegToRad;
  // Apparent longitude: nutation and aberration (-20.4898"/R).
  const double lambda = (theta + dpsi - 20.4898 * kArcsec / R) * kDegToRad;

  const double sl = std::sin(lambda);
  const double ra = std::atan2(std::cos(eps) * sl, std::cos(lambda));
  const double dec = std::asin(std::sin(eps) * sl);

  // GMST (IAU 1982, Meeus Eq. 12.4) plus the equation of the equinoxes.
  const double gmst =
      280.46061837 + 360.98564736629 * (jd - kJ2000) + Tu * Tu * (0.000387933 - Tu / 38710000.0);
  const double gast = norm_deg(gmst + dpsi * std::cos(eps)) * kDegToRad;
  return {ra, dec, gast, R, nu};
}

}  // namespace

SolarPosition solar_position(double t_unix, double lat_deg, double lon_deg, double h_m,
                             double p_hPa, double T_C, double delta_t_s, bool refraction) {
  const Apparent a = apparent_sun(t_unix, delta_t_s);
  const double phi = lat_deg * kDegToRad;
  const double H = a.gast + lon_deg * kDegToRad - a.ra;  // local hour angle
  const double sphi = std::sin(phi), cphi = std::cos(phi);
  const double sdec = std::sin(a.dec), cdec = std::cos(a.dec);
  const double sin_e = std::clamp(sphi * sdec + cphi * cdec * std::cos(H), -1.0, 1.0);
  double e_deg = std::asin(sin_e) * kRadToDeg;
  // Solar parallax (8.794" at 1 AU), reduced by the observer's distance from
  // the centre of the Earth; the change of azimuth is below 1e-5 deg.
  const double rho = 1.0 + h_m / constants::kWgs84A;
  e_deg -= 8.794 * kArcsec / a.R * rho * std::cos(e_deg * kDegToRad);

  double az = std::atan2(std::sin(H), std::cos(H) * sphi - sdec / cdec * cphi) * kRadToDeg + 180.0;
  az = norm_deg(az);

  if (refraction && e_deg >= -(0.26667 + 0.5667)) {
    // NREL SPA Eq. 42 (Bennett 1982 scaled to pressure and temperature).
    const double arg = (e_deg + 10.3 / (e_deg + 5.11)) * kDegToRad;
    e_deg += (p_hPa / 1010.0) * (283.0 / (273.0 + T_C)) * 1.02 / (60.0 * std::tan(arg));
  }
  return {90.0 - e_deg, az, e_deg};
}

SunDirection sun_direction(double t_unix, double delta_t_s) {
  const Apparent a = apparent_sun(t_unix, delta_t_s);
  const double lon_sun = a.ra - a.gast;  // Earth-fixed longitude of the sub-solar point
  const double cdec = std::cos(a.dec);
  return {Eigen::Vector3d(cdec * std::cos(lon_sun), cdec * std::sin(lon_sun), std::sin(a.dec)), a.R,
          a.nu};
}

double distance_factor(double true_anomaly_rad, double eccentricity) {
  const double q = (1.0 + eccentricity) / (1.0 - eccentricity);
  return 1.0 + 0.5 * (q * q - 1.0) * std::cos(true_anomaly_rad);
}

SunEphemeris::SunEphemeris(double t_begin_unix, double t_end_unix, double eccentricity,
                           double delta_t_s)
    : e_(eccentricity), delta_t_(delta_t_s) {
  const double tb = std::min(t_begin_unix, t_end_unix) - kMargin;
  const double te = std::max(t_begin_unix, t_end_unix) + kMargin;
  const auto n = static_cast<std::size_t>(std::ceil((te - tb) / kNodeSpacing)) + 1;
  t0_ = tb;
  t_last_ = tb + static_cast<double>(n - 1) * kNodeSpacing;
  // The cache's key: the first node, the node count and TT - UT.
  struct Entry {
    double tb, delta_t;
    std::size_t n;
    std::shared_ptr<const Table> table;
  };
  thread_local std::array<Entry, kCached> cache{};
  thread_local std::size_t next = 0;
  for (const Entry& c : cache)
    if (c.table && c.tb == tb && c.n == n && c.delta_t == delta_t_s) table_ = c.table;
  if (!table_) {
    table_ = build(tb, n, delta_t_s);
    cache[next] = {tb, delta_t_s, n, table_};
    next = (next + 1) % kCached;
  }
  nodes_ = table_->nodes.data();
  n_nodes_ = table_->nodes.size();
  z_min_ = table_->z_min;
  z_max_ = table_->z_max;
}

std::shared_ptr<const SunEphemeris::Table> SunEphemeris::build(double tb, std::size_t n,
                                                               double delta_t_s) {
  auto t = std::make_shared<Table>();
  t->nodes.reserve(n);
  constexpr double kDiffStep = 30.0;  // [s] central-difference step for the node derivatives
  for (std::size_t i = 0; i < n; ++i) {
    const double ti = tb + static_cast<double>(i) * kNodeSpacing;
    const SunDirection s = sun_direction(ti, delta_t_s);
    const Eigen::Vector3d sp = sun_direction(ti + kDiffStep, delta_t_s).ecef;
    const Eigen::Vector3d sm = sun_direction(ti - kDiffStep, delta_t_s).ecef;
    t->nodes.push_back({s.ecef, (sp - sm) / (2.0 * kDiffStep), std::cos(s.true_anomaly)});
  }
  // The Sun's z component between two nodes stays within their range but for
  // the interpolation error (< 2e-8) and the curvature of sin(dec) over one
  // spacing (< 1e-9): 1e-6 covers both.
  t->z_min = 1.0;
  t->z_max = -1.0;
  for (const Node& nd : t->nodes) {
    t->z_min = std::min(t->z_min, nd.s.z());
    t->z_max = std::max(t->z_max, nd.s.z());
  }
  t->z_min -= 1e-6;
  t->z_max += 1e-6;
  return t;
}

Eigen::Vector3d SunEphemeris::sun_ecef(double t_unix) const {
  if (!(t_unix >= t0_ && t_unix <= t_last_)) return sun_direction(t_unix, delta_t_).ecef;
  const double x = (t_unix - t0_) / kNodeSpacing;
  std::size_t i = static_cast<std::size_t>(x);
  if (i + 1 >= n_nodes_) i = n_nodes_ - 2;
  const double s = x - static_cast<double>(i);
  const Node& a = nodes_[i];
  const Node& b = nodes_[i + 1];
  // Cubic Hermite basis on [0, 1].
  const double s2 = s * s, s3 = s2 * s;
  const double h00 = 2 * s3 - 3 * s2 + 1;
  const double h10 = (s3 - 2 * s2 + s) * kNodeSpacing;
  const double h01 = -2 * s3 + 3 * s2;
  const double h11 = (s3 - s2) * kNodeSpacing;
  const Eigen::Vector3d v = h00 * a.s + h10 * a.ds + h01 * b.s + h11 * b.ds;
  return v / v.norm();
}

double SunEphemeris::distance_factor(double t_unix) const {
  double cos_nu;
  if (!(t_unix >= t0_ && t_unix <= t_last_)) {
    cos_nu = std::cos(sun_direction(t_unix, delta_t_).true_anomaly);
  } else {
    const double x = (t_unix - t0_) / kNodeSpacing;
    std::size_t i = static_cast<std::size_t>(x);
    if (i + 1 >= n_nodes_) i = n_nodes_ - 2;
    const double s = x - static_cast<double>(i);
    cos_nu = (1.0 - s) * nodes_[i].cos_nu + s * nodes_[i + 1].cos_nu;
  }
  const double q = (1.0 + e_) / (1.0 - e_);
  return 1.0 + 0.5 * (q * q - 1.0) * cos_nu;
}

double SunEphemeris::max_sin_elevation(double t_unix, double cos_lat, double sin_lat) const {
  if (!(t_unix >= t0_ && t_unix <= t_last_)) return 1.0;
  // f(z) = cos_lat sqrt(1 - z^2) + sin_lat z is concave with its maximum at z = sin_lat.
  const double z = std::clamp(sin_lat, z_min_, z_max_);
  return cos_lat * std::sqrt(std::max(0.0, 1.0 - z * z)) + sin_lat * z + 1e-9;
}

double horizon_dip(double h_m) {
  const double R = constants::kEarthRadiusMean;
  return std::acos(R / (R + std::max(h_m, 0.0)));
}

}  // namespace sabat::physics
