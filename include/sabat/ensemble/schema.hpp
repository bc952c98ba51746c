#pragma once
// The one output schema of the per-member results and of the statistics that
// ensemble files (docs/output-ensemble.md) and launch-window files
// (docs/output-window.md) share.
//
// Each dataset is described once, in a table:
//   * kMemberFields: the per-member summary values, every double of a
//     member's result with its dataset name, CF units and long name. It
//     drives the member datasets of both file kinds (write_members), the
//     packed member images of a distributed run (run_buffer.cpp) and,
//     through the attributes the writer stores, the Python reader
//     (scripts/sabatplot). A new summary value is added here, once.
//   * member_columns(): the members' integer and string datasets.
//   * kGridSeries x kGridMembers x kGridStatistics: the time-grid statistics
//     of /timeseries (ensemble and window files); the series themselves are
//     kSeriesColumns (runner.hpp), which also gives /tracks.
//   * distribution_datasets(): each scalar output's /distributions/<key>.
//   * landing_datasets(): the landing zone (/landing).
// The tables drive the writers, the generated tables of
// docs/output-ensemble.md (test EnsembleDatasets.DocsTablesAreTheGeneratedOnes)
// and, through the units and long_name attributes they write, sabat-plot.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/runner.hpp"

namespace sabat::io {
class H5Location;
//! The launch site of a flight configuration as scalar datasets of `g`
//! (latitude_deg, longitude_deg, elevation_m, time_unix; attribute time): the
//! "launch_site" group of every output file kind (flight, ensemble, window).
void write_launch_site(const H5Location& g, const flight::FlightConfig& cfg);
}  // namespace sabat::io

