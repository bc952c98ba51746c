#pragma once
// Sub-commands of the sabat executable. Each registers itself on the app and
// sets `action` to what runs when it is chosen; the action returns the exit
// code (0 success). Errors are thrown (InputError -> 2, others -> 1) and
// mapped in main.cpp.

#include <CLI/CLI.hpp>

#include <functional>

namespace sabat::cli {

using Action = std::function<int()>;

void register_fly(CLI::App& app, Action& action);
void register_ensemble(CLI::App& app, Action& action);
void register_export(CLI::App& app, Action& action);
void register_window(CLI::App& app, Action& action);

}  // namespace sabat::cli
