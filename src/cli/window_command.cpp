// `sabat window WINDOW.toml [-o OUT.h5] [--csv OUT.csv] [--members N] [--threads N] [--quiet]`.
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "sabat/core/error.hpp"
#include "sabat/window/config.hpp"
#include "sabat/window/output.hpp"
#include "sabat/window/window.hpp"

namespace sabat::cli {

namespace {
struct WindowArgs {
  std::string file;
  std::string output;
  std::string csv;
  long long members = 0;
  int threads = 0;
  bool quiet = false;
};

int run(const WindowArgs& a) {
  window::WindowConfig cfg = window::load_window_file(a.file);
  if (a.members > 0) cfg.ensemble.members = a.members;
  const window::PreparedWindow w = window::prepare_window(std::move(cfg));
  for (const std::string& s : w.warnings) std::fprintf(stderr, "sabat: warning: %s\n", s.c_str());

  window::WindowOptions opt;
  opt.threads = a.threads;
  if (!a.quiet && isatty(fileno(stderr)) != 0) {
    using clock = std::chrono::steady_clock;
    const clock::time_point t0 = clock::now();
    opt.progress = [t0](std::size_t done, std::size_t total) {
      const double el = std::chrono::duration<double>(clock::now() - t0).count();
      const double eta =
          done ? el / static_cast<double>(done) * static_cast<double>(total - done) : 0.0;
      std::fprintf(stderr, "\r%zu/%zu candidates  %.0f s  ETA %.0f s   ", done, total, el, eta);
      if (done == total) std::fprintf(stderr, "\n");
      std::fflush(stderr);
    };
  }
  const window::WindowResult r = window::run_window(w, opt);

  std::string out = a.output;
  if (out.empty()) out = std::filesystem::path(a.file).stem().string() + ".h5";
  window::write_window_hdf5(out, w, r);
  if (!a.csv.empty()) window::write_window_csv(a.csv, w, r);
  if (!a.quiet) {
    std::fputs(window::text_table(w, r).c_str(), stdout);
    std::printf("output: %s%s\n", out.c_str(), a.csv.empty() ? "" : (", " + a.csv).c_str());
  }
  return 0;
}
}  // namespace

void register_window(CLI::App& app, Action& action) {
  auto args = std::make_shared<WindowArgs>();
  auto* cmd = app.add_subcommand("window", "Rank candidate launch times by their risks");
  cmd->add_option("WINDOW", args->file, "window file (TOML, docs/window-file.md)")->required();
  cmd->add_option("-o,--output", args->output, "HDF5 output (default: <window file stem>.h5)");
  cmd->add_option("--csv", args->csv, "CSV table of the candidates");
  cmd->add_option("--members", args->members, "members per candidate (overrides the file)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threads", args->threads, "OpenMP threads (default: all cores)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--quiet", args->quiet, "no progress line and no table");
  cmd->callback([&action, args]() { action = [args]() { return run(*args); }; });
}

}  // namespace sabat::cli
