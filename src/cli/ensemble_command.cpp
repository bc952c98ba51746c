// `sabat ensemble ENSEMBLE.toml [-o OUT.h5] [--members N] [--seed S] [--threads N]
//  [--member K] [--summary-json OUT.json] [--quiet]`.
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>

#include "commands.hpp"
#include "sabat/core/error.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/output.hpp"
#include "sabat/ensemble/runner.hpp"

namespace sabat::cli {

namespace {
struct EnsembleArgs {
  std::string file;
  std::string output;
  std::string summary_json;
  long long members = 0;
  long long seed = -1;
  int threads = 0;
  long long member = -1;
  bool quiet = false;
};

int run(const EnsembleArgs& a) {
  ensemble::EnsembleConfig cfg = ensemble::load_ensemble_file(a.file);
  if (a.members > 0) cfg.members = a.members;
  if (a.seed >= 0) cfg.seed = static_cast<std::uint64_t>(a.seed);
  ensemble::PreparedEnsemble p = ensemble::prepare_ensemble(std::move(cfg));
  for (const std::string& w : p.warnings) std::fprintf(stderr, "sabat: warning: %s\n", w.c_str());

  ensemble::RunOptions opt;
  opt.threads = a.threads;
  if (a.member >= 0) opt.only_member = a.member;
  const bool tty = isatty(fileno(stderr)) != 0;
  if (!a.quiet && tty) {
    using clock = std::chrono::steady_clock;
    const clock::time_point t0 = clock::now();
    opt.progress = [t0](std::int64_t done, std::int64_t total) {
      const double el = std::chrono::duration<double>(clock::now() - t0).count();
      const double rate = el > 0 ? static_cast<double>(done) / el : 0.0;
      const double eta = rate > 0 ? static_cast<double>(total - done) / rate : 0.0;
      std::fprintf(stderr, "\r%lld/%lld members  %.1f flights/s  ETA %.0f s   ",
                   static_cast<long long>(done), static_cast<long long>(total), rate, eta);
      if (done == total) std::fprintf(stderr, "\n");
      std::fflush(stderr);
    };
  }
  const ensemble::EnsembleRun r = ensemble::run_ensemble(p, opt);
  const ensemble::EnsembleStatistics s = ensemble::compute_statistics(p, r);

  std::string out = a.output;
  if (out.empty()) {
    std::filesystem::path f(a.file);
    out = f.stem().string() + (opt.only_member ? fmt::format("-member{}", a.member) : "") + ".h5";
  }
  ensemble::write_ensemble_hdf5(out, p, r, s);
  if (!a.summary_json.empty()) {
    std::ofstream js(a.summary_json);
    if (!js) throw RunError(fmt::format("{}: cannot write the summary JSON", a.summary_json));
    js << ensemble::summary_json(p, r, s).dump(2) << "\n";
  }
  if (!a.quiet) {
    std::fputs(ensemble::text_report(p, r, s).c_str(), stdout);
    std::printf("output: %s\n", out.c_str());
  }
  const double frac =
      s.n_members ? static_cast<double>(s.n_failed) / static_cast<double>(s.n_members) : 0.0;
  if (frac > p.config.statistics.max_failed_fraction)
    throw RunError(fmt::format(
        "{} of {} members failed ({:.0f} %), more than "
        "statistics.max_failed_fraction = {}; the output was written",
        s.n_failed, s.n_members, 100.0 * frac, p.config.statistics.max_failed_fraction));
  return 0;
}
}  // namespace

void register_ensemble(CLI::App& app, Action& action) {
  auto args = std::make_shared<EnsembleArgs>();
  auto* cmd = app.add_subcommand("ensemble", "Run a Monte Carlo ensemble of flights");
  cmd->add_option("ENSEMBLE", args->file, "ensemble file (TOML, docs/ensemble-file.md)")
      ->required();
  cmd->add_option("-o,--output", args->output, "HDF5 output (default: <ensemble name>.h5)");
  cmd->add_option("--members", args->members, "number of members (overrides the file)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", args->seed, "master seed (overrides the file)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--threads", args->threads, "OpenMP threads (default: all cores)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--member", args->member, "replay member K only (same seed and file)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--summary-json", args->summary_json, "write a JSON summary here");
  cmd->add_flag("--quiet", args->quiet, "no progress line and no report");
  cmd->callback([&action, args]() { action = [args]() { return run(*args); }; });
}

}  // namespace sabat::cli
