#pragma once
// A distributed ensemble over MPI, hybrid with OpenMP: each process (rank)
// flies a static block of member ids with run_ensemble's OpenMP loop, then
// rank 0 gathers every block (run_buffer.hpp: per-member records and grid
// samples, tracks only when the run has tracks) and reassembles the run in
// member order. Members keep their ids and random streams, and statistics
// are computed afterwards from the reassembled run, so rank 0 ends with the
// EnsembleRun a single process would have produced, bit for bit, for any
// rank and thread count.
//
// Two backends define these functions: src/ensemble/mpi_runner.cpp (MPI,
// linked only into the `sabat-mpi` executable of a -DSABAT_MPI=ON build) and
// src/ensemble/mpi_none.cpp (the library's: one process, no launcher is
// ever seen). This header does not include mpi.h. Only
// the thread that created the Session calls MPI (MPI_THREAD_FUNNELED); the
// OpenMP threads never do.
//
// Failures: every collective step first agrees on success (a reduction over
// the ranks), so a rank that fails outside its members' try/catch makes
// every rank throw RankFailure together instead of leaving the others
// waiting. Only if rank 0 fails while receiving (the others may be blocked
// sending) does the run end with MPI_Abort; no output file exists then.
//
// Memory: rank 0 holds the whole run (as a single process does) plus the
// packed image of one rank at a time while reassembling.

#include <cstdint>
#include <string>
#include <vector>

#include "sabat/core/error.hpp"
#include "sabat/ensemble/runner.hpp"

namespace sabat::ensemble::mpi {

//! Whether this process was started by an MPI launcher (mpirun/mpiexec of
//! OpenMPI, MPICH or Intel MPI, or Slurm's srun with PMI/PMIx): one of
//! OMPI_COMM_WORLD_SIZE, PMI_SIZE, PMI_RANK, PMIX_RANK is set.
bool launched_by_mpi_launcher();

//! MPI for the life of the object: MPI_Init_thread (funneled) on
//! construction, MPI_Finalize on destruction. One per process.
class Session {
 public:
  Session();
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  //! Collective: the largest value over the ranks.
  int max_over_ranks(int value) const;
  //! Collective: rank 0's value, on every rank.
  int from_rank0(int value) const;
  //! Collective: rank 0 receives every rank's value (rank order); others get {}.
  std::vector<double> gather_to_rank0(double value) const;
  //! Ends every rank of the job with this exit code (MPI_Abort).
  [[noreturn]] void abort(int code) const;

 private:
  int rank_ = 0;
  int size_ = 1;
};

//! Thrown on every rank when a rank failed outside its members; what() names
//! the rank, its member block and the cause on the rank that failed, and is
//! empty on the others (they only stop).
class RankFailure : public RunError {
 public:
  RankFailure(const std::string& what, bool here) : RunError(what), here_(here) {}
  bool here() const { return here_; }

 private:
  bool here_;
};

//! How one rank's block went.
struct RankReport {
  MemberBlock block;
  int threads = 1;
  double wall_s = 0.0;  //!< [s] of its OpenMP loop
  std::int64_t n_failed = 0;
};

struct DistributedRun {
  //! Rank 0: every member in member order, as run_ensemble returns it
  //! (wall_s from the start of the blocks until every block was received;
  //! threads per rank). Other ranks: no members.
  EnsembleRun run;
  std::vector<RankReport> ranks;  //!< rank 0 only, in rank order
};

struct DistributedOptions {
  //! Test hook: this rank throws after flying its block (a failure outside
  //! any member); -1: none.
  int fail_rank = -1;
  //! Largest piece of a rank's packed block per gather round [bytes]; 0:
  //! 64 MiB (and at most INT_MAX / ranks). Small values test the rounds.
  std::size_t round_bytes = 0;
};

//! Collective over the session's ranks. `options` as for run_ensemble
//! (first_member/member_count are set per rank; with only_member, rank 0
//! flies it alone). The progress callback runs on rank 0 with its own block.
DistributedRun run_distributed(const Session& session, const PreparedEnsemble& p,
                               const RunOptions& options, const DistributedOptions& dist = {});

//! As run_distributed, then rank 0 broadcasts the reassembled run so that
//! every rank holds it (wall_s and threads as on rank 0): for drivers that
//! go on computing from each run on every rank, such as a launch window's
//! candidates. Costs one more transfer of the run to each rank.
EnsembleRun run_distributed_everywhere(const Session& session, const PreparedEnsemble& p,
                                       const RunOptions& options);

//! Collective: agrees on the outcome of a step every rank ran independently
//! (reading the input): `code` 0 success, 1 run failure, 2 input error, with
//! its message. Returns the largest code over the ranks. `line` receives
//! what this rank should print (empty: nothing): rank 0 prints its own
//! error ("sabat: error: ..."), which every rank is expected to share; a
//! rank whose error rank 0 does not share prints it with its rank.
int agree_on_outcome(const Session& session, int code, const std::string& message,
                     std::string& line);

}  // namespace sabat::ensemble::mpi
