#include "sabat/ensemble/checkpoint.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <system_error>

#include "sabat/core/error.hpp"
#include "sabat/core/version.hpp"
#include "sabat/ensemble/run_buffer.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/io/output_file.hpp"

namespace sabat::ensemble {

namespace {

constexpr char kMagic[8] = {'s', 'a', 'b', 'a', 't', '-', 'c', 'k'};
constexpr std::uint32_t kLayout = 1;
constexpr std::int64_t kBlockRecords = 64;
constexpr double kBlockSeconds = 1.0;
// A record larger than this is corrupt (one member's image is a few hundred
// kB at most: 10^6 grid points is the ensemble reader's limit).
constexpr std::uint64_t kMaxPayload = std::uint64_t{1} << 34;

std::string errno_text(int e) {
  return std::error_code(e, std::generic_category()).message();
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

template <class T>
void put(std::vector<std::byte>& out, const T& v) {
  const auto* b = reinterpret_cast<const std::byte*>(&v);
  out.insert(out.end(), b, b + sizeof(T));
}

template <class T>
bool get(const std::vector<std::byte>& in, std::size_t& pos, T& v) {
  if (in.size() - pos < sizeof(T)) return false;
  std::memcpy(&v, in.data() + pos, sizeof(T));
  pos += sizeof(T);
  return true;
}

std::vector<std::byte> read_all(const std::filesystem::path& p) {
  // One copy of the file in memory (a window's checkpoint can be GBs).
  std::ifstream in(p, std::ios::binary | std::ios::ate);
  std::vector<std::byte> out;
  if (!in) return out;
  const std::streamoff n = in.tellg();
  if (n <= 0) return out;
  out.resize(static_cast<std::size_t>(n));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(out.data()), n);
  out.resize(static_cast<std::size_t>(in.gcount()));
  return out;
}

std::uint64_t file_hash(const std::filesystem::path& p) {
  const std::vector<std::byte> b = read_all(p);
  return fnv1a(b.data(), b.size());
}

std::vector<std::byte> header_bytes(const RunFingerprint& fp) {
  // magic, layout (u32), fingerprint (u64), description length (u32) and
  // text, checksum (u64); written with memcpy into a sized buffer.
  const auto dlen = static_cast<std::uint32_t>(fp.description.size());
  std::vector<std::byte> h(sizeof kMagic + 4 + 8 + 4 + dlen + 8);
  std::byte* p = h.data();
  std::memcpy(p, kMagic, sizeof kMagic);
  std::memcpy(p + 8, &kLayout, 4);
  std::memcpy(p + 12, &fp.hash, 8);
  std::memcpy(p + 20, &dlen, 4);
  if (dlen) std::memcpy(p + 24, fp.description.data(), dlen);
  const std::uint64_t sum = fnv1a(p, 24 + dlen);
  std::memcpy(p + 24 + dlen, &sum, 8);
  return h;
}

// The member images of records (run_buffer.cpp): magic (u64), layout
// (u32), member count (u64), grid and track sizes (u64 each), then the
// first member's id (i64).
constexpr std::uint64_t kImageMagic = 0x6e75722d74616273ULL;  // "sbat-run"
constexpr std::size_t kImageIdOffset = 8 + 4 + 8 + 8 + 8;

//! The member id of a record's payload that holds one member (as the
//! checkpoint writes them); false for anything else.
bool one_member_id(const std::vector<std::byte>& image, std::int64_t& id) {
  std::uint64_t magic = 0, n = 0;
  if (image.size() < kImageIdOffset + 8) return false;
  std::memcpy(&magic, image.data(), 8);
  std::memcpy(&n, image.data() + 12, 8);
  if (magic != kImageMagic || n != 1) return false;
  std::memcpy(&id, image.data() + kImageIdOffset, 8);
  return true;
}

}  // namespace

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string canonical_text(const PreparedEnsemble& p) {
  const EnsembleConfig& c = p.config;
  std::string t = fmt::format("sabat {} {}\n", kVersion, kGitDescribe);
  t += fmt::format("[file {}]\n{}\n", c.source.string(), c.text);
  t += fmt::format("[flight]\n{}\n", flight::to_toml(c.flight));
  t += fmt::format("members = {}\nseed = {}\nduration_s = {:a}\n", c.members, c.seed, c.duration_s);
  t += fmt::format("grid = {} x {:a}\ntrack = {} x {:a}\n", p.grid_t_s.size(),
                   c.statistics.grid_step_s, p.track_t_s.size(), c.statistics.track_step_s);
  std::set<std::filesystem::path> files;
  for (const SoundingDate& d : p.dates) {
    t += fmt::format("sounding {} {:a} {}\n", d.file.string(), d.time_unix, d.station_id);
    files.insert(d.file);
  }
  for (const std::filesystem::path& f : files)
    t += fmt::format("content {} {:016x}\n", f.string(), file_hash(f));
  return t;
}

RunFingerprint make_fingerprint(const std::string& canonical, std::string description) {
  return {fnv1a(canonical.data(), canonical.size()), std::move(description)};
}

RunFingerprint fingerprint(const PreparedEnsemble& p) {
  return make_fingerprint(canonical_text(p),
                          fmt::format("ensemble {}, {} members, seed {}", p.config.source.string(),
                                      p.config.members, p.config.seed));
}

std::vector<std::byte> checkpoint_header(const RunFingerprint& fp) {
  return header_bytes(fp);
}

std::vector<std::byte> checkpoint_record(std::uint64_t key, const std::vector<std::byte>& image) {
  const std::uint64_t len = image.size();
  std::vector<std::byte> rec(16 + image.size() + 8);
  std::memcpy(rec.data(), &key, 8);
  std::memcpy(rec.data() + 8, &len, 8);
  if (!image.empty()) std::memcpy(rec.data() + 16, image.data(), image.size());
  const std::uint64_t sum = fnv1a(rec.data(), 16 + image.size());
  std::memcpy(rec.data() + 16 + image.size(), &sum, 8);
  return rec;
}

// Long function: one pass over the records, the integrity checks of each in order.
CheckpointScan scan_checkpoint(const std::vector<std::byte>& have) {
  CheckpointScan r;
  if (have.size() < sizeof kMagic || std::memcmp(have.data(), kMagic, sizeof kMagic) != 0) return r;
  std::size_t pos = sizeof kMagic;
  std::uint32_t dlen = 0;
  std::uint64_t sum = 0;
  if (!get(have, pos, r.layout) || !get(have, pos, r.hash) || !get(have, pos, dlen)) return r;
  if (dlen > have.size() - pos) return r;
  std::string desc(reinterpret_cast<const char*>(have.data() + pos), dlen);
  pos += dlen;
  if (!get(have, pos, sum) || sum != fnv1a(have.data(), pos - sizeof sum)) return r;
  r.header = true;
  r.description = std::move(desc);
  r.good = pos;
  // The record at `at`: its end when it is intact (both lengths hold and
  // its checksum matches), else 0 with what is wrong in *why.
  auto intact = [&have](std::size_t at, std::string* why, bool* torn) -> std::size_t {
    std::size_t q = at;
    std::uint64_t key = 0, len = 0, check = 0;
    if (!get(have, q, key) || !get(have, q, len)) {
      if (torn) *torn = true;  // not even a record's head: a torn write
      if (why) *why = fmt::format("only {} bytes of a record's head", have.size() - at);
      return 0;
    }
    if (len > kMaxPayload) {  // a length no record has: corrupt
      if (why) *why = fmt::format("it declares {} payload bytes, more than any record holds", len);
      return 0;
    }
    if (len > have.size() - q || have.size() - q - len < sizeof check) {
      if (torn) *torn = true;  // the file ends inside the record
      if (why)
        *why = fmt::format("it declares {} payload bytes, more than the {} after its head", len,
                           have.size() - q);
      return 0;
    }
    const std::size_t payload = q;
    q += static_cast<std::size_t>(len);
    get(have, q, check);
    if (check != fnv1a(have.data() + at, payload + static_cast<std::size_t>(len) - at)) {
      // A complete record that fails its checksum: a torn write only when
      // it is the last thing in the file.
      if (torn) *torn = q == have.size();
      if (why) *why = "its checksum does not hold";
      return 0;
    }
    return q;
  };
  for (;;) {
    bool torn = false;
    std::string why;
    const std::size_t q = intact(pos, &why, &torn);
    if (q == 0) {
      r.torn_tail = torn;
      r.damage = std::move(why);
      break;
    }
    std::uint64_t key = 0, len = 0;
    std::memcpy(&key, have.data() + pos, 8);
    std::memcpy(&len, have.data() + pos + 8, 8);
    r.records[key].emplace_back(have.begin() + static_cast<std::ptrdiff_t>(pos + 16),
                                have.begin() + static_cast<std::ptrdiff_t>(pos + 16 + len));
    ++r.count;
    pos = r.good = q;
  }
  if (r.good < have.size()) {
    // Intact records after the bad one, found by their payload's image
    // magic: a corrupt length or byte inside the file, not a torn last
    // write (which leaves nothing intact behind it).
    std::byte magic[8];
    std::memcpy(magic, &kImageMagic, 8);
    std::size_t from = r.good + 1;
    while (have.size() >= from + 16 + 8) {
      const auto it = std::search(have.begin() + static_cast<std::ptrdiff_t>(from + 16), have.end(),
                                  magic, magic + 8);
      if (it == have.end()) break;
      const auto at = static_cast<std::size_t>(it - have.begin()) - 16;
      if (const std::size_t end = intact(at, nullptr, nullptr); end != 0) {
        ++r.intact_after;
        from = end;
      } else {
        from = at + 1;
      }
    }
    if (r.intact_after > 0) r.torn_tail = false;
  }
  if (r.good == have.size()) {
    r.torn_tail = false;
    r.damage.clear();
  }
  r.dropped_bytes = have.size() - r.good;
  return r;
}

std::filesystem::path checkpoint_path(const std::filesystem::path& output) {
  std::filesystem::path p = output;
  p += ".checkpoint";
  return p;
}

// Long function: a linear sequence of file-safety steps (type, lock, scan, truncate) that must run
// in this order.
Checkpoint::Checkpoint(std::filesystem::path path, const RunFingerprint& fp, bool resume)
    : path_(std::move(path)) {
  // Written only as a regular file of its own: never through a symlink
  // (which could point at anything), a device or a FIFO.
  if (struct stat st{}; ::lstat(path_.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    throw InputError(fmt::format(
        "{}: is a symlink or a special file, not a checkpoint; move it away to run this output",
        path_.string()));
  const std::vector<std::byte> want = header_bytes(fp);
  std::size_t good = 0;  // bytes of the existing file to keep
  if (resume && std::filesystem::exists(path_)) {
    // Locked before it is read: a second run resuming the same output
    // would otherwise read a checkpoint that the first one is appending to.
    lock_fd_ = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
    if (lock_fd_ >= 0) lock_or_refuse(lock_fd_);
    const CheckpointScan scan = scan_checkpoint(read_all(path_));
    if (scan.header) {
      if (scan.layout != kLayout || scan.hash != fp.hash)
        throw InputError(fmt::format(
            "--resume: {} was made by another run ({}); this run ({}) differs from it in its "
            "configuration, options, soundings or code version: refusing to mix them; delete "
            "the checkpoint or run without --resume",
            path_.string(), scan.description, fp.description));
      good = scan.good;
      restored_ = scan.records;
      // A member recorded twice (a duplicated record: the file copied
      // onto itself, a record appended again by hand) is one member: the
      // first record is used, the others are counted and named.
      std::size_t duplicates = 0, differing = 0;
      for (auto& [key, images] : restored_) {
        std::map<std::int64_t, std::size_t> first;
        std::vector<std::vector<std::byte>> kept;
        for (std::vector<std::byte>& image : images) {
          std::int64_t id = 0;
          if (one_member_id(image, id)) {
            const auto [it, fresh] = first.emplace(id, kept.size());
            if (!fresh) {
              ++duplicates;
              if (kept[it->second] != image) ++differing;
              continue;
            }
          }
          kept.push_back(std::move(image));
        }
        images = std::move(kept);
      }
      restored_count_ = scan.count - duplicates;
      std::vector<std::string> notes;
      if (scan.dropped_bytes > 0) {
        if (scan.torn_tail)
          notes.emplace_back("a torn last record was dropped");
        else
          notes.push_back(fmt::format(
              "the record at byte {} is corrupt ({}): it and everything after it ({} bytes) "
              "were dropped{}; their members are flown again",
              scan.good, scan.damage, scan.dropped_bytes,
              scan.intact_after > 0
                  ? fmt::format(", among them {} intact record(s) behind the damage",
                                scan.intact_after)
                  : std::string()));
      }
      if (duplicates > 0)
        notes.push_back(fmt::format(
            "{} duplicated record(s) of members already read were ignored (the first record of "
            "each member is used{})",
            duplicates,
            differing > 0 ? fmt::format("; {} of them differ from it", differing) : std::string()));
      repaired_ = !notes.empty();
      for (const std::string& n : notes) repair_note_ += (repair_note_.empty() ? "" : "; ") + n;
    }
  }
  if (good > 0) {
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CLOEXEC | O_NOFOLLOW);
    if (fd_ >= 0 &&
        (::ftruncate(fd_, static_cast<off_t>(good)) != 0 || ::lseek(fd_, 0, SEEK_END) < 0)) {
      ::close(fd_);
      fd_ = -1;
    }
  } else {
    // Opened without O_TRUNC and locked first: a checkpoint that another
    // live run is appending to is refused, never truncated under it.
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd_ >= 0) {
      if (lock_fd_ < 0) lock_or_refuse(fd_);
      if (::ftruncate(fd_, 0) != 0) {
        ::close(fd_);
        fd_ = -1;
      } else {
        append(want);
      }
    }
  }
  if (fd_ < 0)
    throw RunError(
        fmt::format("cannot write the checkpoint {}: {}", path_.string(), errno_text(errno)));
  flush();
  syncer_ = std::thread([this] { sync_loop(); });  // last: nothing after it throws
}

Checkpoint::~Checkpoint() {
  stop_syncer();
  if (fd_ >= 0) {
    ::fsync(fd_);
    ::close(fd_);
  }
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

void Checkpoint::lock_or_refuse(int fd) {
  // An advisory lock (flock) held for the run's life: a second run on the
  // same output sees it and stops before it reads or truncates anything.
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return;
  const int e = errno;
  ::close(fd);  // the constructor throws: nothing else closes it
  (fd == fd_ ? fd_ : lock_fd_) = -1;
  if (e == EWOULDBLOCK)
    throw InputError(fmt::format(
        "{}: the checkpoint is in use by another running sabat (it holds its lock): refusing to "
        "truncate or resume it; wait for that run to end, or write another output",
        path_.string()));
  throw RunError(fmt::format("cannot lock the checkpoint {}: {}", path_.string(), errno_text(e)));
}

EnsembleRun Checkpoint::restored(std::uint64_t key, std::size_t n_grid, std::size_t n_track) const {
  EnsembleRun r;
  r.n_grid = n_grid;
  r.n_track = n_track;
  const auto it = restored_.find(key);
  if (it == restored_.end()) return r;
  for (const std::vector<std::byte>& image : it->second) append_packed_members(image, r);
  return r;
}

void Checkpoint::append(const std::vector<std::byte>& bytes) {
  for (std::size_t off = 0; off < bytes.size();) {
    const ssize_t w = ::write(fd_, bytes.data() + off, bytes.size() - off);
    if (w < 0 && errno == EINTR) continue;
    if (w < 0)
      throw RunError(
          fmt::format("writing the checkpoint {} failed: {}; the run can be resumed "
                      "with --resume once the problem is fixed",
                      path_.string(), errno_text(errno)));
    off += static_cast<std::size_t>(w);
  }
}

void Checkpoint::record(std::uint64_t key, const EnsembleRun& one) {
  const std::vector<std::byte> rec = checkpoint_record(key, pack_members(one));
  const std::lock_guard<std::mutex> lock(mutex_);
  append(rec);  // one write: a SIGKILL loses no finished member
  ++written_;
  ++unflushed_;
  if (kill_after_ > 0 && written_ >= kill_after_) {
    ::fsync(fd_);
    ::raise(SIGKILL);
  }
  if (unflushed_ >= kBlockRecords || now_s() - last_flush_s_ >= kBlockSeconds) {
    // The fsync is the syncer's: this thread goes on with its next flight.
    sync_wanted_ = true;
    sync_cv_.notify_one();
    unflushed_ = 0;
    last_flush_s_ = now_s();
  }
}

void Checkpoint::sync_loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    sync_cv_.wait(lock, [this] { return sync_wanted_ || stopping_; });
    if (!sync_wanted_) return;  // stopping, no fsync pending
    sync_wanted_ = false;
    // Outside the lock: the members recorded meanwhile are written (and
    // synced by the next fsync). The descriptor stays open until
    // stop_syncer() has joined this thread.
    const int fd = fd_;
    lock.unlock();
    if (fd >= 0) ::fsync(fd);
    lock.lock();
  }
}

