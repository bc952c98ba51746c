// Gridded atmosphere: a GridDataset loaded from its files (each read by its
// reader, grid_readers.hpp, into a GridDataset::Builder), the cache of
// loaded datasets and the expansion of file patterns. See
// include/sabat/atmosphere/grid.hpp and docs/gridded-weather.md.
#include "sabat/atmosphere/grid.hpp"

#include <glob.h>
#include <algorithm>

#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>

#include <fmt/format.h>

#include "grid_builder.hpp"
#include "grid_readers.hpp"
#include "grid_window.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"

namespace sabat::atmosphere {

// ---------------------------------------------------------------------------
// GridDataset.

namespace {

enum class FileKind { Grib, NetCDF, Unknown };

FileKind sniff(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open the weather file", file));
  char b[8] = {};
  in.read(b, 8);
  const std::string head(b, static_cast<std::size_t>(in.gcount()));
  if (head.rfind("GRIB", 0) == 0) return FileKind::Grib;
  if (head.rfind("CDF", 0) == 0 || head.rfind("\x89HDF", 0) == 0) return FileKind::NetCDF;
  // GRIB files may start with a header (WMO bulletins): let ecCodes look.
  return FileKind::Unknown;
}

}  // namespace

std::shared_ptr<const GridDataset> GridDataset::load(const GridOptions& options) {
  if (options.files.empty()) throw InputError("gridded atmosphere: no file given");
  check_window_options(options);
  std::vector<std::string> files;
  std::vector<bool> netcdf;
  std::set<std::string> formats;
  double file_bytes = 0.0;
  for (const auto& path : options.files) {
    const std::string f = path.string();
    // A folder, a device (/dev/zero) or a FIFO is no weather file: the
    // readers would fail obscurely or never return.
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(st))
      throw InputError(fmt::format("{}: cannot open the weather file ({})", f,
                                   ec ? ec.message() : std::string("no such file")));
    if (std::filesystem::is_directory(st))
      throw InputError(fmt::format("{}: is a folder, expected a GRIB or NetCDF file", f));
    if (!std::filesystem::is_regular_file(st))
      throw InputError(fmt::format(
          "{}: is a device, a FIFO or another special file, expected a GRIB or NetCDF file", f));
    const bool nc = sniff(f) == FileKind::NetCDF;
    formats.insert(nc ? "NetCDF" : "GRIB");
    netcdf.push_back(nc);
    files.push_back(f);
    file_bytes += static_cast<double>(std::filesystem::file_size(path, ec));
  }
  std::string fmt_s;
  for (const auto& s : formats) fmt_s += fmt::format("{}{}", fmt_s.empty() ? "" : "+", s);
  const std::lock_guard<std::mutex> read_lock(grid_read_mutex());
  // Large data: the index pass, and a sliding window when the fields do not
  // fit max_bytes (docs/gridded-weather.md, "Memory").
  if (options.max_bytes == 0.0 || file_bytes >= kWindowScanFileBytes)
    if (auto ds = load_windowed(options, files, netcdf, fmt_s)) return ds;
  Builder b(options);
  for (std::size_t f = 0; f < files.size(); ++f) {
    if (netcdf[f])
      read_netcdf_file(files[f], b);
    else
      read_grib_file(files[f], b, options.grib_decoder_process);
  }
  return b.finish(fmt_s, files);
}

std::size_t GridDataset::bytes() const {
  if (window_) return window_->stats().slab_bytes * members_.size() * times_.size();
  return cols_.size() * sizeof(float) + sfc_.size() * sizeof(GridSurface);
}

int GridDataset::member_index(int n) const {
  const auto it = std::find(members_.begin(), members_.end(), n);
  return it == members_.end() ? -1 : static_cast<int>(it - members_.begin());
}

std::string GridDataset::describe() const {
  std::string src = files_.empty() ? std::string() : files_.front();
  if (files_.size() > 1) src += fmt::format(" and {} more", files_.size() - 1);
  const std::string times =
      times_.size() == 1 ? iso8601(times_.front())
                         : fmt::format("{} .. {}", iso8601(times_.front()), iso8601(times_.back()));
  const std::string mb =
      window_ ? fmt::format("{:.1f} MB held in a sliding window of {} slabs of {:.1f} MB",
                            static_cast<double>(bytes()) / 1e6, window_->stats().limit,
                            static_cast<double>(window_->stats().slab_bytes) / 1e6)
              : fmt::format("{:.1f} MB", static_cast<double>(bytes()) / 1e6);
  return fmt::format(
      "{} grid {} x {} ({:g} deg, latitudes {:g} .. {:g}, longitudes {:g} .. {:g}), {} levels "
      "{:g} .. {:g} hPa, {} valid time{} {}, {} member{}, {}, from {}",
      format_, geo_.nlon, geo_.nlat, geo_.dlat, geo_.lat0, geo_.lat0 + (geo_.nlat - 1) * geo_.dlat,
      geo_.lon0, geo_.lon0 + (geo_.nlon - 1) * geo_.dlon, p_.size(), p_.front() / 100.0,
      p_.back() / 100.0, times_.size(), times_.size() == 1 ? "" : "s", times, members_.size(),
      members_.size() == 1 ? "" : "s", mb, src);
}

std::shared_ptr<const GridDataset> load_grid_cached(const GridOptions& o) {
  static std::mutex mu;
  static std::map<std::string, std::weak_ptr<const GridDataset>> cache;
  std::string key = fmt::format("{}|{}|{}|{}|{}|{}|{}|", o.lat_min, o.lat_max, o.lon_min, o.lon_max,
                                o.cycle_unix, o.max_bytes, o.window_slabs);
  for (int m : o.members) key += fmt::format("{},", m);
  for (const auto& f : o.files) {
    key += '|';
    key += f.string();
  }
  const std::lock_guard<std::mutex> lock(mu);
  if (auto it = cache.find(key); it != cache.end())
    if (auto sp = it->second.lock()) return sp;
  auto ds = GridDataset::load(o);
  cache[key] = ds;
  return ds;
}

std::vector<std::filesystem::path> expand_glob(const std::string& pattern) {
  glob_t g{};
  std::vector<std::filesystem::path> out;
  if (::glob(pattern.c_str(), 0, nullptr, &g) == 0)
    for (std::size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  ::globfree(&g);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace sabat::atmosphere
