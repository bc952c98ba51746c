// Gridded atmosphere: the sliding window over valid times. A dataset whose
// fields would take more than GridOptions::max_bytes is opened by an index
// pass (every structural check, no values decoded) and its fields are then
// loaded one slab (one member at one valid time) at a time as the flights
// reach them, at most window_slabs resident. See include/sabat/atmosphere/grid.hpp
// and docs/gridded-weather.md ("Memory").
#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <map>
#include <mutex>

#include <fmt/format.h>

#include "grid_builder.hpp"
#include "grid_readers.hpp"
#include "grid_window.hpp"
#include "sabat/atmosphere/grid.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"

namespace sabat::atmosphere {

std::mutex& grid_read_mutex() {
  static std::mutex mu;
  return mu;
}

void check_window_options(const GridOptions& o) {
  if (!(std::isfinite(o.max_bytes) && o.max_bytes >= 0.0))
    throw InputError(fmt::format(
        "atmosphere.max_grid_mb = {:g}: expected a memory budget >= 0 MB (0: always hold the "
        "fields in a sliding window over valid times)",
        o.max_bytes / 1e6));
  if (o.window_slabs < 2 || o.window_slabs > 100000)
    throw InputError(fmt::format(
        "atmosphere.window_slabs = {}: expected 2 .. 100000 slabs (a flight between two valid "
        "times reads two)",
        o.window_slabs));
}

// ---------------------------------------------------------------------------
// GridWindow.

struct GridWindow::Counters {
  std::atomic<std::size_t> resident{0}, peak{0}, loads{0};
};

GridWindow::GridWindow(Index index)
    : ix_(std::move(index)), counters_(std::make_shared<Counters>()) {}

GridWindow::~GridWindow() = default;

GridWindowStats GridWindow::stats() const {
  GridWindowStats s;
  s.resident = counters_->resident.load();
  s.peak_resident = counters_->peak.load();
  s.loads = counters_->loads.load();
  s.slab_bytes = ix_.slab_bytes;
  s.limit = ix_.options.window_slabs;
  return s;
}

std::shared_ptr<const GridSlab> GridWindow::acquire(int m, int k) const {
  const long long key = static_cast<long long>(m) * static_cast<long long>(ix_.times.size()) + k;
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    auto it = live_.find(key);
    if (it == live_.end()) break;
    if (it->second.data) {
      it->second.last_use = ++clock_;
      return it->second.data;
    }
    cv_.wait(lock);  // another thread is loading it
  }
  // Make room: drop the least recently used slabs no flight holds (only this
  // map has them, under this lock) until a new one fits. When every slab is in use, more than
  // window_slabs stay resident (two per flight in progress).
  trim(static_cast<std::size_t>(ix_.options.window_slabs) - 1);
  live_.emplace(key, Entry{});
  lock.unlock();
  std::shared_ptr<const GridSlab> slab;
  try {
    slab = load(m, k);
  } catch (...) {
    // The next flight that needs it tries again (and meets the same error).
    lock.lock();
    live_.erase(key);
    cv_.notify_all();
    throw;
  }
  lock.lock();
  Entry& e = live_[key];
  e.data = slab;
  e.last_use = ++clock_;
  // Back to window_slabs when more were held while this one loaded.
  trim(static_cast<std::size_t>(ix_.options.window_slabs));
  cv_.notify_all();
  return slab;
}

void GridWindow::trim(std::size_t n) const {
  while (live_.size() > n) {
    auto victim = live_.end();
    for (auto e = live_.begin(); e != live_.end(); ++e)
      if (e->second.data && e->second.data.use_count() == 1 &&
          (victim == live_.end() || e->second.last_use < victim->second.last_use))
        victim = e;
    if (victim == live_.end()) break;
    live_.erase(victim);
  }
}

