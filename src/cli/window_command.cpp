// `sabat window WINDOW.toml [-o OUT.h5] [--csv OUT.csv] [--members N] [--batch N [--importance]]
// [--threads N] [--quiet]`,
// also as `mpirun -np R sabat window ...` in the MPI build (docs/mpi.md).
#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <optional>

#include "commands.hpp"
#include "sabat/core/error.hpp"
#include "sabat/outputs/run_checks.hpp"
#include "sabat/sabat.hpp"
#include "sabat/window/config.hpp"
#include "sabat/window/output.hpp"

namespace sabat::cli {

namespace {
struct WindowArgs {
  std::string file;
  std::string output;
  std::string csv;
  long long members = 0;
  long long batch = 0;
  bool importance = false;
  int threads = 0;
  bool quiet = false;
  double max_memory_gb = 0.0;
  bool resume = false;
  long long test_kill_after = 0;  // test hook: SIGKILL after this many checkpoint records
  std::size_t test_spill_above = ensemble::kSpillAboveBytes;  // test hook: series to the scratch
};

// The HDF5 output: -o, or <window file stem>.h5 in the working folder.
std::string output_path(const WindowArgs& a) {
  if (!a.output.empty()) return a.output;
  return std::filesystem::path(a.file).stem().string() + ".h5";
}

RunSettings settings(const WindowArgs& a) {
  RunSettings s;
  s.members = a.members;
  s.threads = a.threads;
  s.window_batch = a.batch;
  s.window_importance = a.importance;
  s.resume = a.resume;
  s.test_kill_after = a.test_kill_after;
  s.spill_above_bytes = a.test_spill_above;
  s.checkpoint_output = output_path(a);
  s.warn = print_warning;
  s.note = print_note;
  s.check_window = [a](const window::WindowConfig& cfg) {
    io::RunInputs inputs;
    io::add_inputs(inputs, cfg);
    io::check_outputs({{output_path(a), a.output.empty() ? "output" : "-o"}, {a.csv, "--csv"}},
                      inputs);
    io::check_memory(io::estimate_window_memory(cfg, a.threads, a.resume), a.file, a.max_memory_gb,
                     cfg.ensemble.flight.run.max_memory_gb);
  };
  s.progress = progress_for("candidates", /*rate=*/false, a.quiet);
  return s;
}

int run(const WindowArgs& a) {
  if (a.importance && a.batch <= 0)
    throw InputError(
        "--importance needs --batch N: the first batch of each candidate is the pilot that fits "
        "the proposal");
  WindowOutcome o = run_window(std::filesystem::path(a.file), settings(a));
  if (!o.extras.root) return 0;
  const std::string out = output_path(a);
  window::write_window_hdf5(out, o.prepared, o.result);
  if (!a.csv.empty()) window::write_window_csv(a.csv, o.prepared, o.result);
  o.extras.outputs_written();
  if (!a.quiet) {
    std::fputs(window::text_table(o.prepared, o.result).c_str(), stdout);
    std::printf("output: %s%s\n", out.c_str(), a.csv.empty() ? "" : (", " + a.csv).c_str());
  }
  return 0;
}
}  // namespace

void register_window(CLI::App& app, Action& action) {
  auto args = std::make_shared<WindowArgs>();
  auto* cmd = app.add_subcommand("window", "Rank candidate launch times by their risks");
  cmd->add_option("WINDOW", args->file, "window file (TOML, docs/window-file.md)")->required();
  cmd->add_option("-o,--output", args->output, "HDF5 output (default: <window file stem>.h5)")
      ->check(CLI::Validator(
          [](std::string& s) {
            return s.empty()
                       ? std::string("an empty file name (leave the option out for the default)")
                       : std::string();
          },
          "PATH"));
  cmd->add_option("--csv", args->csv, "CSV table of the candidates");
  cmd->add_option("--members", args->members, "members per candidate (overrides the file)")
      ->check(integer_at_least(1));
  cmd->add_option("--batch", args->batch,
                  "adaptive allocation: fly each candidate's members in batches of N and stop "
                  "once its go/no-go is settled (docs/window-file.md)")
      ->check(CLI::Range(1LL, 1000000000LL));
  cmd->add_flag("--importance", args->importance,
                "importance sampling for risks with a threshold <= 5 %: after the first batch, "
                "unsettled candidates fly from a proposal fitted to it (needs --batch; "
                "docs/window-file.md)");
  cmd->add_option("--threads", args->threads, "OpenMP threads (default: all cores)")
      ->check(integer_at_least(1));
  cmd->add_flag("--quiet", args->quiet, "no progress line and no table");
  cmd->add_flag("--resume", args->resume,
                "continue an interrupted run from OUT.checkpoint (the same file, options and "
                "soundings); the result is the uninterrupted run's");
  // Test hook (not shown in --help): SIGKILL after this many members are checkpointed.
  cmd->add_option("--test-kill-after", args->test_kill_after)->group("");
  cmd->add_option("--test-spill-above", args->test_spill_above)->group("");
  cmd->add_option("--max-memory", args->max_memory_gb,
                  "refuse a run estimated to need more memory than this (GB; default: 3/4 of "
                  "the machine's)")
      ->check(number_above(0.0));
  cmd->callback([&action, args]() { action = [args]() { return run(*args); }; });
}

}  // namespace sabat::cli
