#pragma once
// Helpers shared by the ensemble tests.
#include <unistd.h>

#include <filesystem>
#include <string>

namespace test_util {

inline std::filesystem::path temp_dir(const std::string& tag) {
  static int counter = 0;
  const auto d =
      std::filesystem::temp_directory_path() /
      ("sabat-ens-" + tag + "-" + std::to_string(getpid()) + "-" + std::to_string(counter++));
  // Empty: a folder of the same name left by a dead process whose pid was
  // reused is not this one's.
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

//! A small, fast ensemble (2 December dates, short flights) with an inline flight.
inline std::string small_ensemble_text(int members = 12, double duration_s = 3600.0) {
  const std::string src = SABAT_SOURCE_DIR;
  return "name = \"test\"\n"
         "members = " +
         std::to_string(members) +
         "\n"
         "seed = 7\n"
         "duration_s = " +
         std::to_string(duration_s) +
         "\n"
         "[flight]\n"
         "name = \"inline\"\n"
         "[flight.balloon]\nvolume_m3 = 340000.0\nfilm_mass_kg = 1400.0\n"
         "[flight.payload]\nmass_kg = 2000.0\n"
         "[flight.ballast]\nmass_kg = 400.0\nreserve_kg = 50.0\n"
         "[flight.gas]\nfree_lift = 0.16\n"
         "[soundings]\n"
         "folder = \"" +
         src +
         "/soundings/ny-alesund\"\n"
         "years = [2019]\nmonths = [12]\ndays = [1, 2]\nhours = [12]\n"
         "[statistics]\ngrid_step_s = 60.0\ndiscard_landed_before_s = 0.0\n";
}

}  // namespace test_util
