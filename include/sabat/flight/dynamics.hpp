#pragma once
// Equations of motion of a zero-pressure balloon: the right-hand side
// dy/dt = f(t, y; modes) that the flight integrates.
//
// State (FlightVector, 12 components; physics.md §1):
//   r       [m]   ECEF position (3)                dr/dt = v
//   v       [m/s] ECEF velocity over ground (3)    dv/dt = M a_enu (M: ENU -> ECEF)
//   m_gas   [kg]  helium on board
//   T_gas   [K]   helium temperature
//   T_film  [K]   film temperature
//   m_ball  [kg]  ballast on board
//   vented  [kg]  gas vented through the ducts (cumulative)
//   valved  [kg]  gas released by the valve (cumulative)
//
// Equations, with their physics.md sections:
//   Buoyancy and added mass (§2, SABAT Eq. 1):
//     (m_gross + m_gas + C_add rho_air V) dv/dt = g [rho_air V - (m_gross + m_gas)] z + D
//     m_gross = film + payload + ballast; C_add rho_air V the added mass of the displaced air.
//   Fluid acceleration (§2): + (1 + C_add) rho_air V Du/Dt on the right, Du/Dt the
//     ECEF acceleration of the air at the balloon (pressure gradient plus added mass,
//     Auton, Hunt & Prud'homme 1988), in ENU with w_air = 0:
//       a_e = du/dt + u du/dx + v du/dy - u v tan(phi) / (N + h)
//       a_n = dv/dt + u dv/dx + v dv/dy + u^2 tan(phi) / (N + h)
//       a_u = -(u^2 / (N + h) + v^2 / (M + h)),
//     dx = (N + h) cos(phi) dlambda, dy = (M + h) dphi; the gradients from the
//     atmosphere (AirState). balloon.fluid_acceleration = false leaves it out.
//   Volume and venting constraint (§3):
//     V_free = m_gas R_He T_gas / p_air,  V = min(V_free, V_design).
//     Full balloon: m_gas <= p V_design / (R_He T_gas) as a rate constraint,
//       vent = max(0, -m_gas (dp/dt / p - dT_gas/dt / T_gas))
//              + max(0, m_gas - m_full) / vent_relaxation_s,
//     the relaxation term pulling numerical drift back to the constraint
//     (never a post-step clamp, which would break the error control).
//   Geometry (§3): A_top = c_top V^(2/3), d = sqrt(4 A_top / pi), S = c_surface V^(2/3).
//   Drag (§4): physics::drag_force (SABAT Eqs. 2-3, per-axis by default).
//   Thermal (§5, Farley 2005): physics::thermal_fluxes;
//     m_film c_film dT_film/dt = net film flux, m_film = film mass x clamp(S / S_design, 0.02, 1);
//     m_gas c_p dT_gas/dt = q_int_conv + m_gas c_p ((gamma-1)/gamma) (T_gas / p) dp/dt,
//     dp/dt = Dp/Dt along the balloon's path: dp/dt|_local + v_e dp/dx + v_n dp/dy
//     - rho_air g v_up (gridded or blended air change in time and space; the
//     vertical part hydrostatic). Adiabatic mode: no heat exchange.
//     Isothermal mode: T_gas = T_film = T_air(h), dT/dt = dT_air/dh v_up.
//   Valve (§6): mdot = C_v A_v sqrt(2 rho_gas dp), dp = g (rho_air - rho_gas) h_bubble,
//     h_bubble the diameter of the sphere of volume V, while the valve is open.
//   Ballast rules (§6): each active rule drops rate_kgps while ballast > reserve;
//     sink-rate rules read v_f, dv_f/dt = (v_up - v_f) / tau (tau = ballast.sink_filter_s).
//   Parachute (§6): after cut-down the payload (descent_mass_kg, or payload +
//     ballast left) falls under C_d A: m dv/dt = -m g z - 1/2 rho |v_rel| C_d A v_rel;
//     the gas and temperatures are frozen.
//
// Assumptions and limitations (SABAT): point mass, 3 degrees of freedom; no
// Earth rotation (Coriolis, centrifugal); no vertical air motion; g(h) from
// the atmosphere.
//
// The right-hand side is pure apart from an evaluation counter and never
// allocates: Eigen fixed-size types, a pre-sized GeographicLib work array.
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "sabat/atmosphere/atmosphere.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/physics/solar.hpp"

