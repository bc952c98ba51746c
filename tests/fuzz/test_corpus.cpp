// Replays every seed input (tests/fuzz/corpus/<target>/) and every input that
// once made a reader fail (tests/fuzz/regressions/<target>/) through its
// harness: none may crash, abort or throw anything but the InputError the
// harness expects. Runs in every build, under the sanitizers in the ASan build.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "harness.hpp"
#include "sabat/core/error.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/flight/config_toml.hpp"
#include "sabat/window/config.hpp"

// A C library asked for an absurd amount of memory (netcdf-c allocates
// what a corrupt header declares, e.g. 34 GB): without the sanitizers
// calloc returns NULL and the reader an error (an InputError); the
// sanitizer's allocator is made to do the same. C++ allocations (new)
// that fail are still reported.
extern "C" const char* __asan_default_options() {
  return "allocator_may_return_null=1";
}

namespace fs = std::filesystem;

namespace {
std::size_t replay(const std::string& kind) {
  std::size_t n = 0;
  const fs::path root = fs::path(SABAT_SOURCE_DIR) / "tests/fuzz" / kind;
  for (const sabat::fuzz::Target& t : sabat::fuzz::targets()) {
    const fs::path dir = root / t.name;
    if (!fs::is_directory(dir)) continue;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (!e.is_regular_file()) continue;
      std::ifstream f(e.path(), std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(f)),
                              std::istreambuf_iterator<char>());
      SCOPED_TRACE(e.path().string());
      EXPECT_NO_THROW(t.run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
      ++n;
    }
  }
  return n;
}
}  // namespace

TEST(FuzzCorpus, EveryTargetHasASeedCorpus) {
  for (const sabat::fuzz::Target& t : sabat::fuzz::targets()) {
    const fs::path dir = fs::path(SABAT_SOURCE_DIR) / "tests/fuzz/corpus" / t.name;
    EXPECT_TRUE(fs::is_directory(dir) && !fs::is_empty(dir)) << dir;
  }
}

