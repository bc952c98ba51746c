// The equations of motion of a balloon flight: see include/sabat/flight/dynamics.hpp.
#include "sabat/flight/dynamics.hpp"

#include <GeographicLib/Geocentric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "sabat/core/constants.hpp"
#include "sabat/numerics/atan2.hpp"
#include "sabat/numerics/bowring.hpp"
#include "sabat/numerics/cbrt.hpp"
#include "sabat/physics/drag.hpp"
#include "sabat/physics/geometry.hpp"
#include "sabat/physics/properties.hpp"
#include "sabat/physics/thermal.hpp"

namespace sabat::flight {

namespace c = sabat::constants;
using Vec3 = Eigen::Vector3d;

//! cos(89.5 deg): the floor of cos(phi) in the frame's 1 / cos(phi).
constexpr double kMinCosLatitude = 0.0087265354983739;

FlightVector state_scale() {
  FlightVector s;
  s << 1e4, 1e4, 1e4, 10, 10, 10, 100, 100, 100, 100, 100, 100,
      std::numeric_limits<double>::infinity();
  return s;
}

GeoConverter::GeoConverter()
    : earth_(GeographicLib::Geocentric::WGS84()),
      a_(earth_.EquatorialRadius()),
      b_(a_ * (1.0 - earth_.Flattening())),
      e2_(earth_.Flattening() * (2.0 - earth_.Flattening())),
      ep2_(e2_ / ((1.0 - earth_.Flattening()) * (1.0 - earth_.Flattening()))),
      m_(9) {}

Geo GeoConverter::operator()(const Vec3& r, bool angles) const {
  const double x = r.x(), y = r.y(), z = r.z();
  const double p2 = x * x + y * y;  // squared distance from the axis
  if constexpr (!numerics::kFastNumerics) return exact(r, angles);
  // Bowring's one pass (numerics/bowring.hpp); outside its domain
  // GeographicLib's conversion.
  const numerics::Bowring bw = numerics::bowring_geodetic(p2, z, a_, b_, e2_, ep2_);
  if (!bw.in_domain()) [[unlikely]]
    return exact(r, angles);
  Geo g;
  g.h = bw.h;
  g.aW = bw.aW;
  const double s = bw.sin_lat;          // sin of the geodetic latitude
  double cl = 1.0, sl = 0.0, cp = 0.0;  // cos, sin of the longitude; cos of the latitude
  g.lon_deg = angles ? 0.0 : std::numeric_limits<double>::quiet_NaN();
  g.lat_deg = g.lon_deg;
  if (p2 > 0.0) {
    const double p = std::sqrt(p2);
    const double ip = 1.0 / p;
    cl = x * ip;
    sl = y * ip;
    cp = p * bw.c * bw.inv_R;
    if (angles) {
      g.lon_deg = numerics::atan2(y, x) * c::kRadToDeg;
      if (g.lon_deg <= -180.0) g.lon_deg += 360.0;  // longitudes in (-180, 180]
    }
  }
  if (angles) g.lat_deg = numerics::atan2(s, cp) * c::kRadToDeg;
  // ENU -> ECEF: columns east, north, up.
  g.M << -sl, -s * cl, cp * cl,  //
      cl, -s * sl, cp * sl,      //
      0.0, cp, s;
  return g;
}

Geo GeoConverter::exact(const Vec3& r, bool angles) const {
  Geo g;
  double lat = 0, lon = 0;
  earth_.Reverse(r.x(), r.y(), r.z(), lat, lon, g.h, m_);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) g.M(i, j) = m_[static_cast<std::size_t>(3 * i + j)];
  const double s = g.M(2, 2);  // the up column's z: sin of the latitude
  g.aW = a_ * std::sqrt(1.0 - e2_ * (s * s));
  if (lon <= -180.0) lon += 360.0;  // longitudes in (-180, 180]
  g.lat_deg = angles ? lat : std::numeric_limits<double>::quiet_NaN();
  g.lon_deg = angles ? lon : std::numeric_limits<double>::quiet_NaN();
  return g;
}

Vec3 GeoConverter::forward(double lat_deg, double lon_deg, double h, Eigen::Matrix3d* M) const {
  double x, y, z;
  earth_.Forward(lat_deg, lon_deg, h, x, y, z, m_);
  if (M)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) (*M)(i, j) = m_[static_cast<std::size_t>(3 * i + j)];
  return Vec3(x, y, z);
}