namespace GeographicLib {
class Geocentric;
}

namespace sabat::physics {
struct TransportProperties;
struct ThermalInputs;
}  // namespace sabat::physics

namespace sabat::flight {

// ---------------------------------------------------------------------------
// State layout.
inline constexpr int kStateSize = 13;
using FlightVector = Eigen::Matrix<double, kStateSize, 1>;
enum StateIndex : int {
  kRx = 0,       //!< [m] ECEF position (3)
  kVx = 3,       //!< [m/s] ECEF velocity over ground (3)
  kGas = 6,      //!< [kg] helium mass
  kTgas = 7,     //!< [K] helium temperature
  kTfilm = 8,    //!< [K] film temperature
  kBallast = 9,  //!< [kg] ballast on board
  kVented = 10,  //!< [kg] cumulative gas vented through the ducts
  kValved = 11,  //!< [kg] cumulative gas released by the valve
  //! [m/s] the vertical speed through the sink-rate rules' first-order
  //! filter, dv_f/dt = (v_up - v_f) / ballast.sink_filter_s (0 without
  //! sink-rate rules or filter; not in the error norm)
  kSinkFilter = 12,
};

//! Scale of each component for the absolute tolerance (atol_i = scale_i
//! atol_scale, docs/flight-file.md): 10 km, 10 m/s, 100 kg or K; infinite
//! for the sink filter, which the error norm leaves out (a linear lag of
//! the vertical speed, whose own error is controlled).
FlightVector state_scale();

//! Discrete modes: constant within a step, changed only at events.
struct Modes {
  bool parachute = false;  //!< balloon detached, payload under the parachute
  bool valve_open = false;
  std::array<bool, 16> ballast_active{};  //!< per ballast rule
};

//! What the right-hand side computed besides the derivative (recording,
//! event functions).
struct Diagnostics {
  double lat_deg = 0, lon_deg = 0;                  //!< [deg] WGS84 geodetic
  double h = 0;                                     //!< [m] altitude above the ellipsoid
  Eigen::Vector3d v_enu = Eigen::Vector3d::Zero();  //!< [m/s] velocity over ground, ENU
  atmosphere::AirState air;
  double V = 0;        //!< [m^3] gas volume (0 under the parachute)
  double V_free = 0;   //!< [m^3] volume the gas would take unconstrained
  double cd = 0;       //!< [-] drag coefficient (parachute: C_d A [m^2])
  double sin_el = -1;  //!< [-] sine of the Sun's elevation (-1 when not computed)
  //! [m] terrain height under the balloon from the atmosphere (NaN: not known;
  //! the flight's configured ground elevation applies).
  double ground_m = std::numeric_limits<double>::quiet_NaN();
};

//! Geodetic position and the ENU -> ECEF rotation of an ECEF point.
struct Geo {
  double lat_deg, lon_deg, h;
  Eigen::Matrix3d M;  //!< columns: east, north, up in ECEF
  double aW;          //!< [m] a sqrt(1 - e^2 sin^2 phi): N = a^2 / aW, M = a^4 (1 - e^2) / aW^3
};

//! WGS84 ECEF <-> geodetic, with the local ENU frame.
//!
//! ECEF -> geodetic (every right-hand-side evaluation) is Bowring's
//! closed-form latitude in one pass (numerics/bowring.hpp: its contract,
//! 5e-12 rad and 1e-8 m from -11 km to 60 km, and its method), and
//! GeographicLib::Geocentric::Reverse outside that height range or with
//! SABAT_FAST_NUMERICS=OFF. A Newton step on the foot-point condition would
//! square Bowring's latitude error at the cost of a square root and a
//! division on every evaluation, for nothing a balloon could show. It works
//! on sin(phi) and cos(phi) without trigonometric functions (the ENU frame
//! is built from them and from x/p, y/p); only the two output angles cost an
//! atan2 each (numerics/atan2.hpp). Pole-safe (on the axis the longitude is
//! 0 and the frame that of longitude 0) and antimeridian-safe (longitudes in
//! (-180, 180]). geodetic -> ECEF (the launch point) is GeographicLib's.
class GeoConverter {
 public:
  GeoConverter();
  //! Longitudes in (-180, 180]. Without angles, lat_deg and lon_deg are NaN
  //! (the height and the frame are the same).
  Geo operator()(const Eigen::Vector3d& r, bool angles = true) const;
  Eigen::Vector3d forward(double lat_deg, double lon_deg, double h,
                          Eigen::Matrix3d* M = nullptr) const;
  double a2() const { return a_ * a_; }                               //!< [m^2] a^2
  double a4_1me2() const { return a_ * a_ * a_ * a_ * (1.0 - e2_); }  //!< [m^4] a^4 (1 - e^2)

