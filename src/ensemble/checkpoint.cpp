#include "sabat/ensemble/checkpoint.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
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
  std::ifstream in(p, std::ios::binary);
  std::vector<char> c((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::byte> out(c.size());
  if (!c.empty()) std::memcpy(out.data(), c.data(), c.size());
  return out;
}

std::uint64_t file_hash(const std::filesystem::path& p) {
  const std::vector<std::byte> b = read_all(p);
  return fnv1a(b.data(), b.size());
}

std::vector<std::byte> header_bytes(const RunFingerprint& fp) {
  std::vector<std::byte> h;
  h.insert(h.end(), reinterpret_cast<const std::byte*>(kMagic),
           reinterpret_cast<const std::byte*>(kMagic) + sizeof kMagic);
  put(h, kLayout);
  put(h, fp.hash);
  put(h, static_cast<std::uint32_t>(fp.description.size()));
  const auto* d = reinterpret_cast<const std::byte*>(fp.description.data());
  h.insert(h.end(), d, d + fp.description.size());
  put(h, fnv1a(h.data(), h.size()));
  return h;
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

std::filesystem::path checkpoint_path(const std::filesystem::path& output) {
  std::filesystem::path p = output;
  p += ".checkpoint";
  return p;
}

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
    const std::vector<std::byte> have = read_all(path_);
    if (have.size() >= want.size() && std::memcmp(have.data(), kMagic, sizeof kMagic) == 0) {
      std::size_t pos = sizeof kMagic;
      std::uint32_t layout = 0, dlen = 0;
      std::uint64_t hash = 0;
      get(have, pos, layout);
      get(have, pos, hash);
      get(have, pos, dlen);
      std::string desc;
      std::uint64_t sum = 0;
      bool whole = dlen <= have.size() - pos;
      if (whole) {
        desc.assign(reinterpret_cast<const char*>(have.data() + pos), dlen);
        pos += dlen;
        whole = get(have, pos, sum) && sum == fnv1a(have.data(), pos - sizeof sum);
      }
      if (whole) {
        if (layout != kLayout || hash != fp.hash)
          throw InputError(fmt::format(
              "--resume: {} was made by another run ({}); this run ({}) differs from it in its "
              "configuration, options, soundings or code version: refusing to mix them; delete "
              "the checkpoint or run without --resume",
              path_.string(), desc, fp.description));
        good = pos;
        for (;;) {
          std::size_t q = pos;
          std::uint64_t key = 0, len = 0, check = 0;
          if (!get(have, q, key) || !get(have, q, len) || len > kMaxPayload ||
              len > have.size() - q)
            break;
          const std::size_t payload = q;
          q += static_cast<std::size_t>(len);
          if (!get(have, q, check) ||
              check != fnv1a(have.data() + pos, payload + static_cast<std::size_t>(len) - pos))
            break;
          restored_[key].emplace_back(have.begin() + static_cast<std::ptrdiff_t>(payload),
                                      have.begin() + static_cast<std::ptrdiff_t>(payload + len));
          ++restored_count_;
          pos = good = q;
        }
        repaired_ = good != have.size();
      }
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
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd_ >= 0) append(want);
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
  const std::vector<std::byte> image = pack_members(one);
  std::vector<std::byte> rec;
  rec.reserve(image.size() + 24);
  put(rec, key);
  put(rec, static_cast<std::uint64_t>(image.size()));
  rec.insert(rec.end(), image.begin(), image.end());
  put(rec, fnv1a(rec.data(), rec.size()));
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
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  std::error_code ec;
  std::filesystem::remove(path_, ec);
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
      *note = fmt::format("resuming from {}: {} member(s) already done{}", path.string(),
                          ck->restored_count(),
                          ck->repaired() ? " (a torn last record was dropped)" : "");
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
