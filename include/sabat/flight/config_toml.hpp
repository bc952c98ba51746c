#pragma once
// Reading a flight definition from an already-parsed TOML table: used by
// flight files and by ensemble/window files that define their flight inline.

#include <filesystem>

#include "sabat/flight/config.hpp"
#include "sabat/io/toml_reader.hpp"

namespace sabat::flight {

//! Reads the flight keys of `root` (launch, atmosphere, balloon, payload,
//! gas, drag, thermal, ballast, valve, termination, integrator, name) on top
//! of `base` (defaults when null). Does NOT call root.finish() (the caller
//! may read more keys) nor validate().
FlightConfig parse_flight_table(io::TableReader& root, const std::filesystem::path& base_dir,
                                const FlightConfig* base = nullptr);

}  // namespace sabat::flight
