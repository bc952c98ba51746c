#include "sabat/sabat.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sabat/core/error.hpp"
#include "sabat/core/keys.hpp"
#include "sabat/flight/reference.hpp"

namespace sabat {

namespace {

//! Prints the warnings of a run's preparation, at most kShownPerKind of each
//! kind: warnings that differ only in the file they name ("F: text") are one
//! kind, the rest of which is counted in one line (a 395-file archive whose
//! files all lack the station position gives 3 lines and a count, not 395).
//! Every warning stays in the output file's /warnings.
void print_warnings(const std::vector<std::string>& warnings,
                    const std::function<void(const std::string&)>& warn) {
  constexpr int kShownPerKind = 3;
  std::map<std::string, int> seen;
  std::vector<std::string> order;
  for (const std::string& w : warnings) {
    const std::size_t colon = w.find(": ");
    const std::string kind = colon == std::string::npos ? w : w.substr(colon + 2);
    const int n = ++seen[kind];
    if (n == 1) order.push_back(kind);
    if (n <= kShownPerKind) warn(w);
  }
  for (const std::string& kind : order)
    if (const int n = seen[kind]; n > kShownPerKind)
      warn(
          fmt::format("... and {} more files with \"{}\" (every warning is in the output's "
                      "/warnings)",
                      n - kShownPerKind, kind));
}

//! What a run that keeps fewer than all its members says on stderr: how many
//! were left out of the statistics and why; a run that keeps none says so
//! loudly, naming the key to change. Empty when every member is kept.
std::string kept_message(const ensemble::EnsembleConfig& c, const ensemble::EnsembleStatistics& st,
                         bool* none_kept) {
  *none_kept = st.n_kept == 0 && st.n_members > 0;
  if (st.n_kept >= st.n_members) return "";
  std::vector<std::string> why;
  if (st.n_discarded)
    why.push_back(
        fmt::format("{} landed on their own before {} s (statistics.discard_landed_before_s)",
                    st.n_discarded, format_number(c.discard_before_s())));
  if (st.n_rejected)
    why.push_back(
        fmt::format("{} rejected: launch C_d outside [{}, {}] "
                    "(statistics.launch_cd_min/max)",
                    st.n_rejected, format_number(c.statistics.launch_cd_min),
                    format_number(c.statistics.launch_cd_max)));
  if (st.n_failed)
    why.push_back(fmt::format("{} failed (status and message of each in /members)", st.n_failed));
  std::string reasons;
  for (const std::string& w : why) reasons += (reasons.empty() ? "" : "; ") + w;
  if (!*none_kept)
    return fmt::format("kept {} of {} members in the statistics: {}", st.n_kept, st.n_members,
                       reasons);
  std::string fix;
  if (st.n_discarded)
    fix =
        " To keep members that land, set statistics.discard_landed_before_s = 0 (or below "
        "their flight times) in the ensemble file.";
  else if (st.n_rejected)
    fix = " To keep them, widen statistics.launch_cd_min/max.";
  return fmt::format(
      "NO MEMBER KEPT: 0 of {} members are in the statistics, so every float and time-series "
      "statistic of this run is empty (\"-\"): {}.{}",
      st.n_members, reasons, fix);
}

// The steps every process of a run executes, written once for ensembles and
// windows. Without an MPI launcher (and always in the single-process sabat,
// whose backend, src/ensemble/mpi_none.cpp, sees no launcher) both are plain
// calls. Under one, agreed() runs a step each rank does on its own (reading
// the input) and makes every rank end with the same outcome, and
// collective() runs a step that involves every rank.
class Orchestrator {
 public:
  Orchestrator() {
    if (ensemble::mpi::launched_by_mpi_launcher())
      session_ = std::make_unique<ensemble::mpi::Session>();
  }

  bool distributed() const { return session_ != nullptr; }
  int rank() const { return session_ ? session_->rank() : 0; }
  int size() const { return session_ ? session_->size() : 1; }
  const ensemble::mpi::Session& session() const { return *session_; }

  template <class F>
  auto agreed(F&& step) -> decltype(step()) {
    if (!distributed()) return step();
    std::optional<decltype(step())> out;
    std::string error;
    int code = 0;
    try {
      out.emplace(step());
    } catch (const InputError& e) {
      error = e.what();
      code = 2;
    } catch (const std::exception& e) {
      error = e.what();
      code = 1;
    }
    // Before anything collective: a rank that could not read its input (a
    // file missing on one node) must not leave the others waiting.
    std::string line;
    if (const int agreed = ensemble::mpi::agree_on_outcome(*session_, code, error, line);
        agreed != 0)
      throw ReportedError(agreed, line);
    return std::move(*out);
  }

  template <class F>
  auto collective(F&& step) -> decltype(step()) {
    if (!distributed()) return step();
    try {
      return step();
    } catch (const ensemble::mpi::RankFailure& e) {
      // Agreed on every rank; the rank that failed says why.
      throw ReportedError(1, e.here() ? "sabat: run failed: " + printable(e.what()) : "");
    } catch (const InputError& e) {
      // Found identically on every rank: rank 0 says it.
      throw ReportedError(2, rank() == 0 ? "sabat: error: " + printable(e.what()) : "");
    } catch (const std::exception& e) {
      // Not agreed with the other ranks, which may be waiting: end the job.
      std::fprintf(stderr, "sabat: run failed: rank %d: %s\n", rank(), printable(e.what()).c_str());
      session_->abort(1);
    }
  }

