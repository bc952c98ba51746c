#pragma once
// One zero-pressure balloon flight: launch, ascent, float with venting,
// ballast, valve, cut-down, parachute descent, landing.
//
// The equations are those of docs/physics.md §1-6 (SABAT paper Eq. 1-3 with
// the corrections listed there, Farley 2005 thermal model). The state is
// integrated with an adaptive Dormand-Prince 5(4) (or fixed-step RK4);
// events are located inside the step by root finding on the dense output.
//
// Position is integrated in Earth-centred Earth-fixed Cartesian coordinates
// (WGS84) and converted to geodetic latitude, longitude and altitude with
// GeographicLib at each evaluation: no 1/cos(latitude) singularity, valid
// across the antimeridian and over the poles. Earth rotation (Coriolis,
// centrifugal) is neglected, as in SABAT.

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sabat/atmosphere/atmosphere.hpp"
#include "sabat/core/keys.hpp"
#include "sabat/flight/config.hpp"

namespace sabat::flight {

enum class FlightStatus {
  Landed,            //!< reached the ground with the balloon (no cut-down)
  CutDown,           //!< cut down and landed under the parachute
  TimeLimit,         //!< still aloft at max_flight_time_s
  NumericalFailure,  //!< the integrator failed (step size underflow, NaN, max steps)
  InputFailure,      //!< the member's inputs were unusable (ensemble use)
};
inline constexpr std::array<EnumName<FlightStatus>, 5> kFlightStatuses = {{
    {FlightStatus::Landed, "landed", "reached the ground with the balloon"},
    {FlightStatus::CutDown, "cut_down", "cut down and landed under the parachute"},
    {FlightStatus::TimeLimit, "time_limit", "still aloft at the time limit"},
    {FlightStatus::NumericalFailure, "numerical_failure", "the integrator failed"},
    {FlightStatus::InputFailure, "input_failure", "the member's inputs were unusable"},
}};
std::string_view to_string(FlightStatus s);

enum class FlightEventKind {
  Launch,
  FullInflation,
  LevelOff,
  Ceiling,
  BallastStart,
  BallastStop,
  BallastDrop,
  BallastExhausted,
  ValveOpen,
  ValveClose,
  FloatEnd,
  CutDown,
  Landing,
  TimeLimit,
};
inline constexpr std::array<EnumName<FlightEventKind>, 14> kFlightEventKinds = {{
    {FlightEventKind::Launch, "launch", "the flight starts"},
    {FlightEventKind::FullInflation, "full_inflation", "the balloon fills: venting starts"},
    {FlightEventKind::LevelOff, "level_off",
     "the first turning point of a balloon that has not filled: its float begins there"},
    {FlightEventKind::Ceiling, "ceiling", "the highest altitude"},
    {FlightEventKind::BallastStart, "ballast_start", "a ballast rule starts (value: rule index)"},
    {FlightEventKind::BallastStop, "ballast_stop", "a ballast rule stops (value: rule index)"},
    {FlightEventKind::BallastDrop, "ballast_drop", "a scheduled drop (value: kg)"},
    {FlightEventKind::BallastExhausted, "ballast_exhausted", "ballast down to the reserve"},
    {FlightEventKind::ValveOpen, "valve_open", "the valve opens"},
    {FlightEventKind::ValveClose, "valve_close", "the valve closes"},
    {FlightEventKind::FloatEnd, "float_end", "1 km below the float's start"},
    {FlightEventKind::CutDown, "cut_down", "the payload is cut away"},
    {FlightEventKind::Landing, "landing", "the ground is reached"},
    {FlightEventKind::TimeLimit, "time_limit", "the flight's time limit"},
}};
std::string_view to_string(FlightEventKind k);

//! One event of the flight, located inside the step.
struct FlightEvent {
  FlightEventKind kind = FlightEventKind::Launch;
  double t_s = 0.0;  //!< [s] since launch
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double altitude_m = 0.0;
  double value = 0.0;  //!< kind-dependent (ballast mass dropped [kg], ...)
};

//! Scalars a user or an ensemble wants; NaN where it did not happen.
struct FlightSummary {
  FlightStatus status = FlightStatus::TimeLimit;
  std::string message;
  //! [s] full inflation (venting starts); for a balloon that never fills, the
  //! first turning point of its altitude (it levelled off and floats there)
  double float_reached_s = kUnset;
  double float_altitude_m = kUnset;      //!< [m] time-mean altitude over the float phase
  double float_duration_s = kUnset;      //!< [s] full inflation until 1 km below it (or the end)
  double ceiling_m = kUnset;             //!< [m] highest altitude
  double ceiling_s = kUnset;             //!< [s] time of the highest altitude
  double max_ascent_speed_mps = kUnset;  //!< [m/s] before float
  double flight_time_s = 0.0;            //!< [s] until landing or the time limit
  double final_altitude_m = kUnset;      //!< [m]
  double final_lat_deg = kUnset, final_lon_deg = kUnset;
  double landing_lat_deg = kUnset, landing_lon_deg = kUnset;  //!< on the ground only
  double vented_gas_kg = 0.0;                                 //!< [kg] through the ducts
  double valved_gas_kg = 0.0;                                 //!< [kg] through the valve
  double ballast_dropped_kg = 0.0;                            //!< [kg]
  double launch_gas_mass_kg = 0.0;                            //!< [kg]
  double free_lift = 0.0;  //!< [-] fraction of gross weight at launch
  double max_above_data_top_m =
      0.0;  //!< [m] how far above the sounding's top the flight went (0 if never)
  //! [m] how far below the sounding's bottom the flight went (0 if never)
  double max_below_data_bottom_m = 0.0;
  //! [-] C_d of the drag model at launch, at the terminal ascent speed where
  //! the drag balances the free lift in still air (physics::launch_drag)
  double launch_cd = kUnset;
  double launch_ascent_speed_mps = kUnset;  //!< [m/s] that terminal ascent speed
  //! [s] time spent with the relative speed below drag.u_floor_mps while the
  //! floor sets C_d (the uncapped "variable" model only: in the capped models
  //! C_d saturates far above the floor; physics.md §4)
  double drag_floor_time_s = 0.0;
  //! [m] how far the launch site lies below the weather model's terrain
  //! (gridded weather with an orography; 0 when on or above it or unknown):
  //! the flight starts at launch.elevation_m and lands on the model terrain
  //! once it has risen above it (docs/gridded-weather.md, "The ground")
  double launch_below_terrain_m = 0.0;
  //! [s] time spent outside the gridded weather's grid (or its region),
  //! where the edge values are held (0 if never; step ends stand for steps)
  double outside_grid_s = 0.0;
  //! [s] first step end outside the grid since launch (NaN: never left)
  double left_grid_s = kUnset;
  long steps = 0;  //!< accepted integrator steps
  long rhs_evaluations = 0;
};

//! Trajectory sampled every output_interval_s (t = n * dt), plus the final point.
struct Trajectory {
  std::vector<double> t_s, lat_deg, lon_deg, altitude_m;
  std::vector<double> v_east_mps, v_north_mps, v_up_mps;
  std::vector<double> gas_mass_kg, gas_temperature_K, film_temperature_K;
  std::vector<double> air_temperature_K, air_pressure_Pa, air_density_kgm3;
  std::vector<double> volume_m3, cd, ballast_kg, vented_kg, sun_elevation_deg;
  std::size_t size() const { return t_s.size(); }
  void reserve(std::size_t n);
};

struct FlightResult {
  FlightSummary summary;
  Trajectory trajectory;
  std::vector<FlightEvent> events;
};

struct SimulationOptions {
  bool record_trajectory = true;
  //! Record only t_s, lat_deg, lon_deg, altitude_m and the velocity (the
  //! other trajectory columns stay empty): what an ensemble keeps, without
  //! a full right-hand-side evaluation per sample. The flight is the same.
  bool kinematic_trajectory = false;
  //! Latitude and longitude in a kinematic trajectory; false: NaN there (an
  //! ensemble that keeps no tracks), which saves two atan2 per sample. The
  //! flight, its summary and the other columns are the same.
  bool trajectory_position = true;
  //! When set (and record_trajectory), called with the trajectory after each
  //! step that added samples; true ends the flight there, as a time limit at
  //! that step's end would (status TimeLimit). For a caller that can decide
  //! from the samples so far that it does not need the rest (the tracker's
  //! early rejection of a Metropolis-Hastings proposal); the samples up to
  //! that point are those of the whole flight.
  std::function<bool(const Trajectory&)> abandon;
};

//! Flies one flight in the given atmosphere. Never throws for a physical or
//! numerical outcome: the status says how it ended. Throws InputError only
//! for an inconsistent configuration (validate() fails, free lift <= 0 at
//! the launch air).
FlightResult simulate_flight(const FlightConfig& config, const atmosphere::Atmosphere& atmosphere,
                             const SimulationOptions& options = {});

//! Builds the atmosphere a FlightConfig names (US76 or the sounding file;
//! with blend_in_time, make_blended_atmosphere).
std::unique_ptr<atmosphere::Atmosphere> make_atmosphere(const FlightConfig& config);
//! The soundings of sounding_file and blend_files blended in time over the
//! flight (atmosphere/blend.hpp: choose_blend from the launch, or the named
//! sounding_time first, to launch + termination.max_flight_time_s).
std::unique_ptr<atmosphere::Atmosphere> make_blended_atmosphere(const FlightConfig& config);

}  // namespace sabat::flight
