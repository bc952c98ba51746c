#pragma once
// FlightConfig: everything that defines one flight, with its defaults, and
// the strict TOML reader for flight files.
//
// Every number is SI once read (the TOML keys carry their unit in their
// name: `volume_m3`, `time_s`). Defaults are written inline; the ones that are
// assumptions say so in docs/flight-file.md. validate() names the violated
// constraint: "balloon.volume_m3 = -3: must be > 0".

#include <array>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "sabat/atmosphere/above_top.hpp"
#include "sabat/physics/drag.hpp"
#include "sabat/physics/geometry.hpp"
#include "sabat/physics/thermal.hpp"

namespace sabat::flight {

inline constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();

struct LaunchConfig {
  double time_unix = kUnset;      //!< [s UTC] launch time (required)
  double latitude_deg = 78.925;   //!< [deg] WGS84, north positive (Ny-Alesund, SABAT paper)
  double longitude_deg = 11.922;  //!< [deg] WGS84, east positive
  double elevation_m = 15.5;      //!< [m] launch-site altitude above mean sea level
  //! [m] ground altitude used for landing detection; NaN = elevation_m.
  double ground_elevation_m = kUnset;
};

enum class AtmosphereModel { US76, Sounding, Grid };

struct AtmosphereConfig {
  AtmosphereModel model = AtmosphereModel::US76;
  std::filesystem::path sounding_file;  //!< for Sounding: resolved path
  //! for Sounding: the nominal time to pick from a multi-sounding file; NaN =
  //! the sounding nearest the launch time (within 12 h).
  double sounding_time_unix = kUnset;
  //! for Grid: the GRIB/NetCDF files (resolved; `files` or the expansion of `glob`).
  std::vector<std::filesystem::path> grid_files;
  std::string grid_glob;  //!< for Grid: the glob as written (echo), empty when files were listed
  int grid_member = 0;    //!< for Grid: ensemble member number (number / perturbationNumber)
  //! [deg] for Grid: region to read (south, north, west, east); NaN = the whole grid.
  std::array<double, 4> grid_region = {kUnset, kUnset, kUnset, kUnset};
  //! [s] for Grid: how far the launch may lie outside the valid times
  //! (a one-time dataset is held constant within it).
  double grid_max_time_offset_s = 6.0 * 3600.0;
  //! for Grid: take the Earth IR (OLR), albedo and ground temperature under
  //! the balloon from the data when it has them (false: the launch-site
  //! constants of [thermal], as with a sounding).
  bool grid_radiation = true;
  //! [bytes] for Grid: fields larger than this are held in a sliding window
  //! over valid times (atmosphere.max_grid_mb; GridOptions::max_bytes).
  double grid_max_bytes = 4000e6;
  //! for Grid: slabs (one member at one valid time) the window keeps
  //! (atmosphere.window_slabs; GridOptions::window_slabs).
  int grid_window_slabs = 8;
  double wind_e_mps = 0.0;  //!< [m/s] uniform wind for US76 (tests, idealised cases)
  double wind_n_mps = 0.0;  //!< [m/s]
  //! for Sounding: interpolate linearly in time between consecutive soundings
  //! (atmosphere/blend.hpp); they are looked for in sounding_file and blend_files.
  bool blend_in_time = false;
  //! [h] soundings further apart than this are not blended (default 24 h,
  //! atmosphere::kDefaultBlendMaxGapS says why).
  double blend_max_gap_h = 24.0;
  //! More files holding the station's other soundings (globs expanded on reading).
  std::vector<std::filesystem::path> blend_files;
  //! [m] for Sounding: the launch site may lie at most this far below the
  //! data's bottom (the air there is the USSA-1976-shaped extension, not
  //! data). 1 km: about the depth of the atmospheric boundary layer, below
  //! which the standard lapse rate does not represent the air (surface
  //! inversions; Stull 1988, "An Introduction to Boundary Layer
  //! Meteorology", ch. 1: 100 m to 3 km, typically 1 km).
  double max_gap_below_m = 1000.0;
  //! [km] for Sounding: a station farther than this from the launch site
  //! gets a warning, farther than station_max_distance_km an input error.
  //! 300 km: a little more than the 250 km WMO asks between upper-air
  //! stations of a dense network (Guide to the Global Observing System,
  //! WMO-No. 488); 1000 km: the largest spacing it accepts (sparsely
  //! populated and ocean areas), also the size of a synoptic weather
  //! system, beyond which the sounding describes other weather.
  double station_warn_distance_km = 300.0;
  double station_max_distance_km = 1000.0;  //!< [km]
  //! [m] for Grid with an orography: the launch site may lie at most this
  //! far below the model terrain (refused beyond: a wrong file, region or
  //! site). Within it the flight starts at the launch elevation and lands on
  //! the model terrain once it has risen above it. 2 km: a 0.25 deg cell
  //! averages a mountain valley with its ridges (over deep Alpine valleys
  //! about half the ridges' height, 1-1.5 km: an estimate from the relief).
  double max_below_terrain_m = 2000.0;
  //! for Sounding: the air above the sounding's top ("extend": hydrostatic
  //! continuation; "none": no air, the SABAT paper's apparent treatment).
  atmosphere::AboveTop above_top = atmosphere::AboveTop::Extend;
};

struct BalloonConfig {
  double volume_m3 = 340000.0;   //!< [m^3] design (full) volume
  double film_mass_kg = 1400.0;  //!< [kg] envelope mass (assumption for the paper's balloon)
  double c_add = 0.5;            //!< [-] added-mass coefficient (potential-flow sphere)
  //! The fluid-acceleration force (1 + c_add) rho V Du/Dt of the air
  //! (docs/physics.md §2); false: the wind acts through the drag only.
  bool fluid_acceleration = true;
  physics::GeometryParams geometry;
  //! [s] relaxation time that vents gas drift above the full-volume
  //! constraint (numerical, see docs/physics.md §3 implementation notes).
  double vent_relaxation_s = 60.0;
};

struct GasConfig {
  //! Free lift as a fraction of the gross weight at launch (buoyancy minus
  //! total weight, divided by m_gross g). Exactly one of free_lift and
  //! mass_kg is given.
  double free_lift = kUnset;
  double mass_kg = kUnset;                 //!< [kg] helium mass at launch
  double temperature_offset_K = 0.0;       //!< [K] T_gas - T_air at launch
  double film_temperature_offset_K = 0.0;  //!< [K] T_film - T_air at launch
};

enum class BallastRuleKind { SinkRate, Floor };

struct BallastRule {
  BallastRuleKind kind = BallastRuleKind::SinkRate;
  double rate_kgps = 0.5;        //!< [kg/s] drop rate while active
  double sink_mps = 1.0;         //!< SinkRate: start when sinking faster than this [m/s]
  double stop_sink_mps = 0.2;    //!< SinkRate: stop when sinking slower than this [m/s]
  double altitude_m = kUnset;    //!< Floor: start below this altitude [m]
  double hysteresis_m = 200.0;   //!< Floor: stop above altitude_m + hysteresis_m
  bool after_float_only = true;  //!< only once full inflation was reached
};

struct BallastDrop {
  double time_s = 0.0;   //!< [s] since launch
  double mass_kg = 0.0;  //!< [kg] dropped at once (never below the reserve)
};

struct BallastConfig {
  double mass_kg = 0.0;     //!< [kg] ballast on board at launch
  double reserve_kg = 0.0;  //!< [kg] never dropped
  //! [s] time constant of the first-order filter on the vertical speed that
  //! the sink-rate rules read (0: the instantaneous speed). 300 s, five
  //! minutes: a controller acts on the sink rate over minutes, not on the
  //! float's buoyancy oscillation (period 3.5-5 min, near the stratosphere's
  //! Brunt-Vaisala period 2 pi / N with N = 0.02-0.025 s^-1, Holton,
  //! "An Introduction to Dynamic Meteorology", 4th ed., §2.7.3;
  //! docs/physics.md §6).
  double sink_filter_s = 300.0;
  //! [s] a sink-rate rule that stopped dropping may start again only this
  //! long after (0: at once). 600 s = 2 sink_filter_s: the filtered rate
  //! shows 86 % of the last drop's effect by then (1 - e^-2).
  double min_interval_s = 600.0;
  std::vector<BallastRule> rules;
  std::vector<BallastDrop> drops;
};

struct ValveOpening {
  double time_s = 0.0;      //!< [s] since launch
  double duration_s = 0.0;  //!< [s]
};

struct ValveConfig {
  double area_m2 = 0.0;                //!< [m^2] apex valve area (0: no valve)
  double discharge_coefficient = 0.6;  //!< [-] C_v
  std::vector<ValveOpening> openings;
};

struct TerminationConfig {
  double max_flight_time_s = 36000.0;   //!< [s] the flight ends (time_limit) here
  double cutdown_time_s = kUnset;       //!< [s] cut down at this flight time
  double cutdown_below_m = kUnset;      //!< [m] cut down when, after float, h falls below this
  double cutdown_distance_km = kUnset;  //!< [km] cut down beyond this distance from launch
  //! [m^2] C_d A of the parachute; NaN: sized so that the descent mass lands
  //! at parachute_landing_speed_mps at sea level (parachute_cd_area()).
  double parachute_cd_area_m2 = kUnset;
  //! [m/s] sea-level landing speed the default parachute is sized for (real
  //! recovery systems: 5-9 m/s, docs/physics.md §6).
  double parachute_landing_speed_mps = 7.0;
  //! [kg] mass that descends under the parachute; NaN = payload + ballast left.
  double descent_mass_kg = kUnset;

