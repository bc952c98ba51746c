// Runner: determinism across thread counts, exact replay of one member,
// failures recorded without killing the run, unusable soundings excluded,
// and the CLI outputs (HDF5 datasets, summary JSON).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

#include "sabat/core/error.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/output.hpp"
#include "sabat/ensemble/runner.hpp"
#include "sabat/io/hdf5.hpp"
#include "test_util.hpp"

using namespace sabat;
using namespace sabat::ensemble;
namespace fs = std::filesystem;

namespace {
const char* kUncertain =
    "[[uncertain]]\nname = \"drag.K_CD\"\ndistribution = \"truncated-normal\"\nmean = 19.8\n"
    "sigma = 1.2\nmin = 0.0\n"
    "[[uncertain]]\nname = \"gas.free_lift\"\ndistribution = \"uniform\"\nmin = 0.12\nmax = 0.2\n"
    "[[uncertain]]\nname = \"launch.time_offset_s\"\ndistribution = \"uniform\"\nmin = -600\n"
    "max = 600\n";

PreparedEnsemble prepare(const std::string& text) {
  return prepare_ensemble(parse_ensemble_toml(text, "test.toml", "."));
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

void expect_same_member(const MemberRecord& a, const MemberRecord& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.date_index, b.date_index);
  EXPECT_EQ(a.summary.status, b.summary.status);
  EXPECT_TRUE(same_bits(a.summary.float_altitude_m, b.summary.float_altitude_m));
  EXPECT_TRUE(same_bits(a.summary.final_lat_deg, b.summary.final_lat_deg));
  EXPECT_TRUE(same_bits(a.summary.max_ascent_speed_mps, b.summary.max_ascent_speed_mps));
  EXPECT_EQ(a.summary.steps, b.summary.steps);
  ASSERT_EQ(a.sampled.size(), b.sampled.size());
  for (std::size_t q = 0; q < a.sampled.size(); ++q)
    EXPECT_TRUE(same_bits(a.sampled[q], b.sampled[q]));
}
}  // namespace

TEST(EnsembleRunner, ThreadCountDoesNotChangeResults) {
  const PreparedEnsemble p = prepare(test_util::small_ensemble_text(16, 3600.0) + kUncertain);
  RunOptions o1, o2;
  o1.threads = 1;
  o2.threads = 2;
  const EnsembleRun r1 = run_ensemble(p, o1);
  const EnsembleRun r2 = run_ensemble(p, o2);
  ASSERT_EQ(r1.members.size(), 16u);
  for (std::size_t i = 0; i < r1.members.size(); ++i)
    expect_same_member(r1.members[i], r2.members[i]);
  ASSERT_EQ(r1.altitude_m.size(), r2.altitude_m.size());
  EXPECT_EQ(std::memcmp(r1.altitude_m.data(), r2.altitude_m.data(), r1.altitude_m.size() * 4), 0);
  EXPECT_EQ(std::memcmp(r1.v_up_mps.data(), r2.v_up_mps.data(), r1.v_up_mps.size() * 4), 0);
  const EnsembleStatistics s1 = compute_statistics(p, r1), s2 = compute_statistics(p, r2);
  EXPECT_TRUE(same_bits(s1.scalars[0].mean, s2.scalars[0].mean));
  EXPECT_EQ(s1.n_kept, 16u);
  // Each date flown equally often.
  int on_first = 0;
  for (const auto& m : r1.members) on_first += m.date_index == 0;
  EXPECT_EQ(on_first, 8);
  // One hour in: every member is aloft and ascending.
  EXPECT_EQ(s1.altitude.n[30], 16);
  EXPECT_GT(s1.v_up.mean[30], 1.0);
}

TEST(EnsembleRunner, ReplayedMemberEqualsItsSlot) {
  const PreparedEnsemble p = prepare(test_util::small_ensemble_text(10, 1800.0) + kUncertain);
  const EnsembleRun all = run_ensemble(p, {});
  RunOptions o;
  o.only_member = 7;
  const EnsembleRun one = run_ensemble(p, o);
  ASSERT_EQ(one.members.size(), 1u);
  expect_same_member(one.members[0], all.members[7]);
  EXPECT_EQ(std::memcmp(one.altitude_m.data(), &all.altitude_m[7 * all.n_grid], all.n_grid * 4), 0);
  o.only_member = 10;
  EXPECT_THROW(run_ensemble(p, o), InputError);
}

