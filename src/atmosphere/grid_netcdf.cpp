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

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "grid_builder.hpp"
#include "grid_readers.hpp"
#include "sabat/core/constants.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"

#include <sys/stat.h>

namespace sabat::atmosphere {

namespace {

// A coordinate (latitude, longitude, time, level, number) of more values
// than this is corrupt: 10^5 is a 0.0036-degree global grid.
constexpr std::size_t kMaxCoordinateValues = 100000;

//! The header of a classic-format file (CDF1, CDF2, CDF5: "CDF" and the
//! version byte 1, 2 or 5), walked before netcdf-c reads it, by the layout
//! of the NetCDF classic format specification (NetCDF User's Guide,
//! "File Format Specifications"): every count, name length and attribute
//! length must fit in the bytes that are left, every name in NC_MAX_NAME,
//! every type and dimension id be one the file defines. netcdf-c 4.9.0
//! allocates what a corrupt header declares and copies names of any length
//! (tests/fuzz/regressions/netcdf/); a header that fails here is an input
//! error naming the byte offset. Other files (HDF5-based NetCDF-4) are left
//! to netcdf-c.
// Long function: the classic format's header walked in its specification's order (dimensions,
// attributes, variables), each field bounded before use
void check_classic_header(const std::string& file) {
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (!f) return;  // nc_open says why
  struct Closer {
    std::FILE* f;
    ~Closer() { std::fclose(f); }
  } closer{f};
  struct stat st {};
  if (::fstat(fileno(f), &st) != 0) return;
  const auto size = static_cast<std::uint64_t>(st.st_size);
  unsigned char magic[4] = {};
  if (std::fread(magic, 1, 4, f) != 4 || std::memcmp(magic, "CDF", 3) != 0) return;
  const int version = magic[3];
  if (version != 1 && version != 2 && version != 5) return;  // nc_open refuses it
  const unsigned w = version == 5 ? 8 : 4;                   // NON_NEG width
  std::uint64_t at = 4;
  auto fail = [&](const std::string& what) {
    throw InputError(fmt::format("{}: corrupt NetCDF header at byte {}: {}", file, at, what));
  };
  auto left = [&] { return size > at ? size - at : 0; };
  auto read_uint = [&](unsigned n, const char* what) -> std::uint64_t {
    unsigned char b[8] = {};
    if (left() < n || std::fread(b, 1, n, f) != n)
      fail(fmt::format("the file ends inside the header (reading {}; {} bytes)", what, size));
    std::uint64_t x = 0;
    for (unsigned i = 0; i < n; ++i) x = x << 8 | b[i];  // big-endian
    at += n;
    return x;
  };
  auto skip = [&](std::uint64_t n, const char* what) {
    if (n > left())
      fail(fmt::format("{} of {} bytes, but only {} bytes are left in the file", what, n, left()));
    if (std::fseek(f, static_cast<long>(at + n), SEEK_SET) != 0) fail("cannot seek");
    at += n;
  };
  auto pad4 = [](std::uint64_t x) { return (x + 3) / 4 * 4; };
  // The list tags of the specification.
  constexpr std::uint64_t kDimensionTag = 10, kVariableTag = 11, kAttributeTag = 12;
  auto count = [&](const char* what, std::uint64_t min_bytes_each) {
    const std::uint64_t n = read_uint(w, what);
    if (n > left() / min_bytes_each)
      fail(fmt::format("{} {}, but each takes at least {} bytes and {} are left", n, what,
                       min_bytes_each, left()));
    return n;
  };
  auto name = [&](const char* what) {
    const std::uint64_t n = read_uint(w, what);
    if (n == 0 || n > NC_MAX_NAME)
      fail(fmt::format("a {} of {} characters (expected 1 to {})", what, n, NC_MAX_NAME));
    skip(pad4(n), what);
  };
  auto type_size = [&](std::uint64_t t) -> std::uint64_t {
    switch (t) {
      case NC_BYTE:
      case NC_CHAR:
        return 1;
      case NC_SHORT:
        return 2;
      case NC_INT:
      case NC_FLOAT:
        return 4;
      case NC_DOUBLE:
        return 8;
      default:
        break;
    }
    if (version == 5) switch (t) {
        case NC_UBYTE:
          return 1;
        case NC_USHORT:
          return 2;
        case NC_UINT:
          return 4;
        case NC_INT64:
        case NC_UINT64:
          return 8;
        default:
          break;
      }
    fail(fmt::format("type {} is not a type of the CDF-{} format", t, version));
    return 0;
  };
  // ABSENT (ZERO ZERO) or the tag and a count of elements.
  auto list = [&](std::uint64_t tag, const char* what, std::uint64_t min_bytes_each) {
    const std::uint64_t t = read_uint(4, what);
    if (t == 0) {
      if (read_uint(w, what) != 0) fail(fmt::format("an absent {} with a nonzero count", what));
      return std::uint64_t{0};
    }
    if (t != tag) fail(fmt::format("tag {} where the {} (tag {}) begins", t, what, tag));
    return count(what, min_bytes_each);
  };
  auto attributes = [&](const char* what) {
    const std::uint64_t n = list(kAttributeTag, what, 2 * w + 8);
    for (std::uint64_t a = 0; a < n; ++a) {
      name("attribute name");
      const std::uint64_t ts = type_size(read_uint(4, "attribute type"));
      const std::uint64_t len = read_uint(w, "attribute length");
      if (len > left() / ts)
        fail(fmt::format("an attribute of {} values of {} bytes, but {} bytes are left", len, ts,
                         left()));
      skip(pad4(len * ts), "attribute values");
    }
  };
  read_uint(w, "the number of records");
  const std::uint64_t ndims = list(kDimensionTag, "dimension list", 2 * w + 4);
  for (std::uint64_t d = 0; d < ndims; ++d) {
    name("dimension name");
    read_uint(w, "dimension length");
  }
  attributes("global attribute list");
  const std::uint64_t nvars = list(kVariableTag, "variable list", 4 * w + 12);
  for (std::uint64_t v = 0; v < nvars; ++v) {
    name("variable name");
    const std::uint64_t nd = count("dimension ids", w);
    if (nd > NC_MAX_VAR_DIMS)
      fail(fmt::format("a variable of {} dimensions (at most {})", nd, NC_MAX_VAR_DIMS));
    for (std::uint64_t k = 0; k < nd; ++k)
      if (const std::uint64_t id = read_uint(w, "dimension id"); id >= ndims)
        fail(fmt::format("dimension id {}, but the file defines {} dimensions", id, ndims));
    attributes("variable attribute list");
    type_size(read_uint(4, "variable type"));
    read_uint(w, "variable size");
    read_uint(version == 1 ? 4 : 8, "variable offset");
  }
}

class NcFile {
 public:
  explicit NcFile(const std::string& file) : file_(file) {
    // netcdf-c copies a name of any length into the caller's buffer, and a
    // corrupt classic header's name can be longer than NC_MAX_NAME: the
    // buffers are as long as the file. (netcdf-c 4.9.0 can still copy more
    // than that from a corrupt header: tests/fuzz/open-findings/netcdf/.)
    struct stat st {};
    name_cap_ = NC_MAX_NAME + 1;
    if (::stat(file.c_str(), &st) == 0 && st.st_size > 0)
      name_cap_ = std::max<std::size_t>(name_cap_, static_cast<std::size_t>(st.st_size) + 1);
    check_classic_header(file);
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
  //! A text attribute, NC_CHAR or NC_STRING (as xarray's h5netcdf engine
  //! writes them); "" when absent.
  std::string att_text(int var, const char* name) const {
    nc_type type = NC_NAT;
    std::size_t len = 0;
    if (nc_inq_att(id_, var, name, &type, &len) != NC_NOERR) return {};
    std::string s;
    if (type == NC_CHAR) {
      s.assign(len, '\0');
      if (len && nc_get_att_text(id_, var, name, s.data()) != NC_NOERR) return {};
    } else if (type == NC_STRING) {
      std::vector<char*> v(len, nullptr);
      if (len && nc_get_att_string(id_, var, name, v.data()) == NC_NOERR) {
        for (char* x : v) s += x ? x : "";
        nc_free_string(len, v.data());
      }
    } else {
      throw InputError(fmt::format("{}: variable {}: attribute {} is not text (expected a string)",
                                   file_, var_name(var), name));
    }
    while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
    return s;
  }
  //! A numeric attribute of one value; nullopt when absent; an InputError
  //! when it is text or holds several values (it would be ignored otherwise).
  std::optional<double> att_double(int var, const char* name) const {
    nc_type type = NC_NAT;
    std::size_t len = 0;
    if (nc_inq_att(id_, var, name, &type, &len) != NC_NOERR) return std::nullopt;
    if (type == NC_CHAR || type == NC_STRING || len != 1)
      throw InputError(fmt::format(
          "{}: variable {}: attribute {} is {} ('{}'), expected one number", file_, var_name(var),
          name,
          len != 1 && type != NC_CHAR && type != NC_STRING ? fmt::format("{} values", len)
                                                           : std::string("text"),
          quote_input(type == NC_CHAR || type == NC_STRING ? att_text(var, name) : std::string())));
    double x = 0;
    check(nc_get_att_double(id_, var, name, &x), std::string("attribute ") + name);
    if (!std::isfinite(x))
      throw InputError(fmt::format("{}: variable {}: attribute {} is {} (expected a finite number)",
                                   file_, var_name(var), name, x));
    return x;
  }
  std::string var_name(int var) const {
    std::string buf(name_cap_, '\0');
    if (var == NC_GLOBAL || nc_inq_varname(id_, var, buf.data()) != NC_NOERR) return "(global)";
    return buf.c_str();
  }
  //! A buffer for netcdf-c's name queries (name_buffer().data()).
  std::string name_buffer() const { return std::string(name_cap_, '\0'); }
  std::vector<int> dims(int var) const {
    int nd = 0;
    check(nc_inq_varndims(id_, var, &nd), "variable dimensions");
    std::vector<int> d(static_cast<std::size_t>(nd));
    if (nd) check(nc_inq_vardimid(id_, var, d.data()), "variable dimensions");
    return d;
  }
  std::string dim_name(int dim) const {
    std::string buf = name_buffer();
    check(nc_inq_dimname(id_, dim, buf.data()), "dimension name");
    return buf.c_str();
  }
  std::size_t dim_len(int dim) const {
    std::size_t n = 0;
    check(nc_inq_dimlen(id_, dim, &n), "dimension length");
    return n;
  }
  std::vector<double> read_all(int var, const std::string& name) const {
    std::size_t n = 1;
    for (int d : dims(var)) {
      n *= dim_len(d);
      if (n > kMaxCoordinateValues)
        throw InputError(fmt::format("{}: variable {} has more than {} values: not a coordinate",
                                     file_, name, kMaxCoordinateValues));
    }
    std::vector<double> x(n);
    check(nc_get_var_double(id_, var, x.data()), "reading variable " + name);
    return x;
  }

 private:
  std::string file_;
  int id_ = -1;
  std::size_t name_cap_ = NC_MAX_NAME + 1;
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
  for (double x : raw)
    if (!std::isfinite(x))
      throw InputError(
          fmt::format("{}: variable {} holds {} (expected finite times)", nc.file(), name, x));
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
    throw InputError(
        fmt::format("{}: variable {}: time unit '{}' (expected seconds, minutes, "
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

//! value_SI = file_value * mult + add for a variable's CF `units`.
struct UnitConversion {
  double mult = 1.0, add = 0.0;
};

bool one_of(const std::string& u, std::initializer_list<const char*> names) {
  for (const char* n : names)
    if (u == n) return true;
  return false;
}

//! The conversion of a variable's units into sabat's (gh in gpm, T in K,
//! winds in m/s, sp in Pa); an empty `units` is the ERA5 unit (z in
//! m^2/s^2, the rest SI). Other units are refused, naming them.
UnitConversion conversion(const NcFile& nc, const std::string& var, GridVar v,
                          const std::string& units) {
  static const std::initializer_list<const char*> kGeopotential = {
      "m**2 s**-2", "m2 s-2", "m^2/s^2", "m2/s2",   "m^2 s^-2",
      "m**2/s**2",  "J kg-1", "J/kg",    "J kg**-1"};
  static const std::initializer_list<const char*> kHeight = {"gpm", "m", "meters", "metres"};
  auto refuse = [&](const char* expected) -> UnitConversion {
    throw InputError(fmt::format("{}: variable {}: units '{}' are not supported (expected {})",
                                 nc.file(), var, quote_input(units), expected));
  };
  switch (v) {
    case GridVar::Gh:
    case GridVar::Orog:
      if ((units.empty() && var == "z") || one_of(units, kGeopotential))
        return {1.0 / constants::kG0, 0.0};
      if (units.empty() || one_of(units, kHeight)) return {1.0, 0.0};
      if (units == "dam") return {10.0, 0.0};
      return refuse("m**2 s**-2 for geopotential, gpm or m for geopotential height");
    case GridVar::T:
    case GridVar::T2:
    case GridVar::Tskin:
      if (units.empty() || one_of(units, {"K", "kelvin", "Kelvin", "degK", "degrees_K"}))
        return {1.0, 0.0};
      if (one_of(units, {"degC", "Celsius", "celsius", "degree_Celsius", "degrees_Celsius", "C",
                         "deg_C", "\u00b0C"}))
        return {1.0, 273.15};
      return refuse("K or degC");
    case GridVar::U:
    case GridVar::V:
    case GridVar::U10:
    case GridVar::V10:
      if (units.empty() || one_of(units, {"m s**-1", "m/s", "m s-1", "m s^-1", "m.s-1",
                                          "meters/second", "metres/second", "m sec-1"}))
        return {1.0, 0.0};
      if (one_of(units, {"knots", "knot", "kt", "kts"})) return {0.514444, 0.0};
      return refuse("m s**-1 or knots");
    case GridVar::Sp:
      if (units.empty() || one_of(units, {"Pa", "pascal", "pascals"})) return {1.0, 0.0};
      if (one_of(units, {"hPa", "mbar", "millibars", "millibar", "mb"})) return {100.0, 0.0};
      return refuse("Pa or hPa");
    default:
      return {1.0, 0.0};
  }
}

//! [Pa] per unit of a pressure-level coordinate.
double level_factor(const NcFile& nc, const std::string& var, const std::string& units) {
  if (units.empty() ||
      one_of(units, {"hPa", "millibars", "millibar", "mbar", "mb", "hectopascal", "hectopascals"}))
    return 100.0;
  if (one_of(units, {"Pa", "pascal", "pascals"})) return 1.0;
  throw InputError(
      fmt::format("{}: variable {}: level units '{}' are not supported (expected hPa "
                  "or Pa)",
                  nc.file(), var, quote_input(units)));
}

//! A classic-format file (CDF1, CDF2, CDF5) shorter than its header says:
//! netcdf-c would read the missing tail as zeros (fill values). The size
//! the header implies is at least the header's own bytes (the format's
//! layout, names and attribute values padded to 4 bytes) plus every
//! variable's data (each padded to 4 bytes; the records numrecs times).
// Long function: one sum over the header's layout and every variable's padded data, in the
// specification's order
void check_classic_size(const NcFile& nc) {
  int fmt_id = 0;
  if (nc_inq_format(nc.id(), &fmt_id) != NC_NOERR) return;
  if (fmt_id != NC_FORMAT_CLASSIC && fmt_id != NC_FORMAT_64BIT_OFFSET && fmt_id != NC_FORMAT_CDF5)
    return;
  const bool cdf5 = fmt_id == NC_FORMAT_CDF5;
  const std::uint64_t w = cdf5 ? 8 : 4;  // NON_NEG width
  const std::uint64_t begin_w = fmt_id == NC_FORMAT_CLASSIC ? 4 : 8;
  auto pad4 = [](std::uint64_t x) { return (x + 3) / 4 * 4; };
  auto type_size = [](nc_type t) -> std::uint64_t {
    switch (t) {
      case NC_BYTE:
      case NC_CHAR:
      case NC_UBYTE:
        return 1;
      case NC_SHORT:
      case NC_USHORT:
        return 2;
      case NC_INT:
      case NC_UINT:
      case NC_FLOAT:
        return 4;
      default:
        return 8;
    }
  };
  auto name_size = [&](const char* n) { return w + pad4(std::strlen(n)); };
  const int id = nc.id();
  int ndims = 0, nvars = 0, ngatts = 0, unlim = -1;
  if (nc_inq(id, &ndims, &nvars, &ngatts, &unlim) != NC_NOERR) return;
  std::uint64_t header = 4 + w;  // magic, numrecs
  auto att_list = [&](int var, int natts) {
    std::uint64_t b = 4 + w;
    for (int a = 0; a < natts; ++a) {
      std::string name = nc.name_buffer();
      nc_type t = NC_NAT;
      std::size_t len = 0;
      if (nc_inq_attname(id, var, a, name.data()) != NC_NOERR ||
          nc_inq_att(id, var, name.c_str(), &t, &len) != NC_NOERR)
        return b;
      b += name_size(name.c_str()) + 4 + w + pad4(len * type_size(t));
    }
    return b;
  };
  header += 4 + w;
  for (int d = 0; d < ndims; ++d) {
    std::string name = nc.name_buffer();
    if (nc_inq_dimname(id, d, name.data()) != NC_NOERR) return;
    header += name_size(name.c_str()) + w;
  }
  header += att_list(NC_GLOBAL, ngatts);
  header += 4 + w;
  std::size_t numrecs = 0;
  if (unlim >= 0 && nc_inq_dimlen(id, unlim, &numrecs) != NC_NOERR) return;
  std::uint64_t fixed = 0, recsize = 0;
  int n_rec_vars = 0;
  for (int v = 0; v < nvars; ++v) {
    std::string name = nc.name_buffer();
    nc_type t = NC_NAT;
    int nd = 0, natts = 0;
    if (nc_inq_varndims(id, v, &nd) != NC_NOERR || nd < 0 || nd > NC_MAX_VAR_DIMS) return;
    int dimids[NC_MAX_VAR_DIMS] = {};
    if (nc_inq_var(id, v, name.data(), &t, &nd, dimids, &natts) != NC_NOERR) return;
    header += name_size(name.c_str()) + w + static_cast<std::uint64_t>(nd) * w +
              att_list(v, natts) + 4 + w + begin_w;
    std::uint64_t n = type_size(t);
    bool record = false;
    for (int k = 0; k < nd; ++k) {
      if (dimids[k] == unlim) {
        record = true;
        continue;
      }
      std::size_t len = 0;
      if (nc_inq_dimlen(id, dimids[k], &len) != NC_NOERR) return;
      n = len > 0 && n > (std::uint64_t{1} << 60) / len ? (std::uint64_t{1} << 60) : n * len;
    }
    if (record) {
      recsize = std::min<std::uint64_t>(recsize + pad4(n), std::uint64_t{1} << 61);
      ++n_rec_vars;
    } else {
      fixed = std::min<std::uint64_t>(fixed + pad4(n), std::uint64_t{1} << 61);
    }
  }
  // In long double: a corrupt header's counts must not wrap around.
  const long double want_ld = static_cast<long double>(header) + static_cast<long double>(fixed) +
                              static_cast<long double>(numrecs) * static_cast<long double>(recsize);
  const std::uint64_t want = want_ld > 1.8e19L ? UINT64_MAX : static_cast<std::uint64_t>(want_ld);
  struct stat st {};
  if (::stat(nc.file().c_str(), &st) != 0) return;
  const auto have = static_cast<std::uint64_t>(st.st_size);
  // A single record variable's records are not padded: allow 3 bytes a record.
  const std::uint64_t slack = n_rec_vars == 1 ? 3 * static_cast<std::uint64_t>(numrecs) : 0;
  if (have + slack < want)
    throw InputError(
        fmt::format("{}: the file is truncated: its header describes at least {} "
                    "bytes, the file has {} (an interrupted download?)",
                    nc.file(), want, have));
}

}  // namespace

// Long function: a linear sequence: grid, units, the roles of the dimensions, each variable's
// slices into the builder
void read_netcdf_file(const std::string& file, GridDataset::Builder& b) {
  const NcFile nc(file);
  check_classic_size(nc);
  const auto lat = find_var(nc, {"latitude", "lat"});
  const auto lon = find_var(nc, {"longitude", "lon"});
  if (!lat || !lon)
    throw InputError(fmt::format("{}: no latitude/longitude coordinate variables", file));
  const std::vector<double> la = nc.read_all(lat->second, lat->first);
  const std::vector<double> lo = nc.read_all(lon->second, lon->first);
  for (const auto* c : {&la, &lo})
    for (double x : *c)
      if (!std::isfinite(x) || std::fabs(x) > 720.0)
        throw InputError(fmt::format("{}: variable {} holds {} (expected degrees)", file,
                                     c == &la ? lat->first : lon->first, x));
  if (la.size() < 2 || lo.size() < 2)
    throw InputError(fmt::format("{}: a grid of {} x {} points is too small (at least 2 x 2)", file,
                                 lo.size(), la.size()));
  // A regular grid: constant steps.
  auto regular = [&](const std::vector<double>& x, const std::string& name) {
    const double step = (x.back() - x.front()) / static_cast<double>(x.size() - 1);
    for (std::size_t i = 1; i < x.size(); ++i)
      if (std::fabs((x[i] - x[i - 1]) - step) > 1e-4 * std::max(1.0, std::fabs(step)))
        throw InputError(
            fmt::format("{}: variable {}: the grid is not regular (step {:g} deg "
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
    const double f = level_factor(nc, lv->first, nc.att_text(lv->second, "units"));
    for (double x : raw) levels_Pa.push_back(x * f);
  }
  std::vector<double> numbers;
  if (const auto nv = find_var(nc, {"number"})) numbers = nc.read_all(nv->second, "number");
  for (double x : numbers)
    if (!(x >= 0.0 && x <= 100000.0 && x == std::floor(x)))
      throw InputError(
          fmt::format("{}: variable number holds {} (expected ensemble member "
                      "numbers 0, 1, 2, ...)",
                      file, x));

  struct Spec {
    const char* name;
    GridVar var;
    bool needs_level;
  };
  // Units: from each variable's `units` (conversion()).
  const Spec specs[] = {
      {"z", GridVar::Gh, true},     {"gh", GridVar::Gh, true},    {"t", GridVar::T, true},
      {"u", GridVar::U, true},      {"v", GridVar::V, true},      {"z", GridVar::Orog, false},
      {"sp", GridVar::Sp, false},   {"t2m", GridVar::T2, false},  {"skt", GridVar::Tskin, false},
      {"u10", GridVar::U10, false}, {"v10", GridVar::V10, false},
  };
  const std::size_t npt = la.size() * lo.size();
  if (npt > 50000000)
    throw InputError(
        fmt::format("{}: a grid of {} x {} points is larger than sabat reads (at most "
                    "5e7 points; cut a region)",
                    file, lo.size(), la.size()));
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
      if (n == tv->first)
        d_time = kk;
      else if (lv && n == lv->first)
        d_level = kk;
      else if (n == "number")
        d_number = kk;
      else if (n == lat->first)
        d_lat = kk;
      else if (n == lon->first)
        d_lon = kk;
      else if (nc.dim_len(dims[k]) != 1)
        throw InputError(fmt::format("{}: variable {}: unexpected dimension '{}' of length {}",
                                     file, s.name, n, nc.dim_len(dims[k])));
    }
    if ((d_level >= 0) != s.needs_level) continue;  // z: isobaric or surface
    if (d_lat < 0 || d_lon < 0 || d_lon != static_cast<int>(dims.size()) - 1 || d_lat != d_lon - 1)
      throw InputError(
          fmt::format("{}: variable {}: expected (..., {}, {}) as the last "
                      "dimensions",
                      file, s.name, lat->first, lon->first));
    if (d_number >= 0 && numbers.size() != nc.dim_len(dims[static_cast<std::size_t>(d_number)]))
      throw InputError(fmt::format(
          "{}: variable {}: its dimension 'number' has {} members but the coordinate variable "
          "'number' {}: the member numbers are unknown",
          file, s.name, nc.dim_len(dims[static_cast<std::size_t>(d_number)]),
          numbers.empty() ? std::string("is missing")
                          : fmt::format("holds {} values", numbers.size())));
    if (d_level >= 0 && levels_Pa.size() != nc.dim_len(dims[static_cast<std::size_t>(d_level)]))
      throw InputError(
          fmt::format("{}: variable {}: its level dimension has {} levels, the "
                      "coordinate variable {} {}",
                      file, s.name, nc.dim_len(dims[static_cast<std::size_t>(d_level)]), lv->first,
                      levels_Pa.size()));
    if (d_time >= 0 && times.size() != nc.dim_len(dims[static_cast<std::size_t>(d_time)]))
      throw InputError(
          fmt::format("{}: variable {}: its time dimension has {} values, the "
                      "coordinate variable {} {}",
                      file, s.name, nc.dim_len(dims[static_cast<std::size_t>(d_time)]), tv->first,
                      times.size()));
    const UnitConversion uc = conversion(nc, s.name, s.var, nc.att_text(*id, "units"));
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
          const int member = d_number >= 0         ? static_cast<int>(numbers.at(im))
                             : numbers.size() == 1 ? static_cast<int>(numbers[0])
                                                   : 0;
          const double p = d_level >= 0 ? levels_Pa.at(il) : 0.0;
          // The sliding window (docs/gridded-weather.md, "Memory"): a slab
          // reads only its own time slices; the index reads no values.
          if (!b.wants(member, times.at(it), s.var)) continue;
          if (b.header_only) {
            b.add(fmt::format("{} variable {}", file, s.name), g, member, times.at(it), s.var, p,
                  nullptr, false, 0.0, std::numeric_limits<double>::quiet_NaN());
            continue;
          }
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
              x = (x * sf + ao) * uc.mult + uc.add;
          }
          b.add(fmt::format("{} variable {}", file, s.name), g, member, times.at(it), s.var, p,
                buf.data(), false, 0.0, std::numeric_limits<double>::quiet_NaN());
        }
  }
}

}  // namespace sabat::atmosphere
