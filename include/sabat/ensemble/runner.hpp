#pragma once
// Runs an ensemble: prepares every input before the first flight (sounding
// dates, one shared immutable atmosphere per date), then flies the members in
// an OpenMP parallel loop (schedule(dynamic)): one result slot per member,
// each member inside its own try/catch ending with a status and a message.
// Nothing a member does depends on the thread that runs it (rng.hpp), and
// statistics (statistics.hpp) are computed after the loop in member order,
// so the results are bitwise identical for any thread count.
//
// Memory per member: its record (MemberRecord: scalars, status message,
// sampled values); its altitude and vertical speed on the common time grid
// as floats (plus the decimated track when asked) stay in memory only while
// they total at most RunOptions::spill_above_bytes, and go to a scratch file
// beyond (scratch.hpp), from which the statistics read them in blocks of
// grid times. The full trajectory is dropped as soon as it has been sampled.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sabat/atmosphere/atmosphere.hpp"
#include "sabat/ensemble/catalog.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/scratch.hpp"
#include "sabat/ensemble/spread_split.hpp"
#include "sabat/ensemble/statistics.hpp"
#include "sabat/ensemble/statistics_mcse.hpp"
#include "sabat/flight/flight.hpp"

namespace sabat::geo {
class Shoreline;
}

