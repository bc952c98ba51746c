#pragma once
// The key table of the window file's own tables, [candidates], [mission] and
// [mission.thresholds] (docs/window-file.md); the rest of a window file is an
// ensemble file (ensemble/keys.hpp). The reader (window/config.cpp) reads and
// checks the keys through it; the key tables of docs/window-file.md are
// generated from it (tests/window/test_window.cpp keeps them in step).
// mission.parachute_cd_area_m2 takes its bounds from the flight key
// termination.parachute_cd_area_m2.

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sabat/io/key_table.hpp"
#include "sabat/window/config.hpp"

namespace sabat::window {

using WindowKey = io::Key<WindowConfig>;

//! Every key of [candidates], [mission] and [mission.thresholds], in that order.
std::span<const WindowKey> window_keys();
//! The row table.key (std::logic_error when absent).
const WindowKey& window_key(std::string_view table, std::string_view key);
//! "candidates", "mission", "mission.thresholds".
std::vector<std::string_view> window_key_tables();
//! The markdown key table of one table (docs/window-file.md).
std::string window_keys_markdown(std::string_view table);

}  // namespace sabat::window
