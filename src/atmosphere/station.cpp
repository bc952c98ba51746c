#include "sabat/atmosphere/station.hpp"

#include <fmt/format.h>
#include <GeographicLib/Geodesic.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <iterator>

namespace sabat::atmosphere {

namespace {

struct Entry {
  int wmo;
  double lat, lon;
};

// {WMO number, latitude, longitude}, sorted by number.
constexpr Entry kStations[] = {
#include "wmo_stations.inc"
};

}  // namespace

std::optional<StationPosition> wmo_station_position(int wmo_number) {
  const auto it = std::lower_bound(std::begin(kStations), std::end(kStations), wmo_number,
                                   [](const Entry& e, int w) { return e.wmo < w; });
  if (it == std::end(kStations) || it->wmo != wmo_number) return std::nullopt;
  return StationPosition{it->lat, it->lon};
}

void complete_station_position(Sounding& s) {
  if (!std::isnan(s.lat_deg) && !std::isnan(s.lon_deg)) return;
  const std::string& id = s.station_id;
  if (id.size() != 5 ||
      !std::all_of(id.begin(), id.end(), [](unsigned char c) { return std::isdigit(c) != 0; }))
    return;
  const auto pos = wmo_station_position(std::stoi(id));
  if (!pos) return;
  s.lat_deg = pos->lat_deg;
  s.lon_deg = pos->lon_deg;
  s.warnings.push_back(fmt::format(
      "{}: station {} position {:.4f} N {:.4f} E taken from the IGRA2 station list (not in the "
      "file)",
      s.source, id, pos->lat_deg, pos->lon_deg));
}

double distance_km(double lat1_deg, double lon1_deg, double lat2_deg, double lon2_deg) {
  double s12 = 0.0;
  GeographicLib::Geodesic::WGS84().Inverse(lat1_deg, lon1_deg, lat2_deg, lon2_deg, s12);
  return s12 / 1000.0;
}

}  // namespace sabat::atmosphere
