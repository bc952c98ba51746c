#include "sabat/flight/sounding_checks.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "sabat/atmosphere/station.hpp"
#include "sabat/core/error.hpp"

namespace sabat::flight {

void check_sounding_for_launch(const FlightConfig& config, const atmosphere::Sounding& sounding,
                               atmosphere::SoundingProfile& profile) {
  const AtmosphereConfig& a = config.atmosphere;
  const LaunchConfig& l = config.launch;
  const std::string& file = sounding.source;
  const std::string station = sounding.station_id.empty() ? "(unknown)" : sounding.station_id;

  // Station distance.
  if (std::isnan(sounding.lat_deg) || std::isnan(sounding.lon_deg)) {
    profile.add_warning(fmt::format(
        "{}: the position of station {} is unknown: its distance to the launch site is not checked",
        file, station));
  } else {
    const double d = atmosphere::distance_km(sounding.lat_deg, sounding.lon_deg, l.latitude_deg,
                                             l.longitude_deg);
    const std::string what = fmt::format(
        "station {} at {:.2f} N {:.2f} E is {:.0f} km from the launch site at {:.2f} N "
        "{:.2f} E",
        station, sounding.lat_deg, sounding.lon_deg, d, l.latitude_deg, l.longitude_deg);
    if (d > a.station_max_distance_km) {
      throw InputError(fmt::format(
          "{}: {}: beyond atmosphere.station_max_distance_km = {:g} (expected a sounding near the "
          "launch site; raise the key to fly it anyway)",
          file, what, a.station_max_distance_km));
    }
    if (d > a.station_warn_distance_km) {
      profile.add_warning(
          fmt::format("{}: {} (more than atmosphere.station_warn_distance_km = {:g})", file, what,
                      a.station_warn_distance_km));
    }
  }

  // Gap between the launch site (or the ground, when lower) and the data's bottom.
  const double ground = std::isnan(l.ground_elevation_m)
                            ? l.elevation_m
                            : std::min(l.elevation_m, l.ground_elevation_m);
  const double gap = profile.bottom_m() - ground;
  if (gap > a.max_gap_below_m) {
    throw InputError(fmt::format(
        "{}: the data start at {:.0f} m, {:.0f} m above the launch site ({:.0f} m): beyond "
        "atmosphere.max_gap_below_m = {:g} (expected a sounding that starts near the ground)",
        file, profile.bottom_m(), gap, ground, a.max_gap_below_m));
  }
  // A gap of a few tens of metres is the difference between the station's
  // and the launch pad's elevation, or a dropped surface level: the
  // extension over 50 m changes p by 0.6 % at most and is not worth a
  // warning (the flight's max_below_data_bottom_m still reports it).
  constexpr double kWarnGapBelowM = 50.0;
  if (gap > kWarnGapBelowM) {
    profile.add_warning(fmt::format(
        "{}: the data start at {:.0f} m, {:.0f} m above the launch site: the air below is the "
        "USSA-1976-shaped extension (flagged as extrapolated)",
        file, profile.bottom_m(), gap));
  }
}

std::unique_ptr<atmosphere::SoundingProfile> make_sounding_profile(const FlightConfig& config,
                                                                   atmosphere::Sounding s) {
  const double station_lat = s.lat_deg;
  if (std::isnan(s.lat_deg)) s.lat_deg = config.launch.latitude_deg;
  auto profile = std::make_unique<atmosphere::SoundingProfile>(s, config.atmosphere.above_top);
  s.lat_deg = station_lat;
  const std::size_t n_warnings = s.warnings.size();
  atmosphere::complete_station_position(s);
  for (std::size_t i = n_warnings; i < s.warnings.size(); ++i) profile->add_warning(s.warnings[i]);
  check_sounding_for_launch(config, s, *profile);
  return profile;
}

}  // namespace sabat::flight
