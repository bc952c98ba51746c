#pragma once
// A scratch file for the members' time series of a large ensemble run, so
// that the run's memory does not grow with its member count (runner.hpp,
// EnsembleRun::scratch).
//
// Each member's series are one record of record_floats() floats at the
// fixed offset slot x record_floats() x 4 bytes: a member is written with
// one pwrite from the thread that flew it, in any order, so that every
// schedule gives the same file; reads are preads of any part of a record.
// The file has no name: it is created with O_TMPFILE (or, on a filesystem
// without it, created and unlinked at once), so nothing is left behind
// however the process ends (success, an error, SIGINT, SIGKILL); its space
// is freed when the last copy of the object is destroyed.

#include <cstddef>
#include <filesystem>

namespace sabat::ensemble {

class SeriesScratch {
 public:
  //! Creates the file in `dir`. RunError naming the directory and the
  //! system's reason when it cannot.
  SeriesScratch(const std::filesystem::path& dir, std::size_t record_floats);
  ~SeriesScratch();
  SeriesScratch(const SeriesScratch&) = delete;
  SeriesScratch& operator=(const SeriesScratch&) = delete;

  std::size_t record_floats() const { return record_floats_; }
  const std::filesystem::path& dir() const { return dir_; }

  //! Writes the record of `slot` (record_floats() values). Thread-safe.
  //! RunError on failure (a full disk).
  void write(std::size_t slot, const float* record) const;
  //! Reads values [first, first + n) of the record of `slot`. Thread-safe.
  //! RunError on failure or a short read (a record never written).
  void read(std::size_t slot, std::size_t first, std::size_t n, float* out) const;

 private:
  std::filesystem::path dir_;
  std::size_t record_floats_ = 0;
  int fd_ = -1;
};

//! Where a run writing `output` keeps its scratch file: the directory of
//! the output (symlinks followed) when it is a regular file's, else the
//! system's temporary directory ($TMPDIR, /tmp).
std::filesystem::path scratch_dir_for(const std::filesystem::path& output);

}  // namespace sabat::ensemble
