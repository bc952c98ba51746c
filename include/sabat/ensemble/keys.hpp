#pragma once
// The key table of ensemble files (docs/ensemble-file.md): every key of the
// top level, [run], [soundings], [weather], [statistics] and [sampling] once,
// with its type, unit, bounds, default and meaning. The reader
// (ensemble/config.cpp) reads and checks the keys through it, and the key
// tables of docs/ensemble-file.md are generated from it
// (tests/ensemble/test_config.cpp keeps them in step). Keys that also exist
// in a flight file (run.max_memory_gb, soundings.blend_max_gap_h,
// soundings.above_top, ...) take their bounds from the flight key table.
//
// Adding a key: one row in ensemble_keys() (src/ensemble/keys.cpp) and the
// member in config.hpp; keys that are not one value (a file or a table, a
// list of times) are read by hand in config.cpp and documented by their row.

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sabat/ensemble/config.hpp"
#include "sabat/io/key_table.hpp"

namespace sabat::ensemble {

using EnsembleKey = io::Key<EnsembleConfig>;

//! Every key, by table in file order ("" top level, run, soundings, weather,
//! statistics, sampling).
std::span<const EnsembleKey> ensemble_keys();
//! The row table.key (std::logic_error when absent).
const EnsembleKey& ensemble_key(std::string_view table, std::string_view key);
//! The tables in row order ("" is the top level; the docs call it "top").
std::vector<std::string_view> ensemble_key_tables();
//! The markdown key table of one table (docs/ensemble-file.md).
std::string ensemble_keys_markdown(std::string_view table);

}  // namespace sabat::ensemble
