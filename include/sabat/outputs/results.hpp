#pragma once
// What `sabat serve` shows of a result file (an ensemble or window HDF5
// file, docs/output-ensemble.md, docs/output-window.md) as JSON: a summary,
// the altitude and vertical-speed bands, the member table and a GeoJSON
// map (the exporter's tracks, landing points and sigma ellipses
// (outputs/export.hpp), plus the 50 % and 90 % landing ellipses, the landing
// probability grid and, for a window, the recovery area and forbidden
// zones). Every function throws InputError naming the file and the object
// when the file is not a sabat ensemble or window file.

#include <cstdint>
#include <filesystem>
#include <optional>

#include <nlohmann/json.hpp>

namespace sabat::serve {

//! k of the k-sigma ellipse that holds probability p of a 2-D normal
//! distribution: sqrt(-2 ln(1 - p)) (the chi-square law with 2 degrees of
//! freedom): 1.1774 for 50 %, 2.1460 for 90 %.
double ellipse_sigma_for(double p);

//! file_type and the root attributes; an ensemble's landing zone and
//! distributions; a window's candidate table (launch time, go, deciding
//! risk, every risk's probability and threshold), ranked.
nlohmann::json result_summary(const std::filesystem::path& file);

//! The window candidate whose members a map shows: `candidate` when given
//! (range-checked), else the best ranked. -1 for an ensemble file.
int map_candidate(const std::filesystem::path& file, std::optional<int> candidate);

//! /timeseries (ensemble) or /candidates/NNNN/timeseries (window): t_s,
//! percentiles, altitude and v_up mean and percentiles.
nlohmann::json result_bands(const std::filesystem::path& file, std::optional<int> candidate = {});

//! The member table: id, status, kept, landing point, the main summary
//! fields and the sampled parameters by name.
nlohmann::json result_members(const std::filesystem::path& file, std::optional<int> candidate = {});

//! The map as a GeoJSON FeatureCollection. Every feature has properties
//! name, kind (track, launch, landing, mean_landing, ellipse,
//! probability_cell, recovery_area, forbidden_zone), description; ellipses
//! carry sigma and, for the 50/90 % ones, probability; landings and tracks
//! member (id); cells probability. Zone files are read only when they lie
//! inside `data_dir`.
nlohmann::json result_geojson(const std::filesystem::path& file,
                              const std::filesystem::path& data_dir,
                              std::optional<int> candidate = {}, std::size_t max_tracks = 50);

}  // namespace sabat::serve

namespace sabat::serve {
//! Whether `p` (after resolving symlinks, "." and "..") lies inside `root`.
bool path_inside(const std::filesystem::path& p, const std::filesystem::path& root);
}  // namespace sabat::serve
