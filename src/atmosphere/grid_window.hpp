#pragma once
// Internal: the sliding window over valid times of a large gridded dataset
// (grid_window.cpp; docs/gridded-weather.md, "Memory").

#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "sabat/atmosphere/grid.hpp"

namespace sabat::atmosphere {

//! Serialises every read of weather files in the process (dataset loads and
//! slab loads): ecCodes and its decoder process are used by one thread at a time.
std::mutex& grid_read_mutex();

//! The index pass: reads the files' field headers (no values), makes every
//! structural check and returns the dataset, windowed, when its fields take
//! more than options.max_bytes (or max_bytes is 0); null when they fit.
std::shared_ptr<const GridDataset> load_windowed(const GridOptions& options,
                                                 const std::vector<std::string>& files,
                                                 const std::vector<bool>& netcdf,
                                                 const std::string& format);

class GridWindow {
 public:
  //! What the index pass found: where each slab's fields are.
  struct Index {
    GridOptions options;
    std::vector<std::string> files;
    std::vector<bool> netcdf;  //!< per file: NetCDF (else GRIB)
    std::string format;
    std::vector<int> members;
    std::vector<double> times, pressures;
    GridGeometry geo;
    std::vector<std::vector<int>> files_of;  //!< per m * n_times + k: file indices
    int orog_member = 0;                     //!< the first orography (full dataset's rule)
    double orog_t_unix = 0.0;
    int orog_file = -1;  //!< its file, -1 when there is none
    std::size_t slab_bytes = 0;
  };

  explicit GridWindow(Index index);
  ~GridWindow();
  GridWindow(const GridWindow&) = delete;
  GridWindow& operator=(const GridWindow&) = delete;

  //! The slab of (member index m, time index k): resident, or loaded now
  //! (other threads wait for it); the least recently used slab no flight
  //! holds is dropped first when window_slabs are resident.
  std::shared_ptr<const GridSlab> acquire(int m, int k) const;
  GridWindowStats stats() const;

 private:
  struct Counters;
  struct Entry {
    std::shared_ptr<const GridSlab> data;  //!< null while loading
    std::uint64_t last_use = 0;
  };
  std::shared_ptr<const GridSlab> load(int m, int k) const;
  //! Drops least recently used slabs no one holds until at most n are resident (under mu_).
  void trim(std::size_t n) const;

  Index ix_;
  std::shared_ptr<Counters> counters_;
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  mutable std::map<long long, Entry> live_;
  mutable std::uint64_t clock_ = 0;
};

}  // namespace sabat::atmosphere
