#include "sabat/io/output_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <fnmatch.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <system_error>

#include "sabat/core/error.hpp"
#include "sabat/io/pending_files.hpp"

namespace sabat::io {

namespace fs = std::filesystem;

namespace {

constexpr int kMaxSymlinkHops = 40;  // as the kernel's own limit (MAXSYMLINKS)

std::string errno_text(int e) {
  return std::error_code(e, std::generic_category()).message();
}

fs::path folder_of(const fs::path& p) {
  const fs::path d = p.parent_path();
  return d.empty() ? fs::path(".") : d;
}

[[noreturn]] void refuse(const std::string& option, const fs::path& requested,
                         const std::string& why) {
  throw InputError(fmt::format("{} {}: {}", option, requested.string(), why));
}

// Identity of an output for the "same file" checks: device and inode of the
// file, or of its folder plus its name when it does not exist yet.
struct Identity {
  dev_t dev = 0;
  ino_t ino = 0;
  bool exists = false;
  std::string name;  // when !exists
  bool operator==(const Identity& o) const {
    return dev == o.dev && ino == o.ino && exists == o.exists && name == o.name;
  }
};

bool identity_of(const OutputTarget& t, Identity& id) {
  struct stat st {};
  if (t.kind != OutputTarget::Kind::New) {
    if (::stat(t.path.c_str(), &st) != 0) return false;
    id = {st.st_dev, st.st_ino, true, {}};
    return true;
  }
  if (::stat(folder_of(t.path).c_str(), &st) != 0) return false;
  id = {st.st_dev, st.st_ino, false, t.path.filename().string()};
  return true;
}

void copy_into(const fs::path& from, const fs::path& to) {
  const int in = ::open(from.c_str(), O_RDONLY | O_CLOEXEC);
  if (in < 0)
    throw RunError(fmt::format("cannot read back '{}': {}", from.string(), errno_text(errno)));
  const int out = ::open(to.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
  if (out < 0) {
    const int e = errno;
    ::close(in);
    throw RunError(fmt::format("cannot open '{}' for writing: {}", to.string(), errno_text(e)));
  }
  std::vector<char> buf(1 << 20);
  int err = 0;
  for (;;) {
    const ssize_t n = ::read(in, buf.data(), buf.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      err = errno;
      break;
    }
    if (n == 0) break;
    for (ssize_t off = 0; off < n;) {
      const ssize_t w = ::write(out, buf.data() + off, static_cast<std::size_t>(n - off));
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) {
        err = errno;
        break;
      }
      off += w;
    }
    if (err) break;
  }
  ::close(in);
  if (::close(out) != 0 && err == 0) err = errno;
  if (err)
    throw RunError(fmt::format("writing into '{}' failed: {}", to.string(), errno_text(err)));
}

// The inputs of this run, as check_outputs() last saw them: the final
// rename checks its target against them again (a path can be replaced by a
// symlink or a hard link to an input while the flights run).
std::mutex g_inputs_mutex;
std::vector<RunInputs::Entry> g_inputs;

const RunInputs::Entry* input_with(dev_t dev, ino_t ino) {
  const std::lock_guard<std::mutex> lock(g_inputs_mutex);
  for (const RunInputs::Entry& e : g_inputs)
    if (e.dev == dev && e.ino == ino) return &e;
  return nullptr;
}

[[noreturn]] void refuse_input(const fs::path& target, const RunInputs::Entry& e) {
  throw RunError(fmt::format(
      "output {}: is now {} ('{}'), an input of this run (the path changed during the run): "
      "refusing to overwrite it; nothing was written",
      target.string(), e.what, e.path));
}

class DirFd {
 public:
  explicit DirFd(const fs::path& dir)
      : fd_(::open(dir.c_str(), O_PATH | O_DIRECTORY | O_CLOEXEC)) {}
  ~DirFd() {
    if (fd_ >= 0) ::close(fd_);
  }
  DirFd(const DirFd&) = delete;
  DirFd& operator=(const DirFd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

void set_run_inputs(const RunInputs& inputs) {
  const std::lock_guard<std::mutex> lock(g_inputs_mutex);
  g_inputs = inputs.entries();
}

OutputTarget resolve_output(const fs::path& path, const std::string& option) {
  OutputTarget t;
  t.requested = path;
  fs::path p = path;
  for (int hop = 0;; ++hop) {
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0) {
      const int e = errno;
      if (e != ENOENT)
        refuse(option, path,
               p == path ? errno_text(e) : fmt::format("'{}': {}", p.string(), errno_text(e)));
      std::error_code ec;
      const fs::path dir = folder_of(p);
      if (!fs::is_directory(dir, ec))
        refuse(option, path, fmt::format("folder '{}' does not exist", dir.string()));
      t.kind = OutputTarget::Kind::New;
      break;
    }
    if (S_ISLNK(st.st_mode)) {
      if (hop >= kMaxSymlinkHops)
        refuse(option, path, fmt::format("more than {} symlinks (a loop?)", kMaxSymlinkHops));
      std::error_code ec;
      const fs::path link = fs::read_symlink(p, ec);
      if (ec) refuse(option, path, fmt::format("cannot read the symlink '{}'", p.string()));
      p = link.is_absolute() ? link : folder_of(p) / link;
      continue;
    }
    if (S_ISREG(st.st_mode)) {
      t.kind = OutputTarget::Kind::Regular;
    } else if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
      t.kind = OutputTarget::Kind::WriteThrough;
    } else if (S_ISDIR(st.st_mode)) {
      refuse(option, path,
             p == path ? "is a folder, expected a file name"
                       : fmt::format("links to the folder '{}'", p.string()));
    } else if (S_ISBLK(st.st_mode)) {
      refuse(option, path,
             fmt::format("'{}' is a block device (a disk): refusing to write an output onto it",
                         p.string()));
    } else {
      refuse(option, path, fmt::format("'{}' is a socket or another special file", p.string()));
    }
    break;
  }
  t.path = p;
  return t;
}

void RunInputs::add_file(const fs::path& file, const std::string& what) {
  if (file.empty()) return;
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) return;
  entries_.push_back({st.st_dev, st.st_ino, file.string(), what});
}

void RunInputs::add_folder(const fs::path& folder, const std::string& pattern,
                           const std::string& what) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!pattern.empty() && ::fnmatch(pattern.c_str(), name.c_str(), 0) != 0) continue;
    std::error_code e2;
    if (it->is_regular_file(e2)) add_file(it->path(), what);
  }
}

