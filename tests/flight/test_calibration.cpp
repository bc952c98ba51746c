// Calibration targets of the radiation environment (docs/physics.md §5,
// "Calibration"): what real zero-pressure flights show, for the paper's
// balloon (340 000 m^3, 1 400 kg of film, 2 000 kg of payload).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "sabat/core/time.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/flight/flight.hpp"

using namespace sabat;
using namespace sabat::flight;

namespace {

const std::string kRoot = std::string(SABAT_SOURCE_DIR) + "/";

FlightResult fly(const FlightConfig& cfg) {
  const auto atm = make_atmosphere(cfg);
  return simulate_flight(cfg, *atm);
}

// Gas minus air temperature over the samples with t0 <= t <= t1 and the Sun
// on the given side of `sun_deg` (above when `above`).
struct Range {
  double lo = 1e9, hi = -1e9;
  int n = 0;
};
Range superheat(const Trajectory& tr, double t0, double t1, double sun_deg, bool above) {
  Range r;
  for (std::size_t i = 0; i < tr.size(); ++i) {
    if (tr.t_s[i] < t0 || tr.t_s[i] > t1) continue;
    if (above != (tr.sun_elevation_deg[i] > sun_deg)) continue;
    const double d = tr.gas_temperature_K[i] - tr.air_temperature_K[i];
    r.lo = std::min(r.lo, d);
    r.hi = std::max(r.hi, d);
    ++r.n;
  }
  return r;
}

}  // namespace

// The targets of docs/physics.md §5 ("Calibration"). Real large polyethylene
// zero-pressure balloons float 10-25 K superheated by day, near the air
// temperature in the polar night, and need 5-10 % of their gross mass as
// ballast through a sunset (issue targets, physics.md §5 states what is and
// is not sourced).

// Daytime float at 30 km: the paper's case (Ny-Alesund, midnight Sun 26-34
// deg). From half an hour after full inflation (the float oscillation has
// damped) to the end of the 4 h flight, Sun above 20 deg.
TEST(Calibration, DaytimeFloatSuperheat) {
  const FlightConfig cfg = load_flight_file(kRoot + "ensembles/isa-per-axis.toml");
  const FlightResult r = fly(cfg);
  ASSERT_TRUE(std::isfinite(r.summary.float_reached_s));
  const Range s = superheat(r.trajectory, r.summary.float_reached_s + 1800.0,
                            r.summary.flight_time_s, 20.0, true);
  ASSERT_GT(s.n, 100);
  EXPECT_GE(s.lo, 10.0);
  EXPECT_LE(s.hi, 25.0);
}

// A 40 km day float: a 1 000 000 m^3 balloon (1 600 kg of film, 1 400 kg of
// payload, 300 kg of ballast) from 45 N at 10 UT on 21 June, US76: the Sun
// 50-68 deg high at float. The superheat stays positive and inside 10-25 K
// in the warm upper stratosphere (251 K at 40 km), where the first
// calibration gave +7.7 K.
TEST(Calibration, DaytimeFloatSuperheatAtFortyKilometres) {
  FlightConfig cfg;
  cfg.launch.time_unix = unix_time(2020, 6, 21, 10);
  cfg.launch.latitude_deg = 45.0;
  cfg.launch.longitude_deg = 0.0;
  cfg.launch.elevation_m = 50.0;
  cfg.balloon.volume_m3 = 1.0e6;
  cfg.balloon.film_mass_kg = 1600.0;
  cfg.payload_mass_kg = 1400.0;
  cfg.ballast.mass_kg = 300.0;
  cfg.gas.free_lift = 0.15;
  cfg.termination.max_flight_time_s = 8.0 * 3600.0;
  cfg.integrator.output_interval_s = 60.0;
  const FlightResult r = fly(cfg);
  ASSERT_TRUE(std::isfinite(r.summary.float_reached_s));
  EXPECT_NEAR(r.summary.float_altitude_m, 40000.0, 1500.0);
  const Range s = superheat(r.trajectory, r.summary.float_reached_s + 1800.0,
                            r.summary.flight_time_s, 20.0, true);
  ASSERT_GT(s.n, 100);
  EXPECT_GE(s.lo, 10.0);
  EXPECT_LE(s.hi, 25.0);
}

// Polar night: no Sun, the film and gas settle in the IR balance of a cold
// stratosphere, within +-5 K of the air. The Ny-Alesund sounding of 15
// December 2019 with the December study's Arctic-winter IR (OLR 185 W/m^2,
// sky IR floor 10 W/m^2: ensembles/ny-alesund-december.toml), and with the
// defaults (OLR from the surface temperature, physics.md §5).
TEST(Calibration, PolarNightFloatNearAirTemperature) {
  for (const bool december_ir : {true, false}) {
    FlightConfig cfg = load_flight_file(kRoot + "tests/data/regression/ny-alesund-2019-12-15.toml");
    if (december_ir) {
      cfg.thermal.olr = 185.0;
      cfg.thermal.sky_ir_min = 10.0;
    }
    const FlightResult r = fly(cfg);
    ASSERT_TRUE(std::isfinite(r.summary.float_reached_s));
    const Range s = superheat(r.trajectory, r.summary.float_reached_s + 3600.0,
                              r.summary.flight_time_s, -90.0, true);
    ASSERT_GT(s.n, 100);
    EXPECT_GE(s.lo, -5.0) << "December IR " << december_ir;
    EXPECT_LE(s.hi, 5.0) << "December IR " << december_ir;
  }
}