BalloonRhs::BalloonRhs(const FlightConfig& cfg, const atmosphere::Atmosphere& atm, double t_launch,
                       double A_top0, double T_ground, double descent_mass_fixed)
    : cfg_(cfg),
      atm_(atm),
      t_launch_(t_launch),
      A_top0_(A_top0),
      T_ground_(T_ground),
      descent_mass_fixed_(descent_mass_fixed),
      sun_(t_launch - 3600.0, t_launch + cfg.termination.max_flight_time_s + 3600.0,
           cfg.thermal.eccentricity),
      S_design_(cfg.balloon.geometry.c_surface * std::pow(cfg.balloon.volume_m3, 2.0 / 3.0)),
      cbrt_V_design_(numerics::cbrt(cfg.balloon.volume_m3)),
      d_per_cbrtV_(std::sqrt(4.0 * cfg.balloon.geometry.c_top / c::kPi)),
      horizontal_(atm.varies_horizontally()),
      surface_fields_(atm.has_surface_fields()),
      ground_temperature_set_(std::isfinite(cfg.thermal.ground_temperature)),
      weather_radiation_(cfg.atmosphere.grid_radiation),
      fluid_acceleration_(cfg.balloon.fluid_acceleration),
      fluid_factor_(1.0 + cfg.balloon.c_add),
      inv_sink_filter_(0.0),
      a2_(geo_.a2()),
      a4_1me2_(geo_.a4_1me2()) {
  bool sink_rule = false;
  for (const BallastRule& r : cfg.ballast.rules)
    sink_rule = sink_rule || r.kind == BallastRuleKind::SinkRate;
  if (sink_rule && cfg.ballast.sink_filter_s > 0.0)
    inv_sink_filter_ = 1.0 / cfg.ballast.sink_filter_s;
}

// The named parts of BalloonRhs::operator(): the balloon's geometry, the
// forces, the thermal rates and the gas flows. Each is forced inline, so
// that the right-hand side compiles to one body as before the split: the
// same arithmetic (bitwise the same results) around the out-of-line calls
// (drag_force, thermal_fluxes) in the same order, so that no value is held
// across a call that was not before (why it is written as it is, and what
// the order costs: docs/performance.md, "Numerics").
#define SABAT_RHS_PART [[gnu::always_inline]] inline

//! The gas and the balloon's size at its fill (zero-pressure: p_gas =
//! p_air; physics.md §3).
struct BalloonRhs::Envelope {
  double m_gas;      //!< [kg] lifting gas (floored at 1e-9)
  double T_gas;      //!< [K]
  double T_film;     //!< [K]
  double m_ballast;  //!< [kg]
  double V_free;     //!< [m^3] the volume the gas would take unconstrained
  double V;          //!< [m^3] the gas volume (V_free, at most the design volume)
  bool full;         //!< V_free >= the design volume
  double cbrtV;      //!< V^(1/3)
  double V23;        //!< V^(2/3)
  double A_top;      //!< [m^2] top projected area
  double d;          //!< [m] reference diameter
  double S;          //!< [m^2] bubble surface
};

//! The film's and the gas's temperature rates (physics.md §5).
struct BalloonRhs::ThermalRates {
  double dT_film;  //!< [K/s]
  double dT_gas;   //!< [K/s]
};

//! The local frame's inverse radii for the gradients and the curvature
//! terms.
struct detail::FrameRadii {
  double inv_rx;  //!< 1 / ((N + h) cos(phi)): d/dx = inv_rx d/dlambda
  double inv_re;  //!< 1 / (N + h)
  double inv_rn;  //!< 1 / (M + h)
};

