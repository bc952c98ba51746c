#pragma once
// Checkpoints of a running ensemble or launch window, so that a run killed
// (SIGKILL, a power cut, a full disk) can be continued with --resume.
//
// The checkpoint is the file "OUT.h5.checkpoint" next to the output. It is
// append-only:
//   header  "sabat-ck" (8 bytes), layout (u32), fingerprint (u64),
//           description length (u32) and text, FNV-1a checksum (u64) of all
//           the header's previous bytes;
//   records key (u64: the window candidate, 0 for an ensemble), payload
//           length (u64), payload (run_buffer.hpp's image of one finished
//           member, its grid samples and track included), FNV-1a checksum
//           (u64) of key, length and payload.
// Native byte order: a checkpoint is resumed by the same build on the same
// machine (the fingerprint holds the code version).
//
// Each record is written with one write() as soon as its member is
// finished, so a killed process loses no finished member; the file is
// fsync'd every block of records (at most 1 s or 64 records apart) and at
// the end, so a power cut loses at most the last block. Reading stops at
// the first torn or corrupt record (the last one, after a crash) and the
// file is truncated there before new records are appended.
//
// Members are independent and keyed by (seed, member id) (rng.hpp), so
// flying only the members that are not in the checkpoint and assembling all
// of them in member order gives the same records, bit for bit, as an
// uninterrupted run. The fingerprint guards that: it hashes the code
// version, the canonical configuration (the input file's text, the resolved
// base flight, members, seed, the time grids, the candidates) and the
// content of every sounding file in use; a checkpoint with another
// fingerprint is refused (InputError).

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sabat/ensemble/runner.hpp"

namespace sabat::ensemble {

//! FNV-1a 64-bit hash, continuing from `h`.
std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = 0xcbf29ce484222325ULL);

//! A run's fingerprint and a short description of it (messages).
struct RunFingerprint {
  std::uint64_t hash = 0;
  std::string description;
};

//! The canonical text of a prepared ensemble: code version, the ensemble
//! file's text, the resolved base flight (flight::to_toml), members, seed,
//! the time grids, and each sounding in use with its time and the hash of
//! its file's content.
std::string canonical_text(const PreparedEnsemble& p);
//! fnv1a of the canonical text.
RunFingerprint make_fingerprint(const std::string& canonical, std::string description);
//! The fingerprint of an ensemble run (window/window.hpp has the window's).
RunFingerprint fingerprint(const PreparedEnsemble& p);

//! The checkpoint file of an output.
std::filesystem::path checkpoint_path(const std::filesystem::path& output);

//! What the bytes of a checkpoint hold: the reader behind Checkpoint's
//! constructor (and the checkpoint fuzz target). Never throws.
struct CheckpointScan {
  bool header = false;       //!< a complete header whose checksum holds
  std::uint32_t layout = 0;  //!< of the header
  std::uint64_t hash = 0;    //!< the fingerprint in the header
  std::string description;   //!< of the run that wrote it
  std::size_t good = 0;      //!< bytes up to the end of the last good record
  std::size_t count = 0;     //!< good records
  //! The good records' payloads by key, in file order.
  std::map<std::uint64_t, std::vector<std::vector<std::byte>>> records;
  //! When good < size: true when the rest is one incomplete record (a torn
  //! last write), false when a complete record there fails its checksum or
  //! declares an impossible length (corruption inside the file).
  bool torn_tail = false;
  std::size_t dropped_bytes = 0;  //!< size - good, once a header was read
  //! When good < size and not torn: what is wrong with the record at `good`
  //! ("its checksum does not hold", "it declares N payload bytes, ...").
  std::string damage;
  //! Intact records (checksums holding) found after the bad one, resyncing
  //! on the member images' magic: dropped with it (their members are flown
  //! again). Any of them makes the damage corruption inside the file, never
  //! a torn last write.
  std::size_t intact_after = 0;
};
CheckpointScan scan_checkpoint(const std::vector<std::byte>& bytes);
//! The header of a checkpoint of the run `fp`, and one record (layout above).
std::vector<std::byte> checkpoint_header(const RunFingerprint& fp);
std::vector<std::byte> checkpoint_record(std::uint64_t key, const std::vector<std::byte>& payload);

