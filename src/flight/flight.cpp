// One zero-pressure balloon flight. See include/sabat/flight/flight.hpp and
// docs/physics.md for the model; the structure is:
//   BalloonRhs      the pure right-hand side (state -> derivative, plus the
//                   diagnostics that the trajectory records)
//   Integrator      Dormand-Prince 5(4) with error control, or RK4; a cubic
//                   Hermite dense output between accepted steps
//   FlightRunner    modes (ballast rules, valve, parachute), events located
//                   by root finding on the dense output, recording, summary
#include "sabat/flight/flight.hpp"

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/Geodesic.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "sabat/atmosphere/profile.hpp"
#include "sabat/atmosphere/readers.hpp"
#include "sabat/atmosphere/us76.hpp"
#include "sabat/core/constants.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/physics/drag.hpp"
#include "sabat/physics/geometry.hpp"
#include "sabat/physics/properties.hpp"
#include "sabat/physics/solar.hpp"
#include "sabat/physics/thermal.hpp"

namespace sabat::flight {

namespace c = sabat::constants;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

std::string_view to_string(FlightStatus s) {
  switch (s) {
    case FlightStatus::Landed:
      return "landed";
    case FlightStatus::CutDown:
      return "cut_down";
    case FlightStatus::TimeLimit:
      return "time_limit";
    case FlightStatus::NumericalFailure:
      return "numerical_failure";
    case FlightStatus::InputFailure:
      return "input_failure";
  }
  return "unknown";
}

void Trajectory::reserve(std::size_t n) {
  for (auto* v :
       {&t_s, &lat_deg, &lon_deg, &altitude_m, &v_east_mps, &v_north_mps, &v_up_mps, &gas_mass_kg,
        &gas_temperature_K, &film_temperature_K, &air_temperature_K, &air_pressure_Pa,
        &air_density_kgm3, &volume_m3, &cd, &ballast_kg, &vented_kg, &sun_elevation_deg})
    v->reserve(n);
}

std::unique_ptr<atmosphere::Atmosphere> make_atmosphere(const FlightConfig& config) {
  if (config.atmosphere.model == AtmosphereModel::US76) {
    return std::make_unique<atmosphere::StandardAtmosphere>(config.atmosphere.wind_e_mps,
                                                            config.atmosphere.wind_n_mps);
  }
  const double t = std::isfinite(config.atmosphere.sounding_time_unix)
                       ? config.atmosphere.sounding_time_unix
                       : config.launch.time_unix;
  const atmosphere::Sounding s =
      atmosphere::read_sounding_at(config.atmosphere.sounding_file, t, 12.0 * 3600.0);
  return std::make_unique<atmosphere::SoundingProfile>(s);
}

namespace {

// ---------------------------------------------------------------------------
// State layout.
constexpr int kN = 12;
using State = Eigen::Matrix<double, kN, 1>;
enum : int {
  kRx = 0,       // [m] ECEF position (3)
  kVx = 3,       // [m/s] ECEF velocity over ground (3)
  kGas = 6,      // [kg] helium mass
  kTgas = 7,     // [K]
  kTfilm = 8,    // [K]
  kBallast = 9,  // [kg] ballast on board
  kVented = 10,  // [kg] cumulative gas vented through the ducts
  kValved = 11,  // [kg] cumulative gas released by the valve
};

//! Discrete modes: constant within a step, changed only at events.
struct Modes {
  bool parachute = false;  //!< balloon detached, payload under the parachute
  bool valve_open = false;
  std::array<bool, 16> ballast_active{};  //!< per ballast rule
};

//! What the right-hand side computed besides the derivative (recording).
struct Diagnostics {
  double lat_deg = 0, lon_deg = 0, h = 0;
  Vec3 v_enu = Vec3::Zero();
  atmosphere::AirState air;
  double V = 0, V_free = 0, cd = 0, sin_el = -1;
};

//! Geodetic position and the ENU->ECEF rotation of an ECEF point.
struct Geo {
  double lat_deg, lon_deg, h;
  Mat3 M;  // columns: east, north, up in ECEF
};

class GeoConverter {
 public:
  GeoConverter() : earth_(GeographicLib::Geocentric::WGS84()), m_(9) {}
  Geo operator()(const Vec3& r) const {
    Geo g;
    earth_.Reverse(r.x(), r.y(), r.z(), g.lat_deg, g.lon_deg, g.h, m_);
    if (g.lon_deg <= -180.0) g.lon_deg += 360.0;  // longitudes in (-180, 180]
    // m_ is row-major: v_ecef = M v_enu.
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) g.M(i, j) = m_[static_cast<std::size_t>(3 * i + j)];
    return g;
  }
  Vec3 forward(double lat_deg, double lon_deg, double h, Mat3* M = nullptr) const {
    double x, y, z;
    earth_.Forward(lat_deg, lon_deg, h, x, y, z, m_);
    if (M)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) (*M)(i, j) = m_[static_cast<std::size_t>(3 * i + j)];
    return Vec3(x, y, z);
  }

 private:
  const GeographicLib::Geocentric& earth_;
  mutable std::vector<double> m_;  // pre-sized work array (no allocation per call)
};

