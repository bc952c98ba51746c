// The command line over the library: readable messages for bad arguments
// (exit 2, naming the option or file, the value and what was expected), and
// the library API (include/sabat/sabat.hpp) used without the command line.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>

#include "../ensemble/test_util.hpp"
#include "sabat/core/error.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/sabat.hpp"

namespace fs = std::filesystem;

namespace {

struct CliRun {
  int code = -1;
  std::string out;  // stdout and stderr
};

CliRun sabat_cli(const std::string& args) {
  const std::string cmd = std::string(SABAT_BINARY) + " " + args + " 2>&1";
  CliRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// The same with environment assignments before the command ("A=1 ").
CliRun sabat_cli_env(const std::string& env, const std::string& args) {
  const std::string cmd = env + std::string(SABAT_BINARY) + " " + args + " 2>&1";
  CliRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

fs::path write_file(const fs::path& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir / name) << text;
  return dir / name;
}

const char* kFlight = R"(
[launch]
time = "2020-06-21T12:00:00Z"
[gas]
free_lift = 0.12
[termination]
max_flight_time_s = 300.0
)";

}  // namespace

TEST(Cli, UnknownCommandIsNamedWithTheCommands) {
  const CliRun r = sabat_cli("flyy x.toml");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("unknown command 'flyy': the commands are fly, ensemble, export, window"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("A subcommand is required"), std::string::npos) << r.out;
}

TEST(Cli, RangeMessagesAreReadable) {
  const fs::path dir = test_util::temp_dir("cli");
  const fs::path e = write_file(dir, "e.toml", test_util::small_ensemble_text(2, 600.0));
  for (const auto& [args, want] :
       {std::pair<std::string, std::string>{"--members 0", "0: must be an integer >= 1"},
        {"--members -3", "-3: must be an integer >= 1"},
        {"--threads 0", "0: must be an integer >= 1"},
        {"--member -1", "-1: must be an integer >= 0"},
        {"--max-memory 0", "0: must be a number > 0"},
        {"--seed -1", "-1: must be an integer in [0, 9223372036854775807]"},
        // 2^64 - 1 was clamped to 2^63 - 1 (three seeds gave the same members).
        {"--seed 18446744073709551615",
         "18446744073709551615: must be an integer in [0, 9223372036854775807]"},
        {"--seed 9223372036854775808",
         "9223372036854775808: must be an integer in [0, 9223372036854775807]"}}) {
    const CliRun r =
        sabat_cli("ensemble " + e.string() + " " + args + " -o " + (dir / "x.h5").string());
    EXPECT_EQ(r.code, 2) << args << ": " << r.out;
    EXPECT_NE(r.out.find(want), std::string::npos) << args << ": " << r.out;
    EXPECT_EQ(r.out.find("1797"), std::string::npos) << args << ": " << r.out;  // DBL_MAX digits
    EXPECT_FALSE(fs::exists(dir / "x.h5"));
  }
}

