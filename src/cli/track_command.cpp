// `sabat track ENSEMBLE.toml TELEMETRY [-o OUT.h5] [--members N] [--seed S]
//  [--threads N] [--format F] [--date D] [--launch-time T] [--now T]
//  [--sigma-altitude-m ...] [--follow ...]` (docs/tracking.md): the
//  arguments, the printing and the outputs; the run is track::run_track.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <thread>

#include "commands.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/geo/gshhg.hpp"
#include "sabat/io/output_file.hpp"
#include "sabat/outputs/run_checks.hpp"
#include "sabat/track/terminate.hpp"
#include "sabat/track/tracker.hpp"

namespace sabat::cli {

namespace {
struct TrackArgs {
  std::string file, telemetry, output;
  long long members = 0;
  std::optional<std::uint64_t> seed;
  int threads = 0;
  std::string format = "auto", date, launch_time, now;
  track::TrackOptions options;
  bool quiet = false;
  bool follow = false;
  double follow_interval_s = 10.0;
  long long follow_updates = 0;  // 0: until idle
  double follow_idle_s = 600.0;  // stop after this long without a new fix
  // The termination planner.
  bool terminate = false;
  double every_min = 15.0, horizon_h = 4.0, max_risk = 0.1;
  std::vector<std::string> recovery, forbidden, recovery_points;
  std::string shoreline = geo::kDefaultGshhgFile, terminate_geojson;
};

track::TerminateOptions terminate_options(const TrackArgs& a) {
  track::TerminateOptions t;
  t.every_s = a.every_min * 60.0;
  t.horizon_s = a.horizon_h * 3600.0;
  t.max_risk = a.max_risk;
  t.threads = a.threads;
  for (const std::string& f : a.recovery) t.recovery.emplace_back(f);
  for (const std::string& f : a.forbidden) t.forbidden.emplace_back(f);
  if (a.shoreline != "none") t.shoreline = a.shoreline;
  for (const std::string& pt : a.recovery_points) {
    const auto comma = pt.find(',');
    try {
      if (comma == std::string::npos) throw std::invalid_argument(pt);
      t.recovery_points.emplace_back(std::stod(pt.substr(0, comma)),
                                     std::stod(pt.substr(comma + 1)));
    } catch (const std::exception&) {
      throw InputError(fmt::format("--recovery-point {}: expected LAT,LON in degrees", pt));
    }
  }
  t.validate();
  return t;
}

double time_arg(const std::string& s, const char* option) {
  try {
    return parse_iso8601(s);
  } catch (const std::exception&) {
    throw InputError(
        fmt::format("{} {}: expected an ISO 8601 time (2026-12-20T12:00:00Z)", option, s));
  }
}

track::Telemetry read(const TrackArgs& a) {
  track::TelemetryOptions to;
  to.format = track::parse_telemetry_format(a.format);
  if (!a.date.empty()) to.date_unix = std::floor(time_arg(a.date, "--date") / 86400.0) * 86400.0;
  track::Telemetry t = track::read_telemetry(a.telemetry, to);
  return t;
}

int run(const TrackArgs& a) {
  ensemble::EnsembleConfig cfg = ensemble::load_ensemble_file(a.file);
  if (a.members > 0) cfg.members = a.members;
  if (a.seed) cfg.seed = *a.seed;
  const std::string out =
      a.output.empty() ? std::filesystem::path(a.file).stem().string() + "-track.h5" : a.output;
  {
    io::RunInputs inputs;
    io::add_inputs(inputs, cfg);
    inputs.add_file(a.telemetry, "the telemetry file");
    io::check_outputs(
        {{out, a.output.empty() ? "output" : "-o"}, {a.terminate_geojson, "--terminate-geojson"}},
        inputs);
  }
  track::TrackOptions o = a.options;
  o.threads = a.threads;
  if (!a.launch_time.empty()) o.launch_time_unix = time_arg(a.launch_time, "--launch-time");
  if (!a.now.empty()) o.now_unix = time_arg(a.now, "--now");
  o.validate();
  const track::TerminateOptions topt = terminate_options(a);
  const ensemble::PreparedEnsemble p = ensemble::prepare_ensemble(cfg);
  for (const std::string& w : p.warnings) print_warning(w);

  std::size_t last_fixes = 0, updates = 0;
  auto last_new = std::chrono::steady_clock::now();
  bool consistent = true;
  std::string verdict;
  while (true) {
    const track::Telemetry t = read(a);
    if (t.fixes.size() > last_fixes || updates == 0) {
      if (updates == 0 || !a.quiet) {
        for (const std::string& w : t.warnings) print_warning(w);
      }
      for (std::size_t k = 0; k < t.rejected.size(); ++k)
        print_warning(fmt::format("{}:{}: row left out: {}", t.source, t.rejected[k].line,
                                  t.rejected[k].reason));
      const track::TrackResult r = track::run_track(p, t, o);
      std::optional<track::TerminatePlan> plan;
      if (a.terminate) plan = track::plan_termination(r, topt);
      track::write_track_hdf5(out, r, t, o, plan ? &*plan : nullptr);
      ++updates;
      last_fixes = t.fixes.size();
      last_new = std::chrono::steady_clock::now();
      consistent = r.consistent;
      verdict = r.consistency;
      if (!a.quiet) {
        if (a.follow) std::printf("update %zu (%zu fixes)\n", updates, t.fixes.size());
        std::fputs(track::track_report(r).c_str(), stdout);
        std::printf("output: %s\n", out.c_str());
        std::fflush(stdout);
      }
      if (!r.consistent) print_warning(r.consistency);
      for (const std::string& w : r.warnings) print_warning(w);
      if (plan) {
        if (!a.quiet) std::fputs(track::terminate_table(*plan).c_str(), stdout);
        if (!a.terminate_geojson.empty())
          io::write_output_text(a.terminate_geojson, track::terminate_geojson(*plan));
      }
    }
    if (!a.follow) break;
    if (a.follow_updates > 0 && updates >= static_cast<std::size_t>(a.follow_updates)) break;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - last_new).count() >
        a.follow_idle_s)
      break;
    std::this_thread::sleep_for(std::chrono::duration<double>(a.follow_interval_s));
  }
  if (!consistent) throw RunError(verdict + "; the output was written");
  return 0;
}
}  // namespace