// ---------------------------------------------------------------------------
// The right-hand side.
class BalloonRhs {
 public:
  BalloonRhs(const FlightConfig& cfg, const atmosphere::Atmosphere& atm, double t_launch,
             double A_top0, double T_ground, double descent_mass_fixed)
      : cfg_(cfg),
        atm_(atm),
        t_launch_(t_launch),
        A_top0_(A_top0),
        T_ground_(T_ground),
        descent_mass_fixed_(descent_mass_fixed),
        sun_(t_launch - 3600.0, t_launch + cfg.termination.max_flight_time_s + 3600.0,
             cfg.thermal.eccentricity),
        S_design_(cfg.balloon.geometry.c_surface * std::pow(cfg.balloon.volume_m3, 2.0 / 3.0)) {}

  //! dy/dt at flight time t [s since launch].
  State operator()(double t, const State& y, const Modes& modes,
                   Diagnostics* diag = nullptr) const {
    ++evaluations_;
    State dy = State::Zero();
    const Vec3 r = y.segment<3>(kRx);
    const Vec3 v_ecef = y.segment<3>(kVx);
    const Geo geo = geo_(r);
    const double t_unix = t_launch_ + t;
    const double lat = geo.lat_deg * c::kDegToRad, lon = geo.lon_deg * c::kDegToRad;
    const atmosphere::AirState air = atm_.at(geo.h, lat, lon, t_unix);
    const Vec3 v_enu = geo.M.transpose() * v_ecef;
    const Vec3 wind(air.wind_e, air.wind_n, 0.0);
    const Vec3 v_rel = v_enu - wind;
    const Vec3 up(0.0, 0.0, 1.0);
    const physics::TransportProperties air_tp = physics::air_properties(air.T);
    const double mu_air = air_tp.mu;

    Vec3 a_enu = Vec3::Zero();
    double V = 0, V_free = 0, cd = 0, sin_el = -1.0;
    if (modes.parachute) {
      const double m = descent_mass(y);
      const double u = v_rel.norm();
      const Vec3 drag = -0.5 * air.rho * u * cfg_.termination.parachute_cd_area_m2 * v_rel;
      a_enu = -air.g * up + drag / m;
      cd = cfg_.termination.parachute_cd_area_m2;
    } else {
      const double m_gas = std::max(y[kGas], 1e-9);
      const bool isothermal = cfg_.thermal_mode == ThermalMode::Isothermal;
      const double T_gas = isothermal ? air.T : y[kTgas];
      const double T_film = isothermal ? air.T : y[kTfilm];
      const double m_ballast = y[kBallast];
      const double V_d = cfg_.balloon.volume_m3;
      V_free = m_gas * c::kRHelium * T_gas / air.p;
      const bool full = V_free >= V_d;
      V = full ? V_d : V_free;
      const double cbrtV = std::cbrt(V);
      const double V23 = cbrtV * cbrtV;
      const double A_top = cfg_.balloon.geometry.c_top * V23;
      const double d = std::sqrt(4.0 * A_top / c::kPi);
      const double S = cfg_.balloon.geometry.c_surface * V23;
      const double m_gross = cfg_.balloon.film_mass_kg + cfg_.payload_mass_kg + m_ballast;
      const double m_eff = m_gross + m_gas + cfg_.balloon.c_add * air.rho * V;

      const physics::DragResult drag =
          physics::drag_force(cfg_.drag, v_rel, air.rho, mu_air, air.g, A_top, A_top0_, d);
      cd = drag.cd;
      a_enu = (air.g * (air.rho * V - (m_gross + m_gas)) * up + drag.force_enu) / m_eff;

      // Thermal model (docs/physics.md §5).
      const double dpdt = -air.rho * air.g * v_enu.z();
      double q_int = 0.0;
      if (cfg_.thermal_mode == ThermalMode::Farley) {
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
        in.distance_factor = sun_.distance_factor(t_unix);
        in.A_top = A_top;
        in.S = S;
        in.d = d;
        in.T_ground = T_ground_;
        const physics::ThermalFluxes q = physics::thermal_fluxes(cfg_.thermal, in);
        const double film_fraction = std::clamp(S / S_design_, 0.02, 1.0);
        const double m_film = cfg_.balloon.film_mass_kg * film_fraction;
        dy[kTfilm] = q.net_film() / (m_film * cfg_.thermal.c_film);
        q_int = q.q_int_conv;
      } else if (diag) {
        sin_el = geo.M.col(2).dot(sun_.sun_ecef(t_unix));
      }
      constexpr double kAdiabatic = (c::kGammaHelium - 1.0) / c::kGammaHelium;
      double dTgas_dt = 0.0;
      if (isothermal) {
        // T_gas = T_air(h): dT/dt = dT_air/dh v_up (centred difference over +-1 m).
        const atmosphere::AirState up1 = atm_.at(geo.h + 1.0, lat, lon, t_unix);
        const atmosphere::AirState dn1 = atm_.at(geo.h - 1.0, lat, lon, t_unix);
        dTgas_dt = 0.5 * (up1.T - dn1.T) * v_enu.z();
        dy[kTgas] = dTgas_dt;
        dy[kTfilm] = dTgas_dt;
      } else {
        dTgas_dt = q_int / (m_gas * c::kCpHelium) + kAdiabatic * (T_gas / air.p) * dpdt;
        dy[kTgas] = dTgas_dt;
      }

      // Venting through the ducts: constraint m_gas <= p V_d / (R T_gas).
      if (full) {
        const double rate = m_gas * (dpdt / air.p - dTgas_dt / T_gas);
        const double m_full = air.p * V_d / (c::kRHelium * T_gas);
        const double vent =
            std::max(0.0, -rate) + std::max(0.0, m_gas - m_full) / cfg_.balloon.vent_relaxation_s;
        dy[kGas] -= vent;
        dy[kVented] = vent;
      }
      // Apex valve: mdot = C_v A_v sqrt(2 rho_gas dp), dp = g (rho_air - rho_gas) h_bubble.
      if (modes.valve_open && cfg_.valve.area_m2 > 0.0) {
        const double rho_gas = air.p / (c::kRHelium * T_gas);
        const double h_bubble = 1.2407009817988 * cbrtV;  // diameter of the same-volume sphere
        const double dp = std::max(0.0, air.g * (air.rho - rho_gas) * h_bubble);
        const double mdot =
            cfg_.valve.discharge_coefficient * cfg_.valve.area_m2 * std::sqrt(2.0 * rho_gas * dp);
        dy[kGas] -= mdot;
        dy[kValved] = mdot;
      }
      // Ballast rules.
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
    }
    return dy;
  }