bool folder_is_writable(const fs::path& folder, std::string* why) {
  std::string templ = (folder / ".sabat-probe-XXXXXX").string();
  const int fd = ::mkstemp(templ.data());
  if (fd < 0) {
    if (why) *why = errno_text(errno);
    return false;
  }
  ::close(fd);
  ::unlink(templ.c_str());
  return true;
}

void check_outputs(const std::vector<OutputRequest>& outputs, const RunInputs& inputs) {
  set_run_inputs(inputs);
  std::vector<std::pair<Identity, const OutputRequest*>> seen;
  for (const OutputRequest& o : outputs) {
    if (o.path.empty()) continue;
    const OutputTarget t = resolve_output(o.path, o.option);
    std::string why;
    if (t.kind == OutputTarget::Kind::WriteThrough) {
      if (::access(t.path.c_str(), W_OK) != 0)
        refuse(o.option, o.path, fmt::format("'{}' is not writable", t.path.string()));
      const fs::path tmp = fs::temp_directory_path();
      if (!folder_is_writable(tmp, &why))
        refuse(o.option, o.path,
               fmt::format("the temporary folder '{}' (TMPDIR), where the data is assembled "
                           "before it is written into '{}', is not writable: {}",
                           tmp.string(), t.path.string(), why));
      continue;  // several outputs may write into the same device (/dev/null)
    }
    const fs::path dir = folder_of(t.path);
    if (!folder_is_writable(dir, &why))
      refuse(o.option, o.path, fmt::format("folder '{}' is not writable: {}", dir.string(), why));
    Identity id;
    if (!identity_of(t, id)) continue;
    if (id.exists)
      for (const RunInputs::Entry& e : inputs.entries())
        if (e.dev == id.dev && e.ino == id.ino)
          refuse(o.option, o.path,
                 fmt::format("is {} ('{}'), an input of this run: refusing to overwrite it", e.what,
                             e.path));
    for (const auto& [other, req] : seen)
      if (other == id)
        refuse(o.option, o.path,
               fmt::format("is the same file as {} {}", req->option, req->path.string()));
    seen.emplace_back(id, &o);
  }
}

namespace {

// The output path resolved again when the write starts, after the flights:
// what was checked before them may have changed (the folder removed, the
// file replaced by a symlink): a run error then, not an input error.
OutputTarget resolve_at_write(const fs::path& target) {
  OutputTarget t;
  try {
    t = resolve_output(target, "output");
  } catch (const InputError& e) {
    throw RunError(
        fmt::format("{} (it was checked before the run: it changed during the run; "
                    "nothing was written)",
                    e.what()));
  }
  struct stat st {};
  if (t.kind == OutputTarget::Kind::Regular && ::stat(t.path.c_str(), &st) == 0)
    if (const RunInputs::Entry* e = input_with(st.st_dev, st.st_ino)) refuse_input(target, *e);
  return t;
}

}  // namespace

