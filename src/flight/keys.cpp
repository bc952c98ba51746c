#include "sabat/flight/keys.hpp"

#include <fmt/format.h>

#include <cmath>

namespace sabat::flight {

namespace {

constexpr double kDay = 86400.0;

// Sampling setters that do more than *ref = v.
void set_free_lift(FlightConfig& c, double v) {
  c.gas.free_lift = v;
  c.gas.mass_kg = kUnset;  // exactly one of free_lift and mass_kg is given
}
void set_gas_mass(FlightConfig& c, double v) {
  c.gas.mass_kg = v;
  c.gas.free_lift = kUnset;
}
void add_time_offset(FlightConfig& c, double v) {
  c.launch.time_unix += v;
}

#define SABAT_REF(member) [](FlightConfig& c) -> double& { return c.member; }
using B = Bounds;

// name, unit, bounds, member, description, why the bound, sample id, optional, setter.
// Sample ids are RNG streams: never renumber, only append (next free id: 31).
const FlightKey kFlightKeys[] = {
    {"launch.latitude_deg", "deg", B::closed(-90.0, 90.0), SABAT_REF(launch.latitude_deg),
     "WGS84 latitude, north positive (default: Ny-Ålesund)", "", 21},
    {"launch.longitude_deg", "deg", B::closed(-180.0, 360.0), SABAT_REF(launch.longitude_deg),
     "WGS84 longitude, east positive", "180-360 are the western meridians counted eastwards", 22},
    {"launch.elevation_m", "m", B::closed(-500.0, 6000.0), SABAT_REF(launch.elevation_m),
     "launch-site altitude above mean sea level",
     "from the lowest land (Dead Sea shore, -430 m) to above the highest launch sites"},
    {"launch.ground_elevation_m", "m", B::closed(-500.0, 6000.0),
     SABAT_REF(launch.ground_elevation_m),
     "ground altitude for landing detection: one flat level for the whole flight, not above "
     "`elevation_m` (the launch site is on or above the ground); unset: `elevation_m`",
     "as elevation_m", -1, true},
    {"launch.time_offset_s", "s", B::closed(-2.0 * kDay, 2.0 * kDay), nullptr,
     "ensembles only: added to the launch time (the sounding's nominal time)",
     "a sounding describes the air for hours (they are made every 12 h); two days away is "
     "another weather situation",
     20, false, add_time_offset},
    {"atmosphere.wind_east_mps", "m/s", B::closed(-200.0, 200.0), SABAT_REF(atmosphere.wind_e_mps),
     "uniform wind (eastward) for `model = \"us76\"` only",
     "about twice the strongest jet-stream winds observed (~110 m/s)"},
    {"atmosphere.wind_north_mps", "m/s", B::closed(-200.0, 200.0), SABAT_REF(atmosphere.wind_n_mps),
     "uniform wind (northward) for `model = \"us76\"` only",
     "about twice the strongest jet-stream winds observed (~110 m/s)"},
    {"atmosphere.blend_max_gap_h", "h", B::closed(1.0, 240.0),
     SABAT_REF(atmosphere.blend_max_gap_h),
     "with `blend_in_time`: soundings further apart are not blended (a gap ends the blend)",
     "24 h is the longest regular interval between two soundings of a station (00 and 12 UT, "
     "once a day at many Arctic stations); 10 days apart are no longer consecutive soundings"},
    {"atmosphere.max_gap_below_m", "m", B::closed(0.0, 30000.0),
     SABAT_REF(atmosphere.max_gap_below_m),
     "`\"sounding\"`: refuse a sounding whose data start more than this above the launch site "
     "(or the ground, when lower); a gap of more than 50 m is a warning, any gap is in the "
     "summary (`max_below_data_bottom_m`). Default 1 km: about the depth of the boundary "
     "layer (Stull 1988), below which the extension's standard lapse rate does not represent "
     "the air",
     "up to the top of the stratosphere a balloon can reach"},
    {"atmosphere.station_warn_distance_km", "km", B::closed(0.0, 20040.0),
     SABAT_REF(atmosphere.station_warn_distance_km),
     "`\"sounding\"`: warn when the station is farther than this from the launch site. Default "
     "300 km: a little more than the 250 km WMO asks between upper-air stations of a dense "
     "network (Guide to the Global Observing System, WMO-No. 488)",
     "half the Earth's circumference"},
    {"atmosphere.station_max_distance_km", "km", B::closed(0.0, 20040.0),
     SABAT_REF(atmosphere.station_max_distance_km),
     "`\"sounding\"`: refuse a station farther than this from the launch site. Default 1000 km: "
     "the largest upper-air station spacing WMO accepts (sparse and ocean areas, WMO-No. 488), "
     "about the size of a synoptic weather system",
     "half the Earth's circumference"},
    {"atmosphere.max_below_terrain_m", "m", B::closed(0.0, 9000.0),
     SABAT_REF(atmosphere.max_below_terrain_m),
     "`\"grid\"` with an orography (`orog` or surface geopotential): refuse a launch site more "
     "than this below the model terrain there (a wrong file, region or site); within it the "
     "flight starts at `launch.elevation_m` and lands on the model terrain once it has risen "
     "above it (summary `launch_below_terrain_m`). Default 2 km: a 0.25 deg model cell (28 km) "
     "averages a mountain valley with its ridges, so over a deep valley the model terrain lies "
     "about half the ridges' height above the floor (1-1.5 km in the Alps: an estimate from "
     "the relief, not a measurement); several km below is no smoothing",
     "above the highest terrain on Earth (8 849 m)"},
    {"balloon.volume_m3", "m^3", B::positive(3e6), SABAT_REF(balloon.volume_m3),
     "design (full) volume", "the largest balloons flown hold 1.7e6 m^3 (60 million cubic feet)",
     12},
    {"balloon.film_mass_kg", "kg", B::positive(2e4), SABAT_REF(balloon.film_mass_kg),
     "envelope mass (an assumption for the paper's balloon)",
     "several times the heaviest envelopes flown (a few tonnes)", 11},
    {"balloon.c_add", "-", B::closed(0.0, 2.0), SABAT_REF(balloon.c_add),
     "added-mass coefficient (potential-flow sphere: 0.5)",
     "0.5 for a sphere, ~1 for a flattened body; 2 is a disc moving face-on", 10},
    {"balloon.c_top", "-", B::closed(0.5, 3.0), SABAT_REF(balloon.geometry.c_top),
     "top projected area A_top = c_top V^(2/3)",
     "a sphere has 1.21; 0.5 is a cigar three times as tall as wide, 3 a flat disc"},
    {"balloon.c_surface", "-", B::closed(4.83, 20.0), SABAT_REF(balloon.geometry.c_surface),
     "heat-exchange surface S = c_surface V^(2/3)",
     "no shape has less surface than the sphere, (36 pi)^(1/3) = 4.836 (isoperimetric "
     "inequality)"},
    {"balloon.c_top_full", "-", B::closed(0.5, 3.0), SABAT_REF(balloon.geometry.c_top_full),
     "top projected area of the fully inflated natural shape / V^(2/3), the thermal shape's "
     "at full inflation (pi/4 1.383^2; docs/physics.md §3)",
     "as c_top"},
    {"balloon.vent_relaxation_s", "s", B::positive(3600.0), SABAT_REF(balloon.vent_relaxation_s),
     "numerical: gas above the full-volume constraint is vented with this time constant "
     "(docs/physics.md §10)",
     "longer than an hour would let the balloon hold far more gas than its volume"},
    {"payload.mass_kg", "kg", B::nonnegative(2e4), SABAT_REF(payload_mass_kg),
     "gondola, instruments, parachute, ladder",
     "several times the heaviest payloads flown (~3 600 kg)", 9},
    {"gas.free_lift", "-", B::positive(2.0), SABAT_REF(gas.free_lift),
     "free lift as a fraction of the gross weight, (buoyancy - weight) / (m_gross g) at launch; "
     "exactly one of `free_lift` and `mass_kg`",
     "a fraction of the gross weight, not a percentage: a balloon without free lift does not "
     "rise",
     6, true, set_free_lift},
    {"gas.mass_kg", "kg", B::positive(5e4), SABAT_REF(gas.mass_kg),
     "helium mass at launch; exactly one of `free_lift` and `mass_kg`",
     "the gas of the largest balloons flown is a few tonnes", 7, true, set_gas_mass},
    {"gas.temperature_offset_K", "K", B::closed(-50.0, 50.0), SABAT_REF(gas.temperature_offset_K),
     "T_gas - T_air at launch", "", 8},
    {"gas.film_temperature_offset_K", "K", B::closed(-50.0, 50.0),
     SABAT_REF(gas.film_temperature_offset_K), "T_film - T_air at launch", "", 25},
    {"drag.cd", "-", B::positive(10.0), SABAT_REF(drag.cd_constant),
     "C_d of `model = \"constant\"`", "bluff bodies have C_d of 0.1-2", 3},
    {"drag.K_CD", "m", B::positive(1000.0), SABAT_REF(drag.K_CD), "SABAT Eq. 3 scale",
     "fifty times the paper's fit (19.8 m)", 0},
    {"drag.k1", "-", B::positive(1e10), SABAT_REF(drag.k1), "SABAT Eq. 3 low-Rn coefficient",
     "three orders of magnitude above the paper's fit (1.5e7)", 1},
    {"drag.k2", "-", B::positive(1e-4), SABAT_REF(drag.k2), "SABAT Eq. 3 high-Rn coefficient",
     "three orders of magnitude above the paper's fit (0.86e-7)", 2},
    {"drag.cd_max", "-", B::positive(10.0), SABAT_REF(drag.cd_max),
     "saturation of C_d (Fitz 1974: 1.6)", "bluff bodies have C_d of 0.1-2", 4},
    {"drag.u_floor_mps", "m/s", B::positive(10.0), SABAT_REF(drag.u_floor),
     "floor on the speed inside Eq. 3 (the non-saturating C_d diverges at u -> 0)",
     "a floor, not a flight speed: above a few m/s it would replace Eq. 3"},
    {"thermal.I0_Wm2", "W/m^2", B::closed(1300.0, 1420.0), SABAT_REF(thermal.I0),
     "solar constant at 1 AU",
     "measured total solar irradiance is 1361 W/m^2 (Kopp & Lean 2011), older values 1353-1373"},
    {"thermal.eccentricity", "-", B::closed(0.0, 0.07), SABAT_REF(thermal.eccentricity),
     "Earth's orbital eccentricity (Sun-Earth distance)",
     "Earth's orbit ranges over 0.00006-0.068 (Milankovitch cycles)"},
    {"thermal.albedo", "-", B::closed(0.0, 1.0), SABAT_REF(thermal.albedo),
     "albedo of the ground and clouds under the balloon (0.6-0.8 over snow and ice); unset: "
     "albedo_ice below the ice-edge temperature, albedo_ice_free above, by place and season "
     "from the surface temperature (Budyko 1969, docs/physics.md §5)",
     "", 17, true},
    {"thermal.albedo_ice", "-", B::closed(0.0, 1.0), SABAT_REF(thermal.albedo_ice),
     "albedo over snow and ice (Budyko 1969: 0.62)", ""},
    {"thermal.albedo_ice_free", "-", B::closed(0.0, 1.0), SABAT_REF(thermal.albedo_ice_free),
     "albedo over ice-free ground and sea (Budyko 1969: 0.32)", ""},
    {"thermal.albedo_ice_T_K", "K", B::closed(230.0, 290.0), SABAT_REF(thermal.albedo_ice_T),
     "surface temperature of the ice edge (Budyko 1969: 263.15 K, -10 C)",
     "an ice edge is observed at annual-mean surface temperatures near -10 C (Budyko 1969)"},
    {"thermal.albedo_ramp_K", "K", B::closed(0.0, 20.0), SABAT_REF(thermal.albedo_ramp_K),
     "half-width of the linear ramp between the two albedos around the ice edge",
     "0 is Budyko's step; a ramp keeps the right-hand side continuous over gridded ground"},
    {"thermal.alpha", "-", B::closed(0.0, 1.0), SABAT_REF(thermal.alpha),
     "film absorptivity, visible (alpha + tau_vis <= 1; thin LDPE, docs/physics.md §5)", "", 13},
    {"thermal.tau_vis", "-", B::closed(0.0, 1.0), SABAT_REF(thermal.tau_vis),
     "film transmissivity, visible", "", 14},
    {"thermal.refl_vis", "-", B::closed(0.0, 0.999), SABAT_REF(thermal.refl_vis),
     "film reflectivity, visible; unset: 1 - alpha - tau_vis",
     "1 would divide by zero in the effective absorptivity", -1, true},
    {"thermal.eps", "-", B::closed(0.0, 1.0), SABAT_REF(thermal.eps),
     "film emissivity = IR absorptivity (eps + tau_ir <= 1)", "", 15},
    {"thermal.tau_ir", "-", B::closed(0.0, 1.0), SABAT_REF(thermal.tau_ir),
     "film transmissivity, IR", "", 16},
    {"thermal.refl_ir", "-", B::closed(0.0, 0.999), SABAT_REF(thermal.refl_ir),
     "film reflectivity, IR; unset: 1 - eps - tau_ir",
     "1 would divide by zero in the effective emissivity", -1, true},
    {"thermal.c_film_JkgK", "J/(kg K)", B::closed(100.0, 5000.0), SABAT_REF(thermal.c_film),
     "film specific heat", "polymer films have 1000-2300 J/(kg K), water 4186", 29},
    {"thermal.eps_ground", "-", B::closed(0.0, 1.0), SABAT_REF(thermal.eps_ground),
     "ground IR emissivity", "", 18},
    {"thermal.ground_temperature_K", "K", B::closed(150.0, 350.0),
     SABAT_REF(thermal.ground_temperature),
     "ground temperature for Earth IR; unset: the atmosphere's surface temperature",
     "beyond the coldest (184 K, Antarctica) and hottest (~340 K) ground measured", 30, true},
    {"thermal.olr_Wm2", "W/m^2", B::closed(50.0, 400.0), SABAT_REF(thermal.olr),
     "outgoing long-wave radiation: the up-welling IR above most of the air (global mean 239; "
     "170-200 in the Arctic winter); unset: olr_A + olr_B (T_ground - 273.15 K), by place and "
     "season (docs/physics.md §5)",
     "the planet's OLR ranges over ~100-330 W/m^2 (cold cloud tops to clear deserts)", 31, true},
    {"thermal.olr_A_Wm2", "W/m^2", B::closed(100.0, 300.0), SABAT_REF(thermal.olr_a),
     "OLR at a 0 C surface (Short, North, Bess & Smith 1984: 204)",
     "the fits of the energy-balance literature give 200-215"},
    {"thermal.olr_B_Wm2K", "W/(m^2 K)", B::closed(0.0, 5.0), SABAT_REF(thermal.olr_b),
     "OLR per K of surface temperature (Short et al. 1984: 1.93)",
     "the fits of the energy-balance literature give 1.5-2.2; sigma T^3 at 288 K is 5.4"},
    {"thermal.sky_ir_q0_Wm2", "W/m^2", B::closed(0.0, 700.0), SABAT_REF(thermal.sky_ir_q0),
     "sky IR at h = 0 (sky IR = max(q0 - slope h, min))",
     "a black sky at 333 K emits 700 W/m^2; measured down-welling IR stays below ~500 W/m^2", 19},
    {"thermal.sky_ir_slope_Wm3", "W/m^3", B::closed(-0.1, 0.1), SABAT_REF(thermal.sky_ir_slope),
     "decrease of sky IR with altitude", "0.1 W/m^3 is 1000 W/m^2 per 10 km, all of the sky IR",
     26},
    {"thermal.sky_ir_min_Wm2", "W/m^2", B::closed(0.0, 700.0), SABAT_REF(thermal.sky_ir_min),
     "floor of sky IR: the stratosphere's down-welling IR (docs/physics.md §5)", "as sky_ir_q0_Wm2",
     27},
    {"thermal.sky_ir_p_min_Pa", "Pa", B::positive(1e5), SABAT_REF(thermal.sky_ir_p_min),
     "pressure down to which the sky IR floor holds; above its level the floor falls as p / "
     "sky_ir_p_min (docs/physics.md §5)",
     "a pressure of the atmosphere"},
    {"thermal.diffuse_fraction", "-", B::closed(0.0, 1.0), SABAT_REF(thermal.diffuse_fraction),
     "diffuse sky-light model (docs/physics.md §10)", "", 28},
    {"ballast.mass_kg", "kg", B::nonnegative(2e4), SABAT_REF(ballast.mass_kg),
     "ballast on board at launch", "several times the heaviest payloads flown", 5},
    {"ballast.reserve_kg", "kg", B::nonnegative(2e4), SABAT_REF(ballast.reserve_kg),
     "never dropped (<= mass_kg)", "as mass_kg"},
    {"ballast.sink_filter_s", "s", B::nonnegative(3600.0), SABAT_REF(ballast.sink_filter_s),
     "time constant of the first-order filter on the vertical speed the sink-rate rules read "
     "(0: the instantaneous speed; default: the float's buoyancy oscillation, 3.5-5 min, "
     "docs/physics.md §6)",
     "an hour would miss a sunset, whose descent lasts about that long"},
    {"ballast.min_interval_s", "s", B::nonnegative(86400.0), SABAT_REF(ballast.min_interval_s),
     "a sink-rate rule that stopped may start again only this long after (default "
     "2 sink_filter_s: the filter then shows 86 % of the last drop's effect)",
     "a day: at most one drop per day"},
    {"valve.area_m2", "m^2", B::nonnegative(100.0), SABAT_REF(valve.area_m2),
     "apex valve area (0: no valve)", "apex valves are ~1 m^2; 100 m^2 is a hole 11 m wide"},
    {"valve.discharge_coefficient", "-", B::closed(0.0, 1.0),
     SABAT_REF(valve.discharge_coefficient), "C_v of the valve flow", ""},
    {"termination.max_flight_time_s", "s", B::closed(1.0, 60.0 * kDay),
     SABAT_REF(termination.max_flight_time_s), "the flight ends (`time_limit`) here",
     "longer than the longest balloon flights (~55 days)"},
    {"termination.cutdown_time_s", "s", B::positive(60.0 * kDay),
     SABAT_REF(termination.cutdown_time_s), "cut down at this flight time; unset: none",
     "as max_flight_time_s", 23, true},
    {"termination.cutdown_below_m", "m", B::positive(6e4), SABAT_REF(termination.cutdown_below_m),
     "cut down when, after float, the altitude falls below this; unset: none",
     "above the highest balloon flight (53.7 km)", -1, true},
    {"termination.cutdown_distance_km", "km", B::positive(20040.0),
     SABAT_REF(termination.cutdown_distance_km),
     "cut down beyond this geodesic distance from the launch site; unset: none",
     "half the Earth's circumference, the longest geodesic", -1, true},
    {"termination.parachute_cd_area_m2", "m^2", B::positive(5000.0),
     SABAT_REF(termination.parachute_cd_area_m2),
     "C_d A of the parachute; unset: 2 m g0 / (rho0 v^2) for the descent mass m, rho0 = 1.225 "
     "kg/m^3 and v = parachute_landing_speed_mps (800 m^2 for 2 400 kg at 7 m/s)",
     "C_d ~0.9 on canopies of up to ~80 m diameter", 24, true},
    {"termination.parachute_landing_speed_mps", "m/s", B::closed(1.0, 30.0),
     SABAT_REF(termination.parachute_landing_speed_mps),
     "sea-level landing speed the default parachute is sized for (real recovery systems 5-9 "
     "m/s, docs/physics.md §6)",
     "below 1 m/s no canopy is practical; above 30 m/s it is no longer a recovery"},
    {"termination.descent_mass_kg", "kg", B::positive(5e4), SABAT_REF(termination.descent_mass_kg),
     "mass under the parachute; unset: payload + ballast left",
     "payload and ballast bounds together", -1, true},
    {"integrator.rtol", "-", B::closed(1e-12, 1e-2), SABAT_REF(integrator.rtol),
     "relative tolerance (DP5(4))",
     "below 1e-12 round-off dominates; above 1e-2 nothing is resolved"},
    {"integrator.atol_scale", "-", B::closed(1e-14, 1e-2), SABAT_REF(integrator.atol_scale),
     "absolute tolerance as a fraction of each component's scale (10 km, 10 m/s, 100 kg, 100 K)",
     "as rtol"},
    {"integrator.max_step_s", "s", B::closed(1e-2, 3600.0), SABAT_REF(integrator.max_step_s),
     "largest step (DP5(4))",
     "10 ms already needs 3.6e6 steps for a 10 h flight, more than the default max_steps"},
    {"integrator.initial_step_s", "s", B::closed(1e-3, 3600.0),
     SABAT_REF(integrator.initial_step_s), "first step (DP5(4))", "as max_step_s"},
    {"integrator.fixed_step_s", "s", B::closed(1e-3, 600.0), SABAT_REF(integrator.fixed_step_s),
     "RK4 step", "beyond 10 min RK4 is unstable on the thermal time scales"},
    {"integrator.output_interval_s", "s", B::closed(0.1, kDay),
     SABAT_REF(integrator.output_interval_s), "trajectory sampling (t = n dt)",
     "0.1 s already records 360 000 samples per 10 h"},
    {"run.max_memory_gb", "GB", B::positive(1e5), SABAT_REF(run.max_memory_gb),
     "refuse a run estimated to need more memory than this (`--max-memory` overrides it); "
     "unset: 3/4 of the machine's memory (physical, or the cgroup limit when lower)",
     "100 TB, more than any single machine holds", -1, true},
};
#undef SABAT_REF

const DeprecatedName kDeprecated[] = {
    {"drag.cd_constant", "drag.cd"},
    {"thermal.sky_ir_q0", "thermal.sky_ir_q0_Wm2"},
};

std::string default_text(const FlightKey& k) {
  if (!k.in_file()) return "0";
  FlightConfig d;
  const double v = k.ref(d);
  return std::isnan(v) ? "unset" : format_number(v);
}

}  // namespace

std::string FlightKey::violation(double v) const {
  if (optional && std::isnan(v)) return "";
  std::string why = bounds.violation(v);
  if (!why.empty() && !bound_reason.empty() && std::isfinite(v))
    why += fmt::format(" ({})", bound_reason);
  return why;
}

void FlightKey::set(FlightConfig& c, double v) const {
  if (apply)
    apply(c, v);
  else
    ref(c) = v;
}

std::span<const FlightKey> flight_keys() {
  return kFlightKeys;
}

const FlightKey* find_flight_key(std::string_view name) {
  for (const FlightKey& k : kFlightKeys)
    if (k.name == name) return &k;
  return nullptr;
}

std::span<const DeprecatedName> deprecated_sampling_names() {
  return kDeprecated;
}

std::string keys_markdown(std::string_view table) {
  std::string s =
      "| key | unit | default | bounds | sampled | meaning |\n"
      "|---|---|---|---|---|---|\n";
  for (const FlightKey& k : kFlightKeys) {
    if (k.table() != table) continue;
    std::string bounds = k.bounds.text();
    if (!k.bound_reason.empty()) bounds += fmt::format(" ({})", k.bound_reason);
    s += fmt::format("| `{}` | {} | {} | {} | {} | {} |\n", k.key(), k.unit, default_text(k),
                     bounds, k.samplable() ? "yes" : "no", k.description);
  }
  return s;
}

}  // namespace sabat::flight