TEST(Cli, LargestSeedIsUsedWhole) {
  // 2^63 - 1 is accepted and is that seed: the run records it.
  const fs::path dir = test_util::temp_dir("cli-seed");
  const fs::path e = write_file(dir, "e.toml", test_util::small_ensemble_text(1, 300.0));
  const CliRun r =
      sabat_cli("ensemble " + e.string() + " --quiet --seed 9223372036854775807 -o " +
                (dir / "a.h5").string() + " --summary-json " + (dir / "a.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(dir / "a.json");
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("9223372036854775807"), std::string::npos) << json;
}

TEST(Cli, FolderGivenAsAFileSaysSo) {
  const fs::path dir = test_util::temp_dir("cli-dir");
  for (const std::string cmd : {"ensemble", "window"}) {
    const CliRun r = sabat_cli(cmd + " " + dir.string() + " -o " + (dir / "x.h5").string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find(dir.string() + ": is a directory; expected " +
                         (cmd == "ensemble" ? "an ensemble" : "a window") + " file (TOML)"),
              std::string::npos)
        << r.out;
  }
}

TEST(Cli, EmptyFlightFileSaysTheLaunchTimeIsMissing) {
  const fs::path dir = test_util::temp_dir("cli-empty");
  const fs::path f = write_file(dir, "empty.toml", "");
  const CliRun r = sabat_cli("fly " + f.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(f.string() + ": launch.time is missing"), std::string::npos) << r.out;
}

TEST(Cli, DeprecatedSamplingNameWarnsOnTheTerminal) {
  const fs::path dir = test_util::temp_dir("cli-deprecated");
  const fs::path e = write_file(dir, "e.toml",
                                test_util::small_ensemble_text(1, 300.0) +
                                    "[[uncertain]]\nname = \"thermal.sky_ir_q0\"\n"
                                    "distribution = \"fixed\"\nvalue = 290.0\n");
  const CliRun r = sabat_cli("ensemble " + e.string() + " --quiet -o " + (dir / "a.h5").string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("sabat: warning: " + e.string() + ":"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"thermal.sky_ir_q0\" is deprecated: it is the flight-file key "
                       "\"thermal.sky_ir_q0_Wm2\""),
            std::string::npos)
      << r.out;
}

// The library without the command line.
TEST(Api, FlightFromAConfiguration) {
  const sabat::flight::FlightConfig cfg =
      sabat::flight::parse_flight_toml(kFlight, "api.toml", ".");
  const sabat::FlightOutcome o = sabat::run_flight(cfg);
  EXPECT_EQ(o.status, sabat::Status::Ok);
  EXPECT_EQ(o.result.summary.status, sabat::flight::FlightStatus::TimeLimit);
  EXPECT_DOUBLE_EQ(o.result.summary.flight_time_s, 300.0);
  EXPECT_NE(o.atmosphere.find("US"), std::string::npos) << o.atmosphere;
  sabat::flight::FlightConfig bad = cfg;
  bad.balloon.volume_m3 = 1e30;
  EXPECT_THROW(sabat::run_flight(bad), sabat::InputError);
}

// The max_failed_fraction policy is the library's: a run whose members all
// fail (every sampled volume is out of bounds) completes with status Failed
// and says why; with the threshold at 1 the same run passes.
TEST(Api, TooManyFailedMembersIsTheRunsStatus) {
  std::string text = test_util::small_ensemble_text(3, 300.0) +
                     "[[uncertain]]\nname = \"balloon.volume_m3\"\n"
                     "distribution = \"normal\"\nmean = 340000.0\nsigma = 1e9\n";
  sabat::EnsembleOutcome o =
      sabat::run_ensemble(sabat::ensemble::parse_ensemble_toml(text, "api.toml", "."));
  EXPECT_TRUE(o.extras.root);
  ASSERT_EQ(o.run.members.size(), 3u);
  EXPECT_EQ(o.statistics.n_failed, 3u);
  EXPECT_EQ(o.status, sabat::Status::Failed);
  EXPECT_NE(o.message.find("3 of 3 members failed (100 %), more than "
                           "statistics.max_failed_fraction = 0.5"),
            std::string::npos)
      << o.message;
  sabat::ensemble::EnsembleConfig c = sabat::ensemble::parse_ensemble_toml(text, "api.toml", ".");
  c.statistics.max_failed_fraction = 1.0;
  EXPECT_EQ(sabat::run_ensemble(c).status, sabat::Status::Ok);
  // And through the command line: exit 1, the output written.
  const fs::path dir = test_util::temp_dir("api-failed");
  const fs::path e = write_file(dir, "e.toml", text);
  const CliRun r = sabat_cli("ensemble " + e.string() + " --quiet -o " + (dir / "a.h5").string());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("more than statistics.max_failed_fraction = 0.5; the output was written"),
            std::string::npos)
      << r.out;
  EXPECT_TRUE(fs::exists(dir / "a.h5"));
}

TEST(Cli, FileForAnotherCommandNamesTheCommand) {
  // An ensemble file given to fly said "unknown key 'duration_s'".
  const std::string ens = std::string(SABAT_SOURCE_DIR) + "/ensembles/";
  const fs::path dir = test_util::temp_dir("cli-kind");
  for (const auto& [cmd, file, want] :
       {std::tuple<std::string, std::string, std::string>{
            "fly", "ny-alesund-december.toml",
            "this is an ensemble file (it has `members`), not a flight file: run it with `sabat "
            "ensemble "},
        {"fly", "ny-alesund-2019-window.toml",
         "this is a window file (it has [candidates]), not a flight file: run it with `sabat "
         "window "},
        {"ensemble", "isa-per-axis.toml",
         "this is a flight file (it has [launch]), not an ensemble file: run it with `sabat fly "},
        {"ensemble", "ny-alesund-2019-window.toml",
         "this is a window file (it has [candidates]), not an ensemble file"},
        {"window", "ny-alesund-december.toml",
         "this is an ensemble file (it has `members`), not a window file"},
        {"window", "isa-per-axis.toml", "this is a flight file (it has [launch]), not a window"}}) {
    const CliRun r = sabat_cli(cmd + " " + ens + file + " -o " + (dir / "x.h5").string());
    EXPECT_EQ(r.code, 2) << cmd << " " << file << ": " << r.out;
    EXPECT_NE(r.out.find(ens + file + ": " + want), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("unknown key"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir / "x.h5"));
  }
}

TEST(Cli, FlyWritesTheDefaultOutput) {
  // Without -o, fly writes <flight file stem>.h5 in the working folder, as
  // ensemble and window do.
  const fs::path dir = test_util::temp_dir("cli-fly-default");
  const fs::path f = write_file(dir, "short-flight.toml", kFlight);
  const std::string cmd = "cd " + dir.string() + " && " + SABAT_BINARY + " fly short-flight.toml";
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int st = pclose(p);
  ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << out;
  EXPECT_NE(out.find("output: short-flight.h5"), std::string::npos) << out;
  ASSERT_TRUE(fs::exists(dir / "short-flight.h5"));
  std::ifstream h5(dir / "short-flight.h5", std::ios::binary);
  std::array<char, 8> magic{};
  h5.read(magic.data(), magic.size());
  EXPECT_EQ(std::string(magic.data(), 8), std::string("\x89HDF\r\n\x1a\n", 8));
}

