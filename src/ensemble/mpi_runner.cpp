#include "sabat/ensemble/mpi_runner.hpp"

#include <fmt/format.h>
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "sabat/ensemble/run_buffer.hpp"

namespace sabat::ensemble::mpi {

namespace {

// MPI errors abort the job (the default handler); a code that is not
// MPI_SUCCESS only comes back under another handler.
void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw RunError(fmt::format("MPI: {} failed (error {})", what, rc));
}

std::string block_text(const MemberBlock& b) {
  if (b.count == 0) return "no members";
  if (b.count == 1) return fmt::format("member {}", b.first);
  return fmt::format("members {}-{}", b.first, b.first + b.count - 1);
}

// Largest piece of one rank's image sent per gather round: every round's
// counts and displacements on rank 0 must fit an int.
std::size_t round_bytes(int ranks, std::size_t wanted) {
  const std::size_t cap = static_cast<std::size_t>(INT_MAX) / static_cast<std::size_t>(ranks);
  const std::size_t want = wanted > 0 ? wanted : std::size_t{64} << 20;
  return std::max<std::size_t>(1, std::min(want, cap));
}

}  // namespace

bool launched_by_mpi_launcher() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMI_RANK", "PMIX_RANK"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

Session::Session() {
  int provided = 0;
  check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  if (provided < MPI_THREAD_FUNNELED) {
    std::fprintf(stderr, "sabat: run failed: the MPI library does not support threads\n");
    abort(1);
  }
}

Session::~Session() {
  MPI_Finalize();
}