namespace sabat::ensemble {

//! One per-member summary value: a double of the flight summary or of the member record.
struct MemberField {
  const char* name;                                  //!< dataset name in members/
  const char* units;                                 //!< CF / UDUNITS units
  const char* long_name;                             //!< CF long_name
  double flight::FlightSummary::*summary = nullptr;  //!< the value, when in the flight summary
  double MemberRecord::*record = nullptr;            //!< the value, when in the record itself
};

//! CF units of times since the Unix epoch.
inline constexpr const char* kUnixTimeUnits = "seconds since 1970-01-01T00:00:00Z";

namespace member_fields_detail {
using FS = flight::FlightSummary;
using MR = MemberRecord;
inline constexpr MemberField kTable[] = {
    {"sounding_time_unix", kUnixTimeUnits, "nominal time of the member's sounding (UTC)", nullptr,
     &MR::sounding_time_unix},
    {"launch_time_unix", kUnixTimeUnits, "launch time (sounding time + launch.time_offset_s)",
     nullptr, &MR::launch_time_unix},
    {"weather_member", "1",
     "forecast-ensemble member flown (number / perturbationNumber; NaN: a sounding)", nullptr,
     &MR::weather_member},
    {"weather_cycle_unix", kUnixTimeUnits,
     "forecast cycle (reference time) flown, when [weather] selects cycles (else NaN)", nullptr,
     &MR::weather_cycle_unix},
    {"float_reached_s", "s", "time of full inflation since launch (NaN: never)",
     &FS::float_reached_s},
    {"float_altitude_m", "m", "time-mean altitude over the float phase", &FS::float_altitude_m},
    {"float_duration_s", "s", "full inflation until 1 km below it (or the end)",
     &FS::float_duration_s},
    {"ceiling_m", "m", "highest altitude", &FS::ceiling_m},
    {"ceiling_s", "s", "time of the highest altitude since launch", &FS::ceiling_s},
    {"max_ascent_speed_mps", "m/s", "maximum vertical speed before float",
     &FS::max_ascent_speed_mps},
    {"flight_time_s", "s", "until landing or the time limit", &FS::flight_time_s},
    {"final_altitude_m", "m", "altitude at the end of the flight", &FS::final_altitude_m},
    {"final_lat_deg", "degrees_north", "final latitude (WGS84)", &FS::final_lat_deg},
    {"final_lon_deg", "degrees_east", "final longitude (WGS84)", &FS::final_lon_deg},
    {"landing_lat_deg", "degrees_north", "landing latitude (on the ground only, else NaN)",
     &FS::landing_lat_deg},
    {"landing_lon_deg", "degrees_east", "landing longitude (on the ground only, else NaN)",
     &FS::landing_lon_deg},
    {"landing_distance_km", "km", "geodesic distance launch -> landing (on the ground only)",
     nullptr, &MR::landing_distance_km},
    {"final_distance_km", "km", "geodesic distance launch -> final position", nullptr,
     &MR::final_distance_km},
    {"landing_gshhg_level", "1",
     "GSHHG level at the landing point: 0 ocean, 1 land, 2 lake, 3 island in a lake, 4 pond "
     "(NaN: not on the ground or no shoreline file, statistics.gshhg)",
     nullptr, &MR::landing_gshhg_level},
    {"vented_gas_kg", "kg", "gas vented through the ducts", &FS::vented_gas_kg},
    {"valved_gas_kg", "kg", "gas released through the apex valve", &FS::valved_gas_kg},
    {"ballast_dropped_kg", "kg", "ballast dropped", &FS::ballast_dropped_kg},
    {"launch_gas_mass_kg", "kg", "helium at launch", &FS::launch_gas_mass_kg},
    {"free_lift", "1", "free lift at launch as a fraction of the gross weight", &FS::free_lift},
    {"max_above_data_top_m", "m", "how far above the atmosphere data's top the flight went",
     &FS::max_above_data_top_m},
    {"max_below_data_bottom_m", "m", "how far below the atmosphere data's bottom the flight went",
     &FS::max_below_data_bottom_m},
    {"launch_cd", "1",
     "drag coefficient at launch, at the terminal ascent speed balancing the free lift",
     &FS::launch_cd},
    {"launch_ascent_speed_mps", "m/s",
     "terminal ascent speed at launch (drag balances the free lift in still air)",
     &FS::launch_ascent_speed_mps},
    {"drag_floor_time_s", "s",
     "time with the relative speed below drag.u_floor_mps (uncapped variable model only)",
     &FS::drag_floor_time_s},
    {"launch_below_terrain_m", "m",
     "how far the launch site lies below the weather model's terrain (0: on or above it)",
     &FS::launch_below_terrain_m},
    {"outside_grid_s", "s",
     "time outside the gridded weather's grid or region, edge values held (0: never)",
     &FS::outside_grid_s},
    {"left_grid_s", "s", "first time outside the gridded weather's grid or region (NaN: never)",
     &FS::left_grid_s},
};
}  // namespace member_fields_detail
inline constexpr const auto& kMemberFields = member_fields_detail::kTable;
inline constexpr std::size_t kNumMemberFields = std::size(kMemberFields);

//! The number of kMemberFields that live in the flight summary.
constexpr std::size_t summary_field_count() {
  std::size_t n = 0;
  for (const MemberField& f : kMemberFields) n += f.summary != nullptr ? 1 : 0;
  return n;
}

//! The value of a field of a member.
inline double field_value(const MemberField& f, const MemberRecord& m) {
  return f.summary != nullptr ? m.summary.*(f.summary) : m.*(f.record);
}
inline double& field_ref(const MemberField& f, MemberRecord& m) {
  return f.summary != nullptr ? m.summary.*(f.summary) : m.*(f.record);
}

//! The table entry of a name, nullptr when none.
const MemberField* find_member_field(std::string_view name);

//! One integer or string dataset of /members beside kMemberFields (the
//! flags, counts and status of each member), in output order.
struct MemberColumn {
  const char* name;
  const char* units;
  const char* long_name;
  std::int64_t (*integer)(const MemberRecord&) = nullptr;  //!< an int64 dataset
  std::string (*text)(const MemberRecord&) = nullptr;      //!< else a string dataset
};
//! The long name of the status_code datasets: "0 landed, 1 cut_down, ..."
//! (flight::kFlightStatuses, code = the enum's value).
const char* status_code_long_name();

//! id, sounding_index, kept, failed, rejected, status_code, status, message, steps,
//! rhs_evaluations.
std::span<const MemberColumn> member_columns();

//! The members group: the coordinate `member`, every member_columns() and
//! kMemberFields dataset, the sampled parameters
//! (parameter_names/units/distributions, sampled [member][parameter]); the
//! group attributes "fields", "field_units" and "field_long_names" list the
//! kMemberFields datasets. Dimensions: member, parameter.
void write_members(const io::H5Location& g, const EnsembleRun& r,
                   const std::vector<UncertainParameter>& uncertain);

//! The coordinate variables `time` (grid_t_s, s since launch) and `percentile` [%].
void write_time_coordinates(const io::H5Location& g, const std::vector<double>& grid_t_s,
                            const std::vector<double>& percentiles);

//! The long-name tails of the two kinds of time-grid statistics.
inline constexpr char kAloft[] = "over the kept members aloft";
inline constexpr char kAllHeld[] =
    "over all kept members, those on the ground held at their landing altitude with vertical "
    "speed 0";

//! The two member sets of the time-grid statistics (docs/output-ensemble.md,
//! "/timeseries"): the members aloft, and all kept members with those on the
//! ground held there (kSeriesColumns::held_at).
struct GridMembers {
  const char* suffix;           //!< after the series name: "" or "_all"
  const char* over;             //!< long-name tail
  bool held;                    //!< members on the ground held there; _min and _max written
  const char* count_name;       //!< the dataset of the members with a value
  const char* count_long_name;  //!< its long name (ensemble files add " at each grid point")
};
inline constexpr GridMembers kGridMembers[] = {
    {"", kAloft, false, "n_aloft", "kept members still aloft"},
    {"_all", kAllHeld, true, "n_all", "kept members aloft or on the ground (the *_all statistics)"},
};

//! A member series on the time grid (kSeriesColumns, on_grid) and where
//! EnsembleStatistics keeps its statistics over each kGridMembers set.
struct GridSeries {
  Series series;
  GridStats EnsembleStatistics::*stats[std::size(kGridMembers)];
};
inline constexpr GridSeries kGridSeries[] = {
    {Series::Altitude, {&EnsembleStatistics::altitude, &EnsembleStatistics::altitude_all}},
    {Series::VUp, {&EnsembleStatistics::v_up, &EnsembleStatistics::v_up_all}},
};

//! One statistic of a grid series over a member set: dataset
//! <series><suffix>_<name>, long name "<quantity>: <phrase> <over>".
enum class GridStat { Mean, Std, MeanMcse, Min, Max, Percentiles, PercentilesMcse };
struct GridStatistic {
  GridStat stat;
  const char* name;
  const char* phrase;
  bool held_only;   //!< only over the held set (GridMembers::held)
  bool percentile;  //!< one value per percentile (dimension percentile last)
  bool value;       //!< a value of the quantity (carries its CF standard_name)
  bool window;      //!< also in the window file's /timeseries
};
inline constexpr GridStatistic kGridStatistics[] = {
    {GridStat::Mean, "mean", "mean", false, false, true, true},
    {GridStat::Std, "std", "sample standard deviation (n - 1)", false, false, false, true},
    {GridStat::MeanMcse, "mean_mcse", "Monte Carlo standard error of the mean, std / sqrt(n) (iid)",
     false, false, false, false},
    {GridStat::Min, "min", "minimum", true, false, true, true},
    {GridStat::Max, "max", "maximum", true, false, true, true},
    {GridStat::Percentiles, "percentiles", "percentiles", false, true, true, true},
    {GridStat::PercentilesMcse, "percentiles_mcse",
     "Monte Carlo standard error of each percentile (order-statistic 95 % interval / (2 x "
     "1.96); NaN: too few members)",
     false, true, false, false},
};

//! The dataset name and long name of a statistic of a grid series over a member set.
std::string grid_dataset_name(const SeriesColumn& c, const GridMembers& m, const GridStatistic& st);
std::string grid_long_name(const SeriesColumn& c, const GridMembers& m, const GridStatistic& st);

//! The values of a statistic at each grid point (a percentile statistic:
//! [time][percentile] row-major, n_pct per point).
std::vector<double> grid_values(const GridStats& s, GridStat stat, std::size_t n_pct);

//! The time-grid statistics of every kGridSeries over every kGridMembers
//! set: the coordinates time and percentile, t_s, percentiles, each
//! kGridStatistics dataset (percentile ones [time][percentile], compressed),
//! the counts (n_aloft, n_all). Dimensions: time, percentile.
void write_timeseries(const io::H5Location& g, const std::vector<double>& grid_t_s,
                      const std::vector<double>& percentiles, const EnsembleStatistics& s);

//! One dataset of /distributions/<key>, in output order: a scalar or a
//! vector along `percentile`, in the key's units (or "1"), its long name a
//! template with {key} (the output), {method} (how mean_mcse was found) and
//! {cv_note} (why the control-variate mean does not apply).
struct DistributionDataset {
  const char* name;
  bool dimensionless;  //!< units "1" instead of the key's
  const char* long_name;
  double (*scalar)(const ScalarStats&, const ScalarErrors&) = nullptr;  //!< a scalar dataset
  const std::vector<double>& (*values)(const ScalarStats&, const ScalarErrors&) = nullptr;
};
std::span<const DistributionDataset> distribution_datasets();

//! /distributions: the coordinate `percentile` and `percentiles`, and one
//! group per scalar output (EnsembleStatistics::scalar_names) with its
//! `percentile` coordinate, every distribution_datasets() row and the
//! attribute long_name (the output's kMemberFields long name).
void write_distributions(const io::H5Location& g, const EnsembleStatistics& s,
                         const std::vector<double>& percentiles);

//! What a /landing dataset is computed from.
struct LandingView {
  const LandingZone& zone;
  const LandingErrors& errors;
};

//! One dataset of /landing, in output order: a scalar, a coordinate
//! variable, or an array along `dims` (comma-separated; 2-D row-major).
struct LandingDataset {
  const char* name;
  const char* units;
  const char* long_name;
  const char* dims;                                             //!< "" for a scalar
  double (*scalar)(const LandingView&) = nullptr;               //!< a scalar dataset
  std::vector<double> (*values)(const LandingView&) = nullptr;  //!< else an array
  bool coordinate = false;  //!< a coordinate variable (dims = its name)
};
//! The datasets of /landing (write_landing; docs/output-ensemble.md).
std::span<const LandingDataset> landing_datasets();
//! The dimensions of a landing dataset (its comma-separated `dims`; none for a scalar).
std::vector<std::string> landing_dims(const LandingDataset& d);
//! The length of dimension `dim` of the 2-d landing datasets: the cells of
//! grid_north or grid_east, else 2 (axis, axis2: east, north).
std::size_t landing_dim_size(std::string_view dim, const LandingZone& z);

//! The landing zone: every landing_datasets() row. Dimensions: landing,
//! ellipse, axis/axis2 (east, north), cep_bound, grid_north, grid_east,
//! grid_north_edge, grid_east_edge.
void write_landing(const io::H5Location& g, const LandingZone& z);

//! The /tracks datasets of a run (the track series of kSeriesColumns) with
//! the coordinates member and time and t_s.
void write_tracks(const io::H5Location& g, const EnsembleRun& r,
                  const std::vector<double>& track_t_s);

//! The markdown tables of docs/output-ensemble.md: "members", "timeseries",
//! "distributions", "landing" or "tracks", and of docs/output-window.md:
//! "window_timeseries" (between <!-- datasets:NAME begin (generated) -->
//! and <!-- datasets:NAME end -->).
std::string datasets_markdown(std::string_view table);

//! The centres of the cells between consecutive edges.
std::vector<double> cell_centres(const std::vector<double>& edges);

}  // namespace sabat::ensemble
