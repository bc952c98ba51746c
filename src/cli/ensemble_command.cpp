// `sabat ensemble ENSEMBLE.toml [-o OUT.h5] [--members N] [--seed S] [--threads N]
//  [--member K] [--summary-json OUT.json] [--quiet] [--reference] [--sensitivity N]`, also as
//  `mpirun -np R sabat ensemble ...` in the MPI build (docs/mpi.md): the
//  arguments, the printing and the outputs; the run is sabat::run_ensemble.
#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>

#include "commands.hpp"
#include "sabat/core/error.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/output.hpp"
#include "sabat/io/hdf5.hpp"
#include "sabat/outputs/flight_output.hpp"
#include "sabat/outputs/run_checks.hpp"
#include "sabat/sabat.hpp"

namespace sabat::cli {

namespace {
struct EnsembleArgs {
  std::string file;
  std::string output;
  std::string summary_json;
  long long members = 0;
  std::optional<std::uint64_t> seed;
  int threads = 0;
  long long member = -1;
  bool quiet = false;
  bool reference = false;  // reference integration (flight/reference.hpp)
  int fail_rank = -1;      // MPI test hooks
  std::size_t round_bytes = 0;
  double max_memory_gb = 0.0;
  bool resume = false;
  long long test_kill_after = 0;  // test hook: SIGKILL after this many checkpoint records
  std::size_t test_spill_above = ensemble::kSpillAboveBytes;  // test hook: series to the scratch
  std::vector<std::string> targets;  // --target QUANTITY:STATISTIC:CRITERION<LIMIT
  long long target_batch = 100;
  long long sensitivity = 0;  // --sensitivity N: Sobol' indices from N base points
};

// The HDF5 output: -o, or <ensemble file stem>[-memberK].h5 in the working folder.
std::string output_path(const EnsembleArgs& a) {
  if (!a.output.empty()) return a.output;
  const std::filesystem::path f(a.file);
  return f.stem().string() + (a.member >= 0 ? fmt::format("-member{}", a.member) : "") + ".h5";
}

// The library's settings for these arguments: overrides, the checks of the
// outputs and of the memory (run on every rank before the soundings are
// loaded), progress on a terminal, checkpointing.
RunSettings settings(const EnsembleArgs& a) {
  RunSettings s;
  s.members = a.members;
  if (a.seed) s.seed = *a.seed;
  s.reference = a.reference;
  s.threads = a.threads;
  if (a.member >= 0) s.only_member = a.member;
  s.resume = a.resume;
  s.test_kill_after = a.test_kill_after;
  s.spill_above_bytes = a.test_spill_above;
  s.mpi.fail_rank = a.fail_rank;
  s.mpi.round_bytes = a.round_bytes;
  s.checkpoint_output = output_path(a);
  s.warn = print_warning;
  s.note = print_note;
  s.check_ensemble = [a](const ensemble::EnsembleConfig& cfg) {
    io::RunInputs inputs;
    io::add_inputs(inputs, cfg);
    io::check_outputs(
        {{output_path(a), a.output.empty() ? "output" : "-o"}, {a.summary_json, "--summary-json"}},
        inputs);
    ensemble::EnsembleConfig sized = cfg;
    if (a.member >= 0) sized.members = 1;
    io::check_memory(io::estimate_ensemble_memory(sized, a.threads, a.resume), a.file,
                     a.max_memory_gb, cfg.flight.run.max_memory_gb);
  };
  s.progress = progress_for("members", /*rate=*/true, a.quiet);
  for (const std::string& t : a.targets) s.targets.push_back(ensemble::parse_target(t));
  s.target_batch = a.target_batch;
  s.sensitivity_base_points = a.sensitivity;
  return s;
}

// The targets' outcome: root attributes of the HDF5 file and the JSON.
void write_targets(const io::H5Location& root, const ensemble::TargetOutcome& t) {
  std::vector<std::string> texts;
  std::vector<double> value, mcse, measure, limit, met;
  for (std::size_t i = 0; i < t.targets.size(); ++i) {
    texts.push_back(t.targets[i].text);
    value.push_back(t.final[i].value);
    mcse.push_back(t.final[i].mcse);
    measure.push_back(t.final[i].measure);
    limit.push_back(t.targets[i].limit);
    met.push_back(t.final[i].met ? 1.0 : 0.0);
  }
  root.attribute("target", texts);
  io::H5Group g = root.group("targets");
  const io::Dims dim{"target"};
  g.write("spec", texts, "each target, as given", dim);
  g.write("value", value, "see target", "the statistic on the final members", dim);
  g.write("mcse", mcse, "see target", "its Monte Carlo standard error", dim);
  g.write("measure", measure, "see target",
          "what the criterion compares with the limit (se: mcse, rel: mcse / |value|, "
          "halfwidth: 95 % half-width)",
          dim);
  g.write("limit", limit, "see target", "the limit", dim);
  g.write("met", met, "1", "1: the target holds on the final members", dim);
  root.attribute("target_all_met", static_cast<std::int64_t>(t.all_met ? 1 : 0));
  root.attribute("target_decided", t.decided);
  root.attribute("target_summary", ensemble::target_summary(t));
  root.attribute("target_batch", static_cast<std::int64_t>(t.batch));
  root.attribute("target_batches", static_cast<std::int64_t>(t.batches));
  root.attribute("target_members_cap", static_cast<std::int64_t>(t.cap));
}

nlohmann::json targets_json(const ensemble::TargetOutcome& t) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < t.targets.size(); ++i)
    list.push_back({{"target", t.targets[i].text},
                    {"value", num(t.final[i].value)},
                    {"value_mcse", num(t.final[i].mcse)},
                    {"measure", num(t.final[i].measure)},
                    {"limit", t.targets[i].limit},
                    {"met", t.final[i].met}});
  return {{"all_met", t.all_met},
          {"decided", t.decided},
          {"members", t.members},
          {"batch", t.batch},
          {"batches", t.batches},
          {"members_cap", t.cap},
          {"summary", ensemble::target_summary(t)},
          {"targets", list}};
}

