// A launch window through gridded weather: candidates at the valid times of
// a multi-time dataset derived from the shipped ERA5 sample (grib_copy,
// grib_set: 4 valid times, winds u = 0 for member 0 and 9 m/s for member 9),
// each scored over its forecast members and physics, bitwise the same for 1
// and 2 threads; candidates outside the data are skipped.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include <fmt/format.h>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/window/config.hpp"
#include "sabat/window/window.hpp"

namespace fs = std::filesystem;
namespace sw = sabat::window;
using sabat::unix_time;

namespace {

const fs::path kSource = SABAT_SOURCE_DIR;
const std::string kEra5 = (kSource / "weather/era5/era5-levels-members.grib").string();

void run(const std::string& cmd) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  ASSERT_EQ(pclose(p), 0) << cmd << "\n" << out;
}

//! Members 0 and 9 of the ERA5 sample (z, t at 4 valid times) with u = 0
//! (member 0) and u = 9 m/s (member 9), v = 0.
const fs::path& data_dir() {
  static const fs::path d = [] {
    const fs::path dir =
        fs::temp_directory_path() / fmt::format("sabat-window-grid-{}", ::getpid());
    fs::create_directories(dir);
    run(fmt::format(
        "cd {} && grib_copy -w number=0/9 {} zt.grib && grib_copy -w shortName=t zt.grib t.grib "
        "&& grib_copy -w number=0 t.grib t0.grib && grib_copy -w number=9 t.grib t9.grib && "
        "grib_set -s paramId=131 -d 0 t0.grib u0.grib && grib_set -s paramId=131 -d 9 t9.grib "
        "u9.grib && grib_set -s paramId=132 -d 0 t.grib v.grib && cat zt.grib u0.grib u9.grib "
        "v.grib > era5-wind.grib",
        dir.string(), kEra5));
    return dir;
  }();
  return d;
}

std::string grid_window(const std::string& candidates) {
  return fmt::format(
      "name = \"grid window\"\nmembers = 8\nseed = 3\n"
      "[flight]\nname = \"through ERA5\"\n"
      "[flight.launch]\ntime = \"2017-01-01T12:00:00Z\"\nlatitude_deg = 78.925\n"
      "longitude_deg = 11.922\nelevation_m = 15.5\n"
      "[flight.atmosphere]\nmodel = \"grid\"\nfiles = [\"{}\"]\n"
      "[flight.balloon]\nvolume_m3 = 340000.0\nfilm_mass_kg = 1400.0\n"
      "[flight.payload]\nmass_kg = 2000.0\n"
      "[flight.ballast]\nmass_kg = 400.0\nreserve_kg = 50.0\n"
      "[flight.gas]\nfree_lift = 0.16\n"
      "[weather]\nmembers = [0, 9]\n"
      "[statistics]\ngrid_step_s = 120.0\n"
      "[candidates]\n{}"
      "[mission]\nflight_time_s = 1800.0\ndescent_allowance_s = 3600.0\n"
      "max_landing_distance_km = 15.0\n"
      "[[uncertain]]\nname = \"gas.free_lift\"\ndistribution = \"uniform\"\nmin = 0.12\n"
      "max = 0.2\n",
      (data_dir() / "era5-wind.grib").string(), candidates);
}

sw::PreparedWindow prepare(const std::string& text) {
  return sw::prepare_window(
      sw::parse_window_toml(text, (kSource / "ensembles/grid-window.toml").string(), kSource));
}

}  // namespace

