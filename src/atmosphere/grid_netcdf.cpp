// NetCDF through netcdf-c: the Copernicus Climate Data Store's ERA5 layout.
//   dimensions  valid_time (or time), pressure_level (or level),
//               latitude (or lat), longitude (or lon), optional number
//   variables   z [m^2/s^2] (or gh [gpm]), t [K], u, v [m/s] on
//               (valid_time, [number,] pressure_level, latitude, longitude);
//               surface sp, z without a level, t2m, skt, u10, v10
//   packing     scale_factor / add_offset and _FillValue / missing_value
//   time units  "<seconds|minutes|hours|days> since YYYY-MM-DD[ HH:MM[:SS]]"
//   levels      in hPa (units "hPa" or "millibars"), or Pa (units "Pa").
#include <netcdf.h>

#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "grid_builder.hpp"
#include "sabat/core/constants.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"

namespace sabat::atmosphere {

namespace {

class NcFile {
 public:
  explicit NcFile(const std::string& file) : file_(file) {
    if (const int e = nc_open(file.c_str(), NC_NOWRITE, &id_); e != NC_NOERR)
      throw InputError(fmt::format("{}: cannot open the NetCDF file ({})", file, nc_strerror(e)));
  }
  ~NcFile() { nc_close(id_); }
  NcFile(const NcFile&) = delete;
  NcFile& operator=(const NcFile&) = delete;
  int id() const { return id_; }
  const std::string& file() const { return file_; }

  void check(int e, const std::string& what) const {
    if (e != NC_NOERR) throw InputError(fmt::format("{}: {}: {}", file_, what, nc_strerror(e)));
  }
  std::optional<int> var(const std::string& name) const {
    int v = -1;
    if (nc_inq_varid(id_, name.c_str(), &v) != NC_NOERR) return std::nullopt;
    return v;
  }
  std::string att_text(int var, const char* name) const {
    std::size_t len = 0;
    if (nc_inq_attlen(id_, var, name, &len) != NC_NOERR) return {};
    std::string s(len, '\0');
    if (nc_get_att_text(id_, var, name, s.data()) != NC_NOERR) return {};
    while (!s.empty() && s.back() == '\0') s.pop_back();
    return s;
  }
  std::optional<double> att_double(int var, const char* name) const {
    double x = 0;
    if (nc_get_att_double(id_, var, name, &x) != NC_NOERR) return std::nullopt;
    return x;
  }
  std::vector<int> dims(int var) const {
    int nd = 0;
    check(nc_inq_varndims(id_, var, &nd), "variable dimensions");
    std::vector<int> d(static_cast<std::size_t>(nd));
    if (nd) check(nc_inq_vardimid(id_, var, d.data()), "variable dimensions");
    return d;
  }
  std::string dim_name(int dim) const {
    char buf[NC_MAX_NAME + 1] = {};
    check(nc_inq_dimname(id_, dim, buf), "dimension name");
    return buf;
  }
  std::size_t dim_len(int dim) const {
    std::size_t n = 0;
    check(nc_inq_dimlen(id_, dim, &n), "dimension length");
    return n;
  }
  std::vector<double> read_all(int var, const std::string& name) const {
    std::size_t n = 1;
    for (int d : dims(var)) n *= dim_len(d);
    std::vector<double> x(n);
    check(nc_get_var_double(id_, var, x.data()), "reading variable " + name);
    return x;
  }