std::shared_ptr<const GridSlab> GridWindow::load(int m, int k) const {
  const std::size_t nt = ix_.times.size();
  const int member = ix_.members[static_cast<std::size_t>(m)];
  const double t = ix_.times[static_cast<std::size_t>(k)];
  GridOptions o = ix_.options;
  o.members = {member};
  GridDataset::Builder b(o);
  b.slab.active = true;
  b.slab.member = member;
  b.slab.t_unix = t;
  b.slab.orog_member = ix_.orog_member;
  b.slab.orog_t_unix = ix_.orog_t_unix;
  std::vector<int> files =
      ix_.files_of[static_cast<std::size_t>(m) * nt + static_cast<std::size_t>(k)];
  if (ix_.orog_file >= 0 && std::find(files.begin(), files.end(), ix_.orog_file) == files.end())
    files.push_back(ix_.orog_file);
  std::sort(files.begin(), files.end());
  std::vector<std::string> names;
  std::shared_ptr<GridDataset> one;
  {
    // One load at a time in the process (ecCodes and its decoder process:
    // docs/gridded-weather.md, "The decoder process").
    const std::lock_guard<std::mutex> read_lock(grid_read_mutex());
    for (int f : files) {
      const std::string& name = ix_.files[static_cast<std::size_t>(f)];
      names.push_back(name);
      b.current_file = f;
      if (ix_.netcdf[static_cast<std::size_t>(f)])
        read_netcdf_file(name, b);
      else
        read_grib_file(name, b, o.grib_decoder_process);
    }
    one = b.finish(ix_.format, names);
  }
  const GridGeometry& g = one->geometry();
  if (one->times_unix().size() != 1 || one->members().size() != 1 ||
      one->pressures_Pa() != ix_.pressures || g.nlat != ix_.geo.nlat || g.nlon != ix_.geo.nlon)
    throw InputError(fmt::format(
        "{}: the fields of member {} at {} are not those found when the data was opened (a "
        "weather file changed while sabat ran?)",
        names.empty() ? std::string("(no file)") : names.front(), member, iso8601(t)));
  auto counters = counters_;
  auto* raw = new GridSlab{std::move(one->cols_), std::move(one->sfc_)};
  std::shared_ptr<const GridSlab> slab(raw, [counters](const GridSlab* p) {
    delete p;
    counters->resident.fetch_sub(1);
  });
  const std::size_t now = counters->resident.fetch_add(1) + 1;
  for (std::size_t peak = counters->peak.load(); now > peak;)
    if (counters->peak.compare_exchange_weak(peak, now)) break;
  counters->loads.fetch_add(1);
  return slab;
}

// ---------------------------------------------------------------------------
// GridDataset.

std::shared_ptr<const GridSlab> GridDataset::slab(int m, int k) const {
  if (!window_) throw RunError("GridDataset::slab: the dataset is not windowed");
  return window_->acquire(m, k);
}

GridWindowStats GridDataset::window_stats() const {
  return window_ ? window_->stats() : GridWindowStats{};
}

std::shared_ptr<const GridDataset> load_windowed(const GridOptions& options,
                                                 const std::vector<std::string>& files,
                                                 const std::vector<bool>& netcdf,
                                                 const std::string& format) {
  GridDataset::Builder b(options);
  b.header_only = true;
  for (std::size_t f = 0; f < files.size(); ++f) {
    b.current_file = static_cast<int>(f);
    if (netcdf[f])
      read_netcdf_file(files[f], b);
    else
      read_grib_file(files[f], b, options.grib_decoder_process);
  }
  std::shared_ptr<GridDataset> ds = b.finish(format, files);
  const GridGeometry& g = ds->geo_;
  const std::size_t slab_points =
      static_cast<std::size_t>(g.nlat) * static_cast<std::size_t>(g.nlon);
  const std::size_t slab_bytes =
      slab_points *
      (4 * sizeof(float) * static_cast<std::size_t>(ds->slots_) + sizeof(GridSurface));
  const double total = static_cast<double>(slab_bytes) *
                       static_cast<double>(ds->members_.size() * ds->times_.size());
  if (options.max_bytes > 0.0 && total <= options.max_bytes) return nullptr;
  GridWindow::Index ix;
  ix.options = options;
  ix.files = files;
  ix.netcdf = netcdf;
  ix.format = format;
  ix.members = ds->members_;
  ix.times = ds->times_;
  ix.pressures = ds->p_;
  ix.geo = g;
  ix.files_of = std::move(b.index_files);
  ix.orog_member = b.index_orog_member;
  ix.orog_t_unix = b.index_orog_t_unix;
  ix.orog_file = b.index_orog_file;
  ix.slab_bytes = slab_bytes;
  ds->window_ = std::make_shared<GridWindow>(std::move(ix));
  return ds;
}

}  // namespace sabat::atmosphere
