// Twin experiments of the tracker (docs/tracking.md, "Validation"):
//   twin_experiments ENSEMBLE.toml [--twins N] [--members M] [--hours 1,2,4] [--threads T]
//   twin_experiments ENSEMBLE.toml --telemetry K --hours H   (twin K's telemetry CSV to stdout)
// For each twin: a hidden truth (the ensemble's member drawn with another
// seed), its noisy telemetry (track::TwinNoise defaults: GPS 15 m, 30-60 s,
// 10 % lost, one 15 min gap), the tracker on the first H hours; the error
// of the end-of-flight position (weighted mean vs the truth), the 50/90 %
// radii and whether the truth is inside the 90 % circle, against the prior
// ensemble (the same members unconditioned). One CSV row per (twin, H),
// then the means.
#include <fmt/format.h>

#include <algorithm>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "sabat/ensemble/statistics.hpp"
#include "sabat/track/tracker.hpp"
#include "sabat/track/twin.hpp"

using namespace sabat;

int main(int argc, char** argv) try {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: twin_experiments ENSEMBLE.toml [--twins N] [--members M] "
                 "[--hours 1,2,4] [--threads T] [--moves-per-particle X] "
                 "[--ess-fraction F] [--covariance-proposal 0|1] "
                 "[--weather-move-probability P] [--independent-move-probability P] "
                 "[--data-phases M]\n");
    return 2;
  }
  int twins = 50, threads = 0, telemetry = -1;
  double moves_per_particle = track::TrackOptions{}.moves_per_particle;
  bool covariance_proposal = track::TrackOptions{}.covariance_proposal;
  double ess_fraction = track::TrackOptions{}.ess_fraction;
  double independent = track::TrackOptions{}.independent_move_probability;
  double weather = track::TrackOptions{}.weather_move_probability;
  int data_phases = track::TrackOptions{}.data_phases;
  long long members = 0;
  std::vector<double> hours = {1, 2, 4};
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--twins") {
      twins = std::atoi(v.c_str());
    } else if (k == "--members") {
      members = std::atoll(v.c_str());
    } else if (k == "--telemetry") {
      telemetry = std::atoi(v.c_str());
    } else if (k == "--threads") {
      threads = std::atoi(v.c_str());
    } else if (k == "--moves-per-particle") {
      moves_per_particle = std::atof(v.c_str());
    } else if (k == "--ess-fraction") {
      ess_fraction = std::atof(v.c_str());
    } else if (k == "--data-phases") {
      data_phases = std::atoi(v.c_str());
    } else if (k == "--weather-move-probability") {
      weather = std::atof(v.c_str());
    } else if (k == "--independent-move-probability") {
      independent = std::atof(v.c_str());
    } else if (k == "--covariance-proposal") {
      covariance_proposal = std::atoi(v.c_str()) != 0;
    } else if (k == "--hours") {
      hours.clear();
      std::size_t a = 0;
      while (a < v.size()) {
        const auto b = v.find(',', a);
        hours.push_back(std::atof(v.substr(a, b - a).c_str()));
        a = b == std::string::npos ? v.size() : b + 1;
      }
    } else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  ensemble::EnsembleConfig cfg = ensemble::load_ensemble_file(argv[1]);
  if (members > 0) cfg.members = members;
  const ensemble::PreparedEnsemble p = ensemble::prepare_ensemble(cfg);
  if (telemetry >= 0) {
    const track::TwinTruth truth = track::fly_truth(p, cfg.seed + 7777, telemetry);
    std::fputs(track::twin_telemetry_csv(truth, hours.at(0) * 3600.0, {}, cfg.seed + 999).c_str(),
               stdout);
    const flight::FlightSummary& s = truth.result.summary;
    std::fprintf(stderr, "twin %d: weather draw %zu, end of flight %.4f %.4f, float %.0f m\n",
                 telemetry, truth.date_index, s.final_lat_deg, s.final_lon_deg, s.float_altitude_m);
    for (std::size_t i = 0; i < cfg.uncertain.size(); ++i)
      std::fprintf(stderr, "  %s = %.6g\n", cfg.uncertain[i].name.c_str(), truth.values[i]);
    return 0;
  }
  // The prior: the ensemble's members, unconditioned, equal weights.
  ensemble::RunOptions ro;
  ro.threads = threads;
  const ensemble::EnsembleRun prior_run = ensemble::run_ensemble(p, ro);
  std::vector<double> la0, lo0, w0(prior_run.members.size(), 1.0);
  for (const auto& m : prior_run.members) {
    la0.push_back(m.summary.final_lat_deg);
    lo0.push_back(m.summary.final_lon_deg);
  }
  track::PositionForecast prior;
  track::position_summary(la0, lo0, w0, prior);

  std::printf(
      "twin,hours,prior_err_km,prior_r50_km,prior_r90_km,prior_in90,post_err_km,"
      "post_r50_km,post_r90_km,post_in50,post_in90,ess,stages,consistent,wall_s\n");
  struct Acc {
    std::vector<double> e0, e1, r50, r90;
    int in0 = 0, in50 = 0, in90 = 0, n = 0, consistent = 0;
    double wall = 0;
  };
  std::vector<Acc> acc(hours.size());
  for (int tw = 0; tw < twins; ++tw) {
    const track::TwinTruth truth = track::fly_truth(p, cfg.seed + 7777, tw);
    const flight::FlightSummary& ts = truth.result.summary;
    const double e0 = ensemble::geodesic_distance_km(prior.lat_deg, prior.lon_deg, ts.final_lat_deg,
                                                     ts.final_lon_deg);
    for (std::size_t h = 0; h < hours.size(); ++h) {
      const std::string csv =
          track::twin_telemetry_csv(truth, hours[h] * 3600.0, {}, cfg.seed + 999);
      const track::Telemetry tel = track::parse_telemetry(csv, fmt::format("twin{}.csv", tw));
      track::TrackOptions o;
      o.threads = threads;
      o.moves_per_particle = moves_per_particle;
      o.covariance_proposal = covariance_proposal;
      o.ess_fraction = ess_fraction;
      o.independent_move_probability = independent;
      o.weather_move_probability = weather;
      o.data_phases = data_phases;
      const track::TrackResult r = track::run_track(p, tel, o);
      const track::PositionForecast& f = r.final_position;
      const double e1 =
          ensemble::geodesic_distance_km(f.lat_deg, f.lon_deg, ts.final_lat_deg, ts.final_lon_deg);
      Acc& a = acc[h];
      a.e0.push_back(e0);
      a.e1.push_back(e1);
      a.r50.push_back(f.r50_km);
      a.r90.push_back(f.r90_km);
      a.in0 += e0 <= prior.r90_km;
      a.in50 += e1 <= f.r50_km;
      a.in90 += e1 <= f.r90_km;
      a.consistent += r.consistent;
      a.wall += r.wall_s;
      ++a.n;
      std::printf("%d,%g,%.2f,%.2f,%.2f,%d,%.2f,%.2f,%.2f,%d,%d,%.0f,%zu,%d,%.2f\n", tw, hours[h],
                  e0, prior.r50_km, prior.r90_km, e0 <= prior.r90_km, e1, f.r50_km, f.r90_km,
                  e1 <= f.r50_km, e1 <= f.r90_km, r.ess, r.stages.size(), r.consistent ? 1 : 0,
                  r.wall_s);
      std::fflush(stdout);
    }
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / static_cast<double>(v.size());
  };
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  };
  std::printf("\n# %lld particles, %d twins; end-of-flight position (t = %g h or landing)\n",
              static_cast<long long>(cfg.members), twins, cfg.duration_s / 3600.0);
  std::printf(
      "# prior: r50 %.1f km, r90 %.1f km, mean error %.1f km, median %.1f km, truth in "
      "90 %%: %d/%d\n",
      prior.r50_km, prior.r90_km, mean(acc[0].e0), median(acc[0].e0), acc[0].in0, acc[0].n);
  for (std::size_t h = 0; h < hours.size(); ++h) {
    const Acc& a = acc[h];
    std::printf(
        "# after %g h: mean error %.1f km (%.2f of the prior's), median %.1f km; mean r50 "
        "%.1f km (%.2f), r90 %.1f km (%.2f); truth in 50 %%: %d/%d, in 90 %%: %d/%d; "
        "consistent %d/%d; %.2f s per run\n",
        hours[h], mean(a.e1), mean(a.e1) / mean(a.e0), median(a.e1), mean(a.r50),
        mean(a.r50) / prior.r50_km, mean(a.r90), mean(a.r90) / prior.r90_km, a.in50, a.n, a.in90,
        a.n, a.consistent, a.n, a.wall / a.n);
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "twin_experiments: %s\n", e.what());
  return 1;
}
