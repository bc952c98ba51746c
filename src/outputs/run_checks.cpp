#include "sabat/outputs/run_checks.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "sabat/core/error.hpp"
#include "sabat/ensemble/runner.hpp"

namespace sabat::io {

void add_inputs(RunInputs& in, const flight::FlightConfig& cfg) {
  in.add_file(cfg.source, "the flight file");
  if (cfg.atmosphere.model == flight::AtmosphereModel::Sounding)
    in.add_file(cfg.atmosphere.sounding_file, "the sounding file");
  for (const auto& f : cfg.atmosphere.blend_files) in.add_file(f, "a sounding file of blend_files");
}

void add_inputs(RunInputs& in, const ensemble::EnsembleConfig& cfg) {
  in.add_file(cfg.source, "the ensemble file");
  in.add_file(cfg.flight_file, "the flight file");
  if (cfg.flight.atmosphere.model == flight::AtmosphereModel::Grid) {
    for (const auto& f : cfg.flight.atmosphere.grid_files) in.add_file(f, "a gridded weather file");
    return;
  }
  const ensemble::SoundingSelection& s = cfg.soundings;
  switch (s.kind) {
    case ensemble::SoundingSourceKind::Folder:
      in.add_folder(s.path, "", "a file of the sounding folder");
      break;
    case ensemble::SoundingSourceKind::Glob: {
      const std::filesystem::path dir = s.path.parent_path().empty() ? "." : s.path.parent_path();
      in.add_folder(dir, s.path.filename().string(), "a sounding file of the glob");
      break;
    }
    case ensemble::SoundingSourceKind::File:
      in.add_file(s.path, "the sounding file");
      break;
  }
}

void add_inputs(RunInputs& in, const window::WindowConfig& cfg) {
  in.add_file(cfg.source, "the window file");
  add_inputs(in, cfg.ensemble);
  for (const std::string& f : cfg.mission.recovery_files) in.add_file(f, "a recovery-area file");
  for (const std::string& f : cfg.mission.forbidden_files) in.add_file(f, "a forbidden-zone file");
  if (cfg.mission.shoreline) in.add_file(cfg.mission.gshhg_file, "the shoreline file");
}

namespace {

// Bytes per trajectory sample: the 18 double columns of flight::Trajectory.
constexpr double kTrajectorySampleBytes = 18 * 8;
// Bytes per CSV row of `sabat fly --csv` (18 formatted numbers, measured
// at about 170 on a long flight; rounded up).
constexpr double kCsvRowBytes = 220;
// Per member besides its arrays: the record, its flight message, the window's outcome.
constexpr double kMemberRecordBytes = sizeof(ensemble::MemberRecord) + 128;

double samples(double duration_s, double step_s) {
  return std::ceil(duration_s / step_s) + 1.0;
}

int thread_count(int threads) {
  return threads > 0 ? threads : omp_get_max_threads();
}

std::string gb(double bytes) {
  if (bytes >= 1e15) return fmt::format("{:.3g} PB", bytes / 1e15);
  if (bytes >= 1e12) return fmt::format("{:.3g} TB", bytes / 1e12);
  return fmt::format("{:.3g} GB", bytes / 1e9);
}

struct Term {
  double bytes;
  std::string what, key;
};

MemoryEstimate total(const std::vector<Term>& terms) {
  MemoryEstimate e;
  const Term* big = &terms.front();
  for (const Term& t : terms) {
    e.bytes += t.bytes;
    if (t.bytes > big->bytes) big = &t;
  }
  e.driver = big->what;
  e.driver_key = big->key;
  return e;
}

// Member arrays of one ensemble run. The series (grids and tracks) are in
// memory while they total at most ensemble::kSpillAboveBytes, in a scratch
// file beyond; the statistics hold one block of one grid series of the kept
// members (at most ensemble::kStatisticsBlockBytes, at least one grid time);
// the writer a double copy of one track field; a resume also the
// checkpoint's members (copies = 2).
std::vector<Term> member_terms(const ensemble::EnsembleConfig& c, double members, double copies) {
  const double n_grid = samples(c.duration_s, c.statistics.grid_step_s);
  const double n_track =
      c.statistics.tracks ? samples(c.duration_s, c.statistics.track_step_s) : 0.0;
  const double sampled = 8.0 * static_cast<double>(c.uncertain.size());
  const bool in_memory =
      members * (2 * n_grid + 3 * n_track) * 4 <= static_cast<double>(ensemble::kSpillAboveBytes);
  const double block =
      std::min(members * n_grid * 4,
               std::max(static_cast<double>(ensemble::kStatisticsBlockBytes), members * 4));
  std::vector<Term> t;
  t.push_back({members * n_grid * 2 * 4 * ((in_memory ? 1 : 0) + (copies - 1)) + block,
               fmt::format("{:.0f} members x {:.0f} grid points (duration_s = {} / "
                           "statistics.grid_step_s = {})",
                           members, n_grid, c.duration_s, c.statistics.grid_step_s),
               n_grid > members ? "statistics.grid_step_s" : "members"});
  if (n_track > 0)
    t.push_back({members * n_track * (3 * 4 * ((in_memory ? 1 : 0) + (copies - 1)) + 8),
                 fmt::format("{:.0f} members x {:.0f} track points (statistics.track_step_s = {})",
                             members, n_track, c.statistics.track_step_s),
                 n_track > members ? "statistics.track_step_s" : "members"});
  t.push_back({members * (kMemberRecordBytes + sampled) * copies,
               fmt::format("{:.0f} members", members), "members"});
  return t;
}

Term thread_term(const ensemble::EnsembleConfig& c, int threads) {
  const double n = samples(c.duration_s, c.statistics.grid_step_s) + 8.0;
  return {static_cast<double>(thread_count(threads)) * n * kTrajectorySampleBytes,
          fmt::format("{} thread(s) x {:.0f} trajectory samples (statistics.grid_step_s = {})",
                      thread_count(threads), n, c.statistics.grid_step_s),
          "statistics.grid_step_s"};
}

double cgroup_limit_bytes() {
  for (const char* f :
       {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    std::ifstream in(f);
    std::string v;
    if (in >> v && !v.empty() && v != "max") {
      try {
        return std::stod(v);
      } catch (...) {
      }
    }
  }
  return INFINITY;
}

}  // namespace

double default_memory_limit_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  double phys = pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page)
                                      : 8e9;  // unknown: assume a small machine
  phys = std::min(phys, cgroup_limit_bytes());
  return 0.75 * phys;
}

