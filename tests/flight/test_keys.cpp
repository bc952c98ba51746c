// The flight key table (flight/keys.hpp): every key has physical bounds,
// the reader, validate() and the sampler enforce the same bounds, samplable
// names are the file keys, contradicting atmosphere keys are refused, and the
// key tables of docs/flight-file.md are the ones the table generates.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "../key_tables.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/keys.hpp"
#include "sabat/core/time.hpp"
#include "sabat/ensemble/parameters.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/flight/datasets.hpp"
#include "sabat/flight/keys.hpp"

using namespace sabat;
using namespace sabat::flight;
namespace fs = std::filesystem;

namespace {

const char* kBase = R"(
[launch]
time = "2020-06-21T12:00:00Z"
[gas]
free_lift = 0.12
)";

std::string error_of(const std::string& text) {
  try {
    parse_flight_toml(text, "case.toml", SABAT_SOURCE_DIR);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// A valid file with `key = value` added in its table (gas.free_lift and
// gas.mass_kg replace the base's free lift).
std::string with_key(const FlightKey& k, const std::string& value) {
  const std::string line = fmt::format("{} = {}\n", k.key(), value);
  const bool lift = k.name == "gas.free_lift" || k.name == "gas.mass_kg";
  return fmt::format("[launch]\ntime = \"2020-06-21T12:00:00Z\"\n{}[gas]\n{}{}{}",
                     k.table() == "launch" ? line : "", lift ? "" : "free_lift = 0.12\n",
                     k.table() == "gas" ? line : "",
                     k.table() == "launch" || k.table() == "gas"
                         ? std::string()
                         : fmt::format("[{}]\n{}", k.table(), line));
}

}  // namespace

TEST(Keys, EveryKeyHasFiniteBoundsThatHoldItsDefault) {
  const FlightConfig d;
  std::set<std::string_view> names;
  for (const FlightKey& k : flight_keys()) {
    EXPECT_TRUE(names.insert(k.name).second) << k.name << " twice";
    EXPECT_TRUE(std::isfinite(k.bounds.lo) && std::isfinite(k.bounds.hi)) << k.name;
    EXPECT_LT(k.bounds.lo, k.bounds.hi) << k.name;
    EXPECT_FALSE(k.unit.empty()) << k.name;
    EXPECT_FALSE(k.description.empty()) << k.name;
    if (k.in_file()) {
      FlightConfig c = d;
      EXPECT_EQ(k.violation(k.ref(c)), "") << k.name << " default " << k.ref(c);
    }
  }
}

// For every key, a value just outside each bound is refused by the reader with
// file, line, key, value and the bound, and the value on a closed bound is read.
TEST(Keys, ReaderRefusesValuesOutsideEveryBound) {
  for (const FlightKey& k : flight_keys()) {
    if (!k.in_file()) continue;
    const double span = k.bounds.hi - k.bounds.lo;
    for (const double outside : {k.bounds.lo - 1e-3 * span, k.bounds.hi + 1e-3 * span}) {
      const std::string text = fmt::format("{}", outside);
      const std::string e = error_of(with_key(k, text));
      EXPECT_NE(e.find(fmt::format("{} = {}: must be {}", k.name, text, k.bounds.text())),
                std::string::npos)
          << k.name << ": " << e;
      EXPECT_NE(e.find("case.toml:"), std::string::npos) << e;
    }
    if (!k.bounds.lo_open) {
      EXPECT_EQ(error_of(with_key(k, fmt::format("{}", k.bounds.lo))), "") << k.name;
    }
  }
}

TEST(Keys, ValidateUsesTheSameBounds) {
  FlightConfig c = parse_flight_toml(kBase, "case.toml", ".");
  c.balloon.volume_m3 = 1e30;
  try {
    c.validate();
    FAIL() << "1e30 m^3 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "balloon.volume_m3 = 1e+30: must be in (0, 3000000] (the largest balloons"),
              std::string::npos)
        << e.what();
  }
}

TEST(Keys, IssueCasesAreRefused) {
  // 1e30 m^3: no balloon is a thousand cubic kilometres.
  EXPECT_NE(error_of(std::string(kBase) + "[balloon]\nvolume_m3 = 1e30\n")
                .find("case.toml:7: balloon.volume_m3 = 1e+30: must be in (0, 3000000]"),
            std::string::npos);
  // A step of 1e-9 s was silently replaced by the end of the flight.
  EXPECT_NE(error_of(std::string(kBase) + "[integrator]\nmax_step_s = 1e-9\n")
                .find("integrator.max_step_s = 1e-09: must be in [0.01, 3600]"),
            std::string::npos);
  // Numbers are printed shortest-roundtrip.
  EXPECT_NE(error_of(std::string(kBase) + "[payload]\nmass_kg = -0.1\n")
                .find("payload.mass_kg = -0.1: must be in [0, 20000]"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kBase) + "[integrator]\nmax_steps = 0\n")
                .find("integrator.max_steps = 0: must be in [1, 1000000000]"),
            std::string::npos);
}