int run(const EnsembleArgs& a) {
  EnsembleOutcome o = run_ensemble(std::filesystem::path(a.file), settings(a));
  if (!o.extras.root) return 0;
  const ensemble::PreparedEnsemble& p = o.prepared;

  nlohmann::json extra_json;
  std::string extra_report;
  if (o.extras.distributed) {
    nlohmann::json ranks = nlohmann::json::array();
    for (std::size_t q = 0; q < o.extras.rank_reports.size(); ++q) {
      const ensemble::mpi::RankReport& rr = o.extras.rank_reports[q];
      ranks.push_back({{"rank", q},
                       {"first_member", rr.block.first},
                       {"members", rr.block.count},
                       {"threads", rr.threads},
                       {"wall_s", rr.wall_s},
                       {"n_failed", rr.n_failed}});
      extra_report +=
          fmt::format("  rank {}: {} member(s) from {}, {} thread(s), {:.2f} s, {} failed\n", q,
                      rr.block.count, rr.block.first, rr.threads, rr.wall_s, rr.n_failed);
    }
    extra_report = fmt::format("MPI: {} ranks\n", o.extras.rank_reports.size()) + extra_report;
    extra_json = {{"mpi_ranks", o.extras.rank_reports.size()}, {"ranks", ranks}};
  }

  const std::string out = output_path(a);
  ensemble::EnsembleOutputExtras extras;
  if (o.targets)
    extras.root = [&o](const io::H5Location& root) { write_targets(root, *o.targets); };
  if (o.sensitivity)
    extras.root = [&o](const io::H5Location& root) {
      ensemble::write_sensitivity(root, *o.sensitivity);
    };
  ensemble::write_ensemble_hdf5(out, p, o.run, o.statistics, extras);
  if (!a.summary_json.empty()) {
    nlohmann::json j = ensemble::summary_json(p, o.run, o.statistics);
    if (extra_json.is_object()) j.update(extra_json);
    if (o.targets) j["targets"] = targets_json(*o.targets);
    if (o.sensitivity) j["sensitivity"] = ensemble::sensitivity_json(*o.sensitivity);
    io::write_output_text(a.summary_json, j.dump(2) + "\n");
  }
  o.extras.outputs_written();
  if (!a.quiet) {
    std::fputs(ensemble::text_report(p, o.run, o.statistics).c_str(), stdout);
    std::fputs(extra_report.c_str(), stdout);
    if (o.sensitivity) std::fputs(ensemble::sensitivity_report(*o.sensitivity).c_str(), stdout);
    if (o.targets) {
      std::printf("targets: %s\n", ensemble::target_summary(*o.targets).c_str());
      for (std::size_t i = 0; i < o.targets->targets.size(); ++i) {
        const ensemble::TargetCheck& c = o.targets->final[i];
        std::printf("  %-40s %s: value %.6g, mcse %.3g, measure %.3g (limit %g)\n",
                    o.targets->targets[i].text.c_str(), c.met ? "met" : "NOT met", c.value, c.mcse,
                    c.measure, o.targets->targets[i].limit);
      }
    }
    std::printf("output: %s\n", out.c_str());
  }
  if (o.status != Status::Ok) throw RunError(o.message + "; the output was written");
  return 0;
}
}  // namespace