TEST(EnsembleRunner, RandomDrawIsReproducible) {
  std::string t = test_util::small_ensemble_text(12, 600.0);
  t.replace(t.find("hours = [12]"), 12, "hours = [12]\ndraw = \"random\"");
  const PreparedEnsemble p = prepare(t);
  std::int64_t d1 = -1, d2 = -1;
  member_config(p, 5, &d1, nullptr);
  member_config(p, 5, &d2, nullptr);
  EXPECT_EQ(d1, d2);
  int counts[2] = {0, 0};
  for (std::int64_t m = 0; m < 200; ++m) {
    std::int64_t d = -1;
    member_config(p, m, &d, nullptr);
    ++counts[d];
  }
  // Binomial(200, 1/2): sd 7.1; 5 sd.
  EXPECT_NEAR(counts[0], 100, 36);
}

TEST(EnsembleRunner, FailuresAreRecordedNotFatal) {
  // Free lift sampled partly negative: those members are input failures.
  const std::string t = test_util::small_ensemble_text(12, 900.0) +
                        "[[uncertain]]\nname = \"gas.free_lift\"\ndistribution = \"uniform\"\n"
                        "min = -0.2\nmax = 0.2\n";
  const PreparedEnsemble p = prepare(t);
  RunOptions o;
  o.inject_failure = {3};
  const EnsembleRun r = run_ensemble(p, o);
  const EnsembleStatistics s = compute_statistics(p, r);
  EXPECT_EQ(r.members[3].summary.status, flight::FlightStatus::NumericalFailure);
  EXPECT_NE(r.members[3].summary.message.find("injected"), std::string::npos);
  std::size_t input_failures = 0;
  for (const auto& m : r.members) {
    if (m.id != 3 && m.sampled[0] <= 0.0) {
      EXPECT_EQ(m.summary.status, flight::FlightStatus::InputFailure) << m.summary.message;
      EXPECT_FALSE(m.summary.message.empty());
      ++input_failures;
    }
    if (m.failed) {
      EXPECT_FALSE(m.kept);
    }
  }
  EXPECT_GT(input_failures, 0u);
  EXPECT_EQ(s.n_failed, s.n_members - s.n_kept - s.n_discarded);
  EXPECT_GE(s.n_failed, input_failures + 1);
  EXPECT_GT(s.n_kept, 0u);
}

TEST(EnsembleRunner, UnusableSoundingIsExcludedWithWarning) {
  const fs::path dir = test_util::temp_dir("soundings");
  const fs::path src = fs::path(SABAT_SOURCE_DIR) / "soundings/ny-alesund";
  fs::copy_file(src / "ID_01004_201912011200.txt", dir / "ID_01004_201912011200.txt");
  // A sounding with a title and header but a single level: indexable, unusable.
  {
    std::ifstream in(src / "ID_01004_201912021200.txt");
    std::ofstream out(dir / "ID_01004_201912021200.txt");
    std::string line;
    for (int i = 0; i < 3 && std::getline(in, line); ++i) out << line << "\n";
  }
  std::string t = test_util::small_ensemble_text(4, 600.0);
  const std::string key = "folder = \"";
  const auto a = t.find(key) + key.size();
  t.replace(a, t.find('"', a) - a, dir.string());
  const PreparedEnsemble p = prepare(t);
  ASSERT_EQ(p.dates.size(), 1u);
  ASSERT_EQ(p.excluded.size(), 1u);
  bool named = false;
  for (const auto& w : p.warnings)
    named = named || w.find("ID_01004_201912021200.txt") != std::string::npos;
  EXPECT_TRUE(named);
  const EnsembleRun r = run_ensemble(p, {});
  for (const auto& m : r.members) EXPECT_EQ(m.date_index, 0);
}

namespace {
int run_cli(const std::string& args) {
  const std::string cmd = std::string(SABAT_BINARY) + " ensemble " + args + " --quiet";
  return std::system(cmd.c_str());
}
}  // namespace