void register_track(CLI::App& app, Action& action) {
  auto a = std::make_shared<TrackArgs>();
  auto* cmd = app.add_subcommand(
      "track", "Condition an ensemble on a flight's telemetry and re-forecast from now");
  cmd->add_option("ENSEMBLE", a->file, "ensemble file (TOML, docs/ensemble-file.md)")->required();
  cmd->add_option("TELEMETRY", a->telemetry, "telemetry: CSV, NMEA or APRS (docs/tracking.md)")
      ->required();
  cmd->add_option("-o,--output", a->output, "HDF5 output (default: <ensemble stem>-track.h5)");
  cmd->add_option("--members", a->members, "particles (overrides the file's members)")
      ->check(integer_at_least(1));
  add_seed_option(cmd, a->seed);
  cmd->add_option("--threads", a->threads, "OpenMP threads (default: all cores)")
      ->check(integer_at_least(1));
  cmd->add_option("--format", a->format, "telemetry format: auto, csv, nmea, aprs");
  cmd->add_option("--date", a->date, "UTC date of NMEA/APRS times without one (YYYY-MM-DD)");
  cmd->add_option("--launch-time", a->launch_time, "launch time (default: the first fix)");
  cmd->add_option("--now", a->now, "use the fixes up to this time only (default: all)");
  track::NoiseModel& n = a->options.noise;
  cmd->add_option("--sigma-altitude-m", n.sigma_altitude_m, "altitude error, 1 sigma [m]")
      ->check(number_above(0.0));
  cmd->add_option("--sigma-vertical-speed-mps", n.sigma_vertical_speed_mps,
                  "vertical speed error, 1 sigma [m/s]")
      ->check(number_above(0.0));
  cmd->add_option("--sigma-horizontal-m", n.sigma_horizontal_m, "position error, 1 sigma [m]")
      ->check(number_above(0.0));
  cmd->add_option("--sigma-gas-temperature-K", n.sigma_gas_temperature_K,
                  "gas temperature error (gas_temperature_K column), 1 sigma [K]")
      ->check(number_above(0.0));
  cmd->add_option("--sigma-film-temperature-K", n.sigma_film_temperature_K,
                  "film temperature error (film_temperature_K column), 1 sigma [K]")
      ->check(number_above(0.0));
  cmd->add_option("--decorrelation-s", n.decorrelation_s, "model-error correlation time [s]")
      ->check(number_above(0.0));
  cmd->add_option("--ess-fraction", a->options.ess_fraction,
                  "target effective sample size / particles of each tempering step");
  cmd->add_option("--moves-per-particle", a->options.moves_per_particle,
                  "MH moves per stage continue until the particles moved this often on average");
  cmd->add_option("--weather-move-probability", a->options.weather_move_probability,
                  "of a move proposing another weather draw (uniform over the draws)");
  cmd->add_option("--independent-move-probability", a->options.independent_move_probability,
                  "of a move proposing the parameters from a Gaussian fitted to the particles");
  cmd->add_option("--data-phases", a->options.data_phases,
                  "data tempering: condition first on the fixes up to now/2^(M-1), ..., then all")
      ->check(CLI::Range(1, 10));
  cmd->add_option("--forecast-hours", a->options.forecast_hours, "lead times after now [h]");
  cmd->add_flag("--quiet", a->quiet, "no report");
  cmd->add_flag("--follow", a->follow, "re-read the growing file and update at each new fix");
  cmd->add_option("--follow-interval-s", a->follow_interval_s, "seconds between reads")
      ->check(number_above(0.0));
  cmd->add_option("--follow-updates", a->follow_updates, "stop after this many updates")
      ->check(integer_at_least(1));
  cmd->add_option("--follow-idle-s", a->follow_idle_s, "stop after this long without a new fix")
      ->check(number_above(0.0));
  cmd->add_flag("--terminate", a->terminate,
                "plan the cut-down: candidate times from now to --horizon-h every --every-min");
  cmd->add_option("--every-min", a->every_min, "minutes between candidate cut-down times")
      ->check(number_above(0.0));
  cmd->add_option("--horizon-h", a->horizon_h, "hours after now of the last candidate");
  cmd->add_option("--recovery", a->recovery,
                  "GeoJSON recovery zone(s): landing must be inside one");
  cmd->add_option("--forbidden", a->forbidden, "GeoJSON forbidden zone(s)");
  cmd->add_option("--recovery-point", a->recovery_points,
                  "LAT,LON of a recovery base (repeatable)");
  cmd->add_option("--shoreline", a->shoreline,
                  "GSHHG binned file for land/sea ('none': not judged)");
  cmd->add_option("--max-risk", a->max_risk, "risk threshold of the last safe cut-down (0-1)");
  cmd->add_option("--terminate-geojson", a->terminate_geojson,
                  "write the 90 % landing ellipse of every candidate here (GeoJSON)");
  cmd->callback([&action, a]() { action = [a]() { return run(*a); }; });
}

}  // namespace sabat::cli
