// `sabat fly FLIGHT.toml`.
#include "commands.hpp"

namespace sabat::cli {
void register_fly(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("fly", "Simulate one flight");
  cmd->callback([&action]() { action = []() { return 1; }; });
}
}  // namespace sabat::cli
