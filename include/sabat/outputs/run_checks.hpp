#pragma once
// Checks of a run before its first flight:
//  - the files each command reads, for the output checks of output_file.hpp
//    (a run refuses an output that is one of them);
//  - an estimate of the memory the run needs, refused with the key that
//    drives it when it exceeds a limit (by default 3/4 of the machine's
//    memory: physical memory, or the cgroup limit when lower).
//
// The estimates count the arrays that grow with the run (members x grid
// points, trajectory samples, tracks), with the copies the code makes (the
// statistics' block of grid values, the HDF5 writer converts tracks to
// double, a resume holds the checkpoint's members beside the run's); the
// members' series count only while they are in memory (up to
// ensemble::kSpillAboveBytes; beyond, they are in a scratch file). What
// does not grow (the program, the soundings) is left out.

#include <cstdint>
#include <string>

#include "sabat/ensemble/config.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/io/output_file.hpp"
#include "sabat/window/config.hpp"

namespace sabat::io {

//! The flight file and its sounding file.
void add_inputs(RunInputs& in, const flight::FlightConfig& cfg);
//! The ensemble file, its flight file, and every file of the sounding
//! folder, glob or file (also those that are skipped as unusable).
void add_inputs(RunInputs& in, const ensemble::EnsembleConfig& cfg);
//! The window file, its ensemble inputs, the GeoJSON area files and the
//! shoreline (GSHHG) file.
void add_inputs(RunInputs& in, const window::WindowConfig& cfg);

//! [bytes] The default memory limit: 3/4 of the physical memory (sysconf),
//! or of the cgroup memory limit when that is lower.
double default_memory_limit_bytes();

//! A memory estimate: the total and the term that dominates it.
struct MemoryEstimate {
  double bytes = 0.0;      //!< [bytes] total
  std::string driver;      //!< "members = 1000000000000 x 601 grid points", ...
  std::string driver_key;  //!< the key or option to change
};

//! One flight: the trajectory (every output_interval_s) and, when `csv`, its text.
MemoryEstimate estimate_flight_memory(const flight::FlightConfig& cfg, bool csv);
//! An ensemble of cfg.members on `threads` threads (0: the machine's cores).
MemoryEstimate estimate_ensemble_memory(const ensemble::EnsembleConfig& cfg, int threads,
                                        bool resume);
//! A launch window: every candidate's members, one candidate's grids at a time.
MemoryEstimate estimate_window_memory(const window::WindowConfig& cfg, int threads, bool resume);

//! InputError when the estimate exceeds `limit_bytes` (<= 0: the default
//! limit): "FILE: KEY: DRIVER need about X GB of memory, more than the limit
//! of Y GB (where the limit came from)".
void check_memory(const MemoryEstimate& e, const std::string& file, double limit_bytes);
//! The same with the limit a run is given: `option_gb` when > 0
//! (`--max-memory`), else `key_gb` when set (the configuration's
//! `run.max_memory_gb`, NaN when unset), else the default; the message names
//! where the limit came from.
void check_memory(const MemoryEstimate& e, const std::string& file, double option_gb,
                  double key_gb);

}  // namespace sabat::io
