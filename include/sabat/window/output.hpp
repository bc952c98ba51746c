#pragma once
// The outputs of a launch window: the ranked text table of stdout, the CSV
// table and the HDF5 file (layout in docs/output-window.md), each written
// atomically from one thread.

#include <filesystem>
#include <string>

#include "sabat/window/window.hpp"

namespace sabat::window {

inline constexpr const char* kWindowFileType = "sabat-window";
inline constexpr std::int64_t kWindowFormatVersion = 3;

//! The ranked table (best first, with the deciding risk) and a summary line.
std::string text_table(const PreparedWindow& w, const WindowResult& r);

//! CSV, one row per candidate, ranked: launch_time (ISO 8601 UTC), rank, go
//! (true/false), deciding_risk, members, members_evaluated, n_failed,
//! n_not_landed, p_<risk>, p_<risk>_lo, p_<risk>_hi per risk (empty when
//! the mission sets no such requirement), float_altitude_mean_m,
//! float_duration_mean_s, the landing zone (mean point, 2-sigma ellipse,
//! CEP50) and the sounding flown.
std::string csv_table(const PreparedWindow& w, const WindowResult& r);

void write_window_csv(const std::filesystem::path& path, const PreparedWindow& w,
                      const WindowResult& r);
void write_window_hdf5(const std::filesystem::path& path, const PreparedWindow& w,
                       const WindowResult& r);

}  // namespace sabat::window