TEST(Keys, EmptyFileSaysTheLaunchTimeIsMissing) {
  const std::string e = error_of("");
  EXPECT_NE(e.find("case.toml: launch.time is missing: give [launch] time = "), std::string::npos)
      << e;
  EXPECT_EQ(e.find("nan"), std::string::npos) << e;
}

TEST(Keys, LeapSecondSixtyIsRefused) {
  // 12:00:60 was read as 12:01:00.
  const std::string e =
      error_of("[launch]\ntime = \"2019-12-15T12:00:60Z\"\n[gas]\nfree_lift = 0.1\n");
  EXPECT_NE(e.find("case.toml:2: launch.time = \"2019-12-15T12:00:60Z\""), std::string::npos) << e;
  EXPECT_NE(e.find("seconds must be in [0, 60)"), std::string::npos) << e;
  EXPECT_DOUBLE_EQ(parse_iso8601("2019-12-15T12:00:59.5Z") - parse_iso8601("2019-12-15T12:00Z"),
                   59.5);
}

TEST(Keys, ContradictingAtmosphereKeysAreRefused) {
  const std::string snd = "soundings/ny-alesund/ID_01004_201912011200.txt";
  // A file without model = "sounding" flew US76.
  EXPECT_NE(error_of(std::string(kBase) + "[atmosphere]\nfile = \"" + snd + "\"\n")
                .find("atmosphere.file = \"" + snd + "\": is given but model is \"us76\""),
            std::string::npos);
  // model = "us76" with a (missing) file was accepted.
  EXPECT_NE(error_of(std::string(kBase) + "[atmosphere]\nmodel = \"us76\"\nfile = \"nope.txt\"\n")
                .find("atmosphere.file = \"nope.txt\": is given but model is \"us76\""),
            std::string::npos);
  // A uniform wind was ignored with a sounding.
  EXPECT_NE(error_of(std::string(kBase) + "[atmosphere]\nmodel = \"sounding\"\nfile = \"" + snd +
                     "\"\nwind_east_mps = 5.0\n")
                .find("atmosphere.wind_east_mps = 5: applies to model = \"us76\" only"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kBase) + "[atmosphere]\nmodel = \"us76\"\nsounding_time = "
                                          "\"2019-12-01T12:00:00Z\"\n")
                .find("atmosphere.sounding_time = \"2019-12-01T12:00:00Z\": applies to model = "
                      "\"sounding\" only"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kBase) + "[atmosphere]\nmodel = \"sounding\"\nfile = "
                                          "\"soundings\"\n")
                .find("is a directory"),
            std::string::npos);
  // The consistent forms are read.
  EXPECT_EQ(
      error_of(std::string(kBase) + "[atmosphere]\nmodel = \"sounding\"\nfile = \"" + snd + "\"\n"),
      "");
  EXPECT_EQ(error_of(std::string(kBase) + "[atmosphere]\nwind_east_mps = 5.0\n"), "");
}

TEST(Keys, EnumNamesRoundTrip) {
  for (const auto& e : kThermalModes) EXPECT_EQ(parse_enum(kThermalModes, e.name), e.value);
  EXPECT_EQ(parse_enum(kThermalModes, "farly"), std::nullopt);
  EXPECT_EQ(enum_expected(kIntegratorMethods),
            "expected \"dopri5\" (adaptive Dormand-Prince 5(4)) or \"rk4\" (fixed step)");
  EXPECT_NE(error_of(std::string(kBase) + "[thermal]\nmodel = \"farly\"\n")
                .find("thermal.model = \"farly\": expected \"farley\" (full thermal model), "
                      "\"adiabatic\""),
            std::string::npos);
}