class Checkpoint {
 public:
  //! resume = false: starts a new checkpoint (an old one is replaced).
  //! resume = true: continues the existing one; InputError when its
  //! fingerprint differs; a missing checkpoint, or one without a complete
  //! header, starts a new one (restored() is then empty). RunError when the
  //! file cannot be created.
  Checkpoint(std::filesystem::path path, const RunFingerprint& fp, bool resume);
  ~Checkpoint();
  Checkpoint(const Checkpoint&) = delete;
  Checkpoint& operator=(const Checkpoint&) = delete;

  const std::filesystem::path& path() const { return path_; }
  //! How many members were read back from an earlier run (each once: a
  //! member recorded twice, as a copied or duplicated record, counts once
  //! and only its first record is used).
  std::size_t restored_count() const { return restored_count_; }
  //! Whether a torn or corrupt tail was cut off, or duplicated records were
  //! ignored, when resuming.
  bool repaired() const { return repaired_; }
  //! What was cut off, for the resume note ("" when nothing was).
  const std::string& repair_note() const { return repair_note_; }

  //! The restored members of `key` (in checkpoint order), with grids of
  //! n_grid and tracks of n_track points. RunError when a record does not
  //! fit them.
  EnsembleRun restored(std::uint64_t key, std::size_t n_grid, std::size_t n_track) const;

  //! Appends one finished member (`one` holds exactly one). Thread-safe.
  //! RunError when the write fails (a full disk): the run stops there and
  //! can be resumed. The record is written at once (a SIGKILL loses no
  //! finished member); every 64 records or every second the file is
  //! fsync'd by a thread of the checkpoint's own, so that no flight waits
  //! for the disk (an fsync takes milliseconds, as long as a flight).
  void record(std::uint64_t key, const EnsembleRun& one);
  //! fsync of everything recorded so far.
  void flush();
  //! Deletes the file (after the final output is in place).
  void remove();

  //! Test hook: after this many records (counted from this process's start)
  //! have been written and flushed, the process kills itself with SIGKILL,
  //! as a crash would at that point. 0: off.
  void kill_after(std::int64_t records) { kill_after_ = records; }

 private:
  void append(const std::vector<std::byte>& bytes);
  void lock_or_refuse(int fd);  // flock(LOCK_EX | LOCK_NB), else InputError naming the file
  void sync_loop();             // the syncer thread: an fsync whenever one is asked for
  void stop_syncer();           // the pending fsync done, the syncer ended

  std::filesystem::path path_;
  int fd_ = -1;
  int lock_fd_ = -1;  // the descriptor holding the lock when it is not fd_
  std::mutex mutex_;
  std::map<std::uint64_t, std::vector<std::vector<std::byte>>> restored_;
  std::size_t restored_count_ = 0;
  bool repaired_ = false;
  std::string repair_note_;
  std::int64_t written_ = 0;
  std::int64_t unflushed_ = 0;
  double last_flush_s_ = 0.0;
  std::int64_t kill_after_ = 0;
  std::condition_variable sync_cv_;  // wakes the syncer (sync_wanted_ or stopping_)
  bool sync_wanted_ = false;
  bool stopping_ = false;
  std::thread syncer_;
};

//! The checkpoint of a run that writes `output` (symlinks followed), or
//! nullptr when it has none (an output written through, such as a FIFO or
//! /dev/null, cannot be resumed: --resume is then an InputError). With
//! `resume`, `note` receives what is restored ("resuming from F: 17 of 24
//! members done"). test_kill_after: Checkpoint::kill_after.
std::unique_ptr<Checkpoint> open_checkpoint(const std::filesystem::path& output,
                                            const RunFingerprint& fp, bool resume,
                                            std::int64_t test_kill_after, std::string* note);

}  // namespace sabat::ensemble
