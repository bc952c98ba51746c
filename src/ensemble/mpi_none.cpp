// The single-process backend of mpi_runner.hpp, in the library and so in the
// `sabat` executable, the tests and the Python module: no MPI library, and
// no launcher is ever recognised, so under `mpirun` each process of this
// executable runs the whole job on its own (docs/mpi.md). The distributed
// backend is src/ensemble/mpi_runner.cpp, linked into `sabat-mpi` (a
// -DSABAT_MPI=ON build) ahead of the library: it defines every symbol this
// file defines, so the linker never takes this file's object from the
// archive there.
//
// A Session cannot be created here; the functions that take one are
// therefore never reached, and say so if they were.
#include "sabat/ensemble/mpi_runner.hpp"

#include <cstdlib>

namespace sabat::ensemble::mpi {

namespace {

[[noreturn]] void no_mpi(const char* what) {
  throw RunError(std::string(what) +
                 ": this sabat is built without MPI (the distributed runs are sabat-mpi's, "
                 "a -DSABAT_MPI=ON build: docs/mpi.md)");
}

}  // namespace

bool launched_by_mpi_launcher() {
  return false;
}

Session::Session() {
  no_mpi("an MPI session");
}
Session::~Session() = default;
int Session::max_over_ranks(int) const {
  no_mpi("max_over_ranks");
}
int Session::from_rank0(int) const {
  no_mpi("from_rank0");
}
std::vector<double> Session::gather_to_rank0(double) const {
  no_mpi("gather_to_rank0");
}
void Session::abort(int code) const {
  std::exit(code);
}

DistributedRun run_distributed(const Session&, const PreparedEnsemble&, const RunOptions&,
                               const DistributedOptions&) {
  no_mpi("a distributed ensemble");
}

EnsembleRun run_distributed_everywhere(const Session&, const PreparedEnsemble&, const RunOptions&) {
  no_mpi("a distributed ensemble");
}

int agree_on_outcome(const Session&, int, const std::string&, std::string&) {
  no_mpi("agree_on_outcome");
}

}  // namespace sabat::ensemble::mpi