MemoryEstimate estimate_flight_memory(const flight::FlightConfig& cfg, bool csv) {
  const double t_end = cfg.termination.max_flight_time_s;
  const double dt = cfg.integrator.output_interval_s;
  const double n = std::floor(t_end / dt) + 8.0;  // as Trajectory::reserve in flight.cpp
  MemoryEstimate e;
  e.bytes = n * (kTrajectorySampleBytes + (csv ? kCsvRowBytes : 0.0));
  e.driver = fmt::format(
      "{:.3g} trajectory samples (termination.max_flight_time_s = {} / "
      "integrator.output_interval_s = {})",
      n, t_end, dt);
  e.driver_key = "integrator.output_interval_s";
  return e;
}

MemoryEstimate estimate_ensemble_memory(const ensemble::EnsembleConfig& cfg, int threads,
                                        bool resume) {
  std::vector<Term> t = member_terms(cfg, static_cast<double>(cfg.members), resume ? 2.0 : 1.0);
  t.push_back(thread_term(cfg, threads));
  return total(t);
}

// A window's output is assembled in memory (HDF5's core driver) until it
// is complete: per candidate, a group of datasets whose object headers and
// attributes take kCandidateGroupBytes besides the data. Measured on
// ny-alesund soundings, 2 members, 121 grid points (7 200 s / 60 s), one
// thread: the file grows by 94 kB per candidate, of which 16 kB are data;
// the process's peak RSS by 214 kB per candidate (501 candidates: 177 MB,
// 2 001: 498 MB): 2.3 times the file's growth (the image grown in 1 MiB
// steps, HDF5's metadata and free lists). kCandidateMemoryFactor rounds it
// up; kWindowBaseBytes is the peak RSS less the candidates' share (69 MB:
// the program, the sounding archive, HDF5).
constexpr double kCandidateGroupBytes = 80e3;
constexpr double kCandidateMemoryFactor = 3.0;
constexpr double kWindowBaseBytes = 100e6;