namespace {

using detail::FrameRadii;

//! cos(phi) floored at 89.5 deg: on the axis the east and north components
//! of the wind have no limit. With P = a^2 + h aW and Q = a^4 (1 - e^2) +
//! h aW^3: N + h = P / aW, M + h = Q / aW^3, so that one division gives all
//! three inverses.
SABAT_RHS_PART FrameRadii frame_radii(const Geo& geo, double a2, double a4_1me2) {
  const double cosp = std::max(geo.M(2, 1), kMinCosLatitude);
  const double aW = geo.aW, aW3 = aW * aW * aW;
  const double P = a2 + geo.h * aW, Q = a4_1me2 + geo.h * aW3;
  const double inv = 1.0 / (P * Q * cosp);
  FrameRadii fr;
  fr.inv_rx = aW * Q * inv;
  fr.inv_re = fr.inv_rx * cosp;
  fr.inv_rn = aW3 * P * cosp * inv;
  return fr;
}

//! Fluid acceleration (physics.md §2): the air's ECEF acceleration at the
//! balloon, in ENU.
SABAT_RHS_PART Vec3 air_acceleration(const atmosphere::AirState& air, const Geo& geo,
                                     const FrameRadii& fr) {
  const double ue = air.wind_e, un = air.wind_n;
  const double tan_re = geo.M(2, 2) * fr.inv_rx;  // tan(phi) / (N + h)
  return Vec3(air.dwind_e_dt + ue * air.dwind_e_dlon * fr.inv_rx +
                  un * air.dwind_e_dlat * fr.inv_rn - ue * un * tan_re,
              air.dwind_n_dt + ue * air.dwind_n_dlon * fr.inv_rx +
                  un * air.dwind_n_dlat * fr.inv_rn + ue * ue * tan_re,
              -(ue * ue * fr.inv_re + un * un * fr.inv_rn));
}

//! Dp/Dt along the path: the air's local and horizontal change (gridded or
//! blended air) and the hydrostatic vertical part.
SABAT_RHS_PART double pressure_rate(const atmosphere::AirState& air, const Vec3& v_enu,
                                    const FrameRadii& fr) {
  return air.dp_dt + v_enu.x() * air.dp_dlon * fr.inv_rx + v_enu.y() * air.dp_dlat * fr.inv_rn -
         air.rho * air.g * v_enu.z();
}

//! What the right-hand side computed, for the recording and the events.
SABAT_RHS_PART void fill_diagnostics(Diagnostics& d, const Geo& geo, const Vec3& v_enu,
                                     const atmosphere::AirState& air, double V, double V_free,
                                     double cd, double sin_el, double ground_m) {
  d.lat_deg = geo.lat_deg;
  d.lon_deg = geo.lon_deg;
  d.h = geo.h;
  d.v_enu = v_enu;
  d.air = air;
  d.V = V;
  d.V_free = V_free;
  d.cd = cd;
  d.sin_el = sin_el;
  d.ground_m = ground_m;
}

}  // namespace

SABAT_RHS_PART BalloonRhs::Envelope BalloonRhs::envelope(const FlightVector& y,
                                                         const atmosphere::AirState& air) const {
  Envelope e;
  e.m_gas = std::max(y[kGas], 1e-9);
  const bool isothermal = cfg_.thermal_mode == ThermalMode::Isothermal;
  e.T_gas = isothermal ? air.T : y[kTgas];
  e.T_film = isothermal ? air.T : y[kTfilm];
  e.m_ballast = y[kBallast];
  const double V_d = cfg_.balloon.volume_m3;
  e.V_free = e.m_gas * c::kRHelium * e.T_gas / air.p;
  e.full = e.V_free >= V_d;
  e.V = e.full ? V_d : e.V_free;
  // min: V^(1/3) monotonic across the switch to full (numerics::cbrt is
  // not correctly rounded, so V < V_d could give one ulp above V_d^(1/3)).
  e.cbrtV = e.full ? cbrt_V_design_ : std::min(numerics::cbrt(e.V), cbrt_V_design_);
  e.V23 = e.cbrtV * e.cbrtV;
  e.A_top = cfg_.balloon.geometry.c_top * e.V23;
  e.d = d_per_cbrtV_ * e.cbrtV;  // sqrt(4 A_top / pi), without the square root
  e.S = cfg_.balloon.geometry.c_surface * e.V23;
  return e;
}

SABAT_RHS_PART Vec3 BalloonRhs::parachute_acceleration(const FlightVector& y,
                                                       const atmosphere::AirState& air,
                                                       const Vec3& v_rel, double& cd) const {
  const Vec3 up(0.0, 0.0, 1.0);
  const double m = descent_mass(y);
  const double u = v_rel.norm();
  const double cd_area = cfg_.termination.parachute_cd_area(m);
  const Vec3 drag = -0.5 * air.rho * u * cd_area * v_rel;
  cd = cd_area;
  return -air.g * up + drag / m;
}