void register_ensemble(CLI::App& app, Action& action) {
  auto args = std::make_shared<EnsembleArgs>();
  auto* cmd = app.add_subcommand("ensemble", "Run a Monte Carlo ensemble of flights");
  cmd->add_option("ENSEMBLE", args->file, "ensemble file (TOML, docs/ensemble-file.md)")
      ->required();
  cmd->add_option("-o,--output", args->output, "HDF5 output (default: <ensemble name>.h5)")
      ->check(CLI::Validator(
          [](std::string& s) {
            return s.empty()
                       ? std::string("an empty file name (leave the option out for the default)")
                       : std::string();
          },
          "PATH"));
  cmd->add_option("--members", args->members, "number of members (overrides the file)")
      ->check(integer_at_least(1));
  add_seed_option(cmd, args->seed);
  cmd->add_option("--threads", args->threads, "OpenMP threads (default: all cores)")
      ->check(integer_at_least(1));
  cmd->add_option("--member", args->member, "replay member K only (same seed and file)")
      ->check(integer_at_least(0));
  cmd->add_option("--summary-json", args->summary_json, "write a JSON summary here");
  cmd->add_flag("--quiet", args->quiet, "no progress line and no report");
  cmd->add_flag("--reference", args->reference,
                "reference integration: rtol 1e-10, max step 5 s (the accuracy yardstick)");
  cmd->add_option("--max-memory", args->max_memory_gb,
                  "refuse a run estimated to need more memory than this (GB; default: 3/4 of "
                  "the machine's)")
      ->check(number_above(0.0));
  cmd->add_option("--target", args->targets,
                  "stop when good enough: QUANTITY:STATISTIC:CRITERION<LIMIT, e.g. "
                  "float_altitude_m:mean:se<20 or landing:cep50:rel<0.05 (repeatable; members "
                  "flown in batches up to --members)");
  cmd->add_option("--target-batch", args->target_batch,
                  "members per batch with --target (default 100)");
  cmd->add_option("--sensitivity", args->sensitivity,
                  "Sobol' first-order and total indices from N base points: flies the Saltelli "
                  "design, N (k + 2) flights for k factors, instead of the members")
      ->check(integer_at_least(2));
  cmd->add_flag("--resume", args->resume,
                "continue an interrupted run from OUT.checkpoint (the same file, options and "
                "soundings); the result is the uninterrupted run's");
  // Test hook (not shown in --help): SIGKILL after this many members are checkpointed.
  cmd->add_option("--test-kill-after", args->test_kill_after)->group("");
  // Test hook: the members' series go to the scratch file above this many bytes.
  cmd->add_option("--test-spill-above", args->test_spill_above)->group("");
  // Test hooks of a distributed run (sabat-mpi under a launcher; not shown in
  // --help, no effect in one process): this rank fails after flying its
  // members; gather in rounds of this many bytes.
  cmd->add_option("--test-fail-rank", args->fail_rank)->group("");
  cmd->add_option("--test-round-bytes", args->round_bytes)->group("");
  cmd->callback([&action, args]() { action = [args]() { return run(*args); }; });
}

}  // namespace sabat::cli
