#pragma once
// The one output schema of the per-member results and of the statistics that
// ensemble files (docs/output-ensemble.md) and launch-window files
// (docs/output-window.md) share.
//
// kMemberFields is the table of the per-member summary values: every double
// of a member's result with its dataset name, CF units and long name. It
// drives the member datasets of both file kinds (write_members), the packed
// member images of a distributed run (run_buffer.cpp) and, through the
// attributes the writer stores, the Python reader (scripts/sabatplot). A new
// summary value is added here, once.

#include <cstddef>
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

//! The members group: id, sounding_index, kept, failed, rejected, status_code,
//! status, message, steps, rhs_evaluations, every kMemberFields value, the sampled parameters
//! (parameter_names/units/distributions, sampled [member][parameter]); the
//! group attributes "fields", "field_units" and "field_long_names" list the
//! kMemberFields datasets. Dimensions: member, parameter.
void write_members(const io::H5Location& g, const EnsembleRun& r,
                   const std::vector<UncertainParameter>& uncertain);

//! The coordinate variables `time` (grid_t_s, s since launch) and `percentile` [%].
void write_time_coordinates(const io::H5Location& g, const std::vector<double>& grid_t_s,
                            const std::vector<double>& percentiles);

//! The long-name tails of the two kinds of time-grid statistics.
extern const char* const kAloft;    //!< over the kept members aloft
extern const char* const kAllHeld;  //!< over all kept members, landed ones held on the ground

//! The time-grid statistics of altitude and vertical speed: the coordinates
//! time and percentile, t_s, percentiles, <what>_mean, _std, _percentiles
//! [time][percentile] (compressed) over the members aloft, the same with
//! _min, _max as <what>_all_* over all kept members (landed ones held on the
//! ground), n_aloft, n_all. Dimensions: time, percentile.
void write_timeseries(const io::H5Location& g, const std::vector<double>& grid_t_s,
                      const std::vector<double>& percentiles, const EnsembleStatistics& s);

//! The landing zone: n, mean point, 2x2 covariance, 1/2/3-sigma ellipses,
//! CEP50/90, each landing in the local frame, the probability grid.
//! Dimensions: landing, ellipse, axis/axis2 (east, north), grid_north, grid_east,
//! grid_north_edge, grid_east_edge.
void write_landing(const io::H5Location& g, const LandingZone& z);

//! The centres of the cells between consecutive edges.
std::vector<double> cell_centres(const std::vector<double>& edges);

}  // namespace sabat::ensemble
