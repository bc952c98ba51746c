#include "sabat/window/keys.hpp"

#include "sabat/flight/keys.hpp"

namespace sabat::window {

namespace {

using C = WindowConfig;
using B = Bounds;
constexpr double kDay = 86400.0;

//! The row of risk R's threshold.
template <std::size_t R>
WindowKey threshold_key(std::string_view description) {
  return {"mission.thresholds",
          kRiskNames[R],
          "-",
          B::closed(0.0, 1.0),
          [](C& w) -> double& { return w.mission.threshold[R]; },
          description};
}

//! [candidates]: exactly one of the four forms (read by hand), then the tolerance.
std::vector<WindowKey> candidate_keys() {
  return {
      {"candidates",
       "times",
       "",
       {},
       std::monostate{},
       "launch times, ISO 8601 UTC (`\"2019-12-15T12:00:00Z\"`), each once",
       "",
       "-",
       "string or list of strings"},
      {"candidates",
       "from",
       "",
       {},
       std::monostate{},
       "first launch time (ISO 8601 UTC); with `to`: `from`, `from + step_h`, ... up to `to` "
       "inclusive",
       "",
       "-",
       "string"},
      {"candidates",
       "to",
       "",
       {},
       std::monostate{},
       "last launch time, not before `from`",
       "",
       "-",
       "string"},
      {"candidates", "step_h", "h", B::positive(8784.0), SABAT_SLOT(C, candidates.step_h),
       "step between `from` and `to` (at most 100 000 candidates)", "a leap year"},
      {"candidates",
       "month",
       "",
       {},
       std::monostate{},
       "`\"2019-12\"` (or a list): every day of the month at `hour_utc`",
       "",
       "-",
       "string or list of strings"},
      {"candidates", "hour_utc", "", B::closed(0.0, 23.0), SABAT_SLOT(C, candidates.hour_utc),
       "with `month`: the hour (UTC) of each day"},
      {"candidates",
       "valid_times",
       "",
       {},
       std::monostate{},
       "`true`, through a gridded dataset only: its valid times (those the ensemble's `[weather]` "
       "selects with `years`/`months`/`days`/`hours`, else every one)",
       "",
       "-",
       "boolean"},
      {"candidates", "sounding_tolerance_h", "h", B::closed(0.0, 24.0),
       SABAT_SLOT(C, candidates.sounding_tolerance_s),
       "a candidate flies the sounding of the archive nearest its time within this; candidates "
       "without one are skipped with a warning, none left is an error. Not with `valid_times`",
       "a sounding describes the air for hours; the sampled launch.time_offset_s that carries the "
       "difference is bounded to 2 days",
       "", "", 3600.0},
  };
}

//! [mission] and [mission.thresholds].
std::vector<WindowKey> mission_keys() {
  const flight::FlightKey& parachute = *flight::find_flight_key("termination.parachute_cd_area_m2");
  return {
      {"mission", "min_float_altitude_m", "m", B::closed(0.0, 6e4),
       SABAT_SLOT(C, mission.min_float_altitude_m),
       "the float (time-mean altitude over the float phase) must reach this; no float counts as "
       "too low",
       "above the highest balloon flight (53.7 km)"},
      {"mission", "min_float_duration_s", "s", B::nonnegative(60.0 * kDay),
       SABAT_SLOT(C, mission.min_float_duration_s),
       "the float (full inflation until 1 km below it, or the cut-down) must last this long",
       "longer than the longest balloon flights (~55 days)"},
      {"mission", "flight_time_s", "s", B::positive(60.0 * kDay),
       SABAT_SLOT(C, mission.flight_time_s),
       "cut-down at this flight time (`termination.cutdown_time_s`)", "as min_float_duration_s"},
      {"mission", "descent_allowance_s", "s", B::positive(kDay),
       SABAT_SLOT(C, mission.descent_allowance_s),
       "simulated after the cut-down for the parachute descent",
       "from 60 km under a parachute at ~5 m/s is ~3.5 h; a day is plenty"},
      {"mission", "parachute_cd_area_m2", parachute.unit, parachute.bounds,
       SABAT_SLOT(C, mission.parachute_cd_area_m2),
       "C_d A of the parachute, in place of the flight file's `termination.parachute_cd_area_m2`",
       parachute.bound_reason, "the flight file's"},
      {"mission",
       "recovery_area",
       "",
       {},
       std::monostate{},
       "GeoJSON file (or list): the payload must come down inside",
       "",
       "none",
       "string or list of strings"},
      {"mission",
       "recovery_on_land",
       "",
       {},
       SABAT_SLOT(C, mission.recovery_on_land),
       "the recovery area counts only on land (GSHHG level odd)"},
      {"mission",
       "forbidden_zones",
       "",
       {},
       std::monostate{},
       "GeoJSON file (or list): the payload must not come down inside",
       "",
       "none",
       "string or list of strings"},
      {"mission", "max_landing_distance_km", "km", B::positive(20040.0),
       SABAT_SLOT(C, mission.max_landing_distance_km), "geodesic distance launch -> landing",
       "half the Earth's circumference", "none"},
      {"mission",
       "gshhg",
       "",
       {},
       std::monostate{},
       "GMT binned GSHHG shorelines (Debian `gmt-gshhg-low`: `c` crude, `l` low, `i` "
       "intermediate, the default); a file that cannot be read is an error naming the key",
       "",
       "`/usr/share/gmt-gshhg/binned_GSHHS_i.nc`",
       "string"},
      {"mission",
       "go_rule",
       "",
       {},
       SABAT_ENUM_SLOT(C, mission.go_rule, kGoRules),
       "`\"estimate\"`: go when each probability k/n is below its threshold; `\"upper\"`: when "
       "the upper end of its 95 % Wilson interval is"},
      // [mission.thresholds]: the largest acceptable probability of each risk.
      threshold_key<0>("no float, or float altitude < `min_float_altitude_m`"),
      threshold_key<1>("no float, or float duration < `min_float_duration_s`"),
      threshold_key<2>("landing outside every recovery area (or at sea / in a lake with "
                       "`recovery_on_land`)"),
      threshold_key<3>("the landing point is ocean"),
      threshold_key<4>("landing inside a forbidden zone"),
      threshold_key<5>("landing distance > `max_landing_distance_km`"),
  };
}

std::vector<WindowKey> make_keys() {
  std::vector<WindowKey> k = candidate_keys();
  const std::vector<WindowKey> m = mission_keys();
  k.insert(k.end(), m.begin(), m.end());
  return k;
}

}  // namespace

std::span<const WindowKey> window_keys() {
  static const std::vector<WindowKey> keys = make_keys();
  return keys;
}

const WindowKey& window_key(std::string_view table, std::string_view key) {
  return io::find_key(window_keys(), table, key);
}

std::vector<std::string_view> window_key_tables() {
  return io::key_tables(window_keys());
}

std::string window_keys_markdown(std::string_view table) {
  return io::keys_markdown(window_keys(), table);
}

}  // namespace sabat::window