MemoryEstimate estimate_window_memory(const window::WindowConfig& cfg, int threads, bool resume) {
  const ensemble::EnsembleConfig& c = cfg.ensemble;
  const double members = static_cast<double>(c.members);
  const double candidates = static_cast<double>(cfg.candidates.times_unix.size());
  // One candidate's grids at a time; every candidate's records stay, and its
  // tracks when its series are in memory (not in its scratch file).
  std::vector<Term> t = member_terms(c, members, resume ? 2.0 : 1.0);
  const double n_grid = samples(c.duration_s, c.statistics.grid_step_s);
  const double n_track =
      c.statistics.tracks ? samples(c.duration_s, c.statistics.track_step_s) : 0.0;
  const bool in_memory =
      members * (2 * n_grid + 3 * n_track) * 4 <= static_cast<double>(ensemble::kSpillAboveBytes);
  t.push_back({candidates * members *
                   (kMemberRecordBytes + 8.0 * static_cast<double>(c.uncertain.size()) +
                    (in_memory ? n_track * 3 * 4 : 0.0)),
               fmt::format("{:.0f} candidates x {:.0f} members", candidates, members), "members"});
  // Every candidate's state until the output is written: its statistics
  // (mean, std, count and the percentiles of two grid series), its members'
  // outcomes, and its share of the in-memory output file.
  const double P = static_cast<double>(c.statistics.percentiles.size());
  const double stats = 2.0 * n_grid * (3.0 + P) * 8.0;
  const double member_out =
      members *
      (kMemberRecordBytes + 8.0 * static_cast<double>(c.uncertain.size()) + n_track * 3 * 4 + 64.0);
  t.push_back(
      {candidates * (stats + kCandidateMemoryFactor * (kCandidateGroupBytes + stats + member_out)),
       fmt::format("{:.0f} candidates, each with its statistics ({:.0f} grid points) and "
                   "its part of the output file, held until the output is written",
                   candidates, n_grid),
       "candidates"});
  if (resume) {
    // The checkpoint is read whole, and its records kept until each
    // candidate is flown: two copies of every member's image.
    const double image = 64.0 + kMemberRecordBytes + 8.0 * static_cast<double>(c.uncertain.size()) +
                         (2 * n_grid + 3 * n_track) * 4;
    t.push_back({2.0 * candidates * members * image,
                 fmt::format("the checkpoint of {:.0f} candidates x {:.0f} members, read back",
                             candidates, members),
                 "candidates"});
  }
  t.push_back({kWindowBaseBytes, "the program, its soundings and the output's fixed part", ""});
  t.push_back(thread_term(c, threads));
  return total(t);
}

namespace {

void check_memory_against(const MemoryEstimate& e, const std::string& file, double limit,
                          std::string_view origin) {
  if (e.bytes <= limit) return;
  throw InputError(fmt::format("{}: {}: {} need about {} of memory, more than the limit of {} ({})",
                               file, e.driver_key, e.driver, gb(e.bytes), gb(limit), origin));
}

}  // namespace

void check_memory(const MemoryEstimate& e, const std::string& file, double limit_bytes) {
  if (limit_bytes > 0)
    check_memory_against(e, file, limit_bytes, "--max-memory");
  else
    check_memory_against(e, file, default_memory_limit_bytes(),
                         "3/4 of this machine's memory; --max-memory GB or [run] max_memory_gb "
                         "changes it");
}

void check_memory(const MemoryEstimate& e, const std::string& file, double option_gb,
                  double key_gb) {
  if (!(option_gb > 0) && key_gb > 0)
    check_memory_against(e, file, key_gb * 1e9, "run.max_memory_gb; --max-memory GB overrides it");
  else
    check_memory(e, file, option_gb > 0 ? option_gb * 1e9 : 0.0);
}

}  // namespace sabat::io
