// `sabat ensemble`: registered here, implemented in the ensemble area.
#include "commands.hpp"

namespace sabat::cli {
void register_ensemble(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("ensemble", "Run a Monte Carlo ensemble of flights (not yet available)");
  cmd->callback([&action]() { action = []() { return 1; }; });
}
}  // namespace sabat::cli