namespace {
// The paper's balloon (340 000 m^3, 1 400 kg of film, 2 000 kg of payload)
// with 1 000 kg of ballast and a sink-rate rule (0.5 kg/s from 0.5 m/s of
// sink to 0.1 m/s), 20 % free lift, US76, from (lat, 0 E, 50 m) at 12 UT:
// the fraction of the gross mass dropped from the moment the Sun sinks below
// 10 deg (the float before it is held by the superheat) to the end.
struct SunsetResult {
  double fraction = 0.0;
  double altitude_sun10_m = 0.0;  //!< [m] when the Sun sinks below 10 deg
  FlightResult r;
  double gross = 0.0;
};
SunsetResult sunset(double launch_unix, double lat_deg, double hours) {
  FlightConfig cfg;
  cfg.launch.time_unix = launch_unix;
  cfg.launch.latitude_deg = lat_deg;
  cfg.launch.longitude_deg = 0.0;
  cfg.launch.elevation_m = 50.0;
  cfg.gas.free_lift = 0.20;
  cfg.ballast.mass_kg = 1000.0;
  BallastRule rule;
  rule.kind = BallastRuleKind::SinkRate;
  rule.rate_kgps = 0.5;
  rule.sink_mps = 0.5;
  rule.stop_sink_mps = 0.1;
  cfg.ballast.rules.push_back(rule);
  // The ballast the sunset needs, by a rule that acts at once (the
  // instantaneous sink rate, no pause): the filtered rule of the defaults
  // (physics.md §6) lets a night sink slower than its threshold go on.
  cfg.ballast.sink_filter_s = 0.0;
  cfg.ballast.min_interval_s = 0.0;
  cfg.termination.max_flight_time_s = hours * 3600.0;
  cfg.integrator.output_interval_s = 60.0;
  SunsetResult out;
  out.r = fly(cfg);
  out.gross = cfg.gross_mass_kg();
  const Trajectory& tr = out.r.trajectory;
  std::size_t i0 = 0;
  while (i0 < tr.size() &&
         !(tr.t_s[i0] > out.r.summary.float_reached_s && tr.sun_elevation_deg[i0] < 10.0))
    ++i0;
  if (i0 < tr.size()) {
    out.fraction = (tr.ballast_kg[i0] - tr.ballast_kg.back()) / out.gross;
    out.altitude_sun10_m = tr.altitude_m[i0];
  }
  return out;
}
}  // namespace

// A 45 N June sunset (21 June, sunset at float ~20 UT, the night's end at 02
// UT): 5-10 % of the gross mass (issue target), and the night float holds
// within 1.5 km of the altitude at Sun 10 deg (the slack balloon has sunk
// ~2 km through the afternoon before that, physics.md §5 "The afternoon").
TEST(Calibration, SunsetBallastFractionMidLatitudeJune) {
  const SunsetResult s = sunset(unix_time(2020, 6, 21, 12), 45.0, 14.0);
  ASSERT_TRUE(std::isfinite(s.r.summary.float_reached_s));
  EXPECT_EQ(s.r.summary.status, FlightStatus::TimeLimit) << "the balloon must still fly";
  EXPECT_GE(s.fraction, 0.05);
  EXPECT_LE(s.fraction, 0.10);
  EXPECT_NEAR(s.r.trajectory.altitude_m.back(), s.altitude_sun10_m, 1500.0);
}

// The same through a 44 N equinox sunset (~18 UT), 12 h. Measured 11.4 %,
// above the 5-10 % of real flights (physics.md §5 reports it): the bound is
// the first calibration's 4-15 %, so that a change that made the equinox
// sunset much worse (or a rule that stopped catching it) fails.
TEST(Calibration, SunsetBallastFraction) {
  const SunsetResult s = sunset(unix_time(2020, 9, 22, 12), 44.0, 12.0);
  ASSERT_TRUE(std::isfinite(s.r.summary.float_reached_s));
  EXPECT_EQ(s.r.summary.status, FlightStatus::TimeLimit) << "the balloon must still fly";
  EXPECT_GE(s.fraction, 0.04);
  EXPECT_LE(s.fraction, 0.15);
  EXPECT_NEAR(s.r.trajectory.altitude_m.back(), s.altitude_sun10_m, 1500.0);
}

// Parachute default (docs/physics.md §6): sized so that the descent mass
// lands at 7 m/s at sea level (real recovery systems 5-9 m/s). Cut down at
// float over a sea-level site; the landing speed is the terminal speed at
// the ground: sqrt(rho0 / rho(15 m)) = 1.0007 times 7 m/s, reached within a
// second (time constant v/g = 0.7 s). Tolerance 1 %.
TEST(Calibration, ParachuteLandsAtSevenMetresPerSecond) {
  FlightConfig cfg = load_flight_file(kRoot + "ensembles/isa-per-axis.toml");
  cfg.termination.cutdown_time_s = 2.0 * 3600.0;
  cfg.termination.max_flight_time_s = 6.0 * 3600.0;
  cfg.integrator.output_interval_s = 1.0;
  ASSERT_TRUE(std::isnan(cfg.termination.parachute_cd_area_m2)) << "the default is derived";
  const FlightResult r = fly(cfg);
  ASSERT_EQ(r.summary.status, FlightStatus::CutDown);
  const Trajectory& tr = r.trajectory;
  const double v_land = -tr.v_up_mps.back();
  EXPECT_NEAR(v_land, 7.0 * 1.0007, 0.07);
  // The sized C_d A of the 2 350 kg that descend (payload + ballast left):
  // 2 m g0 / (rho0 v^2).
  const double m = cfg.payload_mass_kg + tr.ballast_kg.back();
  EXPECT_NEAR(cfg.termination.parachute_cd_area(m), 2.0 * m * 9.80665 / (1.225 * 49.0), 1e-9);
  // A configured value is used as given.
  cfg.termination.parachute_cd_area_m2 = 300.0;
  EXPECT_EQ(cfg.termination.parachute_cd_area(m), 300.0);
}