TEST(Keys, BoundsText) {
  EXPECT_EQ(Bounds::positive(3e6).text(), "in (0, 3000000]");
  EXPECT_EQ(Bounds::closed(-90, 90).text(), "in [-90, 90]");
  EXPECT_EQ(Bounds{}.text(), "any finite number");
  EXPECT_EQ(Bounds::positive().text(), "> 0");
  EXPECT_EQ(Bounds::positive().violation(0.0), "must be > 0");
  EXPECT_EQ(Bounds::positive().violation(NAN), "must be a finite number");
  EXPECT_EQ(format_number(-0.1), "-0.1");
  EXPECT_EQ(format_number(1.7976931348623157e308), "1.7976931348623157e+308");
}

// Samplable names are exactly the flight-file keys (launch.time_offset_s,
// which has no flight-file key, apart); the old names still find their key.
TEST(Keys, SamplableNamesAreTheFileKeys) {
  for (const ensemble::ParameterInfo& p : ensemble::parameter_table()) {
    const FlightKey* k = find_flight_key(p.name);
    ASSERT_NE(k, nullptr) << p.name;
    EXPECT_TRUE(k->in_file() || p.name == "launch.time_offset_s") << p.name;
  }
  // The ids of the first release are kept (RNG streams: members do not move).
  EXPECT_EQ(ensemble::find_parameter("drag.K_CD")->id, 0);
  EXPECT_EQ(ensemble::find_parameter("drag.cd")->id, 3);
  EXPECT_EQ(ensemble::find_parameter("thermal.sky_ir_q0_Wm2")->id, 19);
  EXPECT_EQ(ensemble::find_parameter("launch.time_offset_s")->id, 20);
  EXPECT_EQ(ensemble::find_parameter("gas.film_temperature_offset_K")->id, 25);
  bool deprecated = false;
  EXPECT_EQ(ensemble::find_parameter("drag.cd_constant", &deprecated)->name, "drag.cd");
  EXPECT_TRUE(deprecated);
  EXPECT_EQ(ensemble::find_parameter("thermal.sky_ir_q0", &deprecated)->name,
            "thermal.sky_ir_q0_Wm2");
  EXPECT_TRUE(deprecated);
  EXPECT_EQ(ensemble::find_parameter("drag.cd", &deprecated)->id, 3);
  EXPECT_FALSE(deprecated);
}

// docs/flight-file.md carries the generated key tables; SABAT_UPDATE_DOCS=1
// rewrites them from the table.
TEST(Keys, DocsTablesAreTheGeneratedOnes) {
  std::set<std::string_view> tables;
  for (const FlightKey& k : flight_keys()) tables.insert(k.table());
  sabat::test::expect_generated_tables(
      fs::path(SABAT_SOURCE_DIR) / "docs/flight-file.md", "keys", {tables.begin(), tables.end()},
      [](std::string_view t) { return keys_markdown(t); }, "Keys.DocsTables");
}

// docs/output-flight.md carries the trajectory, summary and events tables generated
// from flight/datasets.cpp; SABAT_UPDATE_DOCS=1 rewrites them.
TEST(FlightDatasets, DocsTablesAreTheGeneratedOnes) {
  sabat::test::expect_generated_tables(
      fs::path(SABAT_SOURCE_DIR) / "docs/output-flight.md", "datasets",
      {"trajectory", "summary", "events"}, [](std::string_view t) { return datasets_markdown(t); },
      "FlightDatasets.DocsTables");
}

// Every trajectory column is a distinct member and name, time first; every
// summary field a distinct member with a JSON key and a dataset.
TEST(FlightDatasets, TablesNameEveryMemberOnce) {
  const auto cols = trajectory_columns();
  ASSERT_FALSE(cols.empty());
  EXPECT_EQ(cols[0].member, &Trajectory::t_s);
  std::set<std::string_view> names, csv;
  for (const TrajectoryColumn& c : cols) {
    EXPECT_TRUE(names.insert(c.name).second) << c.name;
    EXPECT_TRUE(csv.insert(c.csv_name).second) << c.csv_name;
    EXPECT_FALSE(c.units.empty()) << c.name;
    EXPECT_EQ(fmt::format(fmt::runtime(c.csv_format), 1.5).find('{'), std::string::npos);
  }
  EXPECT_EQ(cols.size(), sizeof(Trajectory) / sizeof(std::vector<double>));
  std::set<std::string_view> keys, ds;
  for (const SummaryField& f : summary_fields()) {
    EXPECT_TRUE(keys.insert(f.json_key).second) << f.json_key;
    EXPECT_TRUE(ds.insert(f.name).second) << f.name;
  }
}