TEST(Cli, ProgressLinesInALog) {
  // stderr is a pipe here (not a terminal): one line at most every
  // SABAT_PROGRESS_INTERVAL_S and one at the end; --quiet silences them.
  const fs::path dir = test_util::temp_dir("cli-progress");
  // 600 members of 10 h on 1 thread: at least ~1.5 s on an idle machine
  // (~400 flights/s), so that the runner, which reports every 0.5 s, reports
  // during the run and not only at its end.
  const fs::path e = write_file(dir, "e.toml", test_util::small_ensemble_text(600, 36000.0));
  const std::string base = "ensemble " + e.string() + " --threads 1 -o " + (dir / "a.h5").string();
  const CliRun r = sabat_cli(base);  // default interval 15 s: only the final line
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("sabat: progress 600/600 members (100 %), "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" flights/s, ETA 0 s\n"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find('\r'), std::string::npos) << "no terminal line in a log";
  // A short interval: lines as the run goes, each done/total with a rate and an ETA.
  const std::string env = "SABAT_PROGRESS_INTERVAL_S=0.01 ";
  const CliRun fast = sabat_cli_env(env, base);
  ASSERT_EQ(fast.code, 0) << fast.out;
  int lines = 0;
  long long last = -1;
  for (std::size_t at = fast.out.find("sabat: progress "); at != std::string::npos;
       at = fast.out.find("sabat: progress ", at + 1)) {
    const long long done = std::stoll(fast.out.substr(at + 16));
    EXPECT_GT(done, last) << fast.out;
    last = done;
    ++lines;
    const std::string line = fast.out.substr(at, fast.out.find('\n', at) - at);
    EXPECT_NE(line.find("/600 members ("), std::string::npos) << line;
    EXPECT_NE(line.find(" flights/s, ETA "), std::string::npos) << line;
  }
  EXPECT_GE(lines, 2) << fast.out;
  EXPECT_EQ(last, 600);
  EXPECT_EQ(sabat_cli_env(env, base + " --quiet").out.find("progress"), std::string::npos);
  const CliRun bad = sabat_cli_env("SABAT_PROGRESS_INTERVAL_S=soon ", base);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("SABAT_PROGRESS_INTERVAL_S = 'soon': expected seconds between progress "
                         "lines"),
            std::string::npos)
      << bad.out;
}

TEST(Cli, RunKeepingNoMemberWarnsNamingTheKey) {
  // The December study flown for 40 h: every member lands on its own after
  // 25-35 h (test_runner.cpp). Discarding what lands before 40 h keeps none:
  // a loud warning naming the key; before 30 h some: one line with the count.
  const fs::path dir = test_util::temp_dir("cli-kept");
  const std::string src = SABAT_SOURCE_DIR;
  std::ifstream in(src + "/ensembles/ny-alesund-december.toml");
  std::string t((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto replace = [&t](const std::string& a, const std::string& b) {
    ASSERT_NE(t.find(a), std::string::npos) << a;
    t.replace(t.find(a), a.size(), b);
  };
  replace("members = 1000", "members = 14");
  replace("duration_s = 36000.0", "duration_s = 144000.0");
  replace("../soundings/ny-alesund", src + "/soundings/ny-alesund");
  replace("\"isa-per-axis.toml\"", "\"" + src + "/ensembles/isa-per-axis.toml\"");
  replace("discard_landed_before_s = 36000.0", "discard_landed_before_s = 144000.0");
  const fs::path e = write_file(dir, "e.toml", t);
  const CliRun r = sabat_cli("ensemble " + e.string() + " --quiet -o " + (dir / "a.h5").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("sabat: warning: NO MEMBER KEPT: 0 of 14 members are in the statistics"),
            std::string::npos)
      << r.out;
  EXPECT_NE(
      r.out.find("14 landed on their own before 144000 s (statistics.discard_landed_before_s)"),
      std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("set statistics.discard_landed_before_s = 0"), std::string::npos) << r.out;
  replace("discard_landed_before_s = 144000.0", "discard_landed_before_s = 108000.0");
  write_file(dir, "e.toml", t);
  const CliRun some =
      sabat_cli("ensemble " + e.string() + " --quiet -o " + (dir / "a.h5").string() +
                " --summary-json " + (dir / "a.json").string());
  ASSERT_EQ(some.code, 0) << some.out;
  std::ifstream js(dir / "a.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  const auto kept = j["n_kept"].get<long long>();
  EXPECT_GT(kept, 0);
  EXPECT_LT(kept, 14);
  EXPECT_NE(some.out.find(fmt::format("sabat: kept {} of 14 members in the statistics: {} landed "
                                      "on their own before 108000 s",
                                      kept, 14 - kept)),
            std::string::npos)
      << some.out;
  EXPECT_EQ(some.out.find("NO MEMBER KEPT"), std::string::npos);
}