  double descent_mass(const State& y) const {
    return std::isfinite(descent_mass_fixed_) ? descent_mass_fixed_
                                              : cfg_.payload_mass_kg + y[kBallast];
  }
  const GeoConverter& geo() const { return geo_; }
  long evaluations() const { return evaluations_; }
  const atmosphere::Atmosphere& atm() const { return atm_; }
  double t_launch() const { return t_launch_; }

 private:
  const FlightConfig& cfg_;
  const atmosphere::Atmosphere& atm_;
  double t_launch_;
  double A_top0_;
  double T_ground_;
  double descent_mass_fixed_;
  physics::SunEphemeris sun_;
  double S_design_;
  GeoConverter geo_;
  mutable long evaluations_ = 0;
};

// ---------------------------------------------------------------------------
// Integrator: one step of DP5(4) or RK4, with cubic Hermite dense output.

struct StepResult {
  State y1;
  State f1;    // derivative at the end (FSAL)
  double err;  // scaled error norm (DP5), 0 for RK4
};

class Stepper {
 public:
  Stepper(const BalloonRhs& rhs, const IntegratorConfig& ic) : rhs_(rhs), ic_(ic) {
    // Absolute tolerance scales per component (see docs/flight-file.md).
    scale_ << 1e4, 1e4, 1e4, 10, 10, 10, 100, 100, 100, 100, 100, 100;
    atol_ = scale_ * ic.atol_scale;
    rtol_.setConstant(ic.rtol);
    rtol_.segment<3>(kRx).setZero();  // ECEF position: absolute error only (|r| ~ 6.4e6 m)
  }

  StepResult dp5(double t, const State& y, const State& k1, double h, const Modes& m,
                 Diagnostics* d_end) const {
    static constexpr double a21 = 1.0 / 5.0;
    static constexpr double a31 = 3.0 / 40.0, a32 = 9.0 / 40.0;
    static constexpr double a41 = 44.0 / 45.0, a42 = -56.0 / 15.0, a43 = 32.0 / 9.0;
    static constexpr double a51 = 19372.0 / 6561.0, a52 = -25360.0 / 2187.0, a53 = 64448.0 / 6561.0,
                            a54 = -212.0 / 729.0;
    static constexpr double a61 = 9017.0 / 3168.0, a62 = -355.0 / 33.0, a63 = 46732.0 / 5247.0,
                            a64 = 49.0 / 176.0, a65 = -5103.0 / 18656.0;
    static constexpr double b1 = 35.0 / 384.0, b3 = 500.0 / 1113.0, b4 = 125.0 / 192.0,
                            b5 = -2187.0 / 6784.0, b6 = 11.0 / 84.0;
    static constexpr double e1 = 71.0 / 57600.0, e3 = -71.0 / 16695.0, e4 = 71.0 / 1920.0,
                            e5 = -17253.0 / 339200.0, e6 = 22.0 / 525.0, e7 = -1.0 / 40.0;
    const State k2 = rhs_(t + h / 5.0, y + h * a21 * k1, m);
    const State k3 = rhs_(t + 0.3 * h, y + h * (a31 * k1 + a32 * k2), m);
    const State k4 = rhs_(t + 0.8 * h, y + h * (a41 * k1 + a42 * k2 + a43 * k3), m);
    const State k5 =
        rhs_(t + 8.0 / 9.0 * h, y + h * (a51 * k1 + a52 * k2 + a53 * k3 + a54 * k4), m);
    const State k6 = rhs_(t + h, y + h * (a61 * k1 + a62 * k2 + a63 * k3 + a64 * k4 + a65 * k5), m);
    StepResult r;
    r.y1 = y + h * (b1 * k1 + b3 * k3 + b4 * k4 + b5 * k5 + b6 * k6);
    r.f1 = rhs_(t + h, r.y1, m, d_end);
    const State e = h * (e1 * k1 + e3 * k3 + e4 * k4 + e5 * k5 + e6 * k6 + e7 * r.f1);
    double sum = 0.0;
    for (int i = 0; i < kN; ++i) {
      const double sc = atol_[i] + rtol_[i] * std::max(std::fabs(y[i]), std::fabs(r.y1[i]));
      const double q = e[i] / sc;
      sum += q * q;
    }
    r.err = std::sqrt(sum / kN);
    if (!std::isfinite(r.err)) r.err = 1e10;
    return r;
  }