namespace sabat::ensemble {

//! A date whose sounding could not be used (excluded from the draw).
struct ExcludedSounding {
  SoundingDate date;
  std::string reason;
};

//! Everything resolved before the first flight runs.
struct PreparedEnsemble {
  EnsembleConfig config;
  std::vector<SoundingDate> dates;  //!< usable dates, in time order: what members draw from
  std::vector<std::shared_ptr<const atmosphere::Atmosphere>> atmospheres;  //!< per date
  std::vector<ExcludedSounding> excluded;
  std::vector<std::string> warnings;
  std::vector<double> grid_t_s;   //!< [s] 0, step, ..., >= duration
  std::vector<double> track_t_s;  //!< [s] when tracks are on
  //! Judges land or sea at each landing (statistics.gshhg); null: not judged.
  std::shared_ptr<const geo::Shoreline> shoreline;
};

//! Resolves the sounding dates and loads each distinct sounding once. Dates
//! whose sounding is unusable are excluded with a warning naming the file;
//! InputError when none is left (or on any ensemble-file error).
//! A flight through a gridded dataset instead loads the dataset once per
//! cycle of [weather] and makes one draw per (cycle, launch time, member),
//! in that order: the launch times are the selected valid times (or the
//! flight's launch time), the members those listed (or every one in the
//! data). A listed member, cycle, year, month, day or hour that the data
//! does not hold is an InputError naming it.
PreparedEnsemble prepare_ensemble(EnsembleConfig config);

//! A gridded ensemble's draws at one launch time (a window candidate):
//! every (cycle, forecast member) of [weather] launched at t, the time
//! lists of [weather] aside. InputError when t is outside the data.
PreparedEnsemble grid_ensemble_at(const PreparedEnsemble& base, double launch_time_unix);
//! The valid times of a gridded ensemble's datasets (all its cycles), ascending;
//! empty through soundings.
std::vector<double> grid_valid_times(const PreparedEnsemble& p);

//! One member's result slot.
struct MemberRecord {
  std::int64_t id = 0;
  std::int64_t date_index = -1;                //!< into PreparedEnsemble::dates (-1: none)
  double sounding_time_unix = flight::kUnset;  //!< [s]
  double launch_time_unix = flight::kUnset;    //!< [s]
  double weather_member = flight::kUnset;      //!< grid: forecast member flown (NaN: soundings)
  double weather_cycle_unix = flight::kUnset;  //!< [s] grid: forecast cycle flown (NaN: any)
  flight::FlightSummary summary;               //!< status and message included
  bool failed = true;                          //!< no usable flight (input or numerical failure)
  bool kept = false;                           //!< enters the statistics
  //! flew, but its launch C_d is outside [statistics.launch_cd_min, launch_cd_max]:
  //! not kept, not failed; summary.message says why
  bool rejected = false;
  double landing_distance_km = flight::kUnset;  //!< [km] launch -> landing (on the ground only)
  double final_distance_km = flight::kUnset;    //!< [km] launch -> final position
  //! GSHHG level at the landing point (0 ocean, 1 land, 2 lake, 3 island in
  //! a lake, 4 pond); NaN when not on the ground or not judged.
  double landing_gshhg_level = flight::kUnset;
  std::vector<double> sampled;  //!< per uncertain parameter, in file order
};

//! The member's flight configuration (base + date + sampled values) and the
//! sampled values: a pure function of (config, dates, member id).
flight::FlightConfig member_config(const PreparedEnsemble& p, std::int64_t member,
                                   std::int64_t* date_index, std::vector<double>* sampled);

//! The configuration of a draw given explicitly: weather `date_index` of
//! PreparedEnsemble::dates and one value per uncertain parameter (file
//! order), applied as member_config applies its samples (InputError naming
//! `member` and the parameter when a value is outside its key's bounds).
flight::FlightConfig draw_config(const PreparedEnsemble& p, std::size_t date_index,
                                 const std::vector<double>& values, std::int64_t member);

struct EnsembleRun;

//! Members' series of more than this many bytes in all go to a scratch file.
inline constexpr std::size_t kSpillAboveBytes = std::size_t{8} << 20;
//! What compute_statistics holds of the grid series at a time.
inline constexpr std::size_t kStatisticsBlockBytes = std::size_t{8} << 20;

struct RunOptions {
  int threads = 0;  //!< 0: OpenMP default
  //! Run only this member (replay); the result then holds one member.
  std::optional<std::int64_t> only_member;
  //! Run only members [first_member, first_member + member_count) (one
  //! process's block of a distributed run); member_count < 0: through the
  //! last member. Members keep their ids, so a block's records equal the
  //! same slots of the full run. Ignored with only_member.
  std::int64_t first_member = 0;
  std::int64_t member_count = -1;
  //! Called now and then from one thread with (done, total).
  std::function<void(std::int64_t, std::int64_t)> progress;
  //! When set, replaces member_config: the configuration member `id` flies,
  //! with its date index and sampled values (the tracker's particles,
  //! track/tracker.hpp). Must be a pure function of id.
  std::function<flight::FlightConfig(std::int64_t id, std::int64_t* date_index,
                                     std::vector<double>* sampled)>
      member_config;
  //! When set, each member's flight is abandoned as soon as this returns
  //! true for its trajectory so far (flight::SimulationOptions::abandon;
  //! the tracker's early rejection). Called from the member's thread only.
  std::function<bool(std::int64_t id, const flight::Trajectory&)> abandon;
  //! The trajectory given to abandon holds every column (temperatures, gas,
  //! ...; the tracker's temperature terms), not only the kinematic ones.
  bool full_trajectory = false;
  //! Test hook: members whose id is listed throw inside their slot.
  std::vector<std::int64_t> inject_failure;
  //! Members finished by an earlier, interrupted run (checkpoint.hpp):
  //! a member found here (by id) is copied into its slot instead of flown.
  //! Its grid and track sizes must be the run's.
  const EnsembleRun* done = nullptr;
  //! Called with each member flown by this run, as a one-member run, from
  //! the thread that flew it (concurrently: the callee synchronises). An
  //! exception stops the run (members not yet started are not flown) and is
  //! rethrown by run_ensemble after the loop.
  std::function<void(const EnsembleRun&)> on_member;
  //! When the run's series (members x (2 grid + 3 track points) floats)
  //! exceed this many bytes, they go to a scratch file (SeriesScratch) in
  //! scratch_dir instead of memory; 0: always.
  std::size_t spill_above_bytes = kSpillAboveBytes;
  //! Where the scratch file goes; empty: the system's temporary directory.
  std::filesystem::path scratch_dir;
  //! When set and true (from any thread), members not yet started are not
  //! flown and run_ensemble throws Cancelled once the members in flight
  //! are done: the same stop as a failing on_member.
  const std::atomic<bool>* cancel = nullptr;
};

struct EnsembleRun {
  std::vector<MemberRecord> members;  //!< in member order
  std::size_t n_grid = 0;
  std::vector<float> altitude_m;  //!< [m] [member][grid], NaN once not aloft
  std::vector<float> v_up_mps;    //!< [m/s] [member][grid]
  std::size_t n_track = 0;
  std::vector<float> track_lat_deg, track_lon_deg, track_alt_m;  //!< [member][track]
  //! When set, the series are in this file instead (the five vectors above
  //! are empty): the record of member slot i holds altitude and v_up
  //! [n_grid], then track latitude, longitude and altitude [n_track].
  //! read_series and write_member_series work either way.
  std::shared_ptr<const SeriesScratch> scratch;
  int threads = 1;
  double wall_s = 0.0;  //!< [s] of the parallel loop

