// Bad flight input: every error names the file, the key, the value and the
// constraint, before any work is done; the CLI maps it to exit code 2 and
// leaves no output file behind.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "sabat/core/error.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/io/hdf5.hpp"

using namespace sabat;
using namespace sabat::flight;
namespace fs = std::filesystem;

namespace {

const char* kGood = R"(
[launch]
time = "2020-06-21T12:00:00Z"
[gas]
free_lift = 0.12
[termination]
max_flight_time_s = 600.0
)";

std::string error_of(const std::string& text) {
  try {
    parse_flight_toml(text, "case.toml", ".");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

fs::path temp_dir() {
  fs::path d = fs::temp_directory_path() /
               ("sabat-test-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(d);
  return d;
}

int run(const std::string& args) {
  const std::string cmd = std::string(SABAT_BINARY) + " " + args + " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace

TEST(FlightInput, GoodFileParses) {
  const FlightConfig c = parse_flight_toml(kGood, "case.toml", ".");
  EXPECT_DOUBLE_EQ(c.gas.free_lift, 0.12);
  EXPECT_DOUBLE_EQ(c.termination.max_flight_time_s, 600.0);
}

TEST(FlightInput, DefaultsValidate) {
  FlightConfig c;
  c.launch.time_unix = 0.0;
  c.gas.free_lift = 0.1;
  EXPECT_NO_THROW(c.validate());
}

TEST(FlightInput, UnknownKeyNamesFileLineAndKey) {
  const std::string e =
      error_of(std::string(kGood) + "[balloon]\nvolume_m3 = 1000.0\nvolumee_m3 = 3.0\n");
  EXPECT_NE(e.find("case.toml:10"), std::string::npos) << e;
  EXPECT_NE(e.find("balloon.volumee_m3"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
}

// A NUL (\u0000) inside a string would cut a file name short where it
// becomes a C string (open(2) would read "sound" instead of
// "sound\0ing.txt"): refused, naming the file, line and key; also in an
// array of file names and in a key.
TEST(FlightInput, NulInANameIsRefusedNotTruncated) {
  const std::string a = error_of(std::string(kGood) +
                                 "[atmosphere]\nmodel = \"sounding\"\nfile = "
                                 "\"sound\\u0000ing.txt\"\n");
  EXPECT_NE(a.find("case.toml:10: atmosphere.file = \"sound\\0ing.txt\": a NUL "
                   "character (\\u0000) at character 6"),
            std::string::npos)
      << a;
  const std::string b = error_of(std::string(kGood) +
                                 "[atmosphere]\nmodel = \"grid\"\nfiles = [\"a.grib\", "
                                 "\"b\\u0000.grib\"]\n");
  EXPECT_NE(b.find("atmosphere.files = \"b\\0.grib\": a NUL character"), std::string::npos) << b;
  const std::string c = error_of(std::string(kGood) + "[balloon]\n\"volume\\u0000_m3\" = 3.0\n");
  EXPECT_NE(c.find("case.toml:9: the key 'balloon.volume\\0_m3' holds a NUL character"),
            std::string::npos)
      << c;
}

TEST(FlightInput, NegativeVolume) {
  const std::string e = error_of(std::string(kGood) + "[balloon]\nvolume_m3 = -3\n");
  EXPECT_NE(e.find("case.toml:9: balloon.volume_m3 = -3: must be in (0, 3000000]"),
            std::string::npos)
      << e;
}

TEST(FlightInput, WrongType) {
  const std::string e = error_of(std::string(kGood) + "[payload]\nmass_kg = \"heavy\"\n");
  EXPECT_NE(e.find("payload.mass_kg = \"heavy\": expected a number, got a string"),
            std::string::npos)
      << e;
}

TEST(FlightInput, FreeLiftMustBePositive) {
  const std::string e = error_of(R"(
[launch]
time = "2020-06-21T12:00:00Z"
[gas]
free_lift = 0.0
)");
  EXPECT_NE(e.find("gas.free_lift = 0"), std::string::npos) << e;
  EXPECT_NE(e.find("must be in (0, 2]"), std::string::npos) << e;
}

TEST(FlightInput, BadDateAndBadModel) {
  EXPECT_NE(
      error_of("[launch]\ntime = \"2020-02-30T12:00\"\n[gas]\nfree_lift=0.1\n").find("launch.time"),
      std::string::npos);
  const std::string e = error_of(std::string(kGood) + "[drag]\nmodel = \"fast\"\n");
  EXPECT_NE(e.find("drag.model = \"fast\""), std::string::npos) << e;
  EXPECT_NE(e.find("per-axis"), std::string::npos) << e;  // lists the valid names
}

TEST(FlightInput, SyntaxErrorHasLineAndColumn) {
  const std::string e = error_of("[launch\ntime = 3\n");
  EXPECT_NE(e.find("case.toml:1:"), std::string::npos) << e;
}

TEST(FlightInput, MissingSoundingFile) {
  const std::string e =
      error_of(std::string(kGood) + "[atmosphere]\nmodel = \"sounding\"\nfile = \"nowhere.txt\"\n");
  EXPECT_NE(e.find("atmosphere.file"), std::string::npos) << e;
  EXPECT_NE(e.find("no such file"), std::string::npos) << e;
}

TEST(FlightCli, ExitCodesAndNoPartialOutput) {
  const fs::path d = temp_dir();
  {
    std::ofstream(d / "bad.toml") << kGood << "[balloon]\nvolume_m3 = -1\n";
    std::ofstream(d / "good.toml") << kGood;
  }
  EXPECT_EQ(run((d / "bad.toml").string() + " -o " + (d / "bad.h5").string()),
            2);  // no sub-command
  EXPECT_EQ(run("fly " + (d / "bad.toml").string() + " -o " + (d / "bad.h5").string()), 2);
  EXPECT_FALSE(fs::exists(d / "bad.h5"));
  EXPECT_EQ(run("fly " + (d / "missing.toml").string()), 2);
  // Output into a folder that does not exist: an input error before any work, nothing left behind.
  EXPECT_EQ(run("fly " + (d / "good.toml").string() + " -o " + (d / "no/such/dir/x.h5").string()),
            2);
  EXPECT_EQ(run("fly " + (d / "good.toml").string() + " -o " + (d / "good.h5").string() +
                " --summary-json " + (d / "good.json").string()),
            0);
  EXPECT_TRUE(fs::exists(d / "good.h5"));
  EXPECT_TRUE(fs::exists(d / "good.json"));
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().string().find(".partial"), std::string::npos) << e.path();
  EXPECT_EQ(io::read_string_attribute(d / "good.h5", "/", "file_type"), "sabat-flight");
  const auto alt = io::read_double_dataset(d / "good.h5", "/trajectory/altitude");
  EXPECT_GT(alt.size(), 10u);
  EXPECT_EQ(io::read_string_attribute(d / "good.h5", "/trajectory/altitude", "units"), "m");
  fs::remove_all(d);
}

TEST(Cli, OutputFolderCheckedBeforeAnyWork) {
  // Every command refuses an output in a missing folder at once (exit 2),
  // before a single flight is run.
  const std::string ens = std::string(SABAT_SOURCE_DIR) + "/ensembles/";
  EXPECT_EQ(run("ensemble " + ens + "ny-alesund-december.toml -o /nonexistent-dir/x.h5"), 2);
  EXPECT_EQ(
      run("ensemble " + ens + "ny-alesund-december.toml --summary-json /nonexistent-dir/x.json"),
      2);
  EXPECT_EQ(run("window " + ens + "ny-alesund-2019-window.toml --csv /nonexistent-dir/x.csv"), 2);
  EXPECT_EQ(run("fly " + ens + "isa-per-axis.toml --csv /nonexistent-dir/x.csv"), 2);
}

TEST(FlightInput, ResolvedConfigurationRoundTrips) {
  // The configuration echoed into output files (to_toml) reads back to the
  // same configuration: every key written is a key the reader knows.
  for (const char* name : {"isa-per-axis.toml", "isa-constant-cd.toml", "isa-variable.toml"}) {
    const FlightConfig a = load_flight_file(std::string(SABAT_SOURCE_DIR) + "/ensembles/" + name);
    const std::string text = to_toml(a);
    const FlightConfig b = parse_flight_toml(text, "echo.toml", ".");
    EXPECT_EQ(to_toml(b), text) << name;
    EXPECT_EQ(a.launch.time_unix, b.launch.time_unix);
    EXPECT_EQ(a.drag.model, b.drag.model);
    EXPECT_EQ(a.thermal_mode, b.thermal_mode);
    EXPECT_EQ(a.gas.free_lift, b.gas.free_lift);
    EXPECT_EQ(a.thermal.albedo, b.thermal.albedo);
  }
  FlightConfig c = parse_flight_toml(std::string(kGood) + R"(
[ballast]
mass_kg = 300.0
reserve_kg = 20.0
[[ballast.rule]]
type = "floor"
altitude_m = 25000.0
[[ballast.drop]]
time_s = 100.0
mass_kg = 5.0
[valve]
area_m2 = 0.5
[[valve.open]]
time_s = 50.0
duration_s = 10.0
)",
                                     "case.toml", ".");
  const std::string text = to_toml(c);
  EXPECT_EQ(to_toml(parse_flight_toml(text, "echo.toml", ".")), text);
}

// [atmosphere] above_top: "extend" (default) or "none"; anything else names
// the key, the value and the allowed values;
// a non-default value is echoed.
TEST(FlightInput, AboveTopValues) {
  const std::string bad = error_of(std::string(kGood) + "[atmosphere]\nabove_top = \"clamp\"\n");
  EXPECT_NE(bad.find("above_top"), std::string::npos) << bad;
  EXPECT_NE(bad.find("clamp"), std::string::npos) << bad;
  EXPECT_NE(bad.find("\"extend\""), std::string::npos) << bad;
  EXPECT_NE(bad.find("\"none\""), std::string::npos) << bad;
  const FlightConfig c =
      parse_flight_toml(std::string(kGood) + "[atmosphere]\nabove_top = \"none\"\n", "c.toml", ".");
  EXPECT_EQ(c.atmosphere.above_top, sabat::atmosphere::AboveTop::None);
  EXPECT_NE(to_toml(c).find("above_top"), std::string::npos);
  EXPECT_EQ(parse_flight_toml(to_toml(c), "echo.toml", ".").atmosphere.above_top,
            sabat::atmosphere::AboveTop::None);
  EXPECT_EQ(to_toml(parse_flight_toml(kGood, "c.toml", ".")).find("above_top"), std::string::npos);
}