int Session::max_over_ranks(int value) const {
  int out = 0;
  check(MPI_Allreduce(&value, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce");
  return out;
}

int Session::from_rank0(int value) const {
  check(MPI_Bcast(&value, 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Bcast");
  return value;
}

std::vector<double> Session::gather_to_rank0(double value) const {
  std::vector<double> out(rank_ == 0 ? static_cast<std::size_t>(size_) : 0);
  check(MPI_Gather(&value, 1, MPI_DOUBLE, out.data(), 1, MPI_DOUBLE, 0, MPI_COMM_WORLD),
        "MPI_Gather");
  return out;
}

void Session::abort(int code) const {
  std::fflush(stdout);
  std::fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);  // not reached
}

// Long function: a linear sequence every rank runs in step (block, reduction, reports, gather):
// collective calls in one order.
DistributedRun run_distributed(const Session& session, const PreparedEnsemble& p,
                               const RunOptions& options, const DistributedOptions& dist) {
  const int rank = session.rank(), size = session.size();
  // Checked here, identically on every rank, so that it is an input error
  // (as for one process) rather than one rank's failure.
  if (options.only_member && (*options.only_member < 0 || *options.only_member >= p.config.members))
    throw InputError(
        fmt::format("--member {}: must be in [0, {})", *options.only_member, p.config.members));
  const auto t0 = std::chrono::steady_clock::now();

  // 1. This rank's block, with the OpenMP loop.
  RunOptions local = options;
  MemberBlock block;
  if (options.only_member) {
    block = rank == 0 ? MemberBlock{*options.only_member, 1} : MemberBlock{0, 0};
    if (rank != 0) local.only_member.reset();
  } else {
    block = member_block(p.config.members, size, rank);
  }
  local.first_member = block.first;
  local.member_count = block.count;
  if (rank != 0) local.progress = nullptr;
  EnsembleRun mine;
  std::vector<std::byte> image;
  std::string error;
  try {
    mine = run_ensemble(p, local);
    if (rank == dist.fail_rank) throw RunError("injected failure after the block (test hook)");
    if (rank != 0) image = pack_members(mine);
  } catch (const std::exception& e) {
    error = e.what();
  }
  // Every rank reaches this reduction, whatever happened above.
  if (session.max_over_ranks(error.empty() ? 0 : 1) != 0)
    throw RankFailure(error.empty()
                          ? std::string()
                          : fmt::format("rank {} ({}): {}", rank, block_text(block), error),
                      !error.empty());

  // 2. Per-rank reports.
  std::int64_t failed = 0;
  for (const MemberRecord& m : mine.members) failed += m.failed ? 1 : 0;
  const std::vector<double> walls = session.gather_to_rank0(mine.wall_s);
  const std::vector<double> fails = session.gather_to_rank0(static_cast<double>(failed));
  const std::vector<double> threads = session.gather_to_rank0(static_cast<double>(mine.threads));

  // 3. Gather the packed blocks on rank 0, in rounds of at most round_bytes
  // per rank.
  const auto my_size = static_cast<unsigned long long>(image.size());
  std::vector<unsigned long long> sizes(rank == 0 ? static_cast<std::size_t>(size) : 0);
  check(MPI_Gather(&my_size, 1, MPI_UNSIGNED_LONG_LONG, sizes.data(), 1, MPI_UNSIGNED_LONG_LONG, 0,
                   MPI_COMM_WORLD),
        "MPI_Gather");
  const std::size_t chunk = round_bytes(size, dist.round_bytes);
  const auto my_rounds = static_cast<unsigned long long>((image.size() + chunk - 1) / chunk);
  unsigned long long rounds = 0;
  check(MPI_Allreduce(&my_rounds, &rounds, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, MPI_COMM_WORLD),
        "MPI_Allreduce");
  std::vector<std::vector<std::byte>> images(rank == 0 ? static_cast<std::size_t>(size) : 0);
  try {
    for (std::size_t q = 0; q < static_cast<std::size_t>(size) && rank == 0; ++q)
      images[q].reserve(static_cast<std::size_t>(sizes[q]));
    std::vector<int> counts, displs;
    std::vector<std::byte> recv;
    for (unsigned long long k = 0; k < rounds; ++k) {
      const std::size_t off = static_cast<std::size_t>(k) * chunk;
      const std::size_t mine_n = off < image.size() ? std::min(chunk, image.size() - off) : 0;
      if (rank == 0) {
        counts.assign(static_cast<std::size_t>(size), 0);
        displs.assign(static_cast<std::size_t>(size), 0);
        int total = 0;
        for (std::size_t q = 0; q < counts.size(); ++q) {
          const auto sz = static_cast<std::size_t>(sizes[q]);
          counts[q] = static_cast<int>(off < sz ? std::min(chunk, sz - off) : 0);
          displs[q] = total;
          total += counts[q];
        }
        recv.resize(static_cast<std::size_t>(total));
      }
      check(MPI_Gatherv(mine_n ? image.data() + off : nullptr, static_cast<int>(mine_n), MPI_BYTE,
                        recv.data(), counts.data(), displs.data(), MPI_BYTE, 0, MPI_COMM_WORLD),
            "MPI_Gatherv");
      for (std::size_t q = 0; q < images.size(); ++q)
        images[q].insert(images[q].end(), recv.begin() + displs[q],
                         recv.begin() + displs[q] + counts[q]);
    }
  } catch (const std::exception& e) {
    // Another rank may be blocked in the next round: nothing can be agreed.
    std::fprintf(stderr, "sabat: run failed: rank %d (%s) while gathering the members: %s\n", rank,
                 block_text(block).c_str(), e.what());
    session.abort(1);
  }
  image.clear();
  image.shrink_to_fit();

  // 4. Reassemble in member order: rank 0's own block first, then the others'.
  DistributedRun out;
  if (rank != 0) return out;
  out.run = std::move(mine);
  for (std::size_t q = 1; q < images.size(); ++q) {
    append_packed_members(images[q], out.run);
    std::vector<std::byte>().swap(images[q]);
  }
  for (int q = 0; q < size; ++q) {
    const auto i = static_cast<std::size_t>(q);
    RankReport rr;
    rr.block = options.only_member ? (q == 0 ? MemberBlock{*options.only_member, 1} : MemberBlock{})
                                   : member_block(p.config.members, size, q);
    rr.threads = static_cast<int>(threads[i]);
    rr.wall_s = walls[i];
    rr.n_failed = static_cast<std::int64_t>(fails[i]);
    out.ranks.push_back(rr);
  }
  out.run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

EnsembleRun run_distributed_everywhere(const Session& session, const PreparedEnsemble& p,
                                       const RunOptions& options) {
  DistributedRun d = run_distributed(session, p, options);
  const int rank = session.rank();
  std::vector<std::byte> image;
  std::string error;
  if (rank == 0) {
    try {
      image = pack_members(d.run);
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  if (session.from_rank0(error.empty() ? 0 : 1) != 0)
    throw RankFailure(rank == 0 ? fmt::format("rank 0 (packing the run): {}", error) : "",
                      rank == 0);
  unsigned long long n = image.size();
  double info[2] = {d.run.wall_s, static_cast<double>(d.run.threads)};
  check(MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD), "MPI_Bcast");
  check(MPI_Bcast(info, 2, MPI_DOUBLE, 0, MPI_COMM_WORLD), "MPI_Bcast");
  if (rank != 0) image.resize(static_cast<std::size_t>(n));
  const std::size_t chunk = std::size_t{1} << 30;
  for (std::size_t off = 0; off < image.size(); off += chunk)
    check(MPI_Bcast(image.data() + off, static_cast<int>(std::min(chunk, image.size() - off)),
                    MPI_BYTE, 0, MPI_COMM_WORLD),
          "MPI_Bcast");
  if (rank == 0) return std::move(d.run);
  EnsembleRun r;
  r.n_grid = p.grid_t_s.size();
  r.n_track = p.track_t_s.size();
  append_packed_members(image, r);
  r.wall_s = info[0];
  r.threads = static_cast<int>(info[1]);
  return r;
}

int agree_on_outcome(const Session& session, int code, const std::string& message,
                     std::string& line) {
  const int worst = session.max_over_ranks(code);
  const int code0 = session.from_rank0(code);
  line.clear();
  if (code != 0) {
    const char* what = code == 2 ? "error" : "run failed";
    if (session.rank() == 0)
      line = fmt::format("sabat: {}: {}", what, message);
    else if (code0 == 0)
      line = fmt::format("sabat: {}: rank {}: {}", what, session.rank(), message);
  }
  return worst;
}

}  // namespace sabat::ensemble::mpi
