// `sabat fly FLIGHT.toml [-o OUT.h5] [--csv OUT.csv] [--summary-json OUT.json]`; without
// -o the HDF5 output is <flight file stem>.h5 in the working folder, as for
// `ensemble` and `window`.
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "commands.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/flight/flight.hpp"
#include "sabat/outputs/flight_output.hpp"
#include "sabat/outputs/run_checks.hpp"

namespace sabat::cli {

namespace {

std::string fmt_opt(double v, double scale, const char* unit, int prec = 1) {
  if (!std::isfinite(v)) return "-";
  return fmt::format("{:.{}f} {}", v / scale, prec, unit);
}

void print_summary(const flight::FlightConfig& cfg, const flight::FlightResult& r,
                   const std::string& atm) {
  const auto& s = r.summary;
  std::printf("sabat fly: %s\n", cfg.source.empty() ? "(inline)" : cfg.source.c_str());
  std::printf("  atmosphere          %s\n", atm.c_str());
  std::printf("  launch              %s at %.4f N %.4f E, %.0f m\n",
              iso8601(cfg.launch.time_unix).c_str(), cfg.launch.latitude_deg,
              cfg.launch.longitude_deg, cfg.launch.elevation_m);
  std::printf("  drag model          %s\n",
              std::string(physics::to_string(cfg.drag.model)).c_str());
  std::printf("  gas at launch       %.1f kg, free lift %.1f %% of gross %.0f kg\n",
              s.launch_gas_mass_kg, 100.0 * s.free_lift, cfg.gross_mass_kg());
  std::printf("  status              %s\n", std::string(flight::to_string(s.status)).c_str());
  if (s.status == flight::FlightStatus::NumericalFailure)
    std::printf("  message             %s\n", s.message.c_str());
  std::printf("  float reached       %s\n", fmt_opt(s.float_reached_s, 3600.0, "h", 2).c_str());
  std::printf("  launch drag         C_d %.3f at the terminal ascent speed %.2f m/s\n", s.launch_cd,
              s.launch_ascent_speed_mps);
  std::printf("  max ascent speed    %s\n", fmt_opt(s.max_ascent_speed_mps, 1.0, "m/s", 2).c_str());
  std::printf("  float altitude      %s\n", fmt_opt(s.float_altitude_m, 1000.0, "km", 2).c_str());
  std::printf("  float duration      %s\n", fmt_opt(s.float_duration_s, 3600.0, "h", 2).c_str());
  std::printf("  ceiling             %s\n", fmt_opt(s.ceiling_m, 1000.0, "km", 2).c_str());
  std::printf("  gas vented          %.1f kg\n", s.vented_gas_kg);
  std::printf("  ballast dropped     %.1f kg\n", s.ballast_dropped_kg);
  std::printf("  flight time         %s\n", fmt_opt(s.flight_time_s, 3600.0, "h", 2).c_str());
  std::printf("  final altitude      %s\n", fmt_opt(s.final_altitude_m, 1000.0, "km", 2).c_str());
  if (std::isfinite(s.landing_lat_deg))
    std::printf("  landing             %.4f N %.4f E\n", s.landing_lat_deg, s.landing_lon_deg);
  else
    std::printf("  final position      %.4f N %.4f E\n", s.final_lat_deg, s.final_lon_deg);
  if (s.max_above_data_top_m > 0.0)
    std::printf(
        "  above data top      %.0f m (atmosphere extended above the sounding, see docs/physics.md "
        "§7)\n",
        s.max_above_data_top_m);
  if (s.max_below_data_bottom_m > 0.0)
    std::printf(
        "  below data bottom   %.0f m (atmosphere extended below the sounding, see docs/physics.md "
        "§7)\n",
        s.max_below_data_bottom_m);
  if (s.launch_below_terrain_m > 0.0)
    std::printf(
        "  below model terrain %.0f m at launch (the model's smoothed terrain: the flight starts "
        "at "
        "launch.elevation_m and lands on the model terrain once above it)\n",
        s.launch_below_terrain_m);
  if (s.outside_grid_s > 0.0)
    std::printf(
        "  outside the grid    %.2f h from t = %.2f h: the weather grid's edge values were held "
        "(widen the region or the files)\n",
        s.outside_grid_s / 3600.0, s.left_grid_s / 3600.0);
  if (s.drag_floor_time_s > 0.0)
    std::printf(
        "  drag floor          %.2f h with the relative speed below drag.u_floor_mps (the uncapped "
        "variable model creeps there, docs/physics.md §4)\n",
        s.drag_floor_time_s / 3600.0);
  std::printf("  integrator          %ld steps, %ld right-hand-side evaluations\n", s.steps,
              s.rhs_evaluations);
}

}  // namespace

void register_fly(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("fly", "Simulate one flight defined by a flight file");
  auto file = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto csv = std::make_shared<std::string>();
  auto json = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  auto max_memory_gb = std::make_shared<double>(0.0);
  cmd->add_option("FLIGHT", *file, "flight file (TOML, see docs/flight-file.md)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", *out,
                  "HDF5 output: trajectory, events, configuration (default: <flight file "
                  "stem>.h5)")
      ->check(CLI::Validator(
          [](std::string& s) {
            return s.empty()
                       ? std::string("an empty file name (leave the option out for the default)")
                       : std::string();
          },
          "PATH"));
  cmd->add_option("--csv", *csv, "write the trajectory as CSV");
  cmd->add_option("--summary-json", *json, "write the summary scalars as JSON");
  cmd->add_flag("-q,--quiet", *quiet, "do not print the summary");
  cmd->add_option("--max-memory", *max_memory_gb,
                  "refuse a run estimated to need more memory than this (GB; default: 3/4 of "
                  "the machine's)")
      ->check(number_above(0.0));
  cmd->callback([=, &action, &app]() {
    std::string cmdline;
    (void)app;
    action = [=]() {
      const flight::FlightConfig cfg = flight::load_flight_file(*file);
      const std::string h5 =
          out->empty() ? std::filesystem::path(*file).stem().string() + ".h5" : *out;
      io::RunInputs inputs;
      io::add_inputs(inputs, cfg);
      io::check_outputs(
          {{h5, out->empty() ? "output" : "-o"}, {*csv, "--csv"}, {*json, "--summary-json"}},
          inputs);
      io::check_memory(io::estimate_flight_memory(cfg, !csv->empty()), *file, *max_memory_gb,
                       cfg.run.max_memory_gb);
      const FlightOutcome o = run_flight(cfg);
      for (const std::string& w : o.warnings) print_warning(w);
      const flight::FlightResult& r = o.result;
      if (r.summary.launch_below_terrain_m > 0.0)
        print_warning(fmt::format(
            "{}: the launch site is {:.0f} m below the weather model's terrain (within "
            "atmosphere.max_below_terrain_m = {:g}): the flight starts at launch.elevation_m and "
            "lands on the model terrain once it has risen above it",
            *file, r.summary.launch_below_terrain_m, cfg.atmosphere.max_below_terrain_m));
      if (r.summary.outside_grid_s > 0.0)
        print_warning(fmt::format(
            "{}: the flight left the weather grid at t = {:.2f} h and spent {:.2f} h outside it, "
            "where the grid's edge values were held (summary outside_grid_s, left_grid_s)",
            *file, r.summary.left_grid_s / 3600.0, r.summary.outside_grid_s / 3600.0));
      if (!*quiet) print_summary(o.config, r, o.atmosphere);
      io::write_flight_h5(h5, o.config, r, o.atmosphere, "sabat fly " + *file, o.soundings);
      if (!csv->empty()) io::write_flight_csv(*csv, r);
      if (!json->empty()) io::write_output_text(*json, io::summary_json(r.summary).dump(2) + "\n");
      if (!*quiet) std::printf("output: %s\n", h5.c_str());
      return static_cast<int>(o.status);
    };
  });
}

}  // namespace sabat::cli
