#pragma once
// The ensemble's outputs: the HDF5 file (layout in docs/output-ensemble.md,
// written atomically by io::H5OutputFile from one thread), the summary JSON
// of `--summary-json`, and the text report printed at the end of a run.

#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "sabat/ensemble/runner.hpp"

namespace sabat::io {
class H5Location;
}

namespace sabat::ensemble {

//! What a caller adds to the ensemble file (the tracker: weights, posterior):
//! called before the file is committed, into /members and into the root.
struct EnsembleOutputExtras {
  std::function<void(const io::H5Location& members)> members;
  std::function<void(const io::H5Location& root)> root;
};

inline constexpr std::int64_t kEnsembleFormatVersion = 3;

//! Writes the HDF5 file (atomically: nothing under `path` on failure).
void write_ensemble_hdf5(const std::filesystem::path& path, const PreparedEnsemble& p,
                         const EnsembleRun& r, const EnsembleStatistics& s,
                         const EnsembleOutputExtras& extras = {});

//! n_members, n_kept, n_failed, threads, seed, wall_s and, per scalar key,
//! {mean, std, p05, p16, p50, p84, p95, n} over the kept members (null values
//! where no member has one).
nlohmann::json summary_json(const PreparedEnsemble& p, const EnsembleRun& r,
                            const EnsembleStatistics& s);

//! Human-readable report (counts, failures, scalar table; the SABAT paper's
//! numbers side by side when statistics.compare_with_paper).
std::string text_report(const PreparedEnsemble& p, const EnsembleRun& r,
                        const EnsembleStatistics& s);

}  // namespace sabat::ensemble
