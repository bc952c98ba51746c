#pragma once
// WindowConfig: what a window file (docs/window-file.md) defines, and its
// strict TOML reader.
//
// A window file is an ensemble file (docs/ensemble-file.md: flight,
// soundings, members, seed, statistics, uncertain parameters, read by the
// ensemble reader itself) plus two window tables: [candidates] (the launch
// times to compare) and [mission] (requirements, areas, thresholds). Every
// error (unknown key, wrong type, a threshold outside [0, 1], a GeoJSON file
// that is malformed or holds an unclosed ring, candidates without any
// sounding) is an InputError "FILE:LINE: key = value: what", raised before
// any flight runs.

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "sabat/ensemble/config.hpp"
#include "sabat/geo/gshhg.hpp"
#include "sabat/geo/polygon.hpp"

namespace sabat::window {

//! The failures a candidate is judged on, in table order.
enum class Risk { FloatTooLow, FloatTooShort, OutsideRecovery, AtSea, ForbiddenZone, TooFar };
inline constexpr std::size_t kNumRisks = 6;
inline constexpr std::array<const char*, kNumRisks> kRiskNames = {
    "float_too_low", "float_too_short", "outside_recovery", "at_sea", "forbidden_zone", "too_far"};

//! How the probability is compared with its threshold.
enum class GoRule {
  Estimate,  //!< the point estimate k/n must be below the threshold
  Upper,     //!< the upper end of the 95 % Wilson interval must be below it (more cautious)
};
inline constexpr std::array<EnumName<GoRule>, 2> kGoRules = {{
    {GoRule::Estimate, "estimate", "the estimate below the threshold"},
    {GoRule::Upper, "upper", "the upper 95 % Wilson bound below the threshold"},
}};

struct Mission {
  double min_float_altitude_m = 0.0;    //!< [m] float (time-mean) altitude must reach this
  double min_float_duration_s = 0.0;    //!< [s] float must last this long
  double flight_time_s = 36000.0;       //!< [s] cut-down at this flight time
  double descent_allowance_s = 7200.0;  //!< [s] simulated after the cut-down for the descent
  double parachute_cd_area_m2 = flight::kUnset;  //!< [m^2] NaN: the flight file's
  std::vector<geo::Area> recovery;               //!< empty: anywhere is a recovery area
  std::vector<std::string> recovery_files;
  bool recovery_on_land = true;  //!< the recovery area counts only on land (GSHHG)
  std::vector<geo::Area> forbidden;
  std::vector<std::string> forbidden_files;
  double max_landing_distance_km = flight::kUnset;  //!< [km] NaN: no limit
  std::filesystem::path gshhg_file = geo::kDefaultGshhgFile;
  std::shared_ptr<const geo::Shoreline> shoreline;                        //!< loaded by the reader
  std::array<double, kNumRisks> threshold{0.1, 0.1, 0.1, 0.1, 0.1, 0.1};  //!< [-] per risk
  GoRule go_rule = GoRule::Estimate;
};

struct Candidates {
  std::vector<double> times_unix;              //!< [s] requested launch times, ascending, distinct
  double sounding_tolerance_s = 3.0 * 3600.0;  //!< [s] nearest sounding within this
  double step_h = 24.0;                        //!< [h] from/to: the step between candidates
  std::int64_t hour_utc = 12;                  //!< month: the hour (UTC) of each day
  //! the valid times of the ensemble's gridded dataset (those [weather]
  //! selects, else all); times_unix is filled by prepare_window
  bool valid_times = false;
  std::string description;  //!< how they were given (messages, output)
  int line = 0;             //!< of [candidates] in the file (messages)
};

struct WindowConfig {
  ensemble::EnsembleConfig ensemble;  //!< base ensemble (the launch time is set per candidate)
  Candidates candidates;
  Mission mission;
  std::string source;  //!< the window file
  std::string text;    //!< its full text
};

//! Reads a window file; relative paths are relative to its folder.
WindowConfig load_window_file(const std::filesystem::path& path);
//! Same from text (source names the origin in messages).
//! adjust_flight: as parse_ensemble_toml's.
WindowConfig parse_window_toml(const std::string& text, const std::string& source,
                               const std::filesystem::path& base_dir,
                               const ensemble::FlightAdjust& adjust_flight = {});

}  // namespace sabat::window