SABAT_RHS_PART Vec3 BalloonRhs::balloon_acceleration(const Envelope& e,
                                                     const atmosphere::AirState& air,
                                                     const Geo& geo, const Vec3& v_rel,
                                                     double mu_air, FrameRadii& fr,
                                                     double& cd) const {
  const Vec3 up(0.0, 0.0, 1.0);
  const double m_gross = cfg_.balloon.film_mass_kg + cfg_.payload_mass_kg + e.m_ballast;
  const double m_eff = m_gross + e.m_gas + cfg_.balloon.c_add * air.rho * e.V;
  const double inv_m_eff = 1.0 / m_eff;
  const physics::DragResult drag =
      physics::drag_force(cfg_.drag, v_rel, air.rho, mu_air, air.g, e.A_top, A_top0_, e.d);
  cd = drag.cd;
  fr = frame_radii(geo, a2_, a4_1me2_);
  Vec3 f_fluid = Vec3::Zero();
  if (fluid_acceleration_)
    f_fluid = (fluid_factor_ * air.rho * e.V) * air_acceleration(air, geo, fr);
  return (air.g * (air.rho * e.V - (m_gross + e.m_gas)) * up + drag.force_enu + f_fluid) *
         inv_m_eff;
}

SABAT_RHS_PART BalloonRhs::ThermalRates BalloonRhs::thermal_rates(
    double t_unix, const Geo& geo, const atmosphere::AirState& air,
    const atmosphere::SurfaceState& ground, const physics::TransportProperties& air_tp,
    const Vec3& v_rel, const Vec3& v_enu, const Envelope& e, double dpdt, bool want_sun,
    double& sin_el) const {
  ThermalRates rates{0.0, 0.0};
  double q_int = 0.0;
  const double inv_gas_heat_capacity = 1.0 / (e.m_gas * c::kCpHelium);
  if (cfg_.thermal_mode == ThermalMode::Farley) {
    const physics::ThermalInputs in =
        film_inputs(t_unix, geo, air, ground, air_tp, v_rel, e, want_sun, sin_el);
    const double film_fraction = std::clamp(e.S / S_design_, 0.02, 1.0);
    const double m_film = cfg_.balloon.film_mass_kg * film_fraction;
    const double inv_heat_capacity = 1.0 / (m_film * cfg_.thermal.c_film);
    const physics::ThermalFluxes q = physics::thermal_fluxes(cfg_.thermal, in);
    rates.dT_film = q.net_film() * inv_heat_capacity;
    q_int = q.q_int_conv;
  } else if (want_sun) {
    sin_el = geo.M.col(2).dot(sun_.sun_ecef(t_unix));
  }
  if (cfg_.thermal_mode == ThermalMode::Isothermal) {
    // T_gas = T_air(h): dT/dt = dT_air/dh v_up (centred difference over +-1 m).
    const double lat = geo.lat_deg * c::kDegToRad, lon = geo.lon_deg * c::kDegToRad;
    const atmosphere::AirState up1 = atm_.lookup(geo.h + 1.0, lat, lon, t_unix, hint_);
    const atmosphere::AirState dn1 = atm_.lookup(geo.h - 1.0, lat, lon, t_unix, hint_);
    rates.dT_gas = 0.5 * (up1.T - dn1.T) * v_enu.z();
    rates.dT_film = rates.dT_gas;
  } else {
    constexpr double kAdiabatic = (c::kGammaHelium - 1.0) / c::kGammaHelium;
    rates.dT_gas = q_int * inv_gas_heat_capacity + kAdiabatic * (e.T_gas / air.p) * dpdt;
  }
  return rates;
}

