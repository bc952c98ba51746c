#pragma once
// Sub-commands of the sabat executable. Each registers itself on the app and
// sets `action` to what runs when it is chosen; the action returns the exit
// code (0 success). Errors are thrown (InputError -> 2, others -> 1) and
// mapped in main.cpp. The commands parse arguments, print, and write the
// outputs; the runs themselves are the library's (include/sabat/sabat.hpp).

#include <CLI/CLI.hpp>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "sabat/sabat.hpp"

namespace sabat::cli {

using Action = std::function<int()>;

void register_fly(CLI::App& app, Action& action);
void register_ensemble(CLI::App& app, Action& action);
void register_export(CLI::App& app, Action& action);
void register_window(CLI::App& app, Action& action);
void register_fetch(CLI::App& app, Action& action);
void register_track(CLI::App& app, Action& action);
void register_forecast(CLI::App& app, Action& action);

//! "sabat: warning: TEXT" / "sabat: TEXT" on stderr (made printable).
void print_warning(const std::string& text);
void print_note(const std::string& text);

//! A progress line on stderr: "\r12/100 members  3.1 flights/s  ETA 29 s".
Progress progress_line(const std::string& what, bool rate);
//! Progress for a log (stderr not a terminal): one line at most every
//! interval_s, and one when the run is done: "sabat: progress 120/1000
//! members (12 %), 30 s, 4.0 flights/s, ETA 220 s".
Progress progress_log(const std::string& what, bool rate, double interval_s);
//! [s] between progress lines in a log; SABAT_PROGRESS_INTERVAL_S overrides.
inline constexpr double kProgressIntervalS = 15.0;
//! The progress of `ensemble` and `window`: none with --quiet, the line on a
//! terminal, else the log lines (InputError for a bad SABAT_PROGRESS_INTERVAL_S).
Progress progress_for(const std::string& what, bool rate, bool quiet);

//! `sabat serve` (src/cli/serve_command.cpp, docs/serve.md).
void register_serve(CLI::App& app, Action& action);

//! Validators whose messages are readable ("--members 0: must be an
//! integer >= 1", not "Value 0 not in range 1 to 9223372036854775807").
CLI::Validator integer_at_least(long long lo);
CLI::Validator number_above(double lo);

//! --seed: an integer in [0, 2^63 - 1] (the range of a TOML integer, so
//! that every seed can also be written in an ensemble file); anything else,
//! including larger values, is refused.
void add_seed_option(CLI::App* cmd, std::optional<std::uint64_t>& seed);

}  // namespace sabat::cli
