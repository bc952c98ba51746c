#pragma once
// The soundings an ensemble can fly: the source of an ensemble file indexed
// (atmosphere::index_sounding_file) and filtered by its date selection.

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "sabat/ensemble/config.hpp"

namespace sabat::ensemble {

//! One selectable weather draw: a sounding, or (a flight through a gridded
//! dataset) one valid time of one forecast member and cycle.
struct SoundingDate {
  std::filesystem::path file;  //!< the sounding file (grid: the dataset's first file)
  double time_unix = 0.0;      //!< [s] nominal time UTC (grid: the launch time)
  std::string station_id;      //!< (grid: empty)
  int grid_member = -1;        //!< grid: the forecast member (number / perturbationNumber)
  //! [s] grid: the forecast cycle (reference time) when the ensemble selects
  //! cycles, NaN otherwise
  double cycle_unix = std::numeric_limits<double>::quiet_NaN();
};

//! Whether a nominal time passes the selection's lists.
bool selected(const SoundingSelection& s, double time_unix);

//! Indexes the source and applies the date selection; sorted by time, then
//! file. Files that cannot be indexed are skipped with a warning (appended to
//! warnings). InputError naming `ensemble_file`, the key and the value when
//! the source does not exist, holds no sounding, or the selection is empty
//! (the message says what is available).
//! all_timed (when given) receives every sounding of the source with a
//! nominal time, selected or not, in the same order (for blending in time).
std::vector<SoundingDate> resolve_soundings(const SoundingSelection& s,
                                            const std::string& ensemble_file,
                                            std::vector<std::string>& warnings,
                                            std::vector<SoundingDate>* all_timed = nullptr);

}  // namespace sabat::ensemble
