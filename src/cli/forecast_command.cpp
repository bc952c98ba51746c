// `sabat forecast CAMPAIGN.toml [-o DIR] [--offline] [--base-url URL] [--cache DIR]
//  [--threads N] [--quiet]` (docs/forecast.md): the runs are the library's
// (sabat::forecast::run_forecast); this draws the plots with
// scripts/sabat-plot, the one program sabat starts.
#include <fcntl.h>
#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "sabat/core/error.hpp"
#include "sabat/forecast/forecast.hpp"

extern char** environ;

namespace sabat::cli {

namespace {

struct ForecastArgs {
  std::string file, output, base_url, cache;
  bool offline = false, quiet = false, no_plots = false;
  int threads = 0;
  long long members = 0, ensemble_members = 0;
  bool test_fail_before_commit = false;
  int test_signal_before_commit = 0;
};

//! The last non-empty line of a file ("" when none).
std::string last_line(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::string line, last;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  return last;
}

//! Runs `script args...` with stdout and stderr into `log`; its exit status
//! (-1 when it could not be started, 128 + N when killed by signal N).
int run_program(const std::string& script, const std::vector<std::string>& args,
                const std::filesystem::path& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::vector<std::string> all{script};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, script.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

//! The window plot and the landing map, drawn into the folder by
//! scripts/sabat-plot when Python 3 is there; what happened, for the briefing.
std::vector<std::string> draw_plots(const std::filesystem::path& folder, bool quiet) {
  const char* py_env = std::getenv("SABAT_PYTHON");
  const std::string python = py_env && *py_env ? py_env : "/usr/bin/python3";
  const char* script_env = std::getenv("SABAT_PLOT");
  const std::string script = script_env && *script_env ? script_env : SABAT_PLOT_SCRIPT;
  if (::access(python.c_str(), X_OK) != 0)
    return {
        fmt::format("not drawn: no Python at {} (scripts/sabat-plot needs python3 with "
                    "h5py, NumPy and Matplotlib); draw them later with scripts/sabat-plot "
                    "window window.h5 and landing ensemble.h5",
                    python)};
  if (::access(script.c_str(), X_OK) != 0)
    return {fmt::format("not drawn: {} is not there", script)};
  const std::filesystem::path log = folder / ".plots.log";
  std::vector<std::string> out;
  struct Plot {
    const char* kind;
    const char* input;
    const char* png;
  };
  for (const Plot& p :
       {Plot{"window", "window.h5", "window.png"}, Plot{"landing", "ensemble.h5", "landing.png"}}) {
    std::error_code ec;
    std::filesystem::remove(log, ec);
    const int rc = run_program(
        script, {p.kind, (folder / p.input).string(), "-o", (folder / p.png).string()}, log);
    if (rc == 0 && std::filesystem::exists(folder / p.png)) {
      out.push_back(fmt::format("{}: sabat-plot {} {}", p.png, p.kind, p.input));
    } else {
      const std::string why = rc < 0 ? "could not be started" : fmt::format("exit {}", rc);
      out.push_back(fmt::format("{} not drawn: sabat-plot {} {}: {}: {}", p.png, p.kind, p.input,
                                why, last_line(log)));
      std::filesystem::remove(folder / p.png, ec);
      if (!quiet) print_warning(out.back());
    }
    std::filesystem::remove(log, ec);
  }
  return out;
}

int run(const ForecastArgs& a) {
  const forecast::Campaign c = forecast::load_campaign_file(a.file);
  forecast::ForecastSettings s;
  s.output = a.output;
  s.base_url = a.base_url;
  s.cache = a.cache;
  s.offline = a.offline;
  s.threads = a.threads;
  s.members = a.members;
  s.ensemble_members = a.ensemble_members;
  s.log = [q = a.quiet](const std::string& l) {
    if (!q) print_note("fetch: " + l);
  };
  s.warn = print_warning;
  s.note = [q = a.quiet](const std::string& l) {
    if (!q) print_note(l);
  };
  s.window_progress = progress_for("candidates", /*rate=*/false, a.quiet);
  s.ensemble_progress = progress_for("members", /*rate=*/true, a.quiet);
  if (!a.no_plots)
    s.plots = [q = a.quiet](const std::filesystem::path& d) { return draw_plots(d, q); };
  else
    s.plots = [](const std::filesystem::path&) {
      return std::vector<std::string>{"not drawn (--no-plots)"};
    };
  s.test_fail_before_commit = a.test_fail_before_commit;
  s.test_signal_before_commit = a.test_signal_before_commit;
  const forecast::ForecastOutcome o = forecast::run_forecast(c, s);
  if (!a.quiet) {
    std::fputs(o.briefing.c_str(), stdout);
    std::printf("output: %s\n", o.folder.c_str());
  }
  if (o.status != Status::Ok) throw RunError(o.message + "; the folder was written");
  return 0;
}

}  // namespace

void register_forecast(CLI::App& app, Action& action) {
  auto a = std::make_shared<ForecastArgs>();
  auto* cmd = app.add_subcommand(
      "forecast",
      "Launch day in one command: fetch the campaign's forecast, rank its candidate launch "
      "times, run the ensemble of the best and write one folder with a briefing");
  cmd->add_option("CAMPAIGN", a->file, "campaign file (TOML, docs/forecast.md)")->required();
  cmd->add_option("-o,--output", a->output,
                  "the folder to write (default: [forecast] output, else "
                  "<campaign stem>-forecast)");
  cmd->add_flag("--offline", a->offline, "use the cache only, send no request");
  cmd->add_option("--base-url", a->base_url, "server root of the provider's layout");
  cmd->add_option("--cache", a->cache, "cache folder (replaces [data] cache)");
  cmd->add_option("--threads", a->threads, "OpenMP threads (default: all cores)")
      ->check(integer_at_least(1));
  cmd->add_option("--members", a->members, "members per candidate (replaces the file's)")
      ->check(integer_at_least(1));
  cmd->add_option("--ensemble-members", a->ensemble_members,
                  "members of the final ensemble (replaces [forecast] ensemble_members)")
      ->check(integer_at_least(1));
  cmd->add_flag("--no-plots", a->no_plots, "do not draw the plots");
  cmd->add_flag("--quiet", a->quiet, "no progress, no briefing on stdout");
  // Test hook (not shown in --help): fail just before the folder is moved into place.
  cmd->add_flag("--test-fail-before-commit", a->test_fail_before_commit)->group("");
  cmd->add_option("--test-signal-before-commit", a->test_signal_before_commit)->group("");
  cmd->callback([a, &action]() { action = [a]() { return run(*a); }; });
}

}  // namespace sabat::cli
