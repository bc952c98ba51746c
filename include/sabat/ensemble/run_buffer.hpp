#pragma once
// A flat byte image of the members of an EnsembleRun: what one process of a
// distributed run sends to the one that writes the file (mpi_runner.hpp).
//
// The image holds, for each member, every field of its MemberRecord (the
// flight summary with its status and message, the sampled values), then the
// members' altitude and vertical speed on the time grid, then their tracks
// when the run has tracks: the per-member data and nothing else, so its size
// is O(members x (grid points + track points)). Values are copied bit for
// bit (native byte order: sender and receiver run the same binary), so
// unpacking reproduces the records exactly.

#include <cstddef>
#include <span>
#include <vector>

#include "sabat/ensemble/runner.hpp"

namespace sabat::ensemble {

//! The members of `r` (with their grid samples and tracks) as bytes.
std::vector<std::byte> pack_members(const EnsembleRun& r);

//! Appends the members of a packed image to `r`, after its own members.
//! The image's grid and track sizes must match r.n_grid and r.n_track;
//! RunError when they do not or the image is truncated or corrupt.
void append_packed_members(std::span<const std::byte> image, EnsembleRun& r);

}  // namespace sabat::ensemble
