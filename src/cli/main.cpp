// sabat command-line front end: parses arguments, runs the chosen command,
// maps errors to exit codes: 0 success, 2 usage or input error, 1 run failure.
#include <fmt/format.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>

#include "commands.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/version.hpp"
#include "sabat/numerics/switch.hpp"

int main(int argc, char** argv) {
  CLI::App app{"sabat: Monte Carlo ensemble forecaster for zero-pressure stratospheric balloons"};
  app.set_version_flag(
      "--version", fmt::format("sabat {} ({}), numerics: {}", sabat::kVersion, sabat::kGitDescribe,
                               sabat::numerics::build_mode()));
  app.require_subcommand(1);
  // A word that is no command ("sabat flyy") is an error naming it and the
  // commands, not "A subcommand is required".
  app.allow_extras(false);
  sabat::cli::Action action;
  sabat::cli::register_fly(app, action);
  sabat::cli::register_ensemble(app, action);
  sabat::cli::register_export(app, action);
  sabat::cli::register_window(app, action);
  sabat::cli::register_fetch(app, action);
  sabat::cli::register_forecast(app, action);
  sabat::cli::register_track(app, action);
  sabat::cli::register_serve(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // Under an MPI launcher every rank parses the same arguments: only the
    // first one prints the message (or the help).
    const char* rank = std::getenv("OMPI_COMM_WORLD_RANK");
    if (rank == nullptr) rank = std::getenv("PMIX_RANK");
    if (rank == nullptr) rank = std::getenv("PMI_RANK");
    if (rank != nullptr && std::string_view(rank) != "0") return e.get_exit_code() == 0 ? 0 : 2;
    if (e.get_exit_code() != 0 && app.get_subcommands().empty() && argc > 1 && argv[1][0] != '-') {
      std::string names;
      for (const CLI::App* sub : app.get_subcommands({}))
        names += (names.empty() ? "" : ", ") + sub->get_name();
      std::fprintf(stderr,
                   "sabat: error: unknown command '%s': the commands are %s (sabat --help)\n",
                   sabat::printable(argv[1]).c_str(), names.c_str());
      return 2;
    }
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    return action ? action() : 2;
  } catch (const sabat::ReportedError& e) {
    if (*e.what() != '\0') std::fprintf(stderr, "%s\n", e.what());
    return e.code();
  } catch (const sabat::InputError& e) {
    std::fprintf(stderr, "sabat: error: %s\n", sabat::printable(e.what()).c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sabat: run failed: %s\n", sabat::printable(e.what()).c_str());
    return 1;
  }
}