  //! Floats of one member's series: n_grid per grid series, n_track per
  //! track series of kSeriesColumns (2 n_grid + 3 n_track).
  std::size_t record_floats() const;
};

//! A member's series, in the order of its record.
enum class Series { Altitude, VUp, TrackLat, TrackLon, TrackAlt };

//! One series of the members' records, described once: the run's buffer
//! that holds it for every member, its axis and what it is. The table
//! drives the record layout (offsets, lengths, the buffers' sizes and
//! copies, the packed member images of run_buffer.cpp), the /tracks
//! datasets and the names of the /timeseries statistics (schema.hpp,
//! kGridSeries). A new series is a Series value, a buffer of EnsembleRun,
//! and one row here (the runner samples its trajectory column into it).
struct SeriesColumn {
  Series series;
  std::vector<float> EnsembleRun::*values;          //!< [member][point]
  std::vector<double> flight::Trajectory::*source;  //!< the trajectory column it samples
  bool on_grid;               //!< on the statistics' time grid (else on the track's)
  const char* name;           //!< dataset in /tracks; on the grid: the /timeseries prefix
  const char* units;          //!< UDUNITS
  const char* long_name;      //!< of the dataset (on the grid: of the quantity)
  const char* standard_name;  //!< CF standard name ("" when none applies)
  //! On the grid: the value a member that ended on the ground is held at
  //! after its flight time (the *_all statistics); nullptr: 0.
  double flight::FlightSummary::*held_at = nullptr;
};

inline constexpr SeriesColumn kSeriesColumns[] = {
    {Series::Altitude, &EnsembleRun::altitude_m, &flight::Trajectory::altitude_m, true, "altitude",
     "m", "altitude", "height_above_reference_ellipsoid", &flight::FlightSummary::final_altitude_m},
    {Series::VUp, &EnsembleRun::v_up_mps, &flight::Trajectory::v_up_mps, true, "v_up", "m/s",
     "vertical speed", ""},
    {Series::TrackLat, &EnsembleRun::track_lat_deg, &flight::Trajectory::lat_deg, false, "lat_deg",
     "degrees_north", "latitude [member][point], NaN once ended", "latitude"},
    {Series::TrackLon, &EnsembleRun::track_lon_deg, &flight::Trajectory::lon_deg, false, "lon_deg",
     "degrees_east", "longitude [member][point]", "longitude"},
    {Series::TrackAlt, &EnsembleRun::track_alt_m, &flight::Trajectory::altitude_m, false,
     "altitude_m", "m", "altitude [member][point]", "height_above_reference_ellipsoid"},
};

static_assert(
    [] {
      for (std::size_t i = 0; i < std::size(kSeriesColumns); ++i)
        if (static_cast<std::size_t>(kSeriesColumns[i].series) != i) return false;
      return true;
    }(),
    "kSeriesColumns is in the order of Series");

//! The row of a series (the table is in the order of Series).
constexpr const SeriesColumn& series_column(Series s) {
  return kSeriesColumns[static_cast<std::size_t>(s)];
}
//! Values [first, first + n) of series `s` of member slot `slot` into `out`
//! (from memory or the scratch file; RunError on a scratch read failure).
void read_series(const EnsembleRun& r, std::size_t slot, Series s, std::size_t first, std::size_t n,
                 float* out);
//! All of series `s` of every member, [member][point], as doubles (the writer's form).
std::vector<double> series_doubles(const EnsembleRun& r, Series s);
//! The record of member slot `slot` (record_floats() values, in the order of
//! Series) into `record`: what write_member_series stores.
void read_member_series(const EnsembleRun& r, std::size_t slot, float* record);
//! Stores the record of member slot `slot` (record_floats() values, in the
//! order of Series). Thread-safe for distinct slots. RunError on a scratch
//! write failure (a full disk).
void write_member_series(EnsembleRun& r, std::size_t slot, const float* record);
//! Sizes the run for `members` slots of n_grid and n_track points, NaN
//! series: in memory, or in a new scratch file when `spill_above_bytes` is
//! exceeded (RunOptions).
void allocate_series(EnsembleRun& r, std::size_t members, std::size_t n_grid, std::size_t n_track,
                     std::size_t spill_above_bytes, const std::filesystem::path& scratch_dir);

//! Linear interpolation of y(t) (t ascending) at tq; NaN outside [t.front(),
//! t.back()]: how a member's trajectory becomes its grid series.
double interp_linear(const std::vector<double>& t, const std::vector<double>& y, double tq);

EnsembleRun run_ensemble(const PreparedEnsemble& p, const RunOptions& options = {});

//! Static block `part` of `parts` over n members: {first, count}, blocks
//! contiguous in member order, sizes differing by at most one.
struct MemberBlock {
  std::int64_t first = 0;
  std::int64_t count = 0;
};
MemberBlock member_block(std::int64_t n, int parts, int part);

//! The scalar outputs that get distributions and sensitivities.
inline constexpr const char* kScalarKeys[] = {"float_altitude_m",     "float_reached_s",
                                              "max_ascent_speed_mps", "float_duration_s",
                                              "final_altitude_m",     "landing_distance_km"};
double scalar_value(const MemberRecord& m, std::string_view key);

struct EnsembleStatistics {
  std::size_t n_members = 0, n_kept = 0, n_failed = 0, n_discarded = 0;
  std::size_t n_rejected = 0;  //!< launch C_d outside the physical range (not in n_discarded)
  //! Members that flew (not failed) and rose above their atmosphere data's
  //! top (max_above_data_top_m > 0), and by how much over those members [m].
  std::size_t n_above_top = 0;
  double above_top_max_m = 0.0, above_top_mean_m = 0.0;
  //! Members that flew with time at the drag floor (drag_floor_time_s > 0), and how long [s].
  std::size_t n_at_drag_floor = 0;
  double drag_floor_max_s = 0.0, drag_floor_mean_s = 0.0;
  //! Members that flew and left the gridded weather's grid or region
  //! (outside_grid_s > 0: edge values held), and how long they were outside [s].
  std::size_t n_left_grid = 0;
  double outside_grid_max_s = 0.0, outside_grid_mean_s = 0.0;
  //! Members that flew launched below the weather model's terrain, and the largest depth [m].
  std::size_t n_below_terrain = 0;
  double below_terrain_max_m = 0.0;
  GridStats altitude, v_up;  //!< over kept members; altitude.n = members aloft
  //! Over every kept member at every grid time: a member that ended on the
  //! ground (landed, cut down) is held there after its flight time, at its
  //! final (landing) altitude with vertical speed 0, so that no statistic
  //! shows an altitude no member had at that time (the percentiles, min and
  //! max lie within the members' values). altitude_all.n = members with a
  //! value (aloft or on the ground).
  GridStats altitude_all, v_up_all;
  std::vector<std::string> scalar_names;
  std::vector<ScalarStats> scalars;  //!< over kept members, per scalar_names
  //! Their Monte Carlo errors (statistics_mcse.hpp), per scalar_names: the
  //! mean's stratified by the weather draw when `draw = "each"` assigned the
  //! draws, iid otherwise; the control variates are the sampled parameters.
  std::vector<ScalarErrors> scalar_errors;
  LandingZone landing;           //!< over all non-failed members that ended on the ground
  LandingErrors landing_errors;  //!< Monte Carlo errors of `landing`
  //! Of those landings, how many were judged against the shoreline
  //! (statistics.gshhg), and how many of them are on land (GSHHG level 1 or
  //! 3) and at sea (level 0; lakes are neither).
  std::size_t n_landings_judged = 0, n_landed_on_land = 0, n_landed_at_sea = 0;
  ProportionError land_fraction;  //!< n_landed_on_land of n_landings_judged, with its errors
  //! Spearman rho [parameter][output], outputs: float_altitude_m, float_duration_s,
  //! landing_distance_km; over kept members (landing: members on the ground).
  std::vector<std::string> sensitivity_outputs;
  std::vector<double> spearman;
  std::vector<std::int64_t> spearman_n;
  //! Weather vs physics split (spread_split.hpp) over the members grouped by
  //! weather_draw(): of split_names over the kept members (landing distance:
  //! the members on the ground, as for the sensitivities), of the landing
  //! points (as `landing`) and of the final positions of the kept members.
  std::vector<std::string> split_names;
  std::vector<VarianceSplit> split;
  PositionSplit landing_split, final_split;
  std::size_t final_n = 0;  //!< kept members with a final position
};

//! The member's weather draw, the label the spread split groups by: its
//! sounding date, or its (cycle, valid time, forecast member) through a
//! gridded dataset (PreparedEnsemble::dates index).
std::int64_t weather_draw(const MemberRecord& m);

//! The statistics of a run. The grid statistics read the kept members'
//! series in blocks of grid times of at most `block_bytes` (members x block
//! x 4 bytes; at least one grid time): the result does not depend on it.
EnsembleStatistics compute_statistics(const PreparedEnsemble& p, const EnsembleRun& r,
                                      std::size_t block_bytes = kStatisticsBlockBytes);

}  // namespace sabat::ensemble