TEST(EnsembleCli, OneAndTwoThreadsGiveIdenticalDatasets) {
  const fs::path dir = test_util::temp_dir("cli");
  std::ofstream(dir / "e.toml") << test_util::small_ensemble_text(12, 2400.0) << kUncertain
                                << "[statistics.x]\n";
  // The stray table is an unknown key: exit code 2, nothing written.
  EXPECT_EQ(WEXITSTATUS(run_cli((dir / "e.toml").string() + " -o " + (dir / "bad.h5").string())),
            2);
  EXPECT_FALSE(fs::exists(dir / "bad.h5"));
  std::string t = test_util::small_ensemble_text(12, 2400.0) + kUncertain;
  t.replace(t.find("grid_step_s = 60.0"), 18,
            "grid_step_s = 60.0\ntracks = true\ntrack_step_s = 300");
  std::ofstream(dir / "e.toml") << t;
  const fs::path f1 = dir / "t1.h5", f2 = dir / "t2.h5", js = dir / "s.json";
  ASSERT_EQ(run_cli((dir / "e.toml").string() + " --threads 1 -o " + f1.string()), 0);
  ASSERT_EQ(run_cli((dir / "e.toml").string() + " --threads 2 -o " + f2.string() +
                    " --summary-json " + js.string()),
            0);
  for (const char* ds : {"/members/float_altitude_m",
                         "/members/final_lat_deg",
                         "/members/sampled",
                         "/members/max_ascent_speed_mps",
                         "/timeseries/altitude_mean",
                         "/timeseries/altitude_std",
                         "/timeseries/altitude_percentiles",
                         "/timeseries/v_up_mean",
                         "/distributions/float_altitude_m/percentiles",
                         "/sensitivity/spearman",
                         "/tracks/lat_deg",
                         "/tracks/altitude_m",
                         "/timeseries/altitude_all_percentiles",
                         "/timeseries/altitude_all_max",
                         "/timeseries/v_up_all_mean",
                         "/timeseries/time",
                         "/members/member",
                         "/distributions/float_altitude_m/percentiles_mcse",
                         "/distributions/max_ascent_speed_mps/mean_mcse",
                         "/distributions/max_ascent_speed_mps/mean_cv",
                         "/timeseries/altitude_mean_mcse"}) {
    const std::vector<double> a = io::read_double_dataset(f1, ds);
    const std::vector<double> b = io::read_double_dataset(f2, ds);
    ASSERT_EQ(a.size(), b.size()) << ds;
    ASSERT_FALSE(a.empty()) << ds;
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0) << ds;
  }
  EXPECT_EQ(io::read_string_attribute(f1, "/", "file_type"), "sabat-ensemble");
  EXPECT_NE(io::read_string_attribute(f1, "/", "config_toml").find("drag.K_CD"), std::string::npos);
  // The same run gives the same bytes, whatever the thread count: the files
  // hold no object timestamps (H5Pset_obj_track_times off) and no wall time.
  {
    std::ifstream a(f1, std::ios::binary), b(f2, std::ios::binary);
    const std::string ba((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>());
    const std::string bb((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>());
    ASSERT_GT(ba.size(), 1000u);
    EXPECT_EQ(ba.size(), bb.size());
    EXPECT_TRUE(ba == bb) << "the files of two identical runs differ in their bytes";
  }
  EXPECT_NE(io::read_string_attribute(f1, "/", "rng_scheme").find("Philox4x64"), std::string::npos);
  // Summary JSON: exactly the keys of the documented format.
  std::ifstream in(js);
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* k : {"n_members", "n_kept", "n_failed", "threads", "seed", "wall_s"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["n_members"], 12);
  EXPECT_EQ(j["threads"], 2);
  for (const char* k : {"float_altitude_m", "float_reached_s", "max_ascent_speed_mps",
                        "float_duration_s", "final_altitude_m", "landing_distance_km"}) {
    ASSERT_TRUE(j.contains(k)) << k;
    for (const char* q :
         {"mean", "std", "p05", "p16", "p50", "p84", "p95", "n", "mean_mcse", "std_mcse",
          "p05_mcse", "p50_mcse", "p95_mcse", "mean_cv", "mean_cv_mcse", "mean_mcse_method"})
      EXPECT_TRUE(j[k].contains(q)) << k << "." << q;
  }
  // Two dates drawn in turn: the mean's error is the stratified one; every
  // member flew, so the control-variate mean applies to the ascent speed.
  EXPECT_EQ(j["max_ascent_speed_mps"]["mean_mcse_method"], "stratified");
  EXPECT_GT(j["max_ascent_speed_mps"]["mean_mcse"].get<double>(), 0.0);
  EXPECT_TRUE(j["max_ascent_speed_mps"]["mean_cv"].is_number());
  EXPECT_TRUE(j["landing_distance_km"]["mean"].is_null());  // nobody lands in 40 min
  // --member replays member 5 exactly.
  const fs::path f3 = dir / "m5.h5";
  ASSERT_EQ(run_cli((dir / "e.toml").string() + " --member 5 -o " + f3.string()), 0);
  const auto all = io::read_double_dataset(f1, "/members/float_reached_s");
  const auto one = io::read_double_dataset(f3, "/members/max_ascent_speed_mps");
  const auto all_v = io::read_double_dataset(f1, "/members/max_ascent_speed_mps");
  ASSERT_EQ(one.size(), 1u);
  EXPECT_TRUE(same_bits(one[0], all_v[5]));
  EXPECT_EQ(all.size(), 12u);
}

// --target on the command line: a malformed target is a usage error naming
// the value and the form, before any flight and without output; a targeted
// run stops at a batch boundary, says which target decided, and writes the
// same bytes for one and two threads.
TEST(EnsembleCli, TargetStopsInBatchesAndNamesTheDecidingTarget) {
  const fs::path dir = test_util::temp_dir("target");
  std::ofstream(dir / "e.toml") << test_util::small_ensemble_text(24, 1200.0) << kUncertain;
  const fs::path bad = dir / "bad.h5", err = dir / "err.txt";
  const std::string cmd = std::string(SABAT_BINARY) + " ensemble " + (dir / "e.toml").string() +
                          " -o " + bad.string() + " --target 'float_altitude_m:mean:se20' 2> " +
                          err.string();
  EXPECT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 2);
  EXPECT_FALSE(fs::exists(bad));
  std::ifstream e(err);
  const std::string msg((std::istreambuf_iterator<char>(e)), std::istreambuf_iterator<char>());
  EXPECT_NE(msg.find("\"float_altitude_m:mean:se20\""), std::string::npos) << msg;
  EXPECT_NE(msg.find("QUANTITY:STATISTIC:CRITERION<LIMIT"), std::string::npos) << msg;
  // std rel < 10 holds from the first batch; the run stops after it (8 members).
  const fs::path f1 = dir / "t1.h5", f2 = dir / "t2.h5", js = dir / "t.json";
  const std::string t = " --target 'max_ascent_speed_mps:std:rel<10' --target-batch 8";
  ASSERT_EQ(run_cli((dir / "e.toml").string() + t + " --threads 1 -o " + f1.string() +
                    " --summary-json " + js.string()),
            0);
  ASSERT_EQ(run_cli((dir / "e.toml").string() + t + " --threads 2 -o " + f2.string()), 0);
  EXPECT_EQ(io::read_double_dataset(f1, "/members/id").size(), 8u);
  EXPECT_EQ(io::read_string_attribute(f1, "/", "target_decided"),
            "max_ascent_speed_mps:std:rel<10");
  EXPECT_EQ(io::read_double_dataset(f1, "/targets/met"), std::vector<double>{1.0});
  std::ifstream a(f1, std::ios::binary), b(f2, std::ios::binary);
  const std::string ba((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>());
  const std::string bb((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(ba == bb) << "a targeted run's file depends on the thread count";
  std::ifstream in(js);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["targets"]["members"], 8);
  EXPECT_TRUE(j["targets"]["all_met"].get<bool>());
  EXPECT_EQ(j["targets"]["decided"], "max_ascent_speed_mps:std:rel<10");
}

// After a cut-down the members land one by one. The statistics over the
// members aloft (altitude_mean, _percentiles) then describe fewer and fewer,
// higher members; the *_all statistics hold each landed member at its
// landing altitude with vertical speed 0, so that at every grid time their
// percentiles, minimum and maximum lie within the members' own values (the
// band never shows an altitude no member had) and, once every member is
// down, equal the ground.
TEST(EnsembleRunner, StatisticsOverAllMembersAfterCutDown) {
  std::string t = test_util::small_ensemble_text(12, 5.0 * 3600.0);
  t.replace(t.find("[flight.gas]"), 12,
            "[flight.termination]\nparachute_cd_area_m2 = 60.0\n[flight.gas]");
  t += "[[uncertain]]\nname = \"termination.cutdown_time_s\"\ndistribution = \"uniform\"\n"
       "min = 7200\nmax = 10800\n"
       "[[uncertain]]\nname = \"gas.free_lift\"\ndistribution = \"uniform\"\nmin = 0.12\n"
       "max = 0.2\n";
  const PreparedEnsemble p = prepare(t);
  RunOptions o1, o2;
  o1.threads = 1;
  o2.threads = 2;
  const EnsembleRun r = run_ensemble(p, o1);
  const EnsembleStatistics s = compute_statistics(p, r);
  ASSERT_EQ(s.n_kept, 12u);
  double last_landing_s = 0.0, last_cut_s = 0.0;
  for (const MemberRecord& m : r.members) {
    ASSERT_EQ(m.summary.status, flight::FlightStatus::CutDown) << m.summary.message;
    last_landing_s = std::max(last_landing_s, m.summary.flight_time_s);
    last_cut_s = std::max(last_cut_s, m.sampled[0]);
  }
  ASSERT_LT(last_landing_s, 5.0 * 3600.0 - 600.0);  // every member is down before the end
  const std::size_t n = r.members.size();
  bool aloft_band_above_members = false;
  for (std::size_t k = 0; k < r.n_grid; ++k) {
    // Each member's value at this time, held on the ground after landing.
    double a_min = 1e300, a_max = -1e300, v_min = 1e300, v_max = -1e300;
    for (std::size_t i = 0; i < n; ++i) {
      const MemberRecord& m = r.members[i];
      double a = r.altitude_m[i * r.n_grid + k], v = r.v_up_mps[i * r.n_grid + k];
      if (std::isnan(a)) {
        ASSERT_GE(p.grid_t_s[k], m.summary.flight_time_s);
        a = static_cast<float>(m.summary.final_altitude_m);
        v = 0.0;
      }
      a_min = std::min(a_min, a);
      a_max = std::max(a_max, a);
      v_min = std::min(v_min, v);
      v_max = std::max(v_max, v);
    }
    EXPECT_EQ(s.altitude_all.n[k], 12);
    EXPECT_EQ(s.altitude_all.max[k], a_max) << k;
    EXPECT_EQ(s.altitude_all.min[k], a_min) << k;
    EXPECT_EQ(s.v_up_all.max[k], v_max) << k;
    for (const auto& pc : s.altitude_all.percentiles) {
      EXPECT_LE(pc[k], a_max) << k;
      EXPECT_GE(pc[k], a_min) << k;
    }
    for (const auto& pc : s.v_up_all.percentiles) {
      EXPECT_LE(pc[k], v_max) << k;
      EXPECT_GE(pc[k], v_min) << k;
    }
    if (s.altitude.n[k] > 1 && s.altitude.mean[k] + s.altitude.std[k] > a_max)
      aloft_band_above_members = true;
    if (p.grid_t_s[k] > last_cut_s) {
      // After the last cut-down every member falls under its parachute or
      // lies on the ground: no statistic of the vertical speed is upward.
      EXPECT_LE(s.v_up_all.max[k], 0.0) << p.grid_t_s[k];
      EXPECT_LE(s.v_up_all.percentiles.back()[k], 0.0) << p.grid_t_s[k];
    }
    if (p.grid_t_s[k] > last_landing_s) {
      EXPECT_EQ(s.altitude.n[k], 0);  // nobody aloft: the aloft statistics are empty
      EXPECT_EQ(s.v_up_all.mean[k], 0.0);
      EXPECT_LT(s.altitude_all.max[k], 500.0);  // the ground near Ny-Alesund
    }
  }
  // The defect the *_all statistics remove: mean + 1 sigma over the few
  // members still aloft rose above every member at some time.
  EXPECT_TRUE(aloft_band_above_members);
  // Bitwise the same for any thread count.
  const EnsembleStatistics s2 = compute_statistics(p, run_ensemble(p, o2));
  EXPECT_EQ(std::memcmp(s.altitude_all.mean.data(), s2.altitude_all.mean.data(),
                        s.altitude_all.mean.size() * sizeof(double)),
            0);
  EXPECT_EQ(std::memcmp(s.v_up_all.percentiles[0].data(), s2.v_up_all.percentiles[0].data(),
                        r.n_grid * sizeof(double)),
            0);
}

// ---------------------------------------------------------------- kept members
// No default empties a run: members that end by their own cut-down are kept,
// and only members that land on their own before discard_landed_before_s are
// left out. The shipped December studies, adjusted through their text.
namespace {
std::string shipped(const std::string& name) {
  std::ifstream in(fs::path(SABAT_SOURCE_DIR) / "ensembles" / name);
  std::string t((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string dir = std::string(SABAT_SOURCE_DIR) + "/ensembles/";
  auto replace = [&t](const std::string& a, const std::string& b) {
    const std::size_t at = t.find(a);
    if (at != std::string::npos) t.replace(at, a.size(), b);
  };
  replace("folder = \"../soundings/ny-alesund\"",
          "folder = \"" + std::string(SABAT_SOURCE_DIR) + "/soundings/ny-alesund\"");
  replace("flight = \"isa-per-axis.toml\"", "flight = \"" + dir + "isa-per-axis.toml\"");
  return t;
}
void set_line(std::string& t, const std::string& start, const std::string& line) {
  const std::size_t at = t.find("\n" + start);
  ASSERT_NE(at, std::string::npos) << start;
  t.replace(at + 1, t.find('\n', at + 1) - at - 1, line);
}
EnsembleStatistics run_text(const std::string& text, EnsembleRun* out = nullptr) {
  const PreparedEnsemble p = prepare(text);
  RunOptions o;
  o.threads = 2;
  EnsembleRun r = run_ensemble(p, o);
  EnsembleStatistics s = compute_statistics(p, r);
  if (out) *out = std::move(r);
  return s;
}
}  // namespace

TEST(KeptMembers, CutDownStudyKeepsAndLandsEveryMember) {
  // The paper's 10 h, then the cut-down: with the old default
  // (discard_landed_before_s = duration_s) this kept 0 of 200 silently.
  std::string t = shipped("ny-alesund-december-cutdown.toml");
  set_line(t, "members =", "members = 14");  // one member per date
  EnsembleRun r;
  const EnsembleStatistics s = run_text(t, &r);
  EXPECT_EQ(s.n_members, 14u);
  EXPECT_EQ(s.n_kept, 14u);
  EXPECT_EQ(s.n_discarded, 0u);
  EXPECT_EQ(s.landing.n, 14u);
  for (const MemberRecord& m : r.members) {
    EXPECT_EQ(m.summary.status, flight::FlightStatus::CutDown) << m.id;
    // Cut down at 10 h from ~30 km: ~40 min under the parachute (docs/physics.md §6).
    EXPECT_GT(m.summary.flight_time_s, 36000.0) << m.id;
    EXPECT_LT(m.summary.flight_time_s, 36000.0 + 7200.0) << m.id;
  }
  // Landings are judged against the shoreline (gmt-gshhg-low is a set-up package).
  if (fs::exists("/usr/share/gmt-gshhg/binned_GSHHS_i.nc")) {
    EXPECT_EQ(s.n_landings_judged, 14u);
    std::size_t land = 0;
    for (const MemberRecord& m : r.members) {
      ASSERT_TRUE(std::isfinite(m.landing_gshhg_level)) << m.id;
      land += static_cast<int>(m.landing_gshhg_level) % 2 == 1 ? 1 : 0;
    }
    EXPECT_EQ(s.n_landed_on_land, land);
  }
  // With no shoreline nothing is judged.
  set_line(t, "tracks =", "tracks = true\ngshhg = \"\"");
  const EnsembleStatistics none = run_text(t);
  EXPECT_EQ(none.n_landings_judged, 0u);
  EXPECT_EQ(none.n_kept, 14u);
}

TEST(KeptMembers, FortyHourRunLandingAfter26To38HoursKeepsEveryMember) {
  // The December study flown for 40 h: in the polar night every member
  // comes down on its own after 26-38 h (measured on 28 members: 26.3-37.7 h
  // with the refitted film optics of docs/physics.md §5; the first
  // calibration's emissivity 0.10 cooled the night float faster: 24.8-34.4 h).
  // The old default (discard_landed_before_s = duration_s) discarded them all.
  std::string t = shipped("ny-alesund-december.toml");
  set_line(t, "members =", "members = 14");
  set_line(t, "duration_s =", "duration_s = 144000.0");
  set_line(t, "discard_landed_before_s =", "");
  EnsembleRun r;
  const EnsembleStatistics s = run_text(t, &r);
  EXPECT_EQ(s.n_kept, 14u);
  EXPECT_EQ(s.landing.n, 14u);
  for (const MemberRecord& m : r.members) {
    EXPECT_EQ(m.summary.status, flight::FlightStatus::Landed) << m.id;
    EXPECT_GT(m.summary.flight_time_s, 24.0 * 3600.0) << m.id;
    EXPECT_LT(m.summary.flight_time_s, 39.0 * 3600.0) << m.id;
  }
  // The old default, asked for: every member discarded (the CLI warns, test_cli).
  std::string old = t;
  set_line(old, "tracks =", "tracks = false\ndiscard_landed_before_s = 144000.0");
  const EnsembleStatistics none = run_text(old);
  EXPECT_EQ(none.n_kept, 0u);
  EXPECT_EQ(none.n_discarded, 14u);
  // Cut down at 20 h, before any lands on its own: kept under the same rule,
  // as a member's own cut-down is the flight it was asked to fly.
  old +=
      "[[uncertain]]\nname = \"termination.cutdown_time_s\"\ndistribution = \"fixed\"\n"
      "value = 72000.0\n";
  EnsembleRun rc;
  const EnsembleStatistics cut = run_text(old, &rc);
  EXPECT_EQ(cut.n_kept, 14u);
  for (const MemberRecord& m : rc.members)
    EXPECT_EQ(m.summary.status, flight::FlightStatus::CutDown) << m.id;
}

TEST(KeptMembers, DecemberStudyKeepsAllAndTheDiscardRuleHitsOnlyOwnLandings) {
  // The December study (paper rule: discard what lands before 10 h): in the
  // polar night no member comes down, all are kept (docs/studies.md: 1000 of 1000).
  std::string t = shipped("ny-alesund-december.toml");
  set_line(t, "members =", "members = 14");
  const EnsembleStatistics s = run_text(t);
  EXPECT_EQ(s.n_kept, 14u);
  EXPECT_EQ(s.n_discarded, 0u);
  // The same balloon in March: the sunset takes its superheat and every
  // member comes down on its own after 6-9 h (measured: 6.5-8.2 h), before
  // the paper's 10 h: the rule discards them all ...
  set_line(t, "months =", "months = [3]");
  EnsembleRun r;
  const EnsembleStatistics march = run_text(t, &r);
  for (const MemberRecord& m : r.members) {
    EXPECT_EQ(m.summary.status, flight::FlightStatus::Landed) << m.id;
    EXPECT_LT(m.summary.flight_time_s, 36000.0) << m.id;
  }
  EXPECT_EQ(march.n_kept, 0u);
  EXPECT_EQ(march.n_discarded, 14u);
  // ... and without the rule (the default) they are all kept.
  const std::size_t at = t.find("discard_landed_before_s = 36000.0");
  ASSERT_NE(at, std::string::npos);
  t.replace(at, std::string("discard_landed_before_s = 36000.0").size(), "");
  EXPECT_EQ(run_text(t).n_kept, 14u);
}