AtomicOutput::AtomicOutput(const fs::path& target) : target_(resolve_at_write(target)) {
  if (target_.kind == OutputTarget::Kind::WriteThrough) {
    temp_ = fs::temp_directory_path() / fmt::format("sabat-{}.partial-{}",
                                                    target_.path.filename().string(),
                                                    static_cast<long>(::getpid()));
  } else {
    temp_ = target_.path;
    temp_ += fmt::format(".partial-{}", static_cast<long>(::getpid()));
  }
  slot_ = register_pending_file(temp_);
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
  release_pending_file(slot_);
}

void AtomicOutput::commit() {
  pending_file_test_point();
  // On the disk before it replaces the old file: after a power cut the
  // target is the old file or the new one, not an empty name.
  if (const int fd = ::open(temp_.c_str(), O_RDONLY | O_CLOEXEC); fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  std::error_code ec;
  if (target_.kind == OutputTarget::Kind::WriteThrough) {
    try {
      copy_into(temp_, target_.path);
    } catch (...) {
      fs::remove(temp_, ec);
      throw;
    }
    fs::remove(temp_, ec);
  } else {
    rename_into_place();
  }
  committed_ = true;
  release_pending_file(slot_);
  slot_ = -1;
}

// The rename, with the target checked against the run's inputs atomically
// where Linux allows: renameat2(RENAME_EXCHANGE) swaps the new file and the
// directory entry in one step; the entry that comes out is then checked,
// and swapped back if it is an input (the input was never modified, only
// renamed away and back). A new target: RENAME_NOREPLACE (whatever
// appeared there meanwhile goes through the exchange). A file system
// without renameat2 (EINVAL, ENOSYS): the entry is checked, then renamed
// over (a window of microseconds between the two).
void AtomicOutput::rename_into_place() {
  const fs::path dir = folder_of(target_.path);
  const std::string name = target_.path.filename().string();
  const std::string tmp = temp_.filename().string();
  std::error_code ec;
  auto fail = [&](const std::string& msg) {
    fs::remove(temp_, ec);
    throw RunError(
        fmt::format("cannot rename '{}' to '{}': {}", temp_.string(), target_.path.string(), msg));
  };
  const DirFd d(dir);
  if (d.get() < 0) {
    const int e = errno;
    fs::remove(temp_, ec);
    throw RunError(
        fmt::format("output {}: its folder '{}' cannot be opened: {} (it changed "
                    "during the run; nothing was written)",
                    target_.requested.string(), dir.string(), errno_text(e)));
  }
  if (::renameat2(d.get(), tmp.c_str(), d.get(), name.c_str(), RENAME_NOREPLACE) == 0) return;
  if (errno != EEXIST && errno != EINVAL && errno != ENOSYS) fail(errno_text(errno));
  if (::renameat2(d.get(), tmp.c_str(), d.get(), name.c_str(), RENAME_EXCHANGE) == 0) {
    struct stat st {};
    const bool got = ::fstatat(d.get(), tmp.c_str(), &st, AT_SYMLINK_NOFOLLOW) == 0;
    const RunInputs::Entry* in =
        got && S_ISREG(st.st_mode) ? input_with(st.st_dev, st.st_ino) : nullptr;
    if (in || (got && S_ISLNK(st.st_mode))) {
      // Back as it was; the new file is removed.
      ::renameat2(d.get(), tmp.c_str(), d.get(), name.c_str(), RENAME_EXCHANGE);
      fs::remove(temp_, ec);
      if (in) refuse_input(target_.requested, *in);
      throw RunError(
          fmt::format("output {}: '{}' was replaced by a symlink during the run: "
                      "refusing to replace it; nothing was written",
                      target_.requested.string(), target_.path.string()));
    }
    ::unlinkat(d.get(), tmp.c_str(), 0);  // the old file, now under the temporary name
    return;
  }
  if (errno != EINVAL && errno != ENOSYS) fail(errno_text(errno));
  struct stat st {};
  if (::fstatat(d.get(), name.c_str(), &st, 0) == 0)
    if (const RunInputs::Entry* in = input_with(st.st_dev, st.st_ino)) {
      fs::remove(temp_, ec);
      refuse_input(target_.requested, *in);
    }
  if (::renameat(d.get(), tmp.c_str(), d.get(), name.c_str()) != 0) fail(errno_text(errno));
}

void write_output_text(const fs::path& path, const std::string& text) {
  AtomicOutput out(path);
  const int fd = ::open(out.temp_path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0)
    throw RunError(
        fmt::format("cannot create '{}': {}", out.temp_path().string(), errno_text(errno)));
  int err = 0;
  for (std::size_t off = 0; off < text.size();) {
    const ssize_t w = ::write(fd, text.data() + off, text.size() - off);
    if (w < 0 && errno == EINTR) continue;
    if (w < 0) {
      err = errno;
      break;
    }
    off += static_cast<std::size_t>(w);
  }
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err)
    throw RunError(
        fmt::format("writing '{}' failed: {}", out.temp_path().string(), errno_text(err)));
  out.commit();
}

}  // namespace sabat::io