  StepResult rk4(double t, const State& y, const State& k1, double h, const Modes& m,
                 Diagnostics* d_end) const {
    const State k2 = rhs_(t + 0.5 * h, y + 0.5 * h * k1, m);
    const State k3 = rhs_(t + 0.5 * h, y + 0.5 * h * k2, m);
    const State k4 = rhs_(t + h, y + h * k3, m);
    StepResult r;
    r.y1 = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    r.f1 = rhs_(t + h, r.y1, m, d_end);
    r.err = 0.0;
    return r;
  }

 private:
  const BalloonRhs& rhs_;
  const IntegratorConfig& ic_;
  State scale_, atol_, rtol_;
};

//! Cubic Hermite interpolation on [t0, t0+h] from values and derivatives.
State hermite(const State& y0, const State& f0, const State& y1, const State& f1, double h,
              double theta) {
  const double t2 = theta * theta, t3 = t2 * theta;
  const double h10 = t3 - 2 * t2 + theta, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
  // y0 + h01 (y1 - y0) + ...: exact for components that do not change (h00 = 1 - h01).
  return y0 + h01 * (y1 - y0) + (h10 * h) * f0 + (h11 * h) * f1;
}

// ---------------------------------------------------------------------------
// The flight.

class FlightRunner {
 public:
  FlightRunner(const FlightConfig& cfg, const atmosphere::Atmosphere& atm,
               const SimulationOptions& opt)
      : cfg_(cfg), atm_(atm), opt_(opt) {}

  FlightResult run();

 private:
  // Event functions (sign change locates the event). Evaluated on a state at flight time t.
  enum class Ev {
    FullInflation,
    Ceiling,
    FloatEnd,
    BallastStart,
    BallastStop,
    BallastExhausted,
    CutdownAltitude,
    CutdownDistance,
    Landing
  };
  struct EventFn {
    Ev kind = Ev::Landing;
    int rule = -1;
    bool action = false;  // truncates the step and changes modes/state
  };

  //! The armed event functions: a fixed-capacity list (no allocation per step).
  struct EventList {
    std::array<EventFn, 48> items;
    std::size_t n = 0;
    void push_back(const EventFn& e) {
      if (n < items.size()) items[n++] = e;
    }
    std::size_t size() const { return n; }
    const EventFn& operator[](std::size_t i) const { return items[i]; }
  };
  double g_value(const EventFn& e, const State& y, const Diagnostics& d) const;
  EventList armed_events() const;
  void record(double t, const State& y);
  void add_event(const std::string& kind, double t, const State& y, double value = 0.0);
  double distance_km(const Diagnostics& d) const;
  Diagnostics diagnose(double t, const State& y) const {
    Diagnostics d;
    (void)(*rhs_)(t, y, modes_, &d);
    return d;
  }

  const FlightConfig& cfg_;
  const atmosphere::Atmosphere& atm_;
  const SimulationOptions& opt_;
  std::unique_ptr<BalloonRhs> rhs_;
  Modes modes_;
  FlightResult res_;
  double ground_m_ = 0.0;
  double lat0_ = 0.0, lon0_ = 0.0;
  bool full_reached_ = false;
  bool float_ended_ = false;
  double h_full_ = 0.0;
  double float_integral_ = 0.0;  // int h dt over the float phase
  double float_time_ = 0.0;
  bool airborne_ = false;  // rose above the ground once
  double next_output_ = 0.0;
  long output_index_ = 0;
};

double FlightRunner::distance_km(const Diagnostics& d) const {
  double s12 = 0.0;
  GeographicLib::Geodesic::WGS84().Inverse(lat0_, lon0_, d.lat_deg, d.lon_deg, s12);
  return s12 / 1000.0;
}

double FlightRunner::g_value(const EventFn& e, const State& y, const Diagnostics& d) const {
  switch (e.kind) {
    case Ev::FullInflation:
      return 1.0 - d.V_free / cfg_.balloon.volume_m3;
    case Ev::Ceiling:
      return d.v_enu.z();
    case Ev::FloatEnd:
      return d.h - (h_full_ - 1000.0);
    case Ev::BallastStart: {
      const BallastRule& r = cfg_.ballast.rules[static_cast<std::size_t>(e.rule)];
      if (r.kind == BallastRuleKind::SinkRate) return d.v_enu.z() + r.sink_mps;  // + -> - starts
      return d.h - r.altitude_m;
    }
    case Ev::BallastStop: {
      const BallastRule& r = cfg_.ballast.rules[static_cast<std::size_t>(e.rule)];
      if (r.kind == BallastRuleKind::SinkRate) return -(d.v_enu.z() + r.stop_sink_mps);
      return -(d.h - (r.altitude_m + r.hysteresis_m));
    }
    case Ev::BallastExhausted:
      return y[kBallast] - cfg_.ballast.reserve_kg;
    case Ev::CutdownAltitude:
      return d.h - cfg_.termination.cutdown_below_m;
    case Ev::CutdownDistance:
      return cfg_.termination.cutdown_distance_km - distance_km(d);
    case Ev::Landing:
      return d.h - ground_m_;
  }
  return 1.0;
}

