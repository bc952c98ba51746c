#pragma once
// A launch window: one ensemble per candidate launch time, all with the
// same flight, uncertainties and seed, run by the ensemble driver
// (prepare_ensemble, run_ensemble, compute_statistics) one candidate after
// the other, each candidate's members in parallel.
//
// Seeds: common random numbers. Every candidate uses the window's master
// seed, so member k draws the same drag, free lift, masses ... in every
// candidate and the differences between candidates are the weather's. The
// results are a pure function of (file, seed): bitwise the same for any
// thread count.
//
// Soundings: the archive of [soundings] is indexed and every selected
// sounding loaded once, before any flight; a candidate flies the sounding
// nearest its launch time within candidates.sounding_tolerance_h (the
// member launch time is the candidate's: launch.time_offset_s is shifted
// by the difference). Candidates without a sounding are skipped with a
// warning; none left is an InputError naming the candidates key.
//
// Gridded weather ([atmosphere] model = "grid"): a candidate launches at
// its time through every (cycle, forecast member) of [weather]; its members
// draw among them as an ensemble does, so its risks are scored over weather
// and physics together. candidates.valid_times = true takes the dataset's
// valid times (those [weather] selects, else all); a candidate outside the
// data is skipped with a warning.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "sabat/ensemble/checkpoint.hpp"
#include "sabat/ensemble/runner.hpp"
#include "sabat/window/config.hpp"
#include "sabat/window/importance.hpp"
#include "sabat/window/risk.hpp"

namespace sabat::window {

struct PreparedWindow {
  WindowConfig config;
  ensemble::PreparedEnsemble base;        //!< every usable sounding of the archive
  std::vector<double> launch_time_unix;   //!< [s] of the candidates that fly
  std::vector<std::size_t> date_index;    //!< their sounding, into base.dates
  std::vector<double> skipped_time_unix;  //!< [s] candidates without a sounding (or grid data)
  //! Through a gridded dataset: per flying candidate, its draws (every
  //! cycle and forecast member of [weather]) launched at its time.
  std::vector<ensemble::PreparedEnsemble> grid_candidates;
  std::vector<std::string> warnings;
};

//! Resolves soundings and candidates; everything that can be wrong in the
//! input is reported here, before any flight.
PreparedWindow prepare_window(WindowConfig config);

//! The ensemble of candidate c (index into launch_time_unix): the base with
//! one date, launch.time_offset_s shifted to the candidate's time.
ensemble::PreparedEnsemble candidate_ensemble(const PreparedWindow& w, std::size_t c);

struct CandidateResult {
  double launch_time_unix = 0.0;  //!< [s]
  ensemble::SoundingDate sounding;
  ensemble::EnsembleRun run;  //!< members; the time-grid arrays are dropped after the statistics
  ensemble::EnsembleStatistics statistics;
  std::vector<MemberOutcome> outcomes;
  CandidateRisks risks;
  //! Importance sampling (WindowOptions::importance): the proposal fitted
  //! after the pilot (inactive: plain sampling throughout), the pilot's
  //! member count, and per member (member order) its weight phi/q (1 for
  //! the pilot) and whether it drew from the shifted component.
  Proposal proposal;
  std::int64_t pilot = 0;
  std::vector<double> weight;
  std::vector<bool> shifted;
};

struct WindowOptions {
  int threads = 0;  //!< 0: OpenMP default
  //! Called after each candidate with (candidates done, total).
  std::function<void(std::size_t, std::size_t)> progress;
  //! Flies one candidate's members; empty: ensemble::run_ensemble. The MPI
  //! build passes a distributed run (ensemble/mpi_runner.hpp) that returns
  //! the same members on every rank.
  std::function<ensemble::EnsembleRun(const ensemble::PreparedEnsemble&,
                                      const ensemble::RunOptions&)>
      run_members;
  //! Records every member flown, keyed by its candidate index, and supplies
  //! the members an earlier, interrupted run recorded (checkpoint.hpp).
  ensemble::Checkpoint* checkpoint = nullptr;
  //! Where a candidate's series go when large (ensemble::RunOptions::scratch_dir).
  std::filesystem::path scratch_dir;
  std::size_t spill_above_bytes = ensemble::kSpillAboveBytes;  //!< as RunOptions
  const std::atomic<bool>* cancel = nullptr;                   //!< as RunOptions
  //! Adaptive allocation (docs/window-file.md): > 0 flies each candidate's
  //! members in batches of this many (member ids 0, 1, ... as always) and
  //! stops the candidate once its verdict is settled (verdict_settled) or
  //! the file's member count is reached; 0: every member of every candidate.
  //! The members flown depend only on the batch size, never on timing.
  std::int64_t batch = 0;
  //! Importance sampling for small risks (importance.hpp; needs batch > 0):
  //! a candidate still unsettled after its first batch (the pilot, nominal
  //! members) whose unsettled applicable risks include one with a threshold
  //! <= kRareThreshold flies its further members from a proposal fitted to
  //! the pilot and is judged on their weighted estimates; the others are
  //! exactly as with batch alone.
  bool importance = false;
};

struct WindowResult {
  std::vector<CandidateResult> candidates;  //!< in launch-time order
  std::vector<std::size_t> ranking;         //!< candidate indices, best first
  int threads = 1;
  double wall_s = 0.0;  //!< [s]
  std::int64_t flights = 0;
  std::int64_t batch = 0;   //!< WindowOptions::batch of the run
  bool importance = false;  //!< WindowOptions::importance of the run
};

WindowResult run_window(const PreparedWindow& w, const WindowOptions& options = {});

//! The fingerprint of a window run for its checkpoint: the base ensemble's
//! canonical text (checkpoint.hpp), the window file's text and the
//! candidates with their soundings.
//! importance_batch > 0: the batch of an importance-sampled run (its
//! members after the pilot are not a plain run's).
ensemble::RunFingerprint fingerprint(const PreparedWindow& w, std::int64_t importance_batch = 0);

}  // namespace sabat::window