 private:
  //! GeographicLib's conversion (outside Bowring's domain, or all of it
  //! with SABAT_FAST_NUMERICS=OFF).
  Geo exact(const Eigen::Vector3d& r, bool angles) const;

  const GeographicLib::Geocentric& earth_;
  double a_, b_, e2_, ep2_;        // semi-axes [m], first and second eccentricity squared
  mutable std::vector<double> m_;  // pre-sized work array (no allocation per call)
};

namespace detail {
struct FrameRadii;  // the local frame's inverse radii (dynamics.cpp)
}

//! The right-hand side of one flight (see the header comment).
class BalloonRhs {
 public:
  //! t_launch [s UTC]; A_top0 [m^2] the launch top area (drag Eq. 3);
  //! T_ground [K] for the Earth's IR; descent_mass_fixed [kg] or NaN.
  BalloonRhs(const FlightConfig& cfg, const atmosphere::Atmosphere& atm, double t_launch,
             double A_top0, double T_ground, double descent_mass_fixed);

  //! dy/dt at flight time t [s since launch]; fills diag when given. With
  //! diag_angles false, diag's lat_deg and lon_deg are NaN unless the
  //! atmosphere needed them (it varies horizontally); every other field is
  //! the same.
  FlightVector operator()(double t, const FlightVector& y, const Modes& modes,
                          Diagnostics* diag = nullptr, bool diag_angles = true) const;

  //! The diagnostics the event functions and a kinematic trajectory use:
  //! position, velocity over ground and (with_volume, not under the
  //! parachute) the air and V_free, computed by the same expressions as
  //! operator() and so bitwise equal to its values, without the drag and the
  //! thermal model. The other fields keep their defaults. Not counted as an
  //! evaluation. With angles false, lat_deg and lon_deg are NaN unless the
  //! atmosphere needs them (it varies horizontally), as in operator().
  Diagnostics kinematics(double t, const FlightVector& y, const Modes& modes, bool with_volume,
                         bool angles = true) const;

  //! [kg] mass under the parachute.
  double descent_mass(const FlightVector& y) const {
    return std::isfinite(descent_mass_fixed_) ? descent_mass_fixed_
                                              : cfg_.payload_mass_kg + y[kBallast];
  }
  const GeoConverter& geo() const { return geo_; }
  //! Number of evaluations so far.
  long evaluations() const { return evaluations_; }