// Every armed event fires when its function crosses from > 0 to <= 0.
FlightRunner::EventList FlightRunner::armed_events() const {
  EventList ev;
  if (!modes_.parachute) {
    if (!full_reached_) ev.push_back({Ev::FullInflation, -1, true});
    ev.push_back({Ev::Ceiling, -1, false});
    if (full_reached_ && !float_ended_) ev.push_back({Ev::FloatEnd, -1, false});
    bool any_active = false;
    for (std::size_t i = 0; i < cfg_.ballast.rules.size() && i < modes_.ballast_active.size();
         ++i) {
      const BallastRule& r = cfg_.ballast.rules[i];
      if (r.after_float_only && !full_reached_) continue;
      if (modes_.ballast_active[i]) {
        any_active = true;
        ev.push_back({Ev::BallastStop, static_cast<int>(i), true});
      } else {
        ev.push_back({Ev::BallastStart, static_cast<int>(i), true});
      }
    }
    if (any_active) ev.push_back({Ev::BallastExhausted, -1, true});
    if (full_reached_ && std::isfinite(cfg_.termination.cutdown_below_m))
      ev.push_back({Ev::CutdownAltitude, -1, true});
    if (std::isfinite(cfg_.termination.cutdown_distance_km))
      ev.push_back({Ev::CutdownDistance, -1, true});
  }
  if (airborne_) ev.push_back({Ev::Landing, -1, true});
  return ev;
}

void FlightRunner::add_event(const std::string& kind, double t, const State& y, double value) {
  const Diagnostics d = diagnose(t, y);
  FlightEvent e;
  e.kind = kind;
  e.t_s = t;
  e.lat_deg = d.lat_deg;
  e.lon_deg = d.lon_deg;
  e.altitude_m = d.h;
  e.value = value;
  res_.events.push_back(e);
}

void FlightRunner::record(double t, const State& y) {
  if (!opt_.record_trajectory) return;
  const Diagnostics d = diagnose(t, y);
  Trajectory& tr = res_.trajectory;
  tr.t_s.push_back(t);
  tr.lat_deg.push_back(d.lat_deg);
  tr.lon_deg.push_back(d.lon_deg);
  tr.altitude_m.push_back(d.h);
  tr.v_east_mps.push_back(d.v_enu.x());
  tr.v_north_mps.push_back(d.v_enu.y());
  tr.v_up_mps.push_back(d.v_enu.z());
  tr.gas_mass_kg.push_back(modes_.parachute ? 0.0 : y[kGas]);
  tr.gas_temperature_K.push_back(cfg_.thermal_mode == ThermalMode::Isothermal ? d.air.T : y[kTgas]);
  tr.film_temperature_K.push_back(y[kTfilm]);
  tr.air_temperature_K.push_back(d.air.T);
  tr.air_pressure_Pa.push_back(d.air.p);
  tr.air_density_kgm3.push_back(d.air.rho);
  tr.volume_m3.push_back(d.V);
  tr.cd.push_back(d.cd);
  tr.ballast_kg.push_back(y[kBallast]);
  tr.vented_kg.push_back(y[kVented]);
  tr.sun_elevation_deg.push_back(std::asin(std::clamp(d.sin_el, -1.0, 1.0)) * c::kRadToDeg);
}

