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
  const double s = bw.sin_lat;  // sin of the geodetic latitude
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
  const Vec3 up(0.0, 0.0, 1.0);
  const physics::TransportProperties air_tp = physics::air_properties(air.T);
  const double mu_air = air_tp.mu;

  Vec3 a_enu = Vec3::Zero();
  double V = 0, V_free = 0, cd = 0, sin_el = -1.0;
  if (modes.parachute) {
    // Parachute descent (physics.md §6): gravity and the parachute's drag.
    const double m = descent_mass(y);
    const double u = v_rel.norm();
    const double cd_area = cfg_.termination.parachute_cd_area(m);
    const Vec3 drag = -0.5 * air.rho * u * cd_area * v_rel;
    a_enu = -air.g * up + drag / m;
    cd = cd_area;
  } else {
    // Volume (zero-pressure: p_gas = p_air) and geometry (physics.md §3).
    const double m_gas = std::max(y[kGas], 1e-9);
    const bool isothermal = cfg_.thermal_mode == ThermalMode::Isothermal;
    const double T_gas = isothermal ? air.T : y[kTgas];
    const double T_film = isothermal ? air.T : y[kTfilm];
    const double m_ballast = y[kBallast];
    const double V_d = cfg_.balloon.volume_m3;
    V_free = m_gas * c::kRHelium * T_gas / air.p;
    const bool full = V_free >= V_d;
    V = full ? V_d : V_free;
    // min: V^(1/3) monotonic across the switch to full (numerics::cbrt is
    // not correctly rounded, so V < V_d could give one ulp above V_d^(1/3)).
    const double cbrtV = full ? cbrt_V_design_ : std::min(numerics::cbrt(V), cbrt_V_design_);
    const double V23 = cbrtV * cbrtV;
    const double A_top = cfg_.balloon.geometry.c_top * V23;
    const double d = d_per_cbrtV_ * cbrtV;  // sqrt(4 A_top / pi), without the square root
    const double S = cfg_.balloon.geometry.c_surface * V23;
    const double m_gross = cfg_.balloon.film_mass_kg + cfg_.payload_mass_kg + m_ballast;
    const double m_eff = m_gross + m_gas + cfg_.balloon.c_add * air.rho * V;
    const double inv_m_eff = 1.0 / m_eff;

    // Drag (physics.md §4), buoyancy and added mass (physics.md §2, SABAT Eq. 1).
    const physics::DragResult drag =
        physics::drag_force(cfg_.drag, v_rel, air.rho, mu_air, air.g, A_top, A_top0_, d);
    cd = drag.cd;
    // The frame's radii and 1 / cos(phi) for the gradients and the curvature
    // terms (cos(phi) floored at 89.5 deg: on the axis the east and north
    // components of the wind have no limit).
    // With P = a^2 + h aW and Q = a^4 (1 - e^2) + h aW^3: N + h = P / aW,
    // M + h = Q / aW^3, so that one division gives all three inverses.
    const double cosp = std::max(geo.M(2, 1), kMinCosLatitude);
    const double aW = geo.aW, aW3 = aW * aW * aW;
    const double P = a2_ + geo.h * aW, Q = a4_1me2_ + geo.h * aW3;
    const double inv = 1.0 / (P * Q * cosp);
    const double inv_rx = aW * Q * inv;          // 1 / ((N + h) cos(phi)): d/dx = inv_rx d/dlambda
    const double inv_re = inv_rx * cosp;         // 1 / (N + h)
    const double inv_rn = aW3 * P * cosp * inv;  // 1 / (M + h)
    // Fluid acceleration (physics.md §2): the air's ECEF acceleration at the balloon.
    Vec3 f_fluid = Vec3::Zero();
    if (fluid_acceleration_) {
      const double ue = air.wind_e, un = air.wind_n;
      const double tan_re = geo.M(2, 2) * inv_rx;  // tan(phi) / (N + h)
      const Vec3 a_air(air.dwind_e_dt + ue * air.dwind_e_dlon * inv_rx +
                           un * air.dwind_e_dlat * inv_rn - ue * un * tan_re,
                       air.dwind_n_dt + ue * air.dwind_n_dlon * inv_rx +
                           un * air.dwind_n_dlat * inv_rn + ue * ue * tan_re,
                       -(ue * ue * inv_re + un * un * inv_rn));
      f_fluid = (fluid_factor_ * air.rho * V) * a_air;
    }
    a_enu = (air.g * (air.rho * V - (m_gross + m_gas)) * up + drag.force_enu + f_fluid) * inv_m_eff;

    // Thermal model (docs/physics.md §5). Dp/Dt along the path: the air's
    // local and horizontal change (gridded or blended air) and the
    // hydrostatic vertical part.
    const double dpdt = air.dp_dt + v_enu.x() * air.dp_dlon * inv_rx +
                        v_enu.y() * air.dp_dlat * inv_rn - air.rho * air.g * v_enu.z();
    double q_int = 0.0;
    const double inv_gas_heat_capacity = 1.0 / (m_gas * c::kCpHelium);
    if (cfg_.thermal_mode == ThermalMode::Farley) {
      // The Sun's direction and distance only where it can be above the
      // horizon dip (thermal_fluxes ignores both below it): in the polar
      // night the ephemeris' declination range proves it below without
      // interpolating. sin_el stays -1 (<= -sin_dip) then.
      const double sin_dip = physics::sin_horizon_dip(geo.h);
      if (diag || sun_.max_sin_elevation(t_unix, std::abs(geo.M(2, 1)), geo.M(2, 2)) > -sin_dip)
        sin_el = geo.M.col(2).dot(sun_.sun_ecef(t_unix));
      physics::ThermalInputs in;
      in.T_film = T_film;
      in.T_gas = T_gas;
      in.T_air = air.T;
      in.p_air = air.p;
      in.rho_air = air.rho;
      in.mu_air = mu_air;
      in.k_air = air_tp.k;
      in.g = air.g;
      in.u_rel = v_rel.norm();
      in.h = geo.h;
      in.sin_el = sin_el;
      in.sin_dip = sin_dip;
      in.distance_factor = sin_el > -sin_dip ? sun_.distance_factor(t_unix) : 1.0;
      // What the Sun sees: the spheroid of the fill V / V_d (geometry.hpp).
      const physics::SunShape sun_shape =
          physics::sun_shape(V23, V / V_d, cfg_.balloon.geometry);
      in.A_top = sun_shape.A_top;
      in.aspect_sq = sun_shape.aspect_sq;
      in.S = S;
      in.d = d;
      in.T_ground = T_ground_;
      if (weather_radiation_) {
        if (!ground_temperature_set_ && std::isfinite(ground.T_ground)) in.T_ground = ground.T_ground;
        in.olr = ground.olr;
        in.albedo = ground.albedo;
      }
      const double film_fraction = std::clamp(S / S_design_, 0.02, 1.0);
      const double m_film = cfg_.balloon.film_mass_kg * film_fraction;
      const double inv_heat_capacity = 1.0 / (m_film * cfg_.thermal.c_film);
      const physics::ThermalFluxes q = physics::thermal_fluxes(cfg_.thermal, in);
      dy[kTfilm] = q.net_film() * inv_heat_capacity;
      q_int = q.q_int_conv;
    } else if (diag) {
      sin_el = geo.M.col(2).dot(sun_.sun_ecef(t_unix));
    }
    constexpr double kAdiabatic = (c::kGammaHelium - 1.0) / c::kGammaHelium;
    double dTgas_dt = 0.0;
    if (isothermal) {
      // T_gas = T_air(h): dT/dt = dT_air/dh v_up (centred difference over +-1 m).
      const atmosphere::AirState up1 = atm_.lookup(geo.h + 1.0, lat, lon, t_unix, hint_);
      const atmosphere::AirState dn1 = atm_.lookup(geo.h - 1.0, lat, lon, t_unix, hint_);
      dTgas_dt = 0.5 * (up1.T - dn1.T) * v_enu.z();
      dy[kTgas] = dTgas_dt;
      dy[kTfilm] = dTgas_dt;
    } else {
      dTgas_dt = q_int * inv_gas_heat_capacity + kAdiabatic * (T_gas / air.p) * dpdt;
      dy[kTgas] = dTgas_dt;
    }

    // Venting through the ducts (physics.md §3): constraint m_gas <= p V_d / (R T_gas).
    if (full) {
      const double inv_T_gas = 1.0 / T_gas;
      const double rate = m_gas * (dpdt / air.p - dTgas_dt * inv_T_gas);
      const double m_full = air.p * V_d / (c::kRHelium * T_gas);
      const double vent =
          std::max(0.0, -rate) + std::max(0.0, m_gas - m_full) / cfg_.balloon.vent_relaxation_s;
      dy[kGas] -= vent;
      dy[kVented] = vent;
    }
    // Apex valve (physics.md §6): mdot = C_v A_v sqrt(2 rho_gas dp),
    // dp = g (rho_air - rho_gas) h_bubble.
    if (modes.valve_open && cfg_.valve.area_m2 > 0.0) {
      const double rho_gas = air.p / (c::kRHelium * T_gas);
      const double h_bubble = 1.2407009817988 * cbrtV;  // diameter of the same-volume sphere
      const double dp = std::max(0.0, air.g * (air.rho - rho_gas) * h_bubble);
      const double mdot =
          cfg_.valve.discharge_coefficient * cfg_.valve.area_m2 * std::sqrt(2.0 * rho_gas * dp);
      dy[kGas] -= mdot;
      dy[kValved] = mdot;
    }
    // Ballast rules (physics.md §6): the sink-rate rules' filtered vertical speed.
    if (inv_sink_filter_ > 0.0) dy[kSinkFilter] = (v_enu.z() - y[kSinkFilter]) * inv_sink_filter_;
    if (m_ballast > cfg_.ballast.reserve_kg) {
      for (std::size_t i = 0; i < cfg_.ballast.rules.size(); ++i)
        if (modes.ballast_active[i]) dy[kBallast] -= cfg_.ballast.rules[i].rate_kgps;
    }
  }
  dy.segment<3>(kRx) = v_ecef;
  dy.segment<3>(kVx) = geo.M * a_enu;
  if (diag) {
    diag->lat_deg = geo.lat_deg;
    diag->lon_deg = geo.lon_deg;
    diag->h = geo.h;
    diag->v_enu = v_enu;
    diag->air = air;
    diag->V = V;
    diag->V_free = V_free;
    diag->cd = cd;
    diag->sin_el = sin_el;
    diag->ground_m = ground.ground_m;
  }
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