 private:
  std::string file_;
  int id_ = -1;
};

//! The first of the names that exists as a variable.
std::optional<std::pair<std::string, int>> find_var(const NcFile& nc,
                                                    std::initializer_list<const char*> names) {
  for (const char* n : names)
    if (auto v = nc.var(n)) return std::make_pair(std::string(n), *v);
  return std::nullopt;
}

//! [s] Unix times of the values of a time coordinate with CF units.
std::vector<double> unix_times(const NcFile& nc, int var, const std::string& name) {
  const std::vector<double> raw = nc.read_all(var, name);
  const std::string units = nc.att_text(var, "units");
  const auto since = units.find(" since ");
  if (since == std::string::npos)
    throw InputError(fmt::format("{}: variable {}: units '{}' are not '<unit> since <date>'",
                                 nc.file(), name, units));
  const std::string unit = units.substr(0, since);
  double scale = 0.0;
  if (unit == "seconds" || unit == "second" || unit == "s")
    scale = 1.0;
  else if (unit == "minutes" || unit == "minute")
    scale = 60.0;
  else if (unit == "hours" || unit == "hour" || unit == "h")
    scale = 3600.0;
  else if (unit == "days" || unit == "day")
    scale = 86400.0;
  else
    throw InputError(fmt::format("{}: variable {}: time unit '{}' (expected seconds, minutes, "
                                 "hours or days)",
                                 nc.file(), name, unit));
  std::string ref = units.substr(since + 7);
  // "1900-01-01 00:00:00.0" -> parse_iso8601 accepts a space; drop fractions and zones.
  if (const auto dot = ref.find('.'); dot != std::string::npos) ref = ref.substr(0, dot);
  while (!ref.empty() && (ref.back() == ' ' || ref.back() == 'Z')) ref.pop_back();
  double t0 = 0.0;
  try {
    t0 = parse_iso8601(ref);
  } catch (const std::exception&) {
    throw InputError(
        fmt::format("{}: variable {}: cannot read the reference date '{}'", nc.file(), name, ref));
  }
  std::vector<double> t(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) t[i] = t0 + raw[i] * scale;
  return t;
}

}  // namespace

void read_netcdf_file(const std::string& file, GridDataset::Builder& b) {
  const NcFile nc(file);
  const auto lat = find_var(nc, {"latitude", "lat"});
  const auto lon = find_var(nc, {"longitude", "lon"});
  if (!lat || !lon)
    throw InputError(fmt::format("{}: no latitude/longitude coordinate variables", file));
  const std::vector<double> la = nc.read_all(lat->second, lat->first);
  const std::vector<double> lo = nc.read_all(lon->second, lon->first);
  if (la.size() < 2 || lo.size() < 2)
    throw InputError(fmt::format("{}: a grid of {} x {} points is too small (at least 2 x 2)",
                                 file, lo.size(), la.size()));
  // A regular grid: constant steps.
  auto regular = [&](const std::vector<double>& x, const std::string& name) {
    const double step = (x.back() - x.front()) / static_cast<double>(x.size() - 1);
    for (std::size_t i = 1; i < x.size(); ++i)
      if (std::fabs((x[i] - x[i - 1]) - step) > 1e-4 * std::max(1.0, std::fabs(step)))
        throw InputError(fmt::format("{}: variable {}: the grid is not regular (step {:g} deg "
                                     "between {:g} and {:g}, {:g} elsewhere): only regular "
                                     "latitude/longitude grids are supported",
                                     file, name, x[i] - x[i - 1], x[i - 1], x[i], step));
  };
  regular(la, lat->first);
  regular(lo, lon->first);
  RawGrid g;
  g.ni = static_cast<int>(lo.size());
  g.nj = static_cast<int>(la.size());
  g.lat_first = la.front();
  g.lat_last = la.back();
  g.lon_first = lo.front();
  g.lon_last = lo.back();
  g.i_negative = lo.back() < lo.front();

  const auto tv = find_var(nc, {"valid_time", "time"});
  if (!tv) throw InputError(fmt::format("{}: no valid_time (or time) coordinate variable", file));
  const std::vector<double> times = unix_times(nc, tv->second, tv->first);
  std::vector<double> levels_Pa;
  const auto lv = find_var(nc, {"pressure_level", "level", "isobaricInhPa", "plev"});
  if (lv) {
    const std::vector<double> raw = nc.read_all(lv->second, lv->first);
    const std::string units = nc.att_text(lv->second, "units");
    const double f = units == "Pa" ? 1.0 : 100.0;
    for (double x : raw) levels_Pa.push_back(x * f);
  }
  std::vector<double> numbers;
  if (const auto nv = find_var(nc, {"number"})) numbers = nc.read_all(nv->second, "number");

  struct Spec {
    const char* name;
    GridVar var;
    double scale;
    bool needs_level;
  };
  const Spec specs[] = {
      {"z", GridVar::Gh, 1.0 / constants::kG0, true}, {"gh", GridVar::Gh, 1.0, true},
      {"t", GridVar::T, 1.0, true},                   {"u", GridVar::U, 1.0, true},
      {"v", GridVar::V, 1.0, true},                   {"z", GridVar::Orog, 1.0 / constants::kG0, false},
      {"sp", GridVar::Sp, 1.0, false},                {"t2m", GridVar::T2, 1.0, false},
      {"skt", GridVar::Tskin, 1.0, false},            {"u10", GridVar::U10, 1.0, false},
      {"v10", GridVar::V10, 1.0, false},
  };
  const std::size_t npt = la.size() * lo.size();
  std::vector<double> buf(npt);
  for (const Spec& s : specs) {
    const auto id = nc.var(s.name);
    if (!id) continue;
    const std::vector<int> dims = nc.dims(*id);
    // Roles of the dimensions.
    int d_time = -1, d_level = -1, d_number = -1, d_lat = -1, d_lon = -1;
    for (std::size_t k = 0; k < dims.size(); ++k) {
      const std::string n = nc.dim_name(dims[k]);
      const int kk = static_cast<int>(k);
      if (n == tv->first) d_time = kk;
      else if (lv && n == lv->first) d_level = kk;
      else if (n == "number") d_number = kk;
      else if (n == lat->first) d_lat = kk;
      else if (n == lon->first) d_lon = kk;
      else if (nc.dim_len(dims[k]) != 1)
        throw InputError(fmt::format("{}: variable {}: unexpected dimension '{}' of length {}",
                                     file, s.name, n, nc.dim_len(dims[k])));
    }
    if ((d_level >= 0) != s.needs_level) continue;  // z: isobaric or surface
    if (d_lat < 0 || d_lon < 0 || d_lon != static_cast<int>(dims.size()) - 1 || d_lat != d_lon - 1)
      throw InputError(fmt::format("{}: variable {}: expected (..., {}, {}) as the last "
                                   "dimensions",
                                   file, s.name, lat->first, lon->first));
    const double sf = nc.att_double(*id, "scale_factor").value_or(1.0);
    const double ao = nc.att_double(*id, "add_offset").value_or(0.0);
    const auto fill = nc.att_double(*id, "_FillValue");
    const auto miss = nc.att_double(*id, "missing_value");
    const std::size_t nt = d_time >= 0 ? nc.dim_len(dims[static_cast<std::size_t>(d_time)]) : 1;
    const std::size_t nl = d_level >= 0 ? nc.dim_len(dims[static_cast<std::size_t>(d_level)]) : 1;
    const std::size_t nm = d_number >= 0 ? nc.dim_len(dims[static_cast<std::size_t>(d_number)]) : 1;
    if (d_time < 0 && times.size() != 1)
      throw InputError(fmt::format("{}: variable {} has no time dimension", file, s.name));
    for (std::size_t it = 0; it < nt; ++it)
      for (std::size_t im = 0; im < nm; ++im)
        for (std::size_t il = 0; il < nl; ++il) {
          std::vector<std::size_t> start(dims.size(), 0), count(dims.size(), 1);
          if (d_time >= 0) start[static_cast<std::size_t>(d_time)] = it;
          if (d_number >= 0) start[static_cast<std::size_t>(d_number)] = im;
          if (d_level >= 0) start[static_cast<std::size_t>(d_level)] = il;
          count[static_cast<std::size_t>(d_lat)] = la.size();
          count[static_cast<std::size_t>(d_lon)] = lo.size();
          nc.check(nc_get_vara_double(nc.id(), *id, start.data(), count.data(), buf.data()),
                   std::string("reading variable ") + s.name);
          for (double& x : buf) {
            if ((fill && x == *fill) || (miss && x == *miss))
              x = std::numeric_limits<double>::quiet_NaN();
            else
              x = (x * sf + ao) * s.scale;
          }
          const int member = d_number >= 0 ? static_cast<int>(numbers.at(im))
                             : numbers.size() == 1 ? static_cast<int>(numbers[0])
                                                   : 0;
          const double p = d_level >= 0 ? levels_Pa.at(il) : 0.0;
          b.add(fmt::format("{} variable {}", file, s.name), g, member, times.at(it), s.var, p,
                buf.data(), false, 0.0, std::numeric_limits<double>::quiet_NaN());
        }
  }
}

}  // namespace sabat::atmosphere