FlightResult FlightRunner::run() {
  cfg_.validate();
  FlightSummary& sum = res_.summary;
  const double t_launch = cfg_.launch.time_unix;
  lat0_ = cfg_.launch.latitude_deg;
  lon0_ = cfg_.launch.longitude_deg;
  ground_m_ = std::isfinite(cfg_.launch.ground_elevation_m) ? cfg_.launch.ground_elevation_m
                                                            : cfg_.launch.elevation_m;
  const double h0 = cfg_.launch.elevation_m;
  const atmosphere::AirState air0 =
      atm_.at(h0, lat0_ * c::kDegToRad, lon0_ * c::kDegToRad, t_launch);
  const double m_gas0 = cfg_.launch_gas_mass_kg(air0.T, air0.p);
  const double T_gas0 = air0.T + cfg_.gas.temperature_offset_K;
  const double V0 = m_gas0 * c::kRHelium * T_gas0 / air0.p;
  const std::string src = cfg_.source.empty() ? std::string("flight") : cfg_.source.string();
  if (V0 >= cfg_.balloon.volume_m3) {
    throw InputError(fmt::format(
        "{}: the launch gas ({:.1f} kg, {:.0f} m^3 at the ground) overfills balloon.volume_m3 = {}",
        src, m_gas0, V0, cfg_.balloon.volume_m3));
  }
  const double m_gross0 = cfg_.gross_mass_kg();
  const double free_lift_kg = air0.rho * V0 - m_gas0 - m_gross0;
  if (!(free_lift_kg > 0.0)) {
    throw InputError(fmt::format(
        "{}: free lift at launch is {:.1f} kg (gas {:.1f} kg, gross {:.1f} kg): must be > 0", src,
        free_lift_kg, m_gas0, m_gross0));
  }
  sum.launch_gas_mass_kg = m_gas0;
  sum.free_lift = free_lift_kg / m_gross0;
  const physics::Geometry geo0 = physics::balloon_geometry(V0, cfg_.balloon.geometry);
  const double T_ground = std::isfinite(cfg_.thermal.ground_temperature)
                              ? cfg_.thermal.ground_temperature
                              : atm_.surface_temperature();
  rhs_ = std::make_unique<BalloonRhs>(cfg_, atm_, t_launch, geo0.A_top, T_ground,
                                      cfg_.termination.descent_mass_kg);

  // Initial state: at the launch site, moving with the surface wind.
  Mat3 M0;
  State y = State::Zero();
  y.segment<3>(kRx) = rhs_->geo().forward(lat0_, lon0_, h0, &M0);
  y.segment<3>(kVx) = M0 * Vec3(air0.wind_e, air0.wind_n, 0.0);
  y[kGas] = m_gas0;
  y[kTgas] = T_gas0;
  y[kTfilm] = air0.T + cfg_.gas.film_temperature_offset_K;
  y[kBallast] = cfg_.ballast.mass_kg;
  if (cfg_.ballast.rules.size() > modes_.ballast_active.size())
    throw InputError(
        fmt::format("{}: at most {} ballast rules", src, modes_.ballast_active.size()));

  // Scheduled times: ballast drops, valve openings/closings, cut-down, the end.
  struct Timed {
    double t;
    int kind;
    std::size_t index;
  };  // kind 0 drop, 1 valve open, 2 valve close, 3 cutdown
  std::vector<Timed> timed;
  for (std::size_t i = 0; i < cfg_.ballast.drops.size(); ++i)
    timed.push_back({cfg_.ballast.drops[i].time_s, 0, i});
  for (std::size_t i = 0; i < cfg_.valve.openings.size(); ++i) {
    timed.push_back({cfg_.valve.openings[i].time_s, 1, i});
    timed.push_back({cfg_.valve.openings[i].time_s + cfg_.valve.openings[i].duration_s, 2, i});
  }
  if (std::isfinite(cfg_.termination.cutdown_time_s))
    timed.push_back({cfg_.termination.cutdown_time_s, 3, 0});
  std::stable_sort(timed.begin(), timed.end(),
                   [](const Timed& a, const Timed& b) { return a.t < b.t; });
  std::size_t next_timed = 0;
  int valve_depth = 0;

  const IntegratorConfig& ic = cfg_.integrator;
  const double t_end = cfg_.termination.max_flight_time_s;
  const Stepper stepper(*rhs_, ic);
  const bool adaptive = ic.method == IntegratorMethod::DormandPrince54;
  if (opt_.record_trajectory)
    res_.trajectory.reserve(static_cast<std::size_t>(t_end / ic.output_interval_s) + 8);

  add_event("launch", 0.0, y);
  double t = 0.0;
  State f = (*rhs_)(t, y, modes_);
  double h = adaptive ? ic.initial_step_s : ic.fixed_step_s;
  double grid_t0 = 0.0;  // RK4: t = grid_t0 + n * dt
  long grid_n = 0;
  bool cut = false, ended = false;
  double max_ascent = -std::numeric_limits<double>::infinity();
  double ceiling = -std::numeric_limits<double>::infinity(), ceiling_t = 0.0;
  State ceiling_state = y;  // state at the highest point (the "ceiling" event)
  next_output_ = 0.0;
  output_index_ = 0;
  Diagnostics d0 = diagnose(t, y);

  auto fail = [&](const std::string& why) {
    sum.status = FlightStatus::NumericalFailure;
    sum.message = fmt::format("at t = {:.1f} s: {}", t, why);
    ended = true;
  };

  while (!ended) {
    if (sum.steps >= ic.max_steps) {
      fail(fmt::format("more than integrator.max_steps = {} steps", ic.max_steps));
      break;
    }
    // Next hard stop: a scheduled time or the end.
    double t_stop = t_end;
    if (next_timed < timed.size()) t_stop = std::min(t_stop, timed[next_timed].t);
    double h_try;
    if (adaptive) {
      h_try = std::min({h, ic.max_step_s, t_stop - t});
    } else {
      const double t_grid_next = grid_t0 + static_cast<double>(grid_n + 1) * ic.fixed_step_s;
      h_try = std::min(t_grid_next, t_stop) - t;
    }
    if (h_try <= 1e-9) h_try = std::max(t_stop - t, 0.0);
    StepResult sr;
    Diagnostics d_end;
    if (h_try > 0.0) {
      if (adaptive) {
        for (;;) {
          sr = stepper.dp5(t, y, f, h_try, modes_, &d_end);
          if (sr.err <= 1.0) break;
          const double fac = std::max(0.2, 0.9 * std::pow(sr.err, -0.2));
          h_try *= fac;
          if (h_try < 1e-6) break;
        }
        if (h_try < 1e-6) {
          fail("step size underflow");
          break;
        }
      } else {
        sr = stepper.rk4(t, y, f, h_try, modes_, &d_end);
      }
      if (!sr.y1.allFinite()) {
        fail("non-finite state");
        break;
      }
    } else {
      sr.y1 = y;
      sr.f1 = f;
      sr.err = 0.0;
      d_end = d0;
    }
    double t1 = t + h_try;
    State y1 = sr.y1, f1 = sr.f1;
    Diagnostics d1 = d_end;

    // Events: earliest crossing among the armed functions.
    const EventList evs = armed_events();
    double t_ev = std::numeric_limits<double>::infinity();
    int i_ev = -1;
    std::array<std::pair<double, int>, 4> markers{};
    std::size_t n_markers = 0;
    for (std::size_t k = 0; k < evs.size(); ++k) {
      const double g0 = g_value(evs[k], y, d0);
      const double g1 = g_value(evs[k], y1, d1);
      if (!(g0 > 0.0 && g1 <= 0.0)) continue;
      // Locate on the Hermite interpolant (Illinois false position, then bisection safeguard).
      double a = 0.0, b = 1.0, ga = g0, gb = g1;
      int side = 0;
      for (int it = 0; it < 60 && (b - a) * h_try > 1e-3; ++it) {
        double m = (a * gb - b * ga) / (gb - ga);
        if (!(m > a && m < b)) m = 0.5 * (a + b);
        const State ym = hermite(y, f, y1, f1, h_try, m);
        const double gm = g_value(evs[k], ym, diagnose(t + m * h_try, ym));
        if (gm > 0.0) {
          a = m;
          ga = gm;
          if (side == -1) gb *= 0.5;
          side = -1;
        } else {
          b = m;
          gb = gm;
          if (side == 1) ga *= 0.5;
          side = 1;
        }
      }
      const double te = t + b * h_try;
      if (evs[k].action) {
        if (te < t_ev) {
          t_ev = te;
          i_ev = static_cast<int>(k);
        }
      } else {
        if (n_markers < markers.size()) markers[n_markers++] = {te, static_cast<int>(k)};
      }
    }
    // Truncate the step at the earliest action event.
    if (i_ev >= 0 && t_ev < t1) {
      const double theta = (t_ev - t) / h_try;
      y1 = hermite(y, f, y1, f1, h_try, theta);
      t1 = t_ev;
      f1 = (*rhs_)(t1, y1, modes_, &d1);
    }
    // Recording and running statistics over [t, t1].
    const double hs = t1 - t;
    while (opt_.record_trajectory && next_output_ <= t1 + 1e-9) {
      const double theta = hs > 0 ? std::clamp((next_output_ - t) / hs, 0.0, 1.0) : 1.0;
      record(next_output_, hermite(y, f, y1, f1, hs, theta));
      ++output_index_;
      next_output_ = static_cast<double>(output_index_) * ic.output_interval_s;
    }
    {
      // Midpoint: position and velocity only (no atmosphere, no thermal model).
      const State ym = hermite(y, f, y1, f1, hs, 0.5);
      Diagnostics dm = d1;
      if (hs > 0) {
        const Geo gm = rhs_->geo()(ym.segment<3>(kRx));
        dm.h = gm.h;
        dm.v_enu = gm.M.transpose() * ym.segment<3>(kVx);
      }
      if (!modes_.parachute && !full_reached_)
        max_ascent = std::max({max_ascent, dm.v_enu.z(), d1.v_enu.z()});
      for (const Diagnostics* dd : std::array<const Diagnostics*, 2>{&dm, &d1}) {
        if (dd->h > ceiling) {
          ceiling = dd->h;
          ceiling_t = (dd == &dm) ? t + 0.5 * hs : t1;
          ceiling_state = (dd == &dm) ? ym : y1;
        }
        sum.max_above_data_top_m = std::max(sum.max_above_data_top_m, dd->h - atm_.top_m());
      }
      if (full_reached_ && !float_ended_) {
        // Simpson's rule on the float altitude.
        float_integral_ += hs / 6.0 * (d0.h + 4.0 * dm.h + d1.h);
        float_time_ += hs;
      }
    }
    for (std::size_t im = 0; im < n_markers; ++im) {
      const auto& [te, k] = markers[im];
      if (te > t1) continue;
      const EventFn& e = evs[static_cast<std::size_t>(k)];
      const State ye = hermite(y, f, sr.y1, sr.f1, h_try, std::clamp((te - t) / h_try, 0.0, 1.0));
      if (e.kind == Ev::Ceiling) {
        const Diagnostics de = diagnose(te, ye);
        if (de.h > ceiling) {
          ceiling = de.h;
          ceiling_t = te;
          ceiling_state = ye;
        }
      } else if (e.kind == Ev::FloatEnd) {
        float_ended_ = true;
        sum.float_duration_s = te - sum.float_reached_s;
        add_event("float_end", te, ye);
      }
    }
    ++sum.steps;
    t = t1;
    y = y1;
    f = f1;
    d0 = d1;
    if (!adaptive) {
      const double t_grid_next = grid_t0 + static_cast<double>(grid_n + 1) * ic.fixed_step_s;
      if (std::fabs(t - t_grid_next) < 1e-9) ++grid_n;
    }
    if (!airborne_ && d1.h > ground_m_ + 1.0) airborne_ = true;

    // Apply the action event.
    bool restart = false;
    if (i_ev >= 0 && std::fabs(t - t_ev) < 1e-12) {
      const EventFn& e = evs[static_cast<std::size_t>(i_ev)];
      restart = true;
      switch (e.kind) {
        case Ev::FullInflation:
          full_reached_ = true;
          sum.float_reached_s = t;
          h_full_ = d1.h;
          add_event("full_inflation", t, y);
          break;
        case Ev::BallastStart:
          modes_.ballast_active[static_cast<std::size_t>(e.rule)] = true;
          add_event("ballast_start", t, y, static_cast<double>(e.rule));
          break;
        case Ev::BallastStop:
          modes_.ballast_active[static_cast<std::size_t>(e.rule)] = false;
          add_event("ballast_stop", t, y, static_cast<double>(e.rule));
          break;
        case Ev::BallastExhausted:
          y[kBallast] = cfg_.ballast.reserve_kg;
          modes_.ballast_active.fill(false);
          add_event("ballast_exhausted", t, y);
          break;
        case Ev::CutdownAltitude:
        case Ev::CutdownDistance:
          cut = true;
          break;
        case Ev::Landing:
          ended = true;
          add_event("landing", t, y);
          sum.status = modes_.parachute ? FlightStatus::CutDown : FlightStatus::Landed;
          sum.landing_lat_deg = d1.lat_deg;
          sum.landing_lon_deg = d1.lon_deg;
          break;
        default:
          break;
      }
    }
    // Scheduled actions at t.
    while (!ended && next_timed < timed.size() && timed[next_timed].t <= t + 1e-9) {
      const Timed& tm = timed[next_timed++];
      restart = true;
      if (tm.kind == 0) {
        const double avail = std::max(0.0, y[kBallast] - cfg_.ballast.reserve_kg);
        const double dm = std::min(avail, cfg_.ballast.drops[tm.index].mass_kg);
        y[kBallast] -= dm;
        add_event("ballast_drop", t, y, dm);
      } else if (tm.kind == 1) {
        ++valve_depth;
        modes_.valve_open = true;
        add_event("valve_open", t, y);
      } else if (tm.kind == 2) {
        valve_depth = std::max(0, valve_depth - 1);
        modes_.valve_open = valve_depth > 0;
        add_event("valve_close", t, y);
      } else if (tm.kind == 3) {
        cut = true;
      }
    }
    if (cut && !modes_.parachute) {
      if (full_reached_ && !float_ended_) {  // the float phase ends with the balloon
        float_ended_ = true;
        sum.float_duration_s = t - sum.float_reached_s;
      }
      modes_.parachute = true;
      modes_.ballast_active.fill(false);
      modes_.valve_open = false;
      add_event("cut_down", t, y);
      restart = true;
    }
    cut = false;
    if (!ended && t >= t_end - 1e-9) {
      ended = true;
      sum.status = FlightStatus::TimeLimit;
      add_event("time_limit", t, y);
    }
    if (restart && !ended) {
      f = (*rhs_)(t, y, modes_, &d0);
      grid_t0 = t;
      grid_n = 0;
      h = adaptive ? std::max(h, ic.initial_step_s) : ic.fixed_step_s;
    }
    if (adaptive && sr.err >= 0.0 && h_try > 0.0 && !restart) {
      const double fac =
          sr.err > 0 ? std::min(5.0, std::max(0.2, 0.9 * std::pow(sr.err, -0.2))) : 5.0;
      h = h_try * fac;
    }
  }

  // The final point is always recorded.
  if (opt_.record_trajectory &&
      (res_.trajectory.t_s.empty() || res_.trajectory.t_s.back() < t - 1e-9))
    record(t, y);
  const Diagnostics df = diagnose(t, y);
  sum.flight_time_s = t;
  sum.final_altitude_m = df.h;
  sum.final_lat_deg = df.lat_deg;
  sum.final_lon_deg = df.lon_deg;
  if (std::isfinite(ceiling)) {
    sum.ceiling_m = ceiling;
    sum.ceiling_s = ceiling_t;
    // One "ceiling" event: the highest point of the flight, located by the
    // vertical-speed root when it is a turning point.
    const bool was_parachute = modes_.parachute;
    add_event("ceiling", ceiling_t, ceiling_state);
    modes_.parachute = was_parachute;
    std::stable_sort(res_.events.begin(), res_.events.end(),
                     [](const FlightEvent& a, const FlightEvent& b) { return a.t_s < b.t_s; });
  }
  if (std::isfinite(max_ascent)) sum.max_ascent_speed_mps = max_ascent;
  if (full_reached_) {
    if (!float_ended_) sum.float_duration_s = t - sum.float_reached_s;
    if (float_time_ > 0.0)
      sum.float_altitude_m = float_integral_ / float_time_;
    else
      sum.float_altitude_m = h_full_;
  }
  sum.vented_gas_kg = y[kVented];
  sum.valved_gas_kg = y[kValved];
  sum.ballast_dropped_kg = cfg_.ballast.mass_kg - y[kBallast];
  sum.rhs_evaluations = rhs_->evaluations();
  if (sum.message.empty()) sum.message = std::string(to_string(sum.status));
  return std::move(res_);
}

}  // namespace

FlightResult simulate_flight(const FlightConfig& config, const atmosphere::Atmosphere& atmosphere,
                             const SimulationOptions& options) {
  FlightRunner runner(config, atmosphere, options);
  return runner.run();
}

}  // namespace sabat::flight