void Checkpoint::stop_syncer() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  sync_cv_.notify_one();
  if (syncer_.joinable()) syncer_.join();
}

void Checkpoint::flush() {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (fd_ >= 0) ::fsync(fd_);
  unflushed_ = 0;
  last_flush_s_ = now_s();
}

void Checkpoint::remove() {
  stop_syncer();
  const std::lock_guard<std::mutex> lock(mutex_);
  // Removed while still locked: no other run can take it over in between.
  std::error_code ec;
  std::filesystem::remove(path_, ec);
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  if (lock_fd_ >= 0) {
    ::close(lock_fd_);
    lock_fd_ = -1;
  }
}

std::unique_ptr<Checkpoint> open_checkpoint(const std::filesystem::path& output,
                                            const RunFingerprint& fp, bool resume,
                                            std::int64_t test_kill_after, std::string* note) {
  const io::OutputTarget t = io::resolve_output(output, "-o");
  if (t.kind == io::OutputTarget::Kind::WriteThrough) {
    if (resume)
      throw InputError(
          fmt::format("--resume: {} is not a regular file (a device or FIFO): such "
                      "an output has no checkpoint",
                      output.string()));
    return nullptr;
  }
  const std::filesystem::path path = checkpoint_path(t.path);
  const bool existed = std::filesystem::exists(path);
  auto ck = std::make_unique<Checkpoint>(path, fp, resume);
  ck->kill_after(test_kill_after);
  if (note) {
    if (resume && ck->restored_count() > 0)
      *note =
          fmt::format("resuming from {}: {} member(s) already done{}", path.string(),
                      ck->restored_count(), ck->repaired() ? " (" + ck->repair_note() + ")" : "");
    else if (resume)
      *note = fmt::format("--resume: no usable checkpoint {}: starting from the first member",
                          path.string());
    else if (existed)
      *note = fmt::format("replacing the checkpoint {} of an earlier run (--resume continues one)",
                          path.string());
  }
  return ck;
}

}  // namespace sabat::ensemble
