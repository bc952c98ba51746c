#include "sabat/flight/datasets.hpp"

#include <array>

#include <fmt/format.h>

#include "sabat/core/error.hpp"

namespace sabat::flight {

namespace {

using T = Trajectory;

const std::array<TrajectoryColumn, 18> kTrajectoryColumns{{
    {&T::t_s, "time", "time_s", "s", "time since launch", "time", "{:.3f}"},
    {&T::lat_deg, "latitude", "latitude_deg", "degrees_north", "WGS84 geodetic latitude",
     "latitude", "{:.6f}"},
    {&T::lon_deg, "longitude", "longitude_deg", "degrees_east",
     "WGS84 longitude, east positive, (-180, 180]", "longitude", "{:.6f}"},
    {&T::altitude_m, "altitude", "altitude_m", "m",
     "geometric altitude (height above the WGS84 ellipsoid)", "height_above_reference_ellipsoid",
     "{:.2f}"},
    {&T::v_east_mps, "v_east", "v_east_mps", "m/s", "velocity over ground, east component", "",
     "{:.4f}"},
    {&T::v_north_mps, "v_north", "v_north_mps", "m/s", "velocity over ground, north component", "",
     "{:.4f}"},
    {&T::v_up_mps, "v_up", "v_up_mps", "m/s", "vertical velocity", "", "{:.4f}"},
    {&T::gas_mass_kg, "gas_mass", "gas_mass_kg", "kg", "lifting-gas (helium) mass", "", "{:.4f}"},
    {&T::gas_temperature_K, "gas_temperature", "gas_temperature_K", "K", "lifting-gas temperature",
     "", "{:.3f}"},
    {&T::film_temperature_K, "film_temperature", "film_temperature_K", "K",
     "balloon film temperature", "", "{:.3f}"},
    {&T::air_temperature_K, "air_temperature", "air_temperature_K", "K",
     "air temperature at the balloon", "air_temperature", "{:.3f}"},
    {&T::air_pressure_Pa, "air_pressure", "air_pressure_Pa", "Pa", "air pressure at the balloon",
     "air_pressure", "{:.4g}"},
    {&T::air_density_kgm3, "air_density", "air_density_kgm3", "kg/m^3",
     "air density at the balloon", "air_density", "{:.6g}"},
    {&T::volume_m3, "volume", "volume_m3", "m^3", "gas volume (0 under the parachute)", "",
     "{:.1f}"},
    {&T::cd, "cd", "cd", "1",
     "drag coefficient (per-axis: vertical axis); under the parachute: C_d A in m^2", "", "{:.5f}"},
    {&T::ballast_kg, "ballast", "ballast_kg", "kg", "ballast on board", "", "{:.3f}"},
    {&T::vented_kg, "vented_gas", "vented_gas_kg", "kg", "cumulative gas vented through the ducts",
     "", "{:.4f}"},
    {&T::sun_elevation_deg, "sun_elevation", "sun_elevation_deg", "degree",
     "geometric solar elevation (no refraction)", "solar_elevation_angle", "{:.3f}"},
}};

using S = FlightSummary;

const std::array<SummaryField, 18> kSummaryFields{{
    {&S::float_reached_s, "float_reached_s", "float_reached", "s",
     "full inflation; for a balloon that never fills, its level-off (the first turning point of "
     "its altitude); NaN: neither"},
    {&S::float_altitude_m, "float_altitude_m", "float_altitude", "m",
     "time-mean altitude from full inflation (or the level-off) until 1 km below the altitude "
     "it had then, or the end"},
    {&S::float_duration_s, "float_duration_s", "float_duration", "s", "that phase's length"},
    {&S::ceiling_m, "ceiling_m", "ceiling", "m", "highest altitude"},
    {&S::max_ascent_speed_mps, "max_ascent_speed_mps", "max_ascent_speed", "m/s",
     "highest vertical speed before full inflation"},
    {&S::flight_time_s, "flight_time_s", "flight_time", "s", "until landing or the time limit"},
    {&S::final_altitude_m, "final_altitude_m", "final_altitude", "m", "altitude at the end"},
    {&S::landing_lat_deg, "landing_lat_deg", "landing_latitude", "degrees_north",
     "NaN unless on the ground"},
    {&S::landing_lon_deg, "landing_lon_deg", "landing_longitude", "degrees_east",
     "NaN unless on the ground"},
    {&S::launch_gas_mass_kg, "launch_gas_mass_kg", "launch_gas_mass", "kg", "helium at launch"},
    {&S::free_lift, "free_lift", "free_lift", "1", "free lift at launch / gross mass"},
    {&S::vented_gas_kg, "vented_gas_kg", "vented_gas", "kg",
     "helium vented through the ducts over the flight"},
    {&S::ballast_dropped_kg, "ballast_dropped_kg", "ballast_dropped", "kg",
     "ballast dropped over the flight"},
    {&S::max_above_data_top_m, "max_above_data_top_m", "max_above_data_top", "m",
     "how far above the atmosphere data's top the flight went"},
    {&S::max_below_data_bottom_m, "max_below_data_bottom_m", "max_below_data_bottom", "m",
     "how far below the atmosphere data's bottom the flight went"},
    {&S::launch_below_terrain_m, "launch_below_terrain_m", "launch_below_terrain", "m",
     "how far the launch site lies below the weather model's terrain (0: on or above it)"},
    {&S::outside_grid_s, "outside_grid_s", "outside_grid", "s",
     "time outside the gridded weather's grid or region, edge values held"},
    {&S::left_grid_s, "left_grid_s", "left_grid", "s",
     "first time outside the gridded weather's grid or region (NaN: never)"},
}};

}  // namespace

std::span<const TrajectoryColumn> trajectory_columns() {
  return kTrajectoryColumns;
}

std::span<const SummaryField> summary_fields() {
  return kSummaryFields;
}

void Trajectory::reserve(std::size_t n) {
  for (const TrajectoryColumn& c : kTrajectoryColumns) (this->*c.member).reserve(n);
}

namespace {
using E = FlightEvent;
const EventField kEventFields[] = {
    {&E::t_s, "time", "s", "time since launch"},
    {&E::lat_deg, "latitude", "degrees_north", "WGS84 latitude"},
    {&E::lon_deg, "longitude", "degrees_east", "WGS84 longitude"},
    {&E::altitude_m, "altitude", "m", "geometric altitude"},
    {&E::value, "value", "1",
     "kind-dependent: ballast mass dropped (kg) for ballast_drop, rule index for "
     "ballast_start/stop"},
};
}  // namespace

std::span<const EventField> event_fields() {
  return kEventFields;
}

std::string datasets_markdown(std::string_view table) {
  std::string out;
  if (table == "trajectory") {
    out = "| dataset | CSV column | units | meaning | CF standard_name |\n|---|---|---|---|---|\n";
    for (const TrajectoryColumn& c : kTrajectoryColumns) {
      const std::string_view units = c.member == &T::t_s ? "seconds since <launch time>" : c.units;
      out += fmt::format("| `{}` | `{}` | {} | {} | {} |\n", c.name, c.csv_name, units, c.long_name,
                         c.standard_name.empty() ? "" : fmt::format("`{}`", c.standard_name));
    }
  } else if (table == "summary") {
    out = "| dataset | `--summary-json` key | units | meaning |\n|---|---|---|---|\n";
    for (const SummaryField& f : kSummaryFields)
      out += fmt::format("| `{}` | `{}` | {} | {} |\n", f.name, f.json_key, f.units, f.long_name);
  } else if (table == "events") {
    std::string kinds;
    for (const auto& k : kFlightEventKinds)
      kinds += fmt::format("{}`{}`", kinds.empty() ? "" : ", ", k.name);
    out = "| dataset | units | meaning |\n|---|---|---|\n";
    out += fmt::format("| `kind` | 1 | event kind: {} |\n", kinds);
    for (const EventField& f : kEventFields) {
      const std::string_view units = f.member == &E::t_s ? "seconds since <launch time>" : f.units;
      out += fmt::format("| `{}` | {} | {} |\n", f.name, units, f.long_name);
    }
  } else {
    throw InputError(fmt::format("no dataset table '{}' (trajectory, summary, events)", table));
  }
  return out;
}

}  // namespace sabat::flight
