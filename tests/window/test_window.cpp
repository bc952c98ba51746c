// The window driver end to end on a small archive, its determinism, the CLI,
// and bad window files (each an InputError naming file, key and value,
// raised before any flight runs).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "../key_tables.hpp"
#include "sabat/core/error.hpp"
#include "sabat/io/hdf5.hpp"
#include "sabat/window/config.hpp"
#include "sabat/window/keys.hpp"
#include "sabat/window/output.hpp"
#include "sabat/window/window.hpp"

namespace fs = std::filesystem;
namespace sw = sabat::window;

namespace {

const fs::path kSource = SABAT_SOURCE_DIR;
const fs::path kEnsembles = kSource / "ensembles";

// Three January days of 2019 (or the candidates given), 8 members, 3.5 h flights.
std::string small_window(const std::string& candidates =
                             "from = \"2019-01-01T12:00:00Z\"\n"
                             "to = \"2019-01-03T12:00:00Z\"\n",
                         const std::string& mission_extra = "") {
  return "name = \"test window\"\n"
         "members = 8\n"
         "seed = 7\n"
         "flight = \"isa-per-axis.toml\"\n"
         "[soundings]\n"
         "glob = \"../soundings/ny-alesund/ID_01004_2019*\"\n"
         "hours = [12]\n"
         "[statistics]\n"
         "grid_step_s = 120.0\n"
         "[candidates]\n" +
         candidates +
         "[mission]\n"
         "min_float_altitude_m = 30000.0\n"
         "min_float_duration_s = 1800.0\n"
         "flight_time_s = 12600.0\n"
         "descent_allowance_s = 3600.0\n"
         "recovery_area = \"svalbard-recovery.geojson\"\n"
         "forbidden_zones = \"longyearbyen-forbidden.geojson\"\n"
         "max_landing_distance_km = 200.0\n" +
         mission_extra +
         "[mission.thresholds]\n"
         "at_sea = 0.5\n"
         "[[uncertain]]\n"
         "name = \"gas.free_lift\"\n"
         "distribution = \"uniform\"\n"
         "min = 0.15\n"
         "max = 0.25\n"
         "[[uncertain]]\n"
         "name = \"drag.K_CD\"\n"
         "distribution = \"normal\"\n"
         "mean = 19.8\n"
         "sigma = 1.2\n";
}

sw::WindowConfig parse(const std::string& text) {
  return sw::parse_window_toml(text, (kEnsembles / "test-window.toml").string(), kEnsembles);
}

std::string error_of(const std::string& text, bool prepare = false) {
  try {
    sw::WindowConfig c = parse(text);
    if (prepare) sw::prepare_window(std::move(c));
  } catch (const sabat::InputError& e) {
    return e.what();
  }
  return "";
}

fs::path temp(const std::string& name) {
  return fs::temp_directory_path() / name;
}

// "s" in double quotes (built by append: GCC 12 warns falsely on operator+ here).
std::string quoted(const std::string& s) {
  std::string q;
  q.reserve(s.size() + 2);
  q.append(1, '"').append(s).append(1, '"');
  return q;
}

// s with the first `from` replaced by `to` (from must occur).
std::string subst(const std::string& s, const std::string& from, const std::string& to) {
  const std::size_t i = s.find(from);
  EXPECT_NE(i, std::string::npos) << from;
  if (i == std::string::npos) return s;
  return s.substr(0, i) + to + s.substr(i + from.size());
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

TEST(WindowConfig, Reads) {
  const sw::WindowConfig c = parse(small_window());
  EXPECT_EQ(c.ensemble.members, 8);
  EXPECT_EQ(c.ensemble.seed, 7u);
  EXPECT_EQ(c.ensemble.uncertain.size(), 2u);
  EXPECT_EQ(c.candidates.times_unix.size(), 3u);
  EXPECT_DOUBLE_EQ(c.ensemble.duration_s, 16200.0);
  EXPECT_DOUBLE_EQ(c.ensemble.flight.termination.cutdown_time_s, 12600.0);
  EXPECT_DOUBLE_EQ(c.ensemble.discard_before_s(), 0.0);
  EXPECT_EQ(c.mission.recovery.size(), 1u);
  EXPECT_EQ(c.mission.forbidden.size(), 1u);
  EXPECT_DOUBLE_EQ(c.mission.threshold[static_cast<std::size_t>(sw::Risk::AtSea)], 0.5);
  EXPECT_DOUBLE_EQ(c.mission.threshold[static_cast<std::size_t>(sw::Risk::TooFar)], 0.1);
  ASSERT_TRUE(c.mission.shoreline);
  EXPECT_EQ(c.mission.shoreline->resolution(), "i");

  const sw::WindowConfig l =
      parse(small_window("times = [\"2019-06-02T12:00:00Z\", \"2019-06-01T12:00:00Z\"]\n"));
  ASSERT_EQ(l.candidates.times_unix.size(), 2u);
  EXPECT_LT(l.candidates.times_unix[0], l.candidates.times_unix[1]);
  const sw::WindowConfig m = parse(small_window("month = \"2019-02\"\nhour_utc = 12\n"));
  EXPECT_EQ(m.candidates.times_unix.size(), 28u);
}

TEST(WindowConfig, BadInput) {
  // A threshold outside [0, 1]: file, line, key, value.
  std::string e = error_of(subst(small_window(), "[mission.thresholds]\n",
                                 "[mission.thresholds]\nfloat_too_low = 1.5\n"));
  EXPECT_NE(e.find("test-window.toml:"), std::string::npos) << e;
  EXPECT_NE(e.find("mission.thresholds.float_too_low = 1.5"), std::string::npos) << e;
  std::string text = small_window();
  text = subst(text, "at_sea = 0.5", "at_sea = -0.1");
  e = error_of(text);
  EXPECT_NE(e.find("mission.thresholds.at_sea = -0.1"), std::string::npos) << e;

  // Malformed GeoJSON and an unclosed polygon: the window key and the GeoJSON file.
  const fs::path bad = temp("sabat-bad.geojson"), open_ring = temp("sabat-open.geojson");
  std::ofstream(bad) << "{\"type\": \"Polygon\", \"coordinates\": [[[0, 0], [1, 0]";
  std::ofstream(open_ring)
      << R"({"type": "Polygon", "coordinates": [[[10, 74], [35, 74], [35, 81], [10, 81]]]})";
  text = small_window();
  text = subst(text, "\"svalbard-recovery.geojson\"", quoted(bad.string()));
  e = error_of(text);
  EXPECT_NE(e.find("mission.recovery_area"), std::string::npos) << e;
  EXPECT_NE(e.find(bad.string()), std::string::npos) << e;
  EXPECT_NE(e.find("malformed JSON"), std::string::npos) << e;
  text = small_window();
  text = subst(text, "\"longyearbyen-forbidden.geojson\"",
               std::string(1, '[').append(quoted(open_ring.string())).append(1, ']'));
  e = error_of(text);
  EXPECT_NE(e.find("mission.forbidden_zones"), std::string::npos) << e;
  EXPECT_NE(e.find("does not close"), std::string::npos) << e;
  fs::remove(bad);
  fs::remove(open_ring);

  // A date range without soundings (the archive ends in 2019 for this glob).
  e = error_of(small_window("from = \"2021-03-01T12:00:00Z\"\nto = \"2021-03-10T12:00:00Z\"\n"),
               true);
  EXPECT_NE(e.find("test-window.toml:"), std::string::npos) << e;
  EXPECT_NE(e.find("candidates.from = \"2021-03-01T12:00:00Z\""), std::string::npos) << e;
  EXPECT_NE(e.find("none of the 10 candidate"), std::string::npos) << e;

  // Others: unknown keys, bad times, a duration the mission owns, a bad go rule.
  e = error_of(small_window("from = \"2019-01-01T12:00:00Z\"\nto = \"2019-01-03T12:00:00Z\"\n",
                            "max_wind = 3\n"));
  EXPECT_NE(e.find("mission.max_wind"), std::string::npos) << e;
  e = error_of(small_window("from = \"2019-13-01\"\nto = \"2019-01-03T12:00:00Z\"\n"));
  EXPECT_NE(e.find("candidates.from = \"2019-13-01\""), std::string::npos) << e;
  e = error_of(small_window("from = \"2019-01-05T12:00:00Z\"\nto = \"2019-01-03T12:00:00Z\"\n"));
  EXPECT_NE(e.find("candidates.to"), std::string::npos) << e;
  e = error_of(small_window("times = []\n"));
  EXPECT_NE(e.find("candidates.times"), std::string::npos) << e;
  e = error_of("duration_s = 100.0\n" + small_window());
  EXPECT_NE(e.find("duration_s = 100"), std::string::npos) << e;
  e = error_of(small_window("from = \"2019-01-01T12:00:00Z\"\nto = \"2019-01-03T12:00:00Z\"\n",
                            "go_rule = \"lucky\"\n"));
  EXPECT_NE(e.find("mission.go_rule = \"lucky\""), std::string::npos) << e;
  // An ensemble-file error keeps the window file's line numbers.
  text = small_window();
  text = subst(text, "sigma = 1.2", "sigma = -1.2");
  e = error_of(text);
  const int line = [&] {
    int n = 1;
    for (std::size_t i = 0; i < text.find("sigma = -1.2"); ++i) n += text[i] == '\n';
    return n;
  }();
  EXPECT_NE(e.find("test-window.toml:" + std::to_string(line) + ":"), std::string::npos) << e;
}

TEST(Window, EndToEndAndDeterminism) {
  sw::PreparedWindow w = sw::prepare_window(parse(small_window(
      "times = [\"2019-01-01T12:00:00Z\", \"2019-01-02T12:00:00Z\", \"2019-06-20T12:00:00Z\","
      " \"2019-06-21T12:00:00Z\", \"2019-06-21T18:00:00Z\"]\nsounding_tolerance_h = 3\n")));
  // 18 UT has no 12 UT sounding within 3 h: skipped.
  ASSERT_EQ(w.launch_time_unix.size(), 4u);
  ASSERT_EQ(w.skipped_time_unix.size(), 1u);
  sw::WindowOptions o1, o2;
  o1.threads = 1;
  o2.threads = 2;
  const sw::WindowResult r1 = sw::run_window(w, o1);
  const sw::WindowResult r2 = sw::run_window(w, o2);
  ASSERT_EQ(r1.candidates.size(), 4u);
  EXPECT_EQ(r1.flights, 32);
  EXPECT_EQ(sw::csv_table(w, r1), sw::csv_table(w, r2));
  for (std::size_t c = 0; c < 4; ++c) {
    const sw::CandidateResult& a = r1.candidates[c];
    EXPECT_EQ(a.outcomes.size(), 8u);
    EXPECT_EQ(a.risks.risk[0].n, 8);
    for (std::size_t m = 0; m < 8; ++m) {
      const auto& x = a.run.members[m].summary;
      const auto& y = r2.candidates[c].run.members[m].summary;
      EXPECT_EQ(std::memcmp(&x.float_altitude_m, &y.float_altitude_m, sizeof(double)), 0);
      EXPECT_EQ(std::memcmp(&x.landing_lat_deg, &y.landing_lat_deg, sizeof(double)), 0);
      EXPECT_EQ(std::memcmp(&x.landing_lon_deg, &y.landing_lon_deg, sizeof(double)), 0);
    }
    // Common random numbers: member m has the same draws in every candidate.
    EXPECT_EQ(a.run.members[3].sampled, r1.candidates[0].run.members[3].sampled);
    // Cut down at 3.5 h, on the ground by the end: landing risks are judged.
    for (const sw::MemberOutcome& o : a.outcomes) EXPECT_TRUE(o.landed);
    for (const sw::RiskEstimate& e : a.risks.risk) {
      EXPECT_LE(e.ci.lo, e.p);
      EXPECT_GE(e.ci.hi, e.p);
    }
    const sw::RiskEstimate& far = a.risks.risk[static_cast<std::size_t>(sw::Risk::TooFar)];
    std::int64_t k = 0;
    for (const auto& m : a.run.members) k += m.landing_distance_km > 200.0 ? 1 : 0;
    EXPECT_EQ(far.k, k);
  }
  // Ranked: go candidates first, margins ascending among them.
  for (std::size_t k = 1; k < r1.ranking.size(); ++k) {
    const sw::CandidateRisks& a = r1.candidates[r1.ranking[k - 1]].risks;
    const sw::CandidateRisks& b = r1.candidates[r1.ranking[k]].risks;
    EXPECT_TRUE(a.go >= b.go);
    if (a.go == b.go) {
      EXPECT_LE(a.margin, b.margin);
    }
  }

  // CSV columns.
  const std::string csv = sw::csv_table(w, r1);
  const std::string header = csv.substr(0, csv.find('\n'));
  for (const char* col :
       {"launch_time", "go", "members", "p_float_too_low", "p_float_too_low_lo",
        "p_float_too_low_hi", "p_at_sea", "p_at_sea_hi", "p_outside_recovery", "p_forbidden_zone",
        "p_too_far_lo", "p_float_too_short", "float_altitude_mean_m", "float_duration_mean_s"})
    EXPECT_NE(header.find(col), std::string::npos) << col;
  EXPECT_NE(csv.find("\n2019-06-2"), std::string::npos);
  EXPECT_TRUE(csv.find(",true,") != std::string::npos || csv.find(",false,") != std::string::npos);

  // HDF5.
  const fs::path h5 = temp("sabat-test-window.h5");
  sw::write_window_hdf5(h5, w, r1);
  sabat::io::H5InputFile f(h5);
  EXPECT_EQ(f.string_attribute("/", "file_type"), "sabat-window");
  EXPECT_EQ(f.numeric_attribute("/", "format_version"), 3.0);
  EXPECT_EQ(f.string_attribute("/", "Conventions"), "CF-1.10");
  EXPECT_EQ(f.numeric_attribute("/", "seed"), 7.0);
  EXPECT_NE(f.string_attribute("/", "config_toml").find("[mission]"), std::string::npos);
  EXPECT_EQ(f.doubles("risks/launch_time_unix").size(), 4u);
  EXPECT_EQ(f.doubles("risks/p_too_far").size(), 4u);
  // Format 3: every kind of data is one group along the dimension `candidate`
  // (coordinate variable 0..n-1), no group per candidate.
  EXPECT_FALSE(f.exists("candidates"));
  EXPECT_EQ(f.doubles("risks/candidate"), (std::vector<double>{0, 1, 2, 3}));
  const std::size_t nt = w.base.grid_t_s.size();
  EXPECT_EQ(f.shape("timeseries/altitude_mean"), (std::vector<std::size_t>{4, nt}));
  EXPECT_EQ(f.doubles("timeseries/time"), w.base.grid_t_s);
  const std::vector<double> alt = f.doubles("timeseries/altitude_mean");
  const std::vector<double>& alt2 = r1.candidates[2].statistics.altitude.mean;
  for (std::size_t k = 0; k < nt; k += 37)
    if (std::isfinite(alt2[k])) {
      EXPECT_EQ(alt[2 * nt + k], alt2[k]) << k;
    }
  const std::size_t np = w.config.ensemble.statistics.percentiles.size();
  EXPECT_EQ(f.shape("timeseries/altitude_all_percentiles"), (std::vector<std::size_t>{4, nt, np}));
  // The ensemble file's landing zone, one row per candidate: a 2 x 2 covariance, symmetric.
  EXPECT_EQ(f.shape("landing/covariance_km2"), (std::vector<std::size_t>{4, 2, 2}));
  const std::vector<double> cov = f.doubles("landing/covariance_km2");
  EXPECT_EQ(cov[2 * 4 + 1], cov[2 * 4 + 2]);
  const sabat::ensemble::LandingZone& z2 = r1.candidates[2].statistics.landing;
  EXPECT_EQ(cov[2 * 4 + 0], z2.cov_ee_km2);
  EXPECT_EQ(cov[2 * 4 + 3], z2.cov_nn_km2);
  EXPECT_EQ(f.doubles("landing/n")[2], static_cast<double>(z2.n));
  EXPECT_EQ(f.shape("members/float_altitude_m"), (std::vector<std::size_t>{4, 8}));
  const double fa_file = f.doubles("members/float_altitude_m")[2 * 8 + 5];
  const double fa_run = r1.candidates[2].run.members[5].summary.float_altitude_m;
  EXPECT_TRUE(fa_file == fa_run || (std::isnan(fa_file) && std::isnan(fa_run)));
  EXPECT_EQ(f.shape("members/fails"), (std::vector<std::size_t>{4, 8, sw::kNumRisks}));
  EXPECT_EQ(f.strings("members/status").size(), 32u);
  EXPECT_EQ(f.string_attribute("mission", "gshhg_resolution"), "i");
  fs::remove(h5);
}

TEST(Window, CommandLine) {
  const fs::path toml = temp("sabat-cli-window.toml");
  std::string text = small_window();
  for (const char* f :
       {"isa-per-axis.toml", "svalbard-recovery.geojson", "longyearbyen-forbidden.geojson"}) {
    const std::string q = std::string("\"") + f + "\"";
    text = subst(text, q, quoted((kEnsembles / f).string()));
  }
  text = subst(text, "\"../soundings",
               quoted((kSource / "soundings").string())
                   .substr(0, (kSource / "soundings").string().size() + 1));
  std::ofstream(toml) << text;
  const fs::path h5 = temp("sabat-cli-window.h5"), csv = temp("sabat-cli-window.csv");
  const std::string cmd = std::string(SABAT_BINARY) + " window " + toml.string() + " -o " +
                          h5.string() + " --csv " + csv.string() +
                          " --members 4 --threads 2 --quiet";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const std::string out = slurp(csv);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 4);  // header + 3 candidates
  EXPECT_NE(out.find(",4,4,"), std::string::npos) << out;  // members, evaluated
  // Bad input: exit code 2, nothing written.
  std::string bad = text;
  bad = subst(bad, "at_sea = 0.5", "at_sea = 2");
  std::ofstream(toml) << bad;
  fs::remove(h5);
  const int rc = std::system((cmd + " 2>/dev/null").c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  EXPECT_FALSE(fs::exists(h5));
  // --importance without --batch: exit code 2 naming --batch, nothing written.
  std::ofstream(toml) << text;
  const fs::path err = temp("sabat-cli-window.err");
  const int rc2 = std::system((cmd + " --importance 2>" + err.string()).c_str());
  EXPECT_EQ(WEXITSTATUS(rc2), 2);
  EXPECT_NE(slurp(err).find("--importance needs --batch N"), std::string::npos) << slurp(err);
  EXPECT_FALSE(fs::exists(h5));
  fs::remove(err);
  fs::remove(toml);
  fs::remove(csv);
}

// Adaptive allocation (--batch): each candidate flies members 0, 1, ... in
// batches of 8 and stops once its verdict is settled (Risk.VerdictSettled),
// at most the file's 24. The verdicts are those of flying all 24 wherever
// the allocation went to 24, and for a candidate settled early they are the
// verdict of its members, which are bitwise the first members of the full
// run (member ids key the random numbers); the run is the same for 1 and 2
// threads; fewer flights in total.
TEST(Window, AdaptiveAllocationKeepsTheVerdicts) {
  sw::PreparedWindow w = sw::prepare_window(
      parse(subst(small_window("times = [\"2019-01-01T12:00:00Z\", \"2019-01-02T12:00:00Z\","
                               " \"2019-06-20T12:00:00Z\", \"2019-06-21T12:00:00Z\"]\n"
                               "sounding_tolerance_h = 3\n"),
                  "members = 8", "members = 24")));
  sw::WindowOptions full, a1, a2;
  full.threads = 2;
  a1.threads = 1;
  a2.threads = 2;
  a1.batch = a2.batch = 8;
  const sw::WindowResult rf = sw::run_window(w, full);
  const sw::WindowResult r1 = sw::run_window(w, a1);
  const sw::WindowResult r2 = sw::run_window(w, a2);
  EXPECT_EQ(sw::csv_table(w, r1), sw::csv_table(w, r2));
  EXPECT_EQ(rf.flights, 4 * 24);
  EXPECT_LT(r1.flights, rf.flights);
  EXPECT_EQ(r1.batch, 8);
  int early = 0;
  for (std::size_t c = 0; c < 4; ++c) {
    const sw::CandidateResult& a = r1.candidates[c];
    const sw::CandidateResult& f = rf.candidates[c];
    const std::size_t n = a.run.members.size();
    EXPECT_TRUE(n == 8 || n == 16 || n == 24) << n;
    EXPECT_EQ(a.risks.go, f.risks.go) << c;
    if (n < 24) {
      ++early;
      EXPECT_TRUE(sw::verdict_settled(a.risks, w.config.mission)) << c;
    }
    for (std::size_t m = 0; m < n; ++m) {
      EXPECT_EQ(a.run.members[m].id, f.run.members[m].id);
      const auto& x = a.run.members[m].summary;
      const auto& y = f.run.members[m].summary;
      EXPECT_EQ(std::memcmp(&x.landing_lat_deg, &y.landing_lat_deg, sizeof(double)), 0);
      EXPECT_EQ(std::memcmp(&x.float_altitude_m, &y.float_altitude_m, sizeof(double)), 0);
    }
  }
  EXPECT_GE(early, 1);
  const fs::path h5 = temp("sabat-test-window-adaptive.h5");
  sw::write_window_hdf5(h5, w, r1);
  sabat::io::H5InputFile file(h5);
  EXPECT_EQ(file.numeric_attribute("/", "batch"), 8.0);
  EXPECT_EQ(file.numeric_attribute("/", "members_per_candidate"), 24.0);
  fs::remove(h5);
}

// The key table of the window file's own tables (window/keys.hpp): the docs
// carry the tables it generates; SABAT_UPDATE_DOCS=1 rewrites them.
TEST(WindowKeys, DocsTablesAreTheGeneratedOnes) {
  sabat::test::expect_generated_tables(kSource / "docs/window-file.md", "keys",
                                       sw::window_key_tables(), sw::window_keys_markdown,
                                       "WindowKeys.DocsTables");
}

// One row per risk threshold, in the order of kRiskNames; defaults in bounds.
TEST(WindowKeys, EveryKeyOnceWithItsDefaultInBounds) {
  std::set<std::string> names;
  sw::WindowConfig d;
  std::size_t thresholds = 0;
  for (const sw::WindowKey& k : sw::window_keys()) {
    EXPECT_TRUE(names.insert(k.name()).second) << k.name() << " twice";
    EXPECT_FALSE(k.description.empty()) << k.name();
    if (k.table == "mission.thresholds") {
      EXPECT_EQ(k.key, sw::kRiskNames[thresholds++]);
    }
    if (const auto* ref = std::get_if<double& (*)(sw::WindowConfig&)>(&k.slot)) {
      const double v = (*ref)(d) / k.scale;
      EXPECT_TRUE(std::isnan(v) || k.bounds.contains(v)) << k.name() << " default " << v;
    }
  }
  EXPECT_EQ(thresholds, sw::kNumRisks);
}

// Every bounded number of [candidates] and [mission] is refused just outside
// its bounds, naming file, line, key, value and the bound.
TEST(WindowKeys, ReaderRefusesNumbersOutsideTheirBounds) {
  const auto read = [](const sw::WindowKey& k, const std::string& v) {
    const std::string line = fmt::format("{} = {}\n", k.key, v);
    const bool month = k.key == "hour_utc";
    std::string text =
        "flight = \"isa-per-axis.toml\"\n[soundings]\nfolder = \"../soundings/ny-alesund\"\n";
    text += month
                ? "[candidates]\nmonth = \"2019-12\"\n"
                : "[candidates]\nfrom = \"2019-12-15T12:00:00Z\"\nto = \"2019-12-16T12:00:00Z\"\n";
    if (k.table == "candidates") text += line;
    text += "[mission]\n";
    if (k.table == "mission") text += line;
    if (k.table == "mission.thresholds") text += "[mission.thresholds]\n" + line;
    (void)parse(text);
  };
  const int checked = sabat::test::expect_bounds_refused<sw::WindowConfig>(sw::window_keys(), read,
                                                                           "test-window.toml");
  EXPECT_GE(checked, 14);
}

// Importance sampling (--batch N --importance, window/importance.hpp) in
// the window driver: opt-in (needs batch; the plain and batch-only runs are
// untouched), bitwise the same for 1 and 2 threads, the pilot's members
// bitwise those of the batch-only run, candidates without a proposal
// judged exactly as with batch alone, and the weighted members of the
// others judged with their weights (each <= 1 / defensive fraction).
TEST(Window, ImportanceSamplingIsOptInAndReproducible) {
  sw::PreparedWindow w = sw::prepare_window(parse(subst(
      subst(subst(subst(small_window("times = [\"2019-01-31T12:00:00Z\", \"2019-02-03T12:00:00Z\","
                                     " \"2019-06-20T12:00:00Z\"]\nsounding_tolerance_h = 3\n"),
                        "max_landing_distance_km = 200.0", "max_landing_distance_km = 60.0"),
                  "min_float_duration_s = 1800.0", "min_float_duration_s = 300.0"),
            "at_sea = 0.5\n", "at_sea = 0.5\ntoo_far = 0.05\n"),
      "members = 8", "members = 24")));
  sw::WindowOptions plain, i1, i2;
  plain.batch = i1.batch = i2.batch = 8;
  i1.importance = i2.importance = true;
  i1.threads = 1;
  i2.threads = 2;
  const sw::WindowResult rp = sw::run_window(w, plain);
  const sw::WindowResult r1 = sw::run_window(w, i1);
  const sw::WindowResult r2 = sw::run_window(w, i2);
  EXPECT_EQ(sw::csv_table(w, r1), sw::csv_table(w, r2));
  EXPECT_FALSE(rp.importance);
  EXPECT_TRUE(r1.importance);
  EXPECT_EQ(sw::csv_table(w, rp).find("p_at_sea_se"), std::string::npos);
  EXPECT_NE(sw::csv_table(w, r1).find("p_too_far_se"), std::string::npos);
  int active = 0;
  for (std::size_t c = 0; c < r1.candidates.size(); ++c) {
    const sw::CandidateResult& a = r1.candidates[c];
    const sw::CandidateResult& b = rp.candidates[c];
    if (!a.proposal.active()) {
      EXPECT_EQ(a.pilot, 0);
      EXPECT_EQ(a.run.members.size(), b.run.members.size()) << c;
      for (std::size_t k = 0; k < sw::kNumRisks; ++k) {
        EXPECT_EQ(a.risks.risk[k].k, b.risks.risk[k].k);
        EXPECT_EQ(a.risks.risk[k].p, b.risks.risk[k].p);
        EXPECT_TRUE(std::isnan(a.risks.risk[k].se));
      }
      continue;
    }
    ++active;
    EXPECT_EQ(a.pilot, 8);
    EXPECT_LT(a.proposal.target, sw::kNumRisks);
    EXPECT_LE(w.config.mission.threshold[a.proposal.target], sw::kRareThreshold);
    const std::size_t n = a.run.members.size();
    ASSERT_EQ(a.weight.size(), n);
    std::int64_t evaluated_after = 0;
    for (std::size_t m = 0; m < n; ++m) {
      const auto& x = a.run.members[m];
      if (x.id < a.pilot) {
        // the pilot: the batch-only run's members, weight 1
        EXPECT_EQ(a.weight[m], 1.0);
        EXPECT_EQ(x.sampled, b.run.members[m].sampled);
        EXPECT_EQ(std::memcmp(&x.summary.float_altitude_m,
                              &b.run.members[m].summary.float_altitude_m, sizeof(double)),
                  0);
      } else {
        EXPECT_LE(a.weight[m], 1.0 / a.proposal.defensive);
        EXPECT_GT(a.weight[m], 0.0);
        evaluated_after += a.outcomes[m].evaluated ? 1 : 0;
        // the mixture's nominal component draws the plain member's values
        const sabat::ensemble::EnsembleConfig cfg = sw::candidate_ensemble(w, c).config;
        const sw::Draw plain_draw =
            sw::proposal_draw(cfg, sw::stream_layout(cfg), sw::Proposal{}, x.id);
        if (!a.shifted[m]) {
          EXPECT_EQ(x.sampled, plain_draw.values);
        } else {
          EXPECT_NE(x.sampled, plain_draw.values);
        }
      }
    }
    // The statistics describe the nominal draws: exactly the members not
    // shifted, every one of them at launch (altitude_all.n at t = 0).
    std::int64_t nominal = 0, nominal_kept = 0;
    for (std::size_t m = 0; m < n; ++m) {
      if (a.shifted[m]) continue;
      ++nominal;
      nominal_kept += a.run.members[m].kept ? 1 : 0;
    }
    EXPECT_EQ(a.statistics.n_members, static_cast<std::size_t>(nominal));
    ASSERT_FALSE(a.statistics.altitude_all.n.empty());
    EXPECT_EQ(a.statistics.altitude_all.n.front(), nominal_kept);
    EXPECT_GE(a.statistics.altitude_all.min.front(), 0.0);
    EXPECT_LE(a.statistics.altitude_all.max.front(), 1000.0);
    const sw::RiskEstimate& e = a.risks.risk[a.proposal.target];
    EXPECT_EQ(e.n, evaluated_after);
    EXPECT_TRUE(std::isfinite(e.se));
    EXPECT_LE(e.ci.lo, e.p);
    EXPECT_GE(e.ci.hi, e.p);
  }
  EXPECT_GE(active, 1);
  const fs::path h5 = temp("sabat-test-window-importance.h5");
  sw::write_window_hdf5(h5, w, r1);
  sabat::io::H5InputFile file(h5);
  EXPECT_EQ(file.numeric_attribute("/", "importance"), 1.0);
  fs::remove(h5);
  // Opt-in: importance sampling without the batches is refused.
  sw::WindowOptions bad;
  bad.importance = true;
  EXPECT_THROW(sw::run_window(w, bad), sabat::InputError);
}