SABAT_RHS_PART physics::ThermalInputs BalloonRhs::film_inputs(
    double t_unix, const Geo& geo, const atmosphere::AirState& air,
    const atmosphere::SurfaceState& ground, const physics::TransportProperties& air_tp,
    const Vec3& v_rel, const Envelope& e, bool want_sun, double& sin_el) const {
  // The Sun's direction and distance only where it can be above the
  // horizon dip (thermal_fluxes ignores both below it): in the polar night
  // the ephemeris' declination range proves it below without
  // interpolating. sin_el stays -1 (<= -sin_dip) then.
  const double sin_dip = physics::sin_horizon_dip(geo.h);
  if (want_sun || sun_.max_sin_elevation(t_unix, std::abs(geo.M(2, 1)), geo.M(2, 2)) > -sin_dip)
    sin_el = geo.M.col(2).dot(sun_.sun_ecef(t_unix));
  physics::ThermalInputs in;
  in.T_film = e.T_film;
  in.T_gas = e.T_gas;
  in.T_air = air.T;
  in.p_air = air.p;
  in.rho_air = air.rho;
  in.mu_air = air_tp.mu;
  in.k_air = air_tp.k;
  in.g = air.g;
  in.u_rel = v_rel.norm();
  in.h = geo.h;
  in.sin_el = sin_el;
  in.sin_dip = sin_dip;
  in.distance_factor = sin_el > -sin_dip ? sun_.distance_factor(t_unix) : 1.0;
  // What the Sun sees: the spheroid of the fill V / V_d (geometry.hpp).
  const physics::SunShape sun_shape =
      physics::sun_shape(e.V23, e.V / cfg_.balloon.volume_m3, cfg_.balloon.geometry);
  in.A_top = sun_shape.A_top;
  in.aspect_sq = sun_shape.aspect_sq;
  in.S = e.S;
  in.d = e.d;
  in.T_ground = T_ground_;
  if (weather_radiation_) {
    if (!ground_temperature_set_ && std::isfinite(ground.T_ground)) in.T_ground = ground.T_ground;
    in.olr = ground.olr;
    in.albedo = ground.albedo;
  }
  return in;
}

SABAT_RHS_PART void BalloonRhs::gas_flows(const Modes& modes, const Envelope& e,
                                          const atmosphere::AirState& air, double dpdt,
                                          double dT_gas, FlightVector& dy) const {
  const double V_d = cfg_.balloon.volume_m3;
  // Venting through the ducts (physics.md §3): constraint m_gas <= p V_d / (R T_gas).
  if (e.full) {
    const double inv_T_gas = 1.0 / e.T_gas;
    const double rate = e.m_gas * (dpdt / air.p - dT_gas * inv_T_gas);
    const double m_full = air.p * V_d / (c::kRHelium * e.T_gas);
    const double vent =
        std::max(0.0, -rate) + std::max(0.0, e.m_gas - m_full) / cfg_.balloon.vent_relaxation_s;
    dy[kGas] -= vent;
    dy[kVented] = vent;
  }
  // Apex valve (physics.md §6): mdot = C_v A_v sqrt(2 rho_gas dp),
  // dp = g (rho_air - rho_gas) h_bubble.
  if (modes.valve_open && cfg_.valve.area_m2 > 0.0) {
    const double rho_gas = air.p / (c::kRHelium * e.T_gas);
    const double h_bubble = 1.2407009817988 * e.cbrtV;  // diameter of the same-volume sphere
    const double dp = std::max(0.0, air.g * (air.rho - rho_gas) * h_bubble);
    const double mdot =
        cfg_.valve.discharge_coefficient * cfg_.valve.area_m2 * std::sqrt(2.0 * rho_gas * dp);
    dy[kGas] -= mdot;
    dy[kValved] = mdot;
  }
}

SABAT_RHS_PART void BalloonRhs::ballast_rates(const FlightVector& y, const Modes& modes,
                                              const Vec3& v_enu, FlightVector& dy) const {
  // The sink-rate rules' filtered vertical speed.
  if (inv_sink_filter_ > 0.0) dy[kSinkFilter] = (v_enu.z() - y[kSinkFilter]) * inv_sink_filter_;
  if (y[kBallast] > cfg_.ballast.reserve_kg) {
    for (std::size_t i = 0; i < cfg_.ballast.rules.size(); ++i)
      if (modes.ballast_active[i]) dy[kBallast] -= cfg_.ballast.rules[i].rate_kgps;
  }
}

#undef SABAT_RHS_PART

