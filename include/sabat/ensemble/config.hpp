#pragma once
// EnsembleConfig: what an ensemble file (docs/ensemble-file.md) defines, and
// its strict TOML reader. Every error (unknown key, wrong type, impossible
// distribution, empty date selection, a folder without soundings) is an
// InputError "FILE:LINE: key = value: what", raised before any flight runs.

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "sabat/core/keys.hpp"
#include "sabat/ensemble/distribution.hpp"
#include "sabat/flight/config.hpp"

namespace sabat::ensemble {

enum class SoundingSourceKind { Folder, Glob, File };
inline constexpr std::array<EnumName<SoundingSourceKind>, 3> kSoundingSourceKinds = {{
    {SoundingSourceKind::Folder, "folder", "every sounding file of a folder"},
    {SoundingSourceKind::Glob, "glob", "the files a pattern matches"},
    {SoundingSourceKind::File, "file", "one file"},
}};
enum class DrawMode { Each, Random };
inline constexpr std::array<EnumName<DrawMode>, 2> kDrawModes = {{
    {DrawMode::Each, "each", "every matching sounding in turn"},
    {DrawMode::Random, "random", "a random matching sounding per member"},
}};

//! Where the soundings come from and which dates are used. Empty lists mean
//! "any". A sounding is selected when its nominal UTC time matches every list.
struct SoundingSelection {
  SoundingSourceKind kind = SoundingSourceKind::Folder;
  std::filesystem::path path;  //!< folder, glob pattern (wildcards in the file name) or file
  std::string path_text;       //!< as written in the ensemble file (messages)
  std::vector<int> years, months, days, hours;
  DrawMode draw = DrawMode::Each;  //!< each: member m flies date m mod n_dates
  //! [m] soundings whose T/p data end below this geometric height are
  //! excluded (with a warning naming them); NaN: no threshold
  double min_top_m = flight::kUnset;
};

//! The weather draw of an ensemble whose flight has [atmosphere] model =
//! "grid" ([weather], docs/ensemble-file.md). Each member flies one
//! combination of (forecast cycle, launch time, forecast member). Empty
//! lists mean "every one in the data", except the time lists: all empty,
//! the launch time is the flight's; any given, the launch times are the
//! dataset's valid times that match every list, and each listed value
//! must be matched by at least one of them (a missing download is an error).
struct WeatherSelection {
  std::vector<int> years, months, days, hours;  //!< valid times to launch at
  std::vector<int> members;                     //!< number / perturbationNumber
  std::vector<double> cycles_unix;  //!< [s] reference times (GRIB dataDate/dataTime); empty: any
  DrawMode draw = DrawMode::Each;   //!< each: member m flies combination m mod n
  std::size_t line = 0;             //!< line of [weather] (messages), 0 when absent
  //! Whether any time list is given (the launch times are then valid times).
  bool selects_times() const {
    return !years.empty() || !months.empty() || !days.empty() || !hours.empty();
  }
};

//! How a member's uniforms are made ([sampling], docs/ensemble-file.md).
enum class SamplingMethod { Random, Sobol };
inline constexpr std::array<EnumName<SamplingMethod>, 2> kSamplingMethods = {{
    {SamplingMethod::Random, "random", ""},
    {SamplingMethod::Sobol, "sobol", ""},
}};
struct SamplingConfig {
  //! random: each uniform from its own Philox stream (rng.hpp); sobol: the
  //! weather draw and the parameters' uniforms are one scrambled Sobol'
  //! point (sobol.hpp), [soundings]/[weather] draw then ignored.
  SamplingMethod method = SamplingMethod::Random;
  std::int64_t replicates = 16;  //!< sobol: independent scramblings, member m in m mod R
};

struct StatisticsConfig {
  double grid_step_s = 60.0;  //!< [s] common time grid (also the trajectory output interval)
  std::vector<double> percentiles = {5.0, 16.0, 50.0, 84.0, 95.0};  //!< [%]
  //! [s] members that land on their own (no cut-down) before this flight time
  //! are excluded from the statistics (paper: 10 h); a member ended by its own
  //! cut-down is always kept. NaN (default) or 0 keeps all.
  double discard_landed_before_s = flight::kUnset;
  double max_failed_fraction = 0.5;  //!< [-] the run fails (exit 1) above this fraction
  double landing_cell_km = 10.0;     //!< [km] landing-probability grid cell
  bool tracks = false;               //!< store decimated per-member tracks
  //! GSHHG shoreline file judging land or sea at each landing
  //! (members/landing_gshhg_level); "auto" (default): the intermediate file
  //! of Debian's gmt-gshhg-low when installed, else none; "": none.
  std::string gshhg = "auto";
  double track_step_s = 600.0;      //!< [s] track decimation
  bool compare_with_paper = false;  //!< print the SABAT paper's numbers side by side
  //! [-] physical range of a member's launch C_d (FlightSummary::launch_cd):
  //! a member outside it flies but is rejected (not kept, not failed, the
  //! reason in its message). 0.2: a smooth sphere in the drag crisis
  //! (Achenbach 1972) has less drag than any balloon; 1.6: the saturation of
  //! the Fitz 1974 wind-tunnel data (drag.cd_max). docs/physics.md §4.
  double launch_cd_min = 0.2;
  double launch_cd_max = 1.6;
};

struct UncertainParameter {
  std::string name;  //!< flight-file key (parameters.hpp)
  int id = 0;        //!< fixed parameter id (RNG stream)
  std::string unit;
  Distribution distribution;
  //! Parameters with the same non-empty deviate share one uniform draw per
  //! member (the RNG stream of the group's lowest id): each sits at the same
  //! quantile of its own distribution (rank correlation 1). Used to sample
  //! the drag fit as one curve inside its band (docs/physics.md §4).
  std::string deviate;
};

struct EnsembleConfig {
  std::filesystem::path source;  //!< the ensemble file (empty if built from text)
  std::string text;              //!< its full text (echoed into the output)
  std::string name;
  flight::FlightConfig flight;        //!< base flight (launch time replaced per member)
  std::filesystem::path flight_file;  //!< when given by reference
  SoundingSelection soundings;        //!< the sounding draw (a flight through soundings)
  WeatherSelection weather;           //!< the gridded weather draw (a flight through a grid)
  std::int64_t members = 100;
  std::uint64_t seed = 1;
  double duration_s = 36000.0;  //!< [s] flight duration limit (termination.max_flight_time_s)
  StatisticsConfig statistics;
  SamplingConfig sampling;
  std::vector<UncertainParameter> uncertain;
  std::vector<std::string> warnings;  //!< raised while reading (deprecated names), with file:line

  //! The discard threshold with its default resolved [s].
  double discard_before_s() const;
};

//! Reads an ensemble file; relative paths are relative to its folder.
EnsembleConfig load_ensemble_file(const std::filesystem::path& path);
//! Called on the flight once it is read (by reference or inline) and
//! before anything that depends on it is read: a caller's changes to it
//! (`sabat forecast` sets the fetched weather and the campaign's site).
using FlightAdjust = std::function<void(flight::FlightConfig&)>;

//! Same from text (source names the origin in messages).
EnsembleConfig parse_ensemble_toml(const std::string& text, const std::string& source,
                                   const std::filesystem::path& base_dir,
                                   const FlightAdjust& adjust_flight = {});

}  // namespace sabat::ensemble