  //! [m^2] C_d A of the parachute carrying `mass_kg`: the configured value, or
  //! 2 m g0 / (rho0 v^2) with rho0 = 1.225 kg/m^3 (US76 sea level) and v =
  //! parachute_landing_speed_mps, the drag balance at sea level.
  double parachute_cd_area(double mass_kg) const {
    if (parachute_cd_area_m2 == parachute_cd_area_m2) return parachute_cd_area_m2;
    const double v = parachute_landing_speed_mps;
    return 2.0 * mass_kg * 9.80665 / (1.225 * v * v);
  }
};

//! How the gas and film temperatures evolve.
enum class ThermalMode {
  Farley,  //!< full thermal model (docs/physics.md §5): Sun, albedo, IR, convection, adiabatic term
  Adiabatic,   //!< no heat exchange: the gas cools adiabatically (13.7 K/km), the film is not
               //!< tracked
  Isothermal,  //!< gas and film at the air temperature (infinitely fast heat exchange; analytic
               //!< checks)
};
std::string_view to_string(ThermalMode m);

enum class IntegratorMethod { DormandPrince54, RK4 };

struct IntegratorConfig {
  IntegratorMethod method = IntegratorMethod::DormandPrince54;
  double rtol = 3e-4;           //!< [-] relative tolerance (DP5(4)); accuracy: README "Speed"
  double atol_scale = 3e-6;     //!< [-] absolute tolerance as a fraction of each component's scale
  double max_step_s = 60.0;     //!< [s]
  double initial_step_s = 1.0;  //!< [s]
  double fixed_step_s = 1.0;    //!< [s] RK4 step
  double output_interval_s = 10.0;  //!< [s] trajectory sampling
  long max_steps = 2000000;         //!< safety limit -> numerical_failure
};

//! How a run may use the machine (not physics): `[run]`.
struct RunConfig {
  //! [GB] refuse a run estimated to need more memory than this; NaN: 3/4 of
  //! the machine's memory (outputs/run_checks.hpp). `--max-memory` overrides it.
  double max_memory_gb = kUnset;
};

struct FlightConfig {
  std::string name;              //!< free text
  std::filesystem::path source;  //!< file it came from (empty if built in code)
  LaunchConfig launch;
  AtmosphereConfig atmosphere;
  BalloonConfig balloon;
  double payload_mass_kg = 2000.0;  //!< [kg] gondola, instruments, parachute, ladder
  GasConfig gas;
  physics::DragParams drag;
  ThermalMode thermal_mode = ThermalMode::Farley;
  physics::ThermalParams thermal;
  BallastConfig ballast;
  ValveConfig valve;
  TerminationConfig termination;
  IntegratorConfig integrator;
  RunConfig run;

  //! [kg] film + payload + ballast at launch.
  double gross_mass_kg() const;
  //! [kg] helium at launch for given launch air (T, p), from free_lift or mass_kg.
  double launch_gas_mass_kg(double T_air, double p_air) const;

  //! Throws InputError naming the first violated constraint (key, value,
  //! constraint, and the source file when there is one).
  void validate() const;
};

//! Reads a flight file. Unknown keys, wrong types and out-of-range values
//! are InputErrors naming file, line, key, value and the constraint. Paths
//! in the file are relative to the file's folder.
FlightConfig load_flight_file(const std::filesystem::path& path);

//! Same, from TOML text (source names the origin in messages; base_dir
//! resolves relative paths).
FlightConfig parse_flight_toml(const std::string& text, const std::string& source,
                               const std::filesystem::path& base_dir);

//! The fully resolved configuration as TOML text (every key, defaults
//! included), echoed into output files.
std::string to_toml(const FlightConfig& c);

}  // namespace sabat::flight