// The CI check that every reader of user input has a fuzz target: every
// source file of the library that opens or parses files (the patterns
// below) must be listed here, with the targets that fuzz it, or with the
// reason it needs none; each target listed must exist and be built by
// tests/fuzz/CMakeLists.txt. A new reader without a target fails here.
TEST(FuzzCorpus, EveryReaderOfUserInputHasATarget) {
  struct Reader {
    const char* file;
    std::vector<std::string> targets;
    const char* reason;  // when no target
  };
  const std::vector<Reader> readers = {
      {"src/atmosphere/readers.cpp",
       {"wyoming_list", "wyoming_csv", "wyoming_derived_csv", "igra2", "sounding_any", "gzip"},
       ""},
      {"src/io/toml_reader.cpp", {"toml_flight", "toml_ensemble", "toml_window"}, ""},
      {"src/geo/polygon.cpp", {"geojson"}, ""},
      {"src/geo/gshhg.cpp", {"gshhg"}, ""},
      {"src/atmosphere/grid_load.cpp", {"grib", "netcdf"}, ""},
      {"src/atmosphere/grid_grib.cpp", {"grib"}, ""},
      {"src/atmosphere/grid_netcdf.cpp", {"netcdf"}, ""},
      {"src/ensemble/checkpoint.cpp", {"checkpoint"}, ""},
      {"src/track/telemetry.cpp", {"telemetry"}, ""},
      {"src/forecast/campaign.cpp", {"toml_campaign"}, ""},
      {"src/forecast/forecast.cpp",
       {},
       "reads back the JSON summary that its own fetch has just written"},
      {"src/cli/forecast_command.cpp",
       {},
       "reads the log of the plot process it started, for its last line"},
      {"src/fetch/index.cpp",
       {"fetch_index", "grib"},
       "the downloaded messages are checked by ecCodes as the grid reader does (grib)"},
      {"src/fetch/soundings.cpp",
       {"wyoming_list", "igra2"},
       "a downloaded sounding is kept only once the sounding readers accept it; the IGRA2 zip "
       "container is read by libzip"},
      {"src/fetch/fetch.cpp", {}, "reads back the files it has just downloaded and checked"},
      {"src/fetch/cache.cpp",
       {},
       "reads its own manifest and cached files, each checked against its SHA-256 (a damaged "
       "cache is tested in fetch_mirror)"},
      {"src/fetch/era5.cpp",
       {},
       "reads the user's own CDS key file (two 'key: value' lines) and its own cached result"},
      {"src/serve/server.cpp",
       {},
       "serves the page's files byte for byte and parses none; request bodies are JSON read by "
       "nlohmann-json into the TOML key tables (toml_ensemble, toml_window)"},
      {"src/outputs/results.cpp",
       {},
       "reads the recovery and forbidden zones a result file names (inside --data only) with "
       "nlohmann-json, without exceptions, skipping anything that is not a GeoJSON object"},
      {"src/io/hdf5.cpp",
       {},
       "reads sabat's own output files (sabat compare, plots) through libhdf5, and the shoreline "
       "file's container (gshhg fuzzes what is read from it)"},
      {"src/io/output_file.cpp", {}, "copies its own finished temporary file; parses nothing"},
      {"src/outputs/run_checks.cpp",
       {},
       "reads the cgroup memory limit of the machine, not user input"},
  };
  const fs::path root(SABAT_SOURCE_DIR);
  std::ifstream cm(root / "tests/fuzz/CMakeLists.txt");
  const std::string cmake((std::istreambuf_iterator<char>(cm)), std::istreambuf_iterator<char>());
  const auto built = cmake.substr(0, cmake.find(')', cmake.find("set(SABAT_FUZZ_TARGETS")));
  for (const Reader& r : readers) {
    EXPECT_TRUE(fs::exists(root / r.file)) << r.file << " is listed but does not exist";
    EXPECT_TRUE(!r.targets.empty() || std::strlen(r.reason) > 0) << r.file;
    for (const std::string& t : r.targets) {
      EXPECT_NE(sabat::fuzz::find(t), nullptr) << r.file << ": no harness " << t;
      EXPECT_NE(built.find(" " + t), std::string::npos)
          << r.file << ": target " << t << " is not in SABAT_FUZZ_TARGETS";
    }
  }
  const char* const patterns[] = {"std::ifstream",         "fopen(",   "nc_open", "H5Fopen",
                                  "codes_handle_new_from", "O_RDONLY", "gzopen",  "mmap("};
  std::size_t scanned = 0;
  for (const auto& e : fs::recursive_directory_iterator(root / "src")) {
    if (!e.is_regular_file() || e.path().extension() != ".cpp") continue;
    std::ifstream f(e.path());
    const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    ++scanned;
    for (const char* p : patterns) {
      if (text.find(p) == std::string::npos) continue;
      const std::string rel = fs::relative(e.path(), root).string();
      bool listed = false;
      for (const Reader& r : readers) listed = listed || rel == r.file;
      EXPECT_TRUE(listed) << rel << " reads files (" << p
                          << ") but is not in the reader table: give it a fuzz target "
                             "(tests/fuzz/harness.cpp) or the reason it needs none";
      break;
    }
  }
  EXPECT_GT(scanned, 30u);
}

TEST(FuzzCorpus, SeedInputsReplayCleanly) {
  EXPECT_GT(replay("corpus"), 20u);
}

TEST(FuzzCorpus, CrashRegressionsReplayCleanly) {
  replay("regressions");
}

// libFuzzer runs the empty input first: the TOML targets of every file kind
// must refuse it as an input error naming what is missing (an empty file is
// the most common broken input), not crash or abort.
TEST(FuzzRegressions, EmptyFilesAreInputErrorsNamingWhatIsMissing) {
  auto message = [](auto parse) {
    try {
      parse();
    } catch (const sabat::InputError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  for (const char* text : {"", "\n", "# only a comment\n"}) {
    SCOPED_TRACE(text);
    EXPECT_NE(message([&] {
                return sabat::ensemble::parse_ensemble_toml(text, "e.toml", "/nonexistent");
              }).find("e.toml:1: flight: is required"),
              std::string::npos);
    EXPECT_NE(message([&] {
                return sabat::window::parse_window_toml(text, "w.toml", "/nonexistent");
              }).find("w.toml:1: candidates: is required"),
              std::string::npos);
    EXPECT_NE(message([&] {
                return sabat::flight::parse_flight_toml(text, "f.toml", "/nonexistent");
              }).find("f.toml: launch.time is missing"),
              std::string::npos);
    for (const char* target : {"toml_flight", "toml_ensemble", "toml_window"}) {
      const sabat::fuzz::Harness h = sabat::fuzz::find(target);
      ASSERT_NE(h, nullptr) << target;
      EXPECT_NO_THROW(h(reinterpret_cast<const std::uint8_t*>(text), std::strlen(text))) << target;
    }
  }
}
