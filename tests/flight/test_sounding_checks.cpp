// Whether a sounding may stand for the air at the launch site: station
// distance and the gap below the data (issue: a launch at 45 S flown through
// a Ny-Alesund sounding; a sounding starting at 20 km accepted for a launch
// at 16 m). References: the station positions of the IGRA2 station list and
// of the files, WGS84 geodesic distances (GeographicLib).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "sabat/atmosphere/profile.hpp"
#include "sabat/atmosphere/readers.hpp"
#include "sabat/atmosphere/station.hpp"
#include "sabat/core/error.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/flight/flight.hpp"

using namespace sabat;
namespace fs = std::filesystem;

namespace {

const fs::path kSnd = fs::path(SABAT_SOURCE_DIR) / "soundings";
const fs::path kNy = kSnd / "ny-alesund/ID_01004_201912151200.txt";

flight::FlightConfig flight_on(const fs::path& sounding, const std::string& extra_launch = "",
                               const std::string& extra_atm = "") {
  const std::string text = "[launch]\ntime = \"2019-12-15T12:00:00Z\"\n" + extra_launch +
                           "[atmosphere]\nmodel = \"sounding\"\nfile = \"" + sounding.string() +
                           "\"\n" + extra_atm +
                           "[gas]\nfree_lift = 0.22\n[termination]\nmax_flight_time_s = 1200.0\n";
  return flight::parse_flight_toml(text, "checks.toml", fs::temp_directory_path());
}

std::string atmosphere_error(const flight::FlightConfig& c) {
  try {
    flight::make_atmosphere(c);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool has(const std::vector<std::string>& w, const std::string& a, const std::string& b = "") {
  for (const auto& s : w)
    if (s.find(a) != std::string::npos && s.find(b) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(StationPosition, FromTheIgra2ListWhenTheFileHasNone) {
  // SVM00001004 NY-ALESUND II, 78.9233 N 11.9222 E (igra2-station-list.txt line 1956).
  const auto p = atmosphere::wmo_station_position(1004);
  ASSERT_TRUE(p.has_value());
  EXPECT_DOUBLE_EQ(p->lat_deg, 78.9233);
  EXPECT_DOUBLE_EQ(p->lon_deg, 11.9222);
  EXPECT_FALSE(atmosphere::wmo_station_position(99999).has_value());
  atmosphere::Sounding s = atmosphere::read_sounding_file(kNy).front();
  ASSERT_TRUE(std::isnan(s.lat_deg));  // the re-saved CSV carries no position
  atmosphere::complete_station_position(s);
  EXPECT_DOUBLE_EQ(s.lat_deg, 78.9233);
  EXPECT_TRUE(has(s.warnings, "IGRA2 station list"));
  // A file with its own position keeps it (BOI station block: 43.56 N, -116.21).
  atmosphere::Sounding b =
      atmosphere::read_sounding_file(kSnd / "wyoming_text_list/72681_BOI_2010-12-09_12Z.html")
          .front();
  atmosphere::complete_station_position(b);
  EXPECT_NEAR(b.lat_deg, 43.56, 0.01);
  EXPECT_NEAR(b.lon_deg, -116.21, 0.01);
}

TEST(StationPosition, GeodesicDistance) {
  // One degree of latitude at the equator on WGS84: 110.574 km; a quarter
  // meridian: 10 001.966 km (both from the ellipsoid's closed forms).
  EXPECT_NEAR(atmosphere::distance_km(0, 0, 1, 0), 110.574, 0.001);
  EXPECT_NEAR(atmosphere::distance_km(0, 0, 90, 0), 10001.966, 0.001);
}

TEST(SoundingChecks, LaunchFarFromTheStationIsRefused) {
  // The case: a launch at 45 S through the Ny-Alesund sounding
  // (13 800 km away).
  const std::string msg = atmosphere_error(
      flight_on(kNy, "latitude_deg = -45.0\nlongitude_deg = 11.9\nelevation_m = 16.0\n"));
  EXPECT_NE(msg.find(kNy.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("station 01004"), std::string::npos) << msg;
  EXPECT_NE(msg.find("atmosphere.station_max_distance_km = 1000"), std::string::npos) << msg;
  // Accepted when the limit is raised, with a warning.
  const auto atm = flight::make_atmosphere(flight_on(
      kNy, "latitude_deg = -45.0\nlongitude_deg = 11.9\n", "station_max_distance_km = 20000.0\n"));
  EXPECT_TRUE(has(atm->warnings(), "km from the launch site", "station_warn_distance_km = 300"));
}

TEST(SoundingChecks, DistanceBetweenTheLimitsIsAWarning) {
  // Longyearbyen-ish launch 120 km away: silent; 5 degrees of latitude
  // south (556 km): a warning.
  auto near =
      flight::make_atmosphere(flight_on(kNy, "latitude_deg = 78.22\nlongitude_deg = 15.65\n"));
  EXPECT_FALSE(has(near->warnings(), "km from the launch site"));
  auto mid =
      flight::make_atmosphere(flight_on(kNy, "latitude_deg = 73.92\nlongitude_deg = 11.92\n"));
  EXPECT_TRUE(has(mid->warnings(), "is 55", "more than atmosphere.station_warn_distance_km"));
}

TEST(SoundingChecks, GapBelowTheDataIsReportedAndLimited) {
  // The case: the sounding cut so that it starts near 20 km, a
  // launch at 16 m. Levels below 20 km geopotential are removed.
  std::ifstream in(kNy);
  const fs::path cut = fs::temp_directory_path() / "sabat_checks_ID_01004_201912151200.txt";
  std::ofstream out(cut);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (n > 2) {
      // Height: the second field (lines without one are dropped too).
      const double z = std::strtod(line.c_str() + line.find(',') + 1, nullptr);
      if (!(z >= 20000.0)) continue;
    }
    out << line << "\n";
  }
  out.close();
  const std::string msg = atmosphere_error(flight_on(cut, "elevation_m = 16.0\n"));
  EXPECT_NE(msg.find(cut.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("atmosphere.max_gap_below_m = 1000"), std::string::npos) << msg;
  // Allowed by the key: flown, with a warning and the summary field.
  const flight::FlightConfig c =
      flight_on(cut, "elevation_m = 16.0\n", "max_gap_below_m = 25000.0\n");
  const auto atm = flight::make_atmosphere(c);
  EXPECT_TRUE(has(atm->warnings(), "above the launch site", "extension"));
  const auto r = flight::simulate_flight(c, *atm);
  // The flight starts at 16 m, about 20 km below the data: the summary says
  // so (the data bottom is the first level kept, geometric, minus 16 m).
  EXPECT_NEAR(r.summary.max_below_data_bottom_m, atm->bottom_m() - 16.0, 1.0);
  EXPECT_GT(r.summary.max_below_data_bottom_m, 19000.0);
  fs::remove(cut);
}

TEST(SoundingChecks, FullSoundingHasNoGapBelow) {
  // The Ny-Alesund data start at 8 m, below the default launch elevation 15.5 m.
  const flight::FlightConfig c = flight_on(kNy);
  const auto atm = flight::make_atmosphere(c);
  EXPECT_FALSE(has(atm->warnings(), "above the launch site"));
  EXPECT_EQ(flight::simulate_flight(c, *atm).summary.max_below_data_bottom_m, 0.0);
  // 16 m of gap (the data of 22 January 2019 start at 32 m once their
  // inconsistent 8 m level is dropped) is reported in the summary but is no
  // warning: below 50 m the extension moves p by less than 0.6 %.
  const flight::FlightConfig j = flight::parse_flight_toml(
      "[launch]\ntime = \"2019-01-22T12:00:00Z\"\n[atmosphere]\nmodel = \"sounding\"\nfile = \"" +
          (kSnd / "ny-alesund/ID_01004_201901221200.txt").string() +
          "\"\n[gas]\nfree_lift = 0.22\n[termination]\nmax_flight_time_s = 1200.0\n",
      "checks.toml", fs::temp_directory_path());
  const auto aj = flight::make_atmosphere(j);
  EXPECT_FALSE(has(aj->warnings(), "above the launch site"));
  EXPECT_NEAR(flight::simulate_flight(j, *aj).summary.max_below_data_bottom_m, 16.5, 1.0);
}
