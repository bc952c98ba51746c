// The tracker (docs/tracking.md): twin experiments in small (a hidden truth
// from the prior, its noisy telemetry), reproducibility over thread counts,
// a track no particle can explain, and the command with --follow.

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <thread>

#include "sabat/core/error.hpp"
#include "sabat/ensemble/runner.hpp"
#include "sabat/ensemble/statistics.hpp"
#include "sabat/geo/gshhg.hpp"
#include "sabat/geo/polygon.hpp"
#include "sabat/io/hdf5.hpp"
#include "sabat/track/terminate.hpp"
#include "sabat/track/tracker.hpp"
#include "sabat/track/twin.hpp"

using namespace sabat;

namespace {

// The shipped December study, 5 h flights, `members` particles.
ensemble::PreparedEnsemble december(std::int64_t members) {
  ensemble::EnsembleConfig c = ensemble::load_ensemble_file(std::string(SABAT_SOURCE_DIR) +
                                                            "/ensembles/ny-alesund-december.toml");
  c.members = members;
  c.duration_s = 5 * 3600.0;
  c.flight.termination.max_flight_time_s = c.duration_s;
  return ensemble::prepare_ensemble(c);
}

std::string run_cli(const std::string& args) {
  const std::string cmd = std::string(SABAT_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int rc = pclose(p);
  return out + "\n[exit " + std::to_string(WEXITSTATUS(rc)) + "]";
}

}  // namespace

// Four twins, 1 h of telemetry each: the end-of-flight position error and
// the 90 % radius shrink far below the prior's. The bounds are loose (a
// third; the 50-twin study in docs/tracking.md measures ~0.05) but fail for
// an unconditioned ensemble, whose ratio is 1 by construction.
TEST(Tracker, TwinsShrinkTheErrorAndTheRegion) {
  const ensemble::PreparedEnsemble p = december(80);
  const ensemble::EnsembleRun prior_run = ensemble::run_ensemble(p, {});
  std::vector<double> la, lo, w(prior_run.members.size(), 1.0);
  for (const auto& m : prior_run.members) {
    la.push_back(m.summary.final_lat_deg);
    lo.push_back(m.summary.final_lon_deg);
  }
  track::PositionForecast prior;
  track::position_summary(la, lo, w, prior);
  double e0 = 0.0, e1 = 0.0, r90 = 0.0;
  int inside = 0;
  const int twins = 4;
  for (int tw = 0; tw < twins; ++tw) {
    const track::TwinTruth truth = track::fly_truth(p, 4242, tw);
    const std::string csv = track::twin_telemetry_csv(truth, 3600.0, {}, 99);
    const track::Telemetry tel = track::parse_telemetry(csv, "twin.csv");
    ASSERT_TRUE(tel.rejected.empty()) << tel.rejection_messages()[0];
    ASSERT_GT(tel.fixes.size(), 40u);  // 1 h at 30-60 s, 10 % lost, a 15 min gap
    const track::TrackResult r = track::run_track(p, tel, {});
    EXPECT_TRUE(r.consistent) << r.consistency;
    const auto& ts = truth.result.summary;
    e0 += ensemble::geodesic_distance_km(prior.lat_deg, prior.lon_deg, ts.final_lat_deg,
                                         ts.final_lon_deg);
    const double e = ensemble::geodesic_distance_km(
        r.final_position.lat_deg, r.final_position.lon_deg, ts.final_lat_deg, ts.final_lon_deg);
    e1 += e;
    r90 += r.final_position.r90_km;
    inside += e <= r.final_position.r90_km;
    // The weather draw of the truth carries most of the posterior weight.
    EXPECT_GT(r.weather_probability[truth.date_index], 0.5) << "twin " << tw;
  }
  EXPECT_LT(e1, e0 / 3.0) << "posterior " << e1 / twins << " km, prior " << e0 / twins << " km";
  EXPECT_LT(r90 / twins, prior.r90_km / 3.0);
  EXPECT_GE(inside, 2);  // of 4: a 90 % region that misses half the truths is not calibrated
}

// Same inputs and seed: bitwise the same weights, posterior and forecast on
// 1 and 2 threads.
// 48 particles: enough for the independent proposal's fit (at least 40),
// and 30 min of telemetry in three data phases (fixes to 7.5, 15, 30 min).
TEST(Tracker, BitwiseTheSameForAnyThreadCount) {
  const ensemble::PreparedEnsemble p = december(48);
  const track::TwinTruth truth = track::fly_truth(p, 5, 1);
  const track::Telemetry tel =
      track::parse_telemetry(track::twin_telemetry_csv(truth, 1800.0, {}, 3), "twin.csv");
  track::TrackOptions o;
  o.threads = 1;
  const track::TrackResult a = track::run_track(p, tel, o);
  o.threads = 2;
  const track::TrackResult b = track::run_track(p, tel, o);
  ASSERT_EQ(a.weight.size(), b.weight.size());
  for (std::size_t j = 0; j < a.weight.size(); ++j) {
    EXPECT_EQ(a.weight[j], b.weight[j]);
    EXPECT_EQ(a.log_likelihood[j], b.log_likelihood[j]);
    EXPECT_EQ(a.run.members[j].summary.final_lat_deg, b.run.members[j].summary.final_lat_deg);
  }
  EXPECT_EQ(a.final_position.lat_deg, b.final_position.lat_deg);
  EXPECT_EQ(a.parameters[0].posterior.mean, b.parameters[0].posterior.mean);
  EXPECT_EQ(a.stages.size(), b.stages.size());
  EXPECT_EQ(a.rhs_evaluations, b.rhs_evaluations);
  EXPECT_LT(a.stages.front().horizon_s, a.stages.back().horizon_s);  // the phases ran
}

// Early rejection stops a proposal's flight once its partial chi^2 fails
// the acceptance test: the decisions, and so every number of the result,
// are those of flying every proposal to now (bitwise), and some flights
// are stopped (with 1 h of telemetry most proposals are rejected, most of
// them well before now).
TEST(Tracker, EarlyRejectionChangesNothing) {
  const ensemble::PreparedEnsemble p = december(48);  // the independent proposal too
  const track::TwinTruth truth = track::fly_truth(p, 5, 2);
  const track::Telemetry tel =
      track::parse_telemetry(track::twin_telemetry_csv(truth, 3600.0, {}, 3), "twin.csv");
  track::TrackOptions o;
  o.threads = 2;
  o.early_rejection = false;
  const track::TrackResult a = track::run_track(p, tel, o);
  o.early_rejection = true;
  const track::TrackResult b = track::run_track(p, tel, o);
  EXPECT_EQ(a.flights_rejected_early, 0);
  EXPECT_GT(b.flights_rejected_early, a.flights / 10);
  EXPECT_EQ(a.flights, b.flights);
  ASSERT_EQ(a.weight.size(), b.weight.size());
  ASSERT_EQ(a.stages.size(), b.stages.size());
  for (std::size_t s = 0; s < a.stages.size(); ++s) {
    EXPECT_EQ(a.stages[s].phi, b.stages[s].phi);
    if (std::isfinite(a.stages[s].acceptance)) {
      EXPECT_EQ(a.stages[s].acceptance, b.stages[s].acceptance);
    }
  }
  for (std::size_t j = 0; j < a.weight.size(); ++j) {
    EXPECT_EQ(a.weight[j], b.weight[j]);
    EXPECT_EQ(a.log_likelihood[j], b.log_likelihood[j]);
    EXPECT_EQ(a.particles[j].z, b.particles[j].z);
    EXPECT_EQ(a.run.members[j].summary.final_lon_deg, b.run.members[j].summary.final_lon_deg);
  }
  EXPECT_EQ(a.final_position.r90_km, b.final_position.r90_km);
}

// Data tempering (docs/tracking.md, "The sampler"): three phases (the
// fixes to 15 min, to 30 min, then all of the first hour) end at the same
// target as one phase on every fix, so the two runs are two samples of one
// posterior. Both must be consistent, the phases must end on the whole
// track (the last stage's horizon is now, its ESS at the target), and the
// posterior means of the free lift (the parameter the ascent pins, to ~1 %)
// must agree within one posterior standard deviation: with ESS >= 24 the
// difference of two independent estimates of a mean is ~0.3 sd, while a
// sampler that left out the later fixes would keep the 15 min posterior,
// several times wider. The phases' early stages fly to 15 and 30 min only:
// the run does less work.
TEST(Tracker, DataPhasesReachTheSamePosterior) {
  const ensemble::PreparedEnsemble p = december(48);
  const track::TwinTruth truth = track::fly_truth(p, 20191215 + 7777, 1);
  const track::Telemetry tel = track::parse_telemetry(
      track::twin_telemetry_csv(truth, 3600.0, {}, 20191215 + 999), "twin.csv");
  track::TrackOptions o;
  o.threads = 2;
  o.data_phases = 1;
  const track::TrackResult one = track::run_track(p, tel, o);
  o.data_phases = 3;
  const track::TrackResult three = track::run_track(p, tel, o);
  EXPECT_TRUE(one.consistent) << one.consistency;
  EXPECT_TRUE(three.consistent) << three.consistency;
  const double t_now = three.now_unix - three.launch_time_unix;
  ASSERT_GE(three.stages.size(), 3u);
  EXPECT_NEAR(three.stages.front().horizon_s, t_now / 4.0, 1.0);
  EXPECT_NEAR(three.stages.back().horizon_s, t_now, 1.0);
  EXPECT_EQ(three.stages.back().phi, 1.0);
  EXPECT_GE(three.stages.back().ess, o.ess_fraction * 48.0);
  std::size_t i = 0;
  while (p.config.uncertain[i].name != "gas.free_lift") ++i;
  const track::Summary &a = one.parameters[i].posterior, &b = three.parameters[i].posterior;
  std::printf(
      "free lift: truth %.4f; one phase %.4f +- %.4f, three %.4f +- %.4f (prior sd %.4f); "
      "work %.3g and %.3g evaluations\n",
      truth.values[i], a.mean, a.std, b.mean, b.std, one.parameters[i].prior.std,
      static_cast<double>(one.rhs_evaluations), static_cast<double>(three.rhs_evaluations));
  EXPECT_LT(std::abs(a.mean - b.mean), std::max(a.std, b.std));
  EXPECT_LT(b.std, 2.0 * a.std);
  EXPECT_LT(b.std, one.parameters[i].prior.std / 3.0);
  EXPECT_LT(three.rhs_evaluations, one.rhs_evaluations);
}

// A track 3 km higher than any balloon of the ensemble can fly: the
// tracker says so instead of returning a confident forecast.
TEST(Tracker, InconsistentTrackIsReported) {
  const ensemble::PreparedEnsemble p = december(24);
  const track::TwinTruth truth = track::fly_truth(p, 5, 2);
  track::Telemetry tel =
      track::parse_telemetry(track::twin_telemetry_csv(truth, 1800.0, {}, 3), "twin.csv");
  const track::TrackResult ok = track::run_track(p, tel, {});
  EXPECT_TRUE(ok.consistent) << ok.consistency;
  for (std::size_t i = 1; i < tel.fixes.size(); ++i) tel.fixes[i].altitude_m += 3000.0;
  const track::TrackResult bad = track::run_track(p, tel, {});
  EXPECT_FALSE(bad.consistent);
  EXPECT_NE(bad.consistency.find("INCONSISTENT"), std::string::npos);
  EXPECT_GT(bad.chi2_best, bad.chi2_expected + 5.0 * bad.chi2_sd);
}

TEST(Tracker, NoUsableFixIsAnInputError) {
  const ensemble::PreparedEnsemble p = december(4);
  const track::Telemetry tel = track::parse_telemetry(
      "time,latitude_deg,longitude_deg,altitude_m\nnot,a,fix,row\n", "empty.csv");
  try {
    track::run_track(p, tel, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("empty.csv: no usable fix (1 rows rejected)"),
              std::string::npos);
  }
  track::TrackOptions o;
  o.noise.sigma_altitude_m = -1.0;
  EXPECT_THROW(o.validate(), InputError);
}

// The command: the ensemble file with /members/weight and /track; a bad
// row named by file:line; --follow updating as the test appends fixes.
TEST(Tracker, CommandAndFollow) {
  const ensemble::PreparedEnsemble p = december(16);
  const track::TwinTruth truth = track::fly_truth(p, 11, 3);
  const std::string csv = track::twin_telemetry_csv(truth, 3600.0, {}, 1);
  const auto dir =
      std::filesystem::temp_directory_path() / ("sabat-track-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  // The header and the first 24 fixes plus a bad row, then the rest appended later.
  std::vector<std::string> lines;
  {
    std::size_t a = 0;
    while (a < csv.size()) {
      const auto b = csv.find('\n', a);
      lines.push_back(csv.substr(a, b - a));
      a = b + 1;
    }
  }
  ASSERT_GT(lines.size(), 35u);
  const auto tel = dir / "live.csv";
  {
    std::ofstream f(tel);
    for (std::size_t i = 0; i < 25; ++i) f << lines[i] << "\n";
    f << "1797768060,78.9,11.9\n";  // line 26: a field missing
  }
  const std::string ens = std::string(SABAT_SOURCE_DIR) + "/ensembles/ny-alesund-december.toml";
  const auto out = dir / "t.h5";
  std::string follow_out;
  std::thread runner([&] {
    follow_out = run_cli("track " + ens + " " + tel.string() + " -o " + out.string() +
                         " --members 16 --threads 2 --follow --follow-interval-s 0.3 "
                         "--follow-updates 2 --follow-idle-s 120");
  });
  // Wait for the first update, then append the rest.
  for (int i = 0; i < 600 && !std::filesystem::exists(out); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  {  // Appended in one step (a new file renamed over it), so that no read sees half a line.
    std::ofstream f(dir / "next.csv");
    for (std::size_t i = 0; i < 25; ++i) f << lines[i] << "\n";
    f << "1797768060,78.9,11.9\n";
    for (std::size_t i = 25; i < lines.size(); ++i) f << lines[i] << "\n";
  }
  std::filesystem::rename(dir / "next.csv", tel);
  runner.join();
  EXPECT_NE(follow_out.find("live.csv:26: row left out: 3 fields"), std::string::npos)
      << follow_out;
  EXPECT_NE(follow_out.find("update 1 (24 fixes)"), std::string::npos) << follow_out;
  EXPECT_NE(follow_out.find(fmt::format("update 2 ({} fixes)", lines.size() - 1)),
            std::string::npos)
      << follow_out;
  EXPECT_NE(follow_out.find("[exit 0]"), std::string::npos) << follow_out;
  const std::vector<double> w = io::read_double_dataset(out, "members/weight");
  ASSERT_EQ(w.size(), 16u);
  double s = 0.0;
  for (double x : w) s += x;
  EXPECT_NEAR(s, 1.0, 1e-12);
  const std::vector<double> now = io::read_double_dataset(out, "track/now_unix");
  EXPECT_NEAR(now[0], truth.launch_time_unix + 3600.0, 60.0);
  std::filesystem::remove_all(dir);
}

// The planner on a twin 1 h after a Ny-Alesund launch: a cut-down now
// lands on Spitsbergen (GSHHG land, inside the shipped recovery zone); the
// balloon then drifts west over the Greenland Sea, so a cut-down 4 h later
// lands at sea. The ellipses read back as GeoJSON polygons around their
// landing means.
TEST(Tracker, TerminationPlanner) {
  const ensemble::PreparedEnsemble p = december(16);
  // Twin 3 of twin_experiments on this ensemble (seeds: file seed + 7777, + 999).
  const track::TwinTruth truth = track::fly_truth(p, 20191215 + 7777, 3);
  const track::Telemetry tel = track::parse_telemetry(
      track::twin_telemetry_csv(truth, 3600.0, {}, 20191215 + 999), "twin.csv");
  const track::TrackResult r = track::run_track(p, tel, {});
  track::TerminateOptions o;
  o.every_s = 4 * 3600.0;
  o.horizon_s = 4 * 3600.0;
  o.recovery = {std::string(SABAT_SOURCE_DIR) + "/ensembles/svalbard-recovery.geojson"};
  o.forbidden = {std::string(SABAT_SOURCE_DIR) + "/ensembles/longyearbyen-forbidden.geojson"};
  o.shoreline = geo::kDefaultGshhgFile;
  o.recovery_points = {{78.2232, 15.6267}};  // Longyearbyen
  const track::TerminatePlan plan = track::plan_termination(r, o);
  ASSERT_EQ(plan.candidates.size(), 2u);
  const track::CutCandidate &now = plan.candidates[0], &later = plan.candidates[1];
  EXPECT_NEAR(now.p_landed, 1.0, 1e-12);
  EXPECT_LT(now.p_sea, 0.5);
  EXPECT_GT(later.p_sea, 0.9);
  EXPECT_LT(now.risk, later.risk);
  EXPECT_EQ(plan.last_safe, 0);
  EXPECT_EQ(plan.ranked[0], 0u);
  EXPECT_GT(later.distance_km, now.distance_km);
  EXPECT_EQ(now.p_forbidden, 0.0);  // Ny-Alesund is 100 km from Longyearbyen's zone
  const geo::Area a = geo::parse_geojson(track::terminate_geojson(plan), "ellipses");
  ASSERT_EQ(a.polygons.size(), 2u);
  EXPECT_TRUE(a.polygons[1].contains(later.landing.lat_deg, later.landing.lon_deg));
  EXPECT_FALSE(a.polygons[1].contains(now.landing.lat_deg, now.landing.lon_deg));
}

// Weather from a gridded forecast (the shipped GFS 2011-01-15 12 UTC grid,
// one forecast, physics sampled): a twin's first hour conditions the
// particles, and the spread of the position at the end of the 4 h flights
// shrinks against the unconditioned ensemble's. With one weather draw the
// prior spread is the physics' alone (free lift, drag, masses, optics give
// different float altitudes and so different winds); an hour of ascent fixes
// the climb rate and the float altitude the particles head for.
TEST(Tracker, GriddedWeatherTrack) {
  ensemble::EnsembleConfig c = ensemble::load_ensemble_file(
      std::string(SABAT_SOURCE_DIR) + "/ensembles/gfs-2011-01-15-ensemble.toml");
  c.members = 24;
  c.duration_s = 4 * 3600.0;
  c.flight.termination.max_flight_time_s = c.duration_s;
  const ensemble::PreparedEnsemble p = ensemble::prepare_ensemble(c);
  const ensemble::EnsembleRun prior_run = ensemble::run_ensemble(p, {});
  std::vector<double> la, lo, w(prior_run.members.size(), 1.0);
  for (const auto& m : prior_run.members) {
    la.push_back(m.summary.final_lat_deg);
    lo.push_back(m.summary.final_lon_deg);
  }
  track::PositionForecast prior;
  track::position_summary(la, lo, w, prior);
  const track::TwinTruth truth = track::fly_truth(p, 4242, 1);
  const track::Telemetry tel =
      track::parse_telemetry(track::twin_telemetry_csv(truth, 3600.0, {}, 99), "twin.csv");
  ASSERT_TRUE(tel.rejected.empty()) << tel.rejection_messages()[0];
  const track::TrackResult r = track::run_track(p, tel, {});
  EXPECT_TRUE(r.consistent) << r.consistency;
  const auto& ts = truth.result.summary;
  const double e0 = ensemble::geodesic_distance_km(prior.lat_deg, prior.lon_deg, ts.final_lat_deg,
                                                   ts.final_lon_deg);
  const double e1 = ensemble::geodesic_distance_km(
      r.final_position.lat_deg, r.final_position.lon_deg, ts.final_lat_deg, ts.final_lon_deg);
  std::printf("GFS twin: prior r90 %.1f km, error %.1f km; posterior r90 %.1f km, error %.1f km\n",
              prior.r90_km, e0, r.final_position.r90_km, e1);
  // Measured: prior r90 25.9 km, posterior 2.8 km; the bound (half) fails
  // for an unconditioned ensemble, whose ratio is 1.
  EXPECT_LT(r.final_position.r90_km, prior.r90_km / 2.0);
  EXPECT_LE(e1, r.final_position.r90_km + 1.0);
  // The command on the same telemetry and the shipped file (its 10 h
  // flights, 16 particles): it succeeds and writes the weighted particles.
  const auto dir =
      std::filesystem::temp_directory_path() / ("sabat-track-gfs-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "twin.csv");
    f << track::twin_telemetry_csv(truth, 3600.0, {}, 99);
  }
  const std::string out =
      run_cli("track " + std::string(SABAT_SOURCE_DIR) +
              "/ensembles/gfs-2011-01-15-ensemble.toml " + (dir / "twin.csv").string() + " -o " +
              (dir / "t.h5").string() + " --members 16 --threads 2 --quiet");
  EXPECT_NE(out.find("[exit 0]"), std::string::npos) << out;
  const std::vector<double> wt = io::read_double_dataset(dir / "t.h5", "members/weight");
  ASSERT_EQ(wt.size(), 16u);
  double sw = 0.0;
  for (double x : wt) sw += x;
  EXPECT_NEAR(sw, 1.0, 1e-12);
  std::filesystem::remove_all(dir);
}

// The gas temperature in the likelihood: a twin's telemetry with and without
// the truth's gas temperature (gas_temperature_K, the model's own value at
// each fix, as a thermistor would read it up to its error). The film's
// infrared emissivity thermal.eps and the outgoing long-wave radiation
// thermal.olr_Wm2 set the gas temperature in the polar night (the balloon's
// heating is the ground's infrared alone) but hardly the first hour's
// altitude and position, so the column must pull their posterior toward the
// truth's values: the weighted squared error about the truth of each
// (posterior variance + bias^2), in prior standard deviations, must fall.
TEST(Tracker, GasTemperatureConditionsTheOptics) {
  const ensemble::PreparedEnsemble p = december(24);
  const track::TwinTruth truth = track::fly_truth(p, 4242, 2);
  const std::string csv = track::twin_telemetry_csv(truth, 3 * 3600.0, {}, 99);
  // The same fixes with a gas_temperature_K column from the truth's trajectory.
  std::string with_t;
  {
    const flight::Trajectory& tr = truth.result.trajectory;
    std::size_t a = 0;
    bool header = true;
    while (a < csv.size()) {
      const auto b = csv.find('\n', a);
      const std::string line = csv.substr(a, b - a);
      a = b + 1;
      if (line.empty() || line[0] == '#') {
        with_t += line + "\n";
        continue;
      }
      if (header) {
        with_t += line + ",gas_temperature_K\n";
        header = false;
        continue;
      }
      // (the CSV's whole seconds may put the launch fix a fraction before t = 0)
      const double t = std::clamp(
          std::stod(line.substr(0, line.find(','))) - truth.launch_time_unix, 0.0, tr.t_s.back());
      with_t += fmt::format("{},{:.2f}\n", line,
                            ensemble::interp_linear(tr.t_s, tr.gas_temperature_K, t));
    }
  }
  const track::Telemetry tel0 = track::parse_telemetry(csv, "twin.csv");
  const track::Telemetry tel1 = track::parse_telemetry(with_t, "twin-T.csv");
  ASSERT_TRUE(tel1.rejected.empty()) << tel1.rejection_messages()[0];
  ASSERT_EQ(tel0.fixes.size(), tel1.fixes.size());
  ASSERT_TRUE(std::isfinite(tel1.fixes.back().gas_temperature_K));
  track::TrackOptions one, two;
  one.threads = 1;
  two.threads = 2;
  // With temperatures the tracker tempers every fix at once (one phase):
  // the run without them the same way, so that the two differ by the
  // temperature column alone and not by the sampler's path.
  one.data_phases = two.data_phases = 1;
  const track::TrackResult r0 = track::run_track(p, tel0, two);
  const track::TrackResult r1 = track::run_track(p, tel1, two);
  EXPECT_TRUE(r1.consistent) << r1.consistency;
  // The temperature terms are per particle: bitwise the same on one thread.
  EXPECT_EQ(track::run_track(p, tel1, one).weight, r1.weight);
  EXPECT_GT(r1.chi2_expected, r0.chi2_expected);  // the temperature terms are counted
  for (const std::string name : {"thermal.eps", "thermal.olr_Wm2"}) {
    std::size_t i = 0;
    while (i < p.config.uncertain.size() && p.config.uncertain[i].name != name) ++i;
    ASSERT_LT(i, p.config.uncertain.size()) << name;
    const double x = truth.values[i];
    auto err2 = [&](const track::ParameterPosterior& pp) {
      const double b = (pp.posterior.mean - x) / pp.prior.std, s = pp.posterior.std / pp.prior.std;
      return b * b + s * s;
    };
    const double e0 = err2(r0.parameters[i]), e1 = err2(r1.parameters[i]);
    std::printf("%s: truth %.4g; without T: %.4g +- %.3g; with T: %.4g +- %.3g (prior sd %.3g)\n",
                name.c_str(), x, r0.parameters[i].posterior.mean, r0.parameters[i].posterior.std,
                r1.parameters[i].posterior.mean, r1.parameters[i].posterior.std,
                r0.parameters[i].prior.std);
    EXPECT_LT(e1, e0) << name;
  }
}
