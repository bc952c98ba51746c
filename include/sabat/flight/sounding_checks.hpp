#pragma once
// Whether a sounding may stand for the air at a launch site: the station's
// distance from the launch ([atmosphere] station_warn_distance_km,
// station_max_distance_km) and the gap between the launch site and the
// data's bottom ([atmosphere] max_gap_below_m). Beyond a limit: InputError
// naming the sounding file, the key, the value and what was found; within
// it but not exact: a warning on the profile (a gap below the data, a
// distant or unknown station position).

#include <memory>

#include "sabat/atmosphere/profile.hpp"
#include "sabat/atmosphere/sounding.hpp"
#include "sabat/flight/config.hpp"

namespace sabat::flight {

void check_sounding_for_launch(const FlightConfig& config, const atmosphere::Sounding& sounding,
                               atmosphere::SoundingProfile& profile);

//! The profile of one sounding for the launch of `config`, checked as above.
//! A sounding without a station latitude (the Ny-Alesund CSV layout) is
//! converted to geometric heights at the launch latitude; for the distance
//! check its position is taken from the IGRA2 station list when its id is a
//! listed WMO number (atmosphere/station.hpp).
std::unique_ptr<atmosphere::SoundingProfile> make_sounding_profile(const FlightConfig& config,
                                                                   atmosphere::Sounding s);

}  // namespace sabat::flight