FlightVector BalloonRhs::operator()(double t, const FlightVector& y, const Modes& modes,
                                    Diagnostics* diag, bool diag_angles) const {
  ++evaluations_;
  FlightVector dy = FlightVector::Zero();
  const Vec3 r = y.segment<3>(kRx);
  const Vec3 v_ecef = y.segment<3>(kVx);
  // The angles only when the atmosphere or the caller needs them.
  const Geo geo = geo_(r, horizontal_ || (diag != nullptr && diag_angles));
  const double t_unix = t_launch_ + t;
  const double lat = geo.lat_deg * c::kDegToRad, lon = geo.lon_deg * c::kDegToRad;
  // The air and the ground under the balloon (gridded weather only; NaN
  // otherwise) in one lookup, its searches started from the last one's.
  atmosphere::SurfaceState ground{};
  const atmosphere::AirState air =
      atm_.lookup(geo.h, lat, lon, t_unix, hint_, surface_fields_ ? &ground : nullptr);
  const Vec3 v_enu = geo.M.transpose() * v_ecef;
  const Vec3 wind(air.wind_e, air.wind_n, 0.0);
  const Vec3 v_rel = v_enu - wind;
  const physics::TransportProperties air_tp = physics::air_properties(air.T);

  Vec3 a_enu = Vec3::Zero();
  double V = 0, V_free = 0, cd = 0, sin_el = -1.0;
  if (modes.parachute) {
    // Parachute descent (physics.md §6): gravity and the parachute's drag.
    a_enu = parachute_acceleration(y, air, v_rel, cd);
  } else {
    // Geometry (physics.md §3); drag (§4), buoyancy, added mass and the
    // fluid acceleration (§2, SABAT Eq. 1); the thermal model (§5); the
    // gas let out (§3, §6) and the ballast dropped (§6).
    const Envelope e = envelope(y, air);
    V = e.V;
    V_free = e.V_free;
    FrameRadii fr;
    a_enu = balloon_acceleration(e, air, geo, v_rel, air_tp.mu, fr, cd);
    const double dpdt = pressure_rate(air, v_enu, fr);
    const ThermalRates th = thermal_rates(t_unix, geo, air, ground, air_tp, v_rel, v_enu, e, dpdt,
                                          diag != nullptr, sin_el);
    dy[kTfilm] = th.dT_film;
    dy[kTgas] = th.dT_gas;
    gas_flows(modes, e, air, dpdt, th.dT_gas, dy);
    ballast_rates(y, modes, v_enu, dy);
  }
  dy.segment<3>(kRx) = v_ecef;
  dy.segment<3>(kVx) = geo.M * a_enu;
  if (diag) fill_diagnostics(*diag, geo, v_enu, air, V, V_free, cd, sin_el, ground.ground_m);
  return dy;
}

Diagnostics BalloonRhs::kinematics(double t, const FlightVector& y, const Modes& modes,
                                   bool with_volume, bool angles) const {
  Diagnostics d;
  const Geo geo = geo_(y.segment<3>(kRx), angles || horizontal_);
  d.lat_deg = geo.lat_deg;
  d.lon_deg = geo.lon_deg;
  d.h = geo.h;
  d.v_enu = geo.M.transpose() * y.segment<3>(kVx);
  // The landing event needs the terrain under the balloon (gridded weather).
  const double lat = geo.lat_deg * c::kDegToRad, lon = geo.lon_deg * c::kDegToRad;
  atmosphere::SurfaceState ground{};
  atmosphere::SurfaceState* want_ground = surface_fields_ ? &ground : nullptr;
  if (with_volume && !modes.parachute) {
    d.air = atm_.lookup(geo.h, lat, lon, t_launch_ + t, hint_, want_ground);
    const double m_gas = std::max(y[kGas], 1e-9);
    const double T_gas = cfg_.thermal_mode == ThermalMode::Isothermal ? d.air.T : y[kTgas];
    d.V_free = m_gas * c::kRHelium * T_gas / d.air.p;
    d.V = d.V_free >= cfg_.balloon.volume_m3 ? cfg_.balloon.volume_m3 : d.V_free;
  } else if (want_ground) {
    ground = atm_.surface_at(lat, lon, t_launch_ + t);
  }
  d.ground_m = ground.ground_m;
  return d;
}

}  // namespace sabat::flight
