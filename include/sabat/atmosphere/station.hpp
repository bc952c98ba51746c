#pragma once
// Where a sounding was launched from: the station position a file carries
// (Wyoming station block, Wyoming CSV columns, IGRA2 header) or, when it
// carries none (the Wyoming tables re-saved as CSV, e.g. the Ny-Alesund
// archive) and its station id is a WMO number, the position in the IGRA2
// station list (NOAA NCEI, soundings/igra2_docs/igra2-station-list.txt,
// compiled in by scripts/make_station_table.py).

#include <optional>

#include "sabat/atmosphere/sounding.hpp"

namespace sabat::atmosphere {

struct StationPosition {
  double lat_deg;  //!< [deg] north positive
  double lon_deg;  //!< [deg] east positive
};

//! Position of the WMO-numbered station in the IGRA2 station list, if listed.
std::optional<StationPosition> wmo_station_position(int wmo_number);

//! When s has no position and its station id is a 5-digit WMO number listed
//! in the IGRA2 station list: sets s.lat_deg and s.lon_deg from the list and
//! adds a warning saying so. Otherwise leaves s as it is.
void complete_station_position(Sounding& s);

//! [km] geodesic distance on the WGS84 ellipsoid (GeographicLib).
double distance_km(double lat1_deg, double lon1_deg, double lat2_deg, double lon2_deg);

}  // namespace sabat::atmosphere