TEST(WindowGrid, CandidatesAtTheValidTimesScoredOverForecastMembers) {
  const sw::PreparedWindow w = prepare(grid_window("valid_times = true\n"));
  const std::vector<double> expect = {unix_time(2017, 1, 1, 0), unix_time(2017, 1, 1, 12),
                                      unix_time(2017, 1, 2, 0), unix_time(2017, 1, 2, 12)};
  ASSERT_EQ(w.launch_time_unix, expect);
  sw::WindowOptions o1, o2;
  o1.threads = 1;
  o2.threads = 2;
  const sw::WindowResult r1 = sw::run_window(w, o1), r2 = sw::run_window(w, o2);
  ASSERT_EQ(r1.candidates.size(), 4u);
  for (std::size_t c = 0; c < 4; ++c) {
    const sw::CandidateResult& a = r1.candidates[c];
    EXPECT_EQ(a.launch_time_unix, expect[c]);
    ASSERT_EQ(a.run.members.size(), 8u);
    int n9 = 0;
    for (std::size_t m = 0; m < 8; ++m) {
      const auto& x = a.run.members[m];
      const auto& y = r2.candidates[c].run.members[m];
      ASSERT_FALSE(x.failed) << x.summary.message;
      EXPECT_EQ(std::memcmp(&x.summary.landing_lat_deg, &y.summary.landing_lat_deg, 8), 0);
      EXPECT_EQ(std::memcmp(&x.summary.landing_lon_deg, &y.summary.landing_lon_deg, 8), 0);
      // Launched at the candidate's time through forecast member 0 or 9
      // (draw = "each": alternately).
      EXPECT_EQ(x.launch_time_unix, expect[c]);
      EXPECT_EQ(x.weather_member, m % 2 == 0 ? 0.0 : 9.0);
      n9 += x.weather_member == 9.0 ? 1 : 0;
      // Member 9's 9 m/s drift over the 30 min ascent and the descent
      // (> 20 min from 9 km) lands it more than 15 km away; member 0's calm
      // air keeps it within 1 km of the launch.
      if (x.weather_member == 9.0)
        EXPECT_GT(x.landing_distance_km, 15.0);
      else
        EXPECT_LT(x.landing_distance_km, 1.0);
    }
    EXPECT_EQ(n9, 4);
    // The too-far risk is the weather's: exactly the member-9 half.
    const sw::RiskEstimate& far = a.risks.risk[static_cast<std::size_t>(sw::Risk::TooFar)];
    EXPECT_EQ(far.n, 8);
    EXPECT_EQ(far.k, 4);
    EXPECT_FALSE(a.risks.go);
  }
}

TEST(WindowGrid, CandidatesOutsideTheDataAreSkipped) {
  // Every 12 h from 2017-01-01 00 to 2017-01-03 12 UTC: the last two lie more
  // than max_time_offset_h (6 h) after the last valid time.
  const sw::PreparedWindow w = prepare(
      grid_window("from = \"2017-01-01T00:00:00Z\"\nto = \"2017-01-03T12:00:00Z\"\nstep_h = 12\n"));
  EXPECT_EQ(w.launch_time_unix.size(), 4u);
  EXPECT_EQ(w.skipped_time_unix,
            (std::vector<double>{unix_time(2017, 1, 3, 0), unix_time(2017, 1, 3, 12)}));
  ASSERT_FALSE(w.warnings.empty());
  EXPECT_NE(w.warnings.back().find("outside the gridded data"), std::string::npos);
  // None inside: an error naming the candidates.
  try {
    prepare(grid_window("times = [\"2017-02-01T12:00:00Z\"]\n"));
    ADD_FAILURE() << "no error";
  } catch (const sabat::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("grid-window.toml:"), std::string::npos) << m;
    EXPECT_NE(m.find("none of the 1 candidate launch times is within the gridded data"),
              std::string::npos)
        << m;
  }
  // valid_times is for gridded data only.
  try {
    sw::prepare_window(sw::parse_window_toml(
        "members = 2\nflight = \"isa-per-axis.toml\"\n[soundings]\n"
        "glob = \"../soundings/ny-alesund/ID_01004_2019*\"\n[candidates]\nvalid_times = true\n"
        "[mission]\n",
        (kSource / "ensembles/w.toml").string(), kSource / "ensembles"));
    ADD_FAILURE() << "no error";
  } catch (const sabat::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("valid_times = true needs a flight through a gridded"),
              std::string::npos)
        << e.what();
  }
}
