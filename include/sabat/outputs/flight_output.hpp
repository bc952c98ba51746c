#pragma once
// Output of one flight: HDF5 (layout in docs/output-flight.md), CSV of the
// trajectory, JSON summary. Output paths are checked and written by
// io/output_file.hpp, which depends on no other area (flight, ensemble and
// window writers all use it). HDF5 and CSV files are written atomically (a
// temporary name renamed on success).

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sabat/atmosphere/blend.hpp"
#include "sabat/flight/flight.hpp"

namespace sabat::io {

inline constexpr const char* kFlightFileType = "sabat-flight";
inline constexpr std::int64_t kFlightFormatVersion = 3;

//! The summary keys of `sabat fly --summary-json` (SI units, null where it did not happen).
nlohmann::json summary_json(const flight::FlightSummary& s);

//! soundings: the soundings the flight used (atmosphere::soundings_used),
//! written to /soundings (file, time_unix, weight_at_launch) when not empty.
void write_flight_h5(const std::filesystem::path& path, const flight::FlightConfig& cfg,
                     const flight::FlightResult& result, const std::string& atmosphere_description,
                     const std::string& command_line,
                     const std::vector<atmosphere::SoundingUse>& soundings = {});

void write_flight_csv(const std::filesystem::path& path, const flight::FlightResult& result);

}  // namespace sabat::io