 private:
  std::unique_ptr<ensemble::mpi::Session> session_;
};

void check_resume(const Orchestrator& o, const RunSettings& s) {
  if (s.resume && o.distributed())
    throw InputError(
        "--resume: an MPI run keeps no checkpoint, so there is nothing to resume (only a run in "
        "one process, without mpirun, is checkpointed)");
  if (s.resume && s.only_member)
    throw InputError("--resume with --member: a replay of one member has no checkpoint");
  if (!s.targets.empty() && o.distributed())
    throw InputError(
        "--target: an MPI run flies its members in one batch; run the targeted ensemble in one "
        "process (without mpirun)");
  if (!s.targets.empty() && s.only_member)
    throw InputError("--target with --member: a replay of one member has no targets");
  if (s.sensitivity_base_points > 0) {
    if (o.distributed())
      throw InputError("--sensitivity: run the sensitivity design in one process (without mpirun)");
    if (!s.targets.empty())
      throw InputError(
          "--sensitivity with --target: the design's size is fixed by its base points");
    if (s.only_member)
      throw InputError("--sensitivity with --member: a replay of one member has no indices");
    if (s.resume) throw InputError("--sensitivity with --resume: a design run keeps no checkpoint");
    if (s.members > 0)
      throw InputError(
          "--sensitivity with --members: the design flies N (k + 2) flights, N the base points");
  }
}

// Long function: a linear sequence agreed on every rank (read, design, prepare, run, write) in one
// order.
EnsembleOutcome ensemble_impl(const std::function<ensemble::EnsembleConfig()>& read,
                              const RunSettings& s) {
  Orchestrator o;
  EnsembleOutcome out;
  out.extras.ranks = o.size();
  out.extras.distributed = o.distributed();
  // The sensitivity design replaces the members (ensemble/sensitivity.hpp).
  std::optional<ensemble::SensitivityDesign> design;
  out.prepared = o.agreed([&] {
    check_resume(o, s);
    ensemble::EnsembleConfig cfg = read();
    if (s.members > 0) cfg.members = s.members;
    if (s.seed) cfg.seed = *s.seed;
    if (s.reference) flight::use_reference_integrator(cfg.flight.integrator);
    // A design's flights, at most N (parameters + 3), for the caller's memory check.
    if (s.sensitivity_base_points > 0)
      cfg.members = s.sensitivity_base_points * static_cast<std::int64_t>(cfg.uncertain.size() + 3);
    if (s.check_ensemble) s.check_ensemble(cfg);
    ensemble::check_targets(s.targets, cfg.statistics.percentiles);
    if (!s.targets.empty() && s.target_batch <= 0)
      throw InputError(fmt::format("--target-batch {}: must be > 0", s.target_batch));
    ensemble::PreparedEnsemble prepared = ensemble::prepare_ensemble(std::move(cfg));
    if (s.sensitivity_base_points > 0) {
      design = ensemble::make_sensitivity_design(prepared, s.sensitivity_base_points);
      prepared.config.members = design->flights();
    }
    return prepared;
  });
  const ensemble::PreparedEnsemble& p = out.prepared;
  if (o.rank() == 0 && s.warn) print_warnings(p.warnings, s.warn);

  ensemble::RunOptions opt;
  if (design)
    opt.member_config = [&p, &design](std::int64_t id, std::int64_t* di, std::vector<double>* x) {
      return ensemble::design_member_config(p, *design, id, di, x);
    };
  opt.threads = s.threads;
  opt.only_member = s.only_member;
  opt.scratch_dir = ensemble::scratch_dir_for(s.checkpoint_output);
  opt.spill_above_bytes = s.spill_above_bytes;
  opt.cancel = s.cancel;
  if (o.rank() == 0) opt.progress = s.progress;
  if (o.distributed()) {
    ensemble::mpi::DistributedRun d =
        o.collective([&] { return ensemble::mpi::run_distributed(o.session(), p, opt, s.mpi); });
    if (o.rank() != 0) {
      out.extras.root = false;
      return out;
    }
    out.run = std::move(d.run);
    out.extras.rank_reports = std::move(d.ranks);
  } else {
    ensemble::EnsembleRun restored;
    if (!s.only_member && !design && !s.checkpoint_output.empty()) {
      std::string note;
      out.extras.checkpoint = ensemble::open_checkpoint(
          s.checkpoint_output, ensemble::fingerprint(p), s.resume, s.test_kill_after, &note);
      if (!note.empty()) {
        out.extras.notes.push_back(note);
        if (s.note) s.note(note);
      }
      if (ensemble::Checkpoint* ck = out.extras.checkpoint.get()) {
        restored = ck->restored(0, p.grid_t_s.size(), p.track_t_s.size());
        opt.done = &restored;
        opt.on_member = [ck](const ensemble::EnsembleRun& one) { ck->record(0, one); };
      }
    }
    if (s.targets.empty())
      out.run = ensemble::run_ensemble(p, opt);
    else
      out.targets =
          ensemble::run_to_targets(p, opt, s.targets, s.target_batch, out.run, out.statistics);
  }
  if (!out.targets) out.statistics = ensemble::compute_statistics(p, out.run);
  if (design) out.sensitivity = ensemble::compute_sensitivity(p, *design, out.run);
  bool none_kept = false;
  if (const std::string m = kept_message(p.config, out.statistics, &none_kept); !m.empty()) {
    if (none_kept && s.warn)
      s.warn(m);
    else if (!none_kept && s.note)
      s.note(m);
  }
  out.message = failed_fraction_violation(out.statistics, p.config.statistics.max_failed_fraction);
  if (!out.message.empty()) out.status = Status::Failed;
  return out;
}

WindowOutcome window_impl(const std::function<window::WindowConfig()>& read, const RunSettings& s) {
  Orchestrator o;
  WindowOutcome out;
  out.extras.ranks = o.size();
  out.extras.distributed = o.distributed();
  out.prepared = o.agreed([&] {
    check_resume(o, s);
    window::WindowConfig cfg = read();
    if (s.members > 0) cfg.ensemble.members = s.members;
    if (s.check_window) s.check_window(cfg);
    return window::prepare_window(std::move(cfg));
  });
  const window::PreparedWindow& w = out.prepared;
  if (o.rank() == 0 && s.warn) print_warnings(w.warnings, s.warn);

  window::WindowOptions opt;
  opt.threads = s.threads;
  opt.scratch_dir = ensemble::scratch_dir_for(s.checkpoint_output);
  opt.spill_above_bytes = s.spill_above_bytes;
  opt.cancel = s.cancel;
  opt.batch = s.window_batch;
  opt.importance = s.window_importance;
  if (o.rank() == 0 && s.progress)
    opt.progress = [f = s.progress](std::size_t done, std::size_t total) {
      f(static_cast<std::int64_t>(done), static_cast<std::int64_t>(total));
    };
  if (o.distributed()) {
    opt.run_members = [&o](const ensemble::PreparedEnsemble& p, const ensemble::RunOptions& ro) {
      return ensemble::mpi::run_distributed_everywhere(o.session(), p, ro);
    };
    window::WindowResult r = o.collective([&] { return window::run_window(w, opt); });
    if (o.rank() != 0) {
      out.extras.root = false;
      return out;
    }
    out.result = std::move(r);
  } else {
    if (!s.checkpoint_output.empty()) {
      std::string note;
      out.extras.checkpoint = ensemble::open_checkpoint(
          s.checkpoint_output, window::fingerprint(w, s.window_importance ? s.window_batch : 0),
          s.resume, s.test_kill_after, &note);
      if (!note.empty()) {
        out.extras.notes.push_back(note);
        if (s.note) s.note(note);
      }
      opt.checkpoint = out.extras.checkpoint.get();
    }
    out.result = window::run_window(w, opt);
  }
  return out;
}

}  // namespace

FlightOutcome run_flight(const flight::FlightConfig& config) {
  FlightOutcome out;
  out.config = config;
  out.config.validate();
  const auto atm = flight::make_atmosphere(out.config);
  out.warnings = atm->warnings();
  out.atmosphere = atm->describe();
  out.soundings = atmosphere::soundings_used(*atm);
  out.result = flight::simulate_flight(out.config, *atm);
  if (out.result.summary.status == flight::FlightStatus::NumericalFailure)
    out.status = Status::Failed;
  return out;
}

FlightOutcome run_flight(const std::filesystem::path& flight_file) {
  return run_flight(flight::load_flight_file(flight_file));
}

EnsembleOutcome run_ensemble(const std::filesystem::path& ensemble_file,
                             const RunSettings& settings) {
  return ensemble_impl([&] { return ensemble::load_ensemble_file(ensemble_file); }, settings);
}

EnsembleOutcome run_ensemble(ensemble::EnsembleConfig config, const RunSettings& settings) {
  return ensemble_impl([&] { return config; }, settings);
}

WindowOutcome run_window(const std::filesystem::path& window_file, const RunSettings& settings) {
  return window_impl([&] { return window::load_window_file(window_file); }, settings);
}

WindowOutcome run_window(window::WindowConfig config, const RunSettings& settings) {
  return window_impl([&] { return config; }, settings);
}

std::string failed_fraction_violation(const ensemble::EnsembleStatistics& s,
                                      double max_failed_fraction) {
  const double frac =
      s.n_members ? static_cast<double>(s.n_failed) / static_cast<double>(s.n_members) : 0.0;
  if (!(frac > max_failed_fraction)) return "";
  return fmt::format(
      "{} of {} members failed ({:.0f} %), more than "
      "statistics.max_failed_fraction = {}",
      s.n_failed, s.n_members, 100.0 * frac, max_failed_fraction);
}

}  // namespace sabat
