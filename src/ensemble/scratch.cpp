#include "sabat/ensemble/scratch.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <string>
#include <system_error>

#include "sabat/core/error.hpp"
#include "sabat/io/output_file.hpp"

namespace sabat::ensemble {

namespace {

std::string errno_text(int e) {
  return std::error_code(e, std::generic_category()).message();
}

// An unnamed file in dir: O_TMPFILE, else a named file unlinked at once.
int open_unnamed(const std::filesystem::path& dir) {
  const std::string d = dir.empty() ? std::string(".") : dir.string();
  int fd = ::open(d.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
  if (fd >= 0) return fd;
  const int first = errno;
  // Filesystems without O_TMPFILE answer EOPNOTSUPP (or EISDIR on old kernels).
  if (first != EOPNOTSUPP && first != EISDIR && first != EINVAL)
    throw RunError(fmt::format("cannot create a scratch file in {}: {}", d, errno_text(first)));
  std::string name = (std::filesystem::path(d) / ".sabat-scratch-XXXXXX").string();
  fd = ::mkostemp(name.data(), O_CLOEXEC);
  if (fd < 0)
    throw RunError(fmt::format("cannot create a scratch file in {}: {}", d, errno_text(errno)));
  ::unlink(name.c_str());
  return fd;
}

}  // namespace

SeriesScratch::SeriesScratch(const std::filesystem::path& dir, std::size_t record_floats)
    : dir_(dir), record_floats_(record_floats), fd_(open_unnamed(dir)) {}

SeriesScratch::~SeriesScratch() {
  if (fd_ >= 0) ::close(fd_);
}

void SeriesScratch::write(std::size_t slot, const float* record) const {
  const auto* p = reinterpret_cast<const char*>(record);
  std::size_t left = record_floats_ * sizeof(float);
  auto off = static_cast<off_t>(slot * left);
  while (left > 0) {
    const ssize_t w = ::pwrite(fd_, p, left, off);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0)
      throw RunError(fmt::format("writing the scratch file of the members' series in {}: {}",
                                 dir_.string(), errno_text(w < 0 ? errno : ENOSPC)));
    p += w;
    off += w;
    left -= static_cast<std::size_t>(w);
  }
}

void SeriesScratch::read(std::size_t slot, std::size_t first, std::size_t n, float* out) const {
  auto* p = reinterpret_cast<char*>(out);
  std::size_t left = n * sizeof(float);
  auto off = static_cast<off_t>((slot * record_floats_ + first) * sizeof(float));
  while (left > 0) {
    const ssize_t r = ::pread(fd_, p, left, off);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0)
      throw RunError(fmt::format("reading the scratch file of the members' series in {}: {}",
                                 dir_.string(), r < 0 ? errno_text(errno) : "short read"));
    p += r;
    off += r;
    left -= static_cast<std::size_t>(r);
  }
}

std::filesystem::path scratch_dir_for(const std::filesystem::path& output) {
  if (!output.empty()) {
    try {
      const io::OutputTarget t = io::resolve_output(output, "-o");
      if (t.kind != io::OutputTarget::Kind::WriteThrough) {
        const std::filesystem::path d = t.path.parent_path();
        return d.empty() ? std::filesystem::path(".") : d;
      }
    } catch (const std::exception&) {
      // The output's own checks report it; the scratch goes to the default.
    }
  }
  std::error_code ec;
  std::filesystem::path d = std::filesystem::temp_directory_path(ec);
  return ec ? std::filesystem::path("/tmp") : d;
}

}  // namespace sabat::ensemble
