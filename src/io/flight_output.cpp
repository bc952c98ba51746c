#include "sabat/io/flight_output.hpp"

#include <unistd.h>

#include <cmath>
#include <fstream>

#include <fmt/format.h>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/core/version.hpp"
#include "sabat/io/hdf5.hpp"
#include "sabat/io/output_file.hpp"

namespace sabat::io {

namespace {
nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
}  // namespace

nlohmann::json summary_json(const flight::FlightSummary& s) {
  nlohmann::json j;
  j["status"] = std::string(flight::to_string(s.status));
  j["message"] = s.message;
  j["float_reached_s"] = num(s.float_reached_s);
  j["float_altitude_m"] = num(s.float_altitude_m);
  j["float_duration_s"] = num(s.float_duration_s);
  j["ceiling_m"] = num(s.ceiling_m);
  j["max_ascent_speed_mps"] = num(s.max_ascent_speed_mps);
  j["flight_time_s"] = num(s.flight_time_s);
  j["final_altitude_m"] = num(s.final_altitude_m);
  j["landing_lat_deg"] = num(s.landing_lat_deg);
  j["landing_lon_deg"] = num(s.landing_lon_deg);
  j["launch_gas_mass_kg"] = num(s.launch_gas_mass_kg);
  j["free_lift"] = num(s.free_lift);
  j["vented_gas_kg"] = num(s.vented_gas_kg);
  j["ballast_dropped_kg"] = num(s.ballast_dropped_kg);
  j["max_above_data_top_m"] = num(s.max_above_data_top_m);
  j["max_below_data_bottom_m"] = num(s.max_below_data_bottom_m);
  j["launch_below_terrain_m"] = num(s.launch_below_terrain_m);
  j["outside_grid_s"] = num(s.outside_grid_s);
  j["left_grid_s"] = num(s.left_grid_s);
  return j;
}

void write_launch_site(const H5Location& g, const flight::FlightConfig& cfg) {
  g.write_scalar("latitude_deg", cfg.launch.latitude_deg, "degrees_north",
                 "launch-site latitude (WGS84)");
  g.write_scalar("longitude_deg", cfg.launch.longitude_deg, "degrees_east",
                 "launch-site longitude (WGS84)");
  g.write_scalar("elevation_m", cfg.launch.elevation_m, "m",
                 "launch-site altitude above mean sea level");
  g.write_scalar("time_unix", cfg.launch.time_unix, "seconds since 1970-01-01T00:00:00Z",
                 "launch time (UTC) of the flight configuration");
  g.attribute("time", iso8601(cfg.launch.time_unix));
}

void write_flight_h5(const std::filesystem::path& path, const flight::FlightConfig& cfg,
                     const flight::FlightResult& r, const std::string& atmosphere_description,
                     const std::string& command_line,
                     const std::vector<atmosphere::SoundingUse>& soundings) {
  H5OutputFile f(path);
  f.attribute("file_type", std::string(kFlightFileType));
  f.attribute("format_version", kFlightFormatVersion);
  f.attribute("sabat_version", std::string(kVersion));
  f.attribute("git_describe", std::string(kGitDescribe));
  f.attribute("command_line", command_line);
  f.attribute("name", cfg.name);
  f.attribute("atmosphere", atmosphere_description);
  f.attribute("launch_time", iso8601(cfg.launch.time_unix));
  f.attribute("Conventions", std::string(kConventions));
  f.attribute("config_file", cfg.source.string());
  f.attribute("config_toml", flight::to_toml(cfg));
  if (cfg.atmosphere.model == flight::AtmosphereModel::Sounding)
    f.attribute("sounding_file", cfg.atmosphere.sounding_file.string());
  {
    H5Group g = f.group("launch_site");
    write_launch_site(g, cfg);
  }
  if (!soundings.empty()) {
    H5Group g = f.group("soundings");
    std::vector<std::string> files;
    std::vector<double> times, w;
    for (const atmosphere::SoundingUse& u : soundings) {
      files.push_back(u.file);
      times.push_back(u.time_unix);
    }
    // Weights at launch: linear in time between consecutive nominal times.
    for (std::size_t k = 0; k < soundings.size(); ++k) {
      const double t = cfg.launch.time_unix;
      double x = 0.0;
      if (soundings.size() == 1 || (k == 0 && t <= times[0]) ||
          (k + 1 == soundings.size() && t >= times[k]))
        x = 1.0;
      else if (k + 1 < soundings.size() && t >= times[k] && t < times[k + 1])
        x = (times[k + 1] - t) / (times[k + 1] - times[k]);
      else if (k > 0 && t > times[k - 1] && t < times[k])
        x = (t - times[k - 1]) / (times[k] - times[k - 1]);
      w.push_back(x);
    }
    g.attribute("description", std::string(cfg.atmosphere.blend_in_time
                                               ? "the soundings the flight blended linearly in time"
                                               : "the sounding the flight used"));
    g.write("file", files, "sounding file", {"sounding"});
    g.write("time_unix", times, "seconds since 1970-01-01T00:00:00Z",
            "nominal time (UTC) of each sounding", {"sounding"});
    g.write("weight_at_launch", w, "1",
            "weight of each sounding at the launch (linear in time along the flight)",
            {"sounding"});
  }

  const flight::Trajectory& t = r.trajectory;
  // CF time: seconds since the launch (xarray decodes it to dates).
  const std::string time_units = std::isfinite(cfg.launch.time_unix)
                                     ? "seconds since " + iso8601(cfg.launch.time_unix)
                                     : std::string("s");
  {
    H5Group g = f.group("trajectory");
    g.attribute(
        "description",
        std::string(
            "flight state sampled every integrator.output_interval_s, plus the final point"));
    g.write_coordinate("time", t.t_s, time_units, "time since launch");
    g.attribute_of("time", "standard_name", "time");
    g.attribute_of("time", "axis", "T");
    const Dims time{"time"};
    g.write("latitude", t.lat_deg, "degrees_north", "WGS84 geodetic latitude", time);
    g.write("longitude", t.lon_deg, "degrees_east", "WGS84 longitude, east positive, (-180, 180]",
            time);
    g.write("altitude", t.altitude_m, "m", "geometric altitude (height above the WGS84 ellipsoid)",
            time);
    g.write("v_east", t.v_east_mps, "m/s", "velocity over ground, east component", time);
    g.write("v_north", t.v_north_mps, "m/s", "velocity over ground, north component", time);
    g.write("v_up", t.v_up_mps, "m/s", "vertical velocity", time);
    g.write("gas_mass", t.gas_mass_kg, "kg", "lifting-gas (helium) mass", time);
    g.write("gas_temperature", t.gas_temperature_K, "K", "lifting-gas temperature", time);
    g.write("film_temperature", t.film_temperature_K, "K", "balloon film temperature", time);
    g.write("air_temperature", t.air_temperature_K, "K", "air temperature at the balloon", time);
    g.write("air_pressure", t.air_pressure_Pa, "Pa", "air pressure at the balloon", time);
    g.write("air_density", t.air_density_kgm3, "kg/m^3", "air density at the balloon", time);
    g.write("volume", t.volume_m3, "m^3", "gas volume (0 under the parachute)", time);
    g.write("cd", t.cd, "1",
            "drag coefficient (per-axis: vertical axis); under the parachute: C_d A in m^2", time);
    g.write("ballast", t.ballast_kg, "kg", "ballast on board", time);
    g.write("vented_gas", t.vented_kg, "kg", "cumulative gas vented through the ducts", time);
    g.write("sun_elevation", t.sun_elevation_deg, "degree",
            "geometric solar elevation (no refraction)", time);
    for (const auto& [ds, standard] : {std::pair<const char*, const char*>{"latitude", "latitude"},
                                       {"longitude", "longitude"},
                                       {"altitude", "height_above_reference_ellipsoid"},
                                       {"air_temperature", "air_temperature"},
                                       {"air_pressure", "air_pressure"},
                                       {"air_density", "air_density"},
                                       {"sun_elevation", "solar_elevation_angle"}})
      g.attribute_of(ds, "standard_name", standard);
  }
  {
    H5Group g = f.group("events");
    std::vector<std::string> kind;
    std::vector<double> te, la, lo, al, va;
    for (const auto& e : r.events) {
      kind.push_back(e.kind);
      te.push_back(e.t_s);
      la.push_back(e.lat_deg);
      lo.push_back(e.lon_deg);
      al.push_back(e.altitude_m);
      va.push_back(e.value);
    }
    const Dims event{"event"};
    g.write("kind", kind,
            "event kind (launch, full_inflation, ceiling, ballast_*, valve_*, float_end, cut_down, "
            "landing, time_limit)",
            event);
    g.write("time", te, time_units, "time since launch", event);
    g.write("latitude", la, "degrees_north", "WGS84 latitude", event);
    g.write("longitude", lo, "degrees_east", "WGS84 longitude", event);
    g.write("altitude", al, "m", "geometric altitude", event);
    g.write("value", va, "1",
            "kind-dependent: ballast mass dropped (kg) for ballast_drop, rule index for "
            "ballast_start/stop",
            event);
  }
  {
    H5Group g = f.group("summary");
    const nlohmann::json j = summary_json(r.summary);
    g.attribute("status", std::string(flight::to_string(r.summary.status)));
    g.attribute("message", r.summary.message);
    g.attribute("json", j.dump(2));
    const auto& s = r.summary;
    auto sc = [&](const char* name, double v, const char* units, const char* desc) {
      g.write_scalar(name, std::isfinite(v) ? v : std::nan(""), units, desc);
    };
    sc("float_reached", s.float_reached_s, "s", "time of full inflation (NaN: never)");
    sc("float_altitude", s.float_altitude_m, "m",
       "time-mean altitude from full inflation until 1 km below it");
    sc("float_duration", s.float_duration_s, "s",
       "from full inflation until 1 km below its altitude, or the end");
    sc("ceiling", s.ceiling_m, "m", "highest altitude");
    sc("max_ascent_speed", s.max_ascent_speed_mps, "m/s",
       "highest vertical speed before full inflation");
    sc("flight_time", s.flight_time_s, "s", "until landing or the time limit");
    sc("final_altitude", s.final_altitude_m, "m", "altitude at the end");
    sc("landing_latitude", s.landing_lat_deg, "degrees_north", "NaN unless on the ground");
    sc("landing_longitude", s.landing_lon_deg, "degrees_east", "NaN unless on the ground");
    sc("launch_gas_mass", s.launch_gas_mass_kg, "kg", "helium at launch");
    sc("free_lift", s.free_lift, "1", "free lift at launch / gross mass");
    sc("max_above_data_top", s.max_above_data_top_m, "m",
       "how far above the atmosphere data's top the flight went");
    sc("max_below_data_bottom", s.max_below_data_bottom_m, "m",
       "how far below the atmosphere data's bottom the flight went");
    sc("launch_below_terrain", s.launch_below_terrain_m, "m",
       "how far the launch site lies below the weather model's terrain (0: on or above it)");
    sc("outside_grid", s.outside_grid_s, "s",
       "time outside the gridded weather's grid or region, edge values held");
    sc("left_grid", s.left_grid_s, "s",
       "first time outside the gridded weather's grid or region (NaN: never)");
  }
  f.commit();
}

void write_flight_csv(const std::filesystem::path& path, const flight::FlightResult& r) {
  const flight::Trajectory& t = r.trajectory;
  std::string out =
      "time_s,latitude_deg,longitude_deg,altitude_m,v_east_mps,v_north_mps,v_up_mps,gas_mass_kg,"
      "gas_temperature_K,film_temperature_K,air_temperature_K,air_pressure_Pa,air_density_kgm3,"
      "volume_m3,cd,ballast_kg,vented_gas_kg,sun_elevation_deg\n";
  for (std::size_t i = 0; i < t.size(); ++i) {
    out += fmt::format(
        "{:.3f},{:.6f},{:.6f},{:.2f},{:.4f},{:.4f},{:.4f},{:.4f},{:.3f},{:.3f},{:.3f},{:.4g},{:.6g}"
        ",{:.1f},{:.5f},{:.3f},{:.4f},{:.3f}\n",
        t.t_s[i], t.lat_deg[i], t.lon_deg[i], t.altitude_m[i], t.v_east_mps[i], t.v_north_mps[i],
        t.v_up_mps[i], t.gas_mass_kg[i], t.gas_temperature_K[i], t.film_temperature_K[i],
        t.air_temperature_K[i], t.air_pressure_Pa[i], t.air_density_kgm3[i], t.volume_m3[i],
        t.cd[i], t.ballast_kg[i], t.vented_kg[i], t.sun_elevation_deg[i]);
  }
  write_output_text(path, out);
}

}  // namespace sabat::io
