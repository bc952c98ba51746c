#pragma once
// The sabat library API: run a flight, an ensemble or a launch window from a
// file or a configuration and get its results and status. No command-line
// dependency: the executable (src/cli/) parses arguments, calls these, prints
// and writes the outputs (outputs/flight_output.hpp, ensemble/output.hpp,
// window/output.hpp).
//
// Errors are exceptions (core/error.hpp): InputError for bad input (nothing
// has run), RunError when a run could not complete. A run that completes
// with too many failed members is not an exception: its status says so
// (statistics.max_failed_fraction), so that the caller can still write it.
//
// MPI (built with -DSABAT_MPI=ON, docs/mpi.md): started by an MPI launcher,
// run_ensemble and run_window distribute the members over the ranks, with
// every rank reading the input and agreeing on its errors before anything
// collective. Only rank 0 gets the results (`root`); every rank gets the same
// exceptions, and ReportedError on the ranks that must not print them.
//
// Public headers pull in neither toml++ nor hdf5.h (tested: PublicHeaders).

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sabat/atmosphere/blend.hpp"
#include "sabat/ensemble/checkpoint.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/mpi_runner.hpp"
#include "sabat/ensemble/runner.hpp"
#include "sabat/ensemble/sensitivity.hpp"
#include "sabat/ensemble/targets.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/flight/flight.hpp"
#include "sabat/window/config.hpp"
#include "sabat/window/window.hpp"

namespace sabat {

//! How a completed run went (the executable's exit code).
enum class Status {
  Ok = 0,      //!< success
  Failed = 1,  //!< completed, but failed (numerical failure, too many failed members)
};

// ---------------------------------------------------------------------------
// One flight

struct FlightOutcome {
  flight::FlightConfig config;
  flight::FlightResult result;
  std::string atmosphere;             //!< what it flew through (the atmosphere's description)
  std::vector<std::string> warnings;  //!< the atmosphere's (a gap in the sounding, ...)
  std::vector<atmosphere::SoundingUse>
      soundings;               //!< the soundings flown through (blending: several)
  Status status = Status::Ok;  //!< Failed: numerical failure (result.summary.message)
};

//! Flies one configuration (validated first).
FlightOutcome run_flight(const flight::FlightConfig& config);
//! Reads a flight file (docs/flight-file.md) and flies it.
FlightOutcome run_flight(const std::filesystem::path& flight_file);

// ---------------------------------------------------------------------------
// Ensembles and windows

//! Called with (done, total): members of an ensemble, candidates of a window.
using Progress = std::function<void(std::int64_t done, std::int64_t total)>;

struct RunSettings {
  std::int64_t members = 0;                 //!< > 0: replaces the file's member count
  std::optional<std::uint64_t> seed;        //!< replaces the file's seed (ensembles)
  bool reference = false;                   //!< reference integration (flight/reference.hpp)
  int threads = 0;                          //!< OpenMP threads per process; 0: all cores
  std::optional<std::int64_t> only_member;  //!< replay this member only (ensembles)
  Progress progress;                        //!< on rank 0 only
  //! On rank 0, before the first flight: each warning of the prepared run
  //! (an excluded sounding, a deprecated name), and each note ("resuming
  //! from ..."). They are also kept in the outcome.
  std::function<void(const std::string&)> warn, note;
  //! Called on every rank once the configuration is read and before it is
  //! prepared (soundings loaded): the caller's own checks of its outputs
  //! and of the memory. An InputError there is handled as a reading error.
  std::function<void(const ensemble::EnsembleConfig&)> check_ensemble;
  std::function<void(const window::WindowConfig&)> check_window;
  //! Checkpointing (one process only, not with only_member): the output
  //! whose OUT.checkpoint records the finished members; empty: none.
  std::filesystem::path checkpoint_output;
  bool resume = false;               //!< continue from the checkpoint (checkpoint.hpp)
  std::int64_t test_kill_after = 0;  //!< test hook: SIGKILL after this many records
  //! Test hook: ensemble::RunOptions::spill_above_bytes (0: every run's
  //! series go to the scratch file next to checkpoint_output).
  std::size_t spill_above_bytes = ensemble::kSpillAboveBytes;
  ensemble::mpi::DistributedOptions mpi;  //!< test hooks of the MPI build
  //! One process only: set to true from any thread to stop the run
  //! (ensemble::RunOptions::cancel); the run then throws Cancelled.
  const std::atomic<bool>* cancel = nullptr;
  //! Precision targets (ensembles, one process): fly members in batches of
  //! target_batch until every target holds or `members` is reached
  //! (ensemble/targets.hpp).
  std::vector<ensemble::Target> targets;
  std::int64_t target_batch = 100;
  //! Windows: window::WindowOptions::batch (adaptive allocation; 0: off).
  std::int64_t window_batch = 0;
  //! Windows: window::WindowOptions::importance (needs window_batch > 0).
  bool window_importance = false;
  //! > 0 (ensembles, one process): fly the Saltelli design of this many base
  //! points instead of the members and compute the Sobol' indices
  //! (ensemble/sensitivity.hpp); not with targets, members, only_member or resume.
  std::int64_t sensitivity_base_points = 0;
};

//! What a run leaves to its caller besides its results.
struct RunExtras {
  bool root = true;          //!< this process has the results and writes the outputs (MPI: rank 0)
  bool distributed = false;  //!< run over the ranks of an MPI job (even of one rank)
  int ranks = 1;             //!< processes of the run
  std::vector<ensemble::mpi::RankReport> rank_reports;  //!< MPI, rank 0: per rank
  std::vector<std::string> notes;                       //!< to print ("resuming from ...")
  //! The run's checkpoint: remove it (outputs_written()) once the outputs are in place.
  std::shared_ptr<ensemble::Checkpoint> checkpoint;
  void outputs_written() {
    if (checkpoint) checkpoint->remove();
  }
};

struct EnsembleOutcome {
  ensemble::PreparedEnsemble prepared;      //!< its warnings are for the caller to print
  ensemble::EnsembleRun run;                //!< root only
  ensemble::EnsembleStatistics statistics;  //!< root only
  Status status = Status::Ok;  //!< Failed: more than statistics.max_failed_fraction failed
  std::string message;         //!< why it failed
  RunExtras extras;
  //! With RunSettings::targets: how the batches ended (which target decided).
  std::optional<ensemble::TargetOutcome> targets;
  //! With RunSettings::sensitivity_base_points: the Sobol' indices.
  std::optional<ensemble::SensitivityResult> sensitivity;
};

//! Reads an ensemble file (docs/ensemble-file.md), prepares it and flies it.
EnsembleOutcome run_ensemble(const std::filesystem::path& ensemble_file,
                             const RunSettings& settings = {});
//! The same from a configuration built in code.
EnsembleOutcome run_ensemble(ensemble::EnsembleConfig config, const RunSettings& settings = {});

struct WindowOutcome {
  window::PreparedWindow prepared;
  window::WindowResult result;  //!< root only
  Status status = Status::Ok;
  RunExtras extras;
};

//! Reads a window file (docs/window-file.md), prepares it and flies every candidate.
WindowOutcome run_window(const std::filesystem::path& window_file,
                         const RunSettings& settings = {});
WindowOutcome run_window(window::WindowConfig config, const RunSettings& settings = {});

//! The statistics.max_failed_fraction policy: "" when the run passes, else
//! "N of M members failed (P %), more than statistics.max_failed_fraction = F".
std::string failed_fraction_violation(const ensemble::EnsembleStatistics& s,
                                      double max_failed_fraction);

}  // namespace sabat