 private:
  // The named parts of operator() (dynamics.cpp, forced inline there: one
  // body, the arithmetic and its order those of the unsplit function).
  struct Envelope;      // the gas and the balloon's size at its fill (physics.md §3)
  struct ThermalRates;  // dT_film/dt, dT_gas/dt (physics.md §5)
  inline Envelope envelope(const FlightVector& y, const atmosphere::AirState& air) const;
  //! Gravity and the parachute's drag (physics.md §6); cd: its C_d A [m^2].
  inline Eigen::Vector3d parachute_acceleration(const FlightVector& y,
                                                const atmosphere::AirState& air,
                                                const Eigen::Vector3d& v_rel, double& cd) const;
  //! Buoyancy, drag and the fluid force over the effective mass (physics.md
  //! §2, §4); fr: the frame's radii (for Dp/Dt too); cd: the drag coefficient.
  inline Eigen::Vector3d balloon_acceleration(const Envelope& e, const atmosphere::AirState& air,
                                              const Geo& geo, const Eigen::Vector3d& v_rel,
                                              double mu_air, detail::FrameRadii& fr,
                                              double& cd) const;
  //! The film's and the gas's rates; sin_el set where the Sun is needed
  //! (want_sun: always).
  inline ThermalRates thermal_rates(double t_unix, const Geo& geo, const atmosphere::AirState& air,
                                    const atmosphere::SurfaceState& ground,
                                    const physics::TransportProperties& air_tp,
                                    const Eigen::Vector3d& v_rel, const Eigen::Vector3d& v_enu,
                                    const Envelope& e, double dpdt, bool want_sun,
                                    double& sin_el) const;
  //! The film's heat-balance inputs (the Farley model), the Sun's elevation.
  inline physics::ThermalInputs film_inputs(double t_unix, const Geo& geo,
                                            const atmosphere::AirState& air,
                                            const atmosphere::SurfaceState& ground,
                                            const physics::TransportProperties& air_tp,
                                            const Eigen::Vector3d& v_rel, const Envelope& e,
                                            bool want_sun, double& sin_el) const;
  //! Venting through the ducts and the apex valve, into dy (physics.md §3, §6).
  inline void gas_flows(const Modes& modes, const Envelope& e, const atmosphere::AirState& air,
                        double dpdt, double dT_gas, FlightVector& dy) const;
  //! The sink-rate filter and the active ballast rules, into dy (physics.md §6).
  inline void ballast_rates(const FlightVector& y, const Modes& modes, const Eigen::Vector3d& v_enu,
                            FlightVector& dy) const;

  const FlightConfig& cfg_;
  const atmosphere::Atmosphere& atm_;
  double t_launch_;
  double A_top0_;
  double T_ground_;
  double descent_mass_fixed_;
  physics::SunEphemeris sun_;
  double S_design_;
  double cbrt_V_design_;    // V_design^(1/3): the full balloon's geometry
  double d_per_cbrtV_;      // sqrt(4 c_top / pi): d = sqrt(4 A_top / pi) = this V^(1/3)
  bool horizontal_ = true;  // the atmosphere depends on the position (lat, lon needed)
  GeoConverter geo_;
  bool surface_fields_;          //!< the atmosphere knows the ground along the track
  bool ground_temperature_set_;  //!< thermal.ground_temperature_K given: it wins
  bool weather_radiation_;   //!< OLR, albedo, ground T from the atmosphere (atmosphere.radiation)
  bool fluid_acceleration_;  //!< balloon.fluid_acceleration
  double fluid_factor_;      //!< 1 + C_add
  double inv_sink_filter_;   //!< 1 / ballast.sink_filter_s; 0: no filter state
  double a2_, a4_1me2_;      //!< a^2, a^4 (1 - e^2) of WGS84 (the frame's radii)
  mutable long evaluations_ = 0;
  //! Where this flight's last atmosphere lookup landed (its searches start
  //! there; the values never depend on it): per flight, like evaluations_.
  mutable atmosphere::LookupHint hint_;
};

}  // namespace sabat::flight
