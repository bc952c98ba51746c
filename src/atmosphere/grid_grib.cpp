// GRIB editions 1 and 2 through ecCodes: the fields of grid.hpp, on
// regular latitude/longitude grids. Every message is decoded by ecCodes (no
// hand-written GRIB decoding); the fields sabat does not use are skipped
// without decoding their values.
#include <eccodes.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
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

//! What ecCodes' assertion handler throws: by default ecCodes calls abort()
//! on an internal assertion (a corrupt message can trip one); this handler
//! turns it into an exception that read_grib_file reports as an input
//! error naming the file and the message. ecCodes (C) leaves the handle's
//! memory to the caller: what it held is lost, a corrupt file costs a few kB.
class EccodesAssertion : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

void on_eccodes_assertion(const char* message) {
  throw EccodesAssertion(message ? message : "ecCodes assertion failed");
}

void install_assertion_handler() {
  static std::once_flag once;
  std::call_once(once, [] { codes_set_codes_assertion_failed_proc(&on_eccodes_assertion); });
}

}  // namespace

}  // namespace sabat::atmosphere

// Under LeakSanitizer (the sanitizer and fuzz builds): what ecCodes had
// allocated inside a decode that its assertion handler left by the
// exception above is lost by design (tens of kB per corrupt message);
// those allocations, and only those (their stacks are in libeccodes), are
// not reported as leaks. Nor are LLVM's OpenMP runtime's (libomp, the clang
// builds): it keeps a few kB of per-thread state of its worker threads, which
// are still alive at exit, and never frees them (an allocation of libomp
// itself, reached from no sabat code).
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SABAT_LSAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define SABAT_LSAN 1
#endif
#ifdef SABAT_LSAN
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libeccodes.so\nleak:libomp.so\n";
}
#endif

namespace sabat::atmosphere {

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
struct HandleDeleter {
  void operator()(codes_handle* h) const { codes_handle_delete(h); }
};

std::string get_string(codes_handle* h, const char* key) {
  char buf[128] = {};
  std::size_t len = sizeof buf;
  if (codes_get_string(h, key, buf, &len) != CODES_SUCCESS) return {};
  return std::string(buf);
}

std::optional<long> get_long(codes_handle* h, const char* key) {
  long v = 0;
  if (codes_get_long(h, key, &v) != CODES_SUCCESS) return std::nullopt;
  return v;
}

std::optional<double> get_double(codes_handle* h, const char* key) {
  double v = 0;
  if (codes_get_double(h, key, &v) != CODES_SUCCESS) return std::nullopt;
  return v;
}

//! Which field a message is (nullopt: not used). p_Pa set for isobaric ones;
//! scale multiplies the values (z -> gpm).
std::optional<GridVar> classify(const std::string& name, const std::string& level_type, long level,
                                double& p_Pa, double& scale, bool& wanted_elsewhere) {
  scale = 1.0;
  p_Pa = 0.0;
  wanted_elsewhere = false;
  const bool iso = level_type == "isobaricInhPa" || level_type == "isobaricInPa";
  if (iso) {
    p_Pa = level_type == "isobaricInhPa" ? static_cast<double>(level) * 100.0
                                         : static_cast<double>(level);
    if (name == "gh") return GridVar::Gh;
    if (name == "z") {
      scale = 1.0 / constants::kG0;
      return GridVar::Gh;
    }
    if (name == "t") return GridVar::T;
    if (name == "u") return GridVar::U;
    if (name == "v") return GridVar::V;
    return std::nullopt;
  }
  if (level_type == "surface") {
    if (name == "orog") return GridVar::Orog;
    if (name == "z") {
      scale = 1.0 / constants::kG0;
      return GridVar::Orog;
    }
    if (name == "sp") return GridVar::Sp;
    if (name == "t" || name == "skt") return GridVar::Tskin;
    if (name == "uswrf") return GridVar::SwUp;
    if (name == "dswrf") return GridVar::SwDn;
    return std::nullopt;
  }
  if (level_type == "heightAboveGround") {
    if (name == "2t" && level == 2) return GridVar::T2;
    if (name == "10u" && level == 10) return GridVar::U10;
    if (name == "10v" && level == 10) return GridVar::V10;
    return std::nullopt;
  }
  if (level_type == "nominalTop") {
    if (name == "ulwrf") return GridVar::Olr;
    return std::nullopt;
  }
  // Model-level, isentropic, sigma, ... fields of the wanted variables.
  if ((name == "gh" || name == "z" || name == "t" || name == "u" || name == "v") &&
      (level_type == "hybrid" || level_type == "sigma" || level_type == "theta" ||
       level_type == "generalVertical" || level_type == "generalVerticalLayer" ||
       level_type == "hybridHeight" || level_type == "hybridPressure" ||
       level_type == "heightAboveSea"))
    wanted_elsewhere = true;
  return std::nullopt;
}

}  // namespace

namespace {

void read_grib_messages(const std::string& file, std::FILE* f, GridDataset::Builder& b, int& n,
                        int& current);

}  // namespace

namespace {

//! The framing of every message, checked before ecCodes sees the file: each
//! "GRIB" (after any bytes ecCodes also skips, such as a WMO bulletin
//! header) starts a message whose declared length (GRIB1: 3 bytes, GRIB2:
//! 8 bytes) ends inside the file with the "7777" end marker. ecCodes 2.28
//! makes a handle of a message without it and then frees its buffer twice
//! (found by the grib fuzz target): such a file is refused here. GRIB1
//! messages over 8 MB (ECMWF's large-message length encoding) are left to
//! ecCodes. Returns whether a message may hold several fields (a GRIB2
//! message whose sections repeat: more than one data section 7; true too
//! when the walk stopped before the end of the file).
bool check_framing(const std::string& file, std::FILE* f) {
  std::vector<unsigned char> d;
  {
    unsigned char buf[1 << 16];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) d.insert(d.end(), buf, buf + n);
    std::rewind(f);
  }
  std::size_t pos = 0;
  int n = 0;
  bool multi = false;
  for (;;) {
    std::size_t at = pos;
    while (at + 4 <= d.size() && std::memcmp(d.data() + at, "GRIB", 4) != 0) ++at;
    if (at + 4 > d.size()) return multi;
    ++n;
    if (at + 16 > d.size())
      throw InputError(fmt::format("{}: message {} (byte {}): truncated within its first 16 bytes",
                                   file, n, at));
    const int edition = d[at + 7];
    std::uint64_t len = 0;
    if (edition == 1) {
      len = (std::uint64_t{d[at + 4]} << 16) | (std::uint64_t{d[at + 5]} << 8) | d[at + 6];
      if (len & 0x800000) return true;  // a large GRIB1 message: ecCodes' own rules
    } else if (edition == 2) {
      for (int k = 8; k < 16; ++k) len = (len << 8) | d[at + static_cast<std::size_t>(k)];
    } else {
      throw InputError(fmt::format("{}: message {} (byte {}): GRIB edition {} (expected 1 or 2)",
                                   file, n, at, edition));
    }
    if (len < 16 || len > d.size() - at)
      throw InputError(fmt::format("{}: message {} (byte {}): declares {} bytes, {} are left in the "
                                   "file (truncated or corrupt)",
                                   file, n, at, len, d.size() - at));
    if (std::memcmp(d.data() + at + len - 4, "7777", 4) != 0)
      throw InputError(fmt::format("{}: message {} (byte {}): no end marker '7777' at its declared "
                                   "length of {} bytes (corrupt)",
                                   file, n, at, len));
    if (edition == 2) {
      // Sections: 4-byte length, 1-byte number; a second section 7 (data)
      // is a multi-field message (GFS packs u and v so). A section that
      // does not fit is ecCodes' to refuse: counted as multi-field.
      int data_sections = 0;
      const std::size_t end = at + static_cast<std::size_t>(len) - 4;
      for (std::size_t q = at + 16; q < end;) {
        if (end - q < 5) {
          data_sections = 2;
          break;
        }
        const std::size_t slen = (std::size_t{d[q]} << 24) | (std::size_t{d[q + 1]} << 16) |
                                 (std::size_t{d[q + 2]} << 8) | d[q + 3];
        if (slen < 5 || slen > end - q) {
          data_sections = 2;
          break;
        }
        if (d[q + 4] == 7) ++data_sections;
        q += slen;
      }
      multi = multi || data_sections > 1;
    }
    pos = at + static_cast<std::size_t>(len);
  }
}

}  // namespace

void read_grib_file(const std::string& file, GridDataset::Builder& b) {
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(file.c_str(), "rb"));
  if (!f) throw InputError(fmt::format("{}: cannot open the GRIB file", file));
  // ecCodes' multi-field switch is process-wide state: one GRIB file at a time.
  static std::mutex multi_mutex;
  const std::lock_guard<std::mutex> lock(multi_mutex);
  const bool multi = check_framing(file, f.get());
  install_assertion_handler();
  // GFS packs u and v into one multi-field message: every field of it is
  // read with ecCodes' multi-field support, which keeps a record per FILE*
  // (its address) for the context's lifetime. Files without such messages
  // are read without it (no record), and after a file with them its record
  // is let go (reset), so that a later FILE* at the same address does not
  // continue this file's state.
  if (multi)
    codes_grib_multi_support_on(nullptr);
  else
    codes_grib_multi_support_off(nullptr);
  struct MultiReset {
    std::FILE* f;
    bool on;
    ~MultiReset() {
      if (on) codes_grib_multi_support_reset_file(nullptr, f);
    }
  } const reset{f.get(), multi};
  int n = 0, current = 0;
  try {
    read_grib_messages(file, f.get(), b, n, current);
  } catch (const EccodesAssertion& e) {
    throw InputError(fmt::format("{}: message {}: ecCodes cannot decode it: {} (a corrupt or "
                                 "truncated message)",
                                 file, current, e.what()));
  }
  if (n == 0) throw InputError(fmt::format("{}: not a GRIB or NetCDF file (no GRIB message)", file));
}

namespace {

// n: messages read so far; current: the one being decoded (for the error).
void read_grib_messages(const std::string& file, std::FILE* fp, GridDataset::Builder& b, int& n,
                        int& current) {
  std::vector<double> values;
  for (;;) {
    int err = 0;
    current = n + 1;
    std::unique_ptr<codes_handle, HandleDeleter> h(
        codes_handle_new_from_file(nullptr, fp, PRODUCT_GRIB, &err));
    if (!h) {
      if (err != CODES_SUCCESS)
        throw InputError(fmt::format("{}: message {}: ecCodes cannot decode it ({})", file, n + 1,
                                     codes_get_error_message(err)));
      break;
    }
    ++n;
    const std::string where = fmt::format("{} message {}", file, n);
    const std::string name = get_string(h.get(), "shortName");
    const std::string level_type = get_string(h.get(), "typeOfLevel");
    const long level = get_long(h.get(), "level").value_or(0);
    double p_Pa = 0.0, scale = 1.0;
    bool elsewhere = false;
    const auto var = classify(name, level_type, level, p_Pa, scale, elsewhere);
    if (elsewhere) b.note_other_level(where, name, level_type);
    if (!var) continue;
    const std::string grid_type = get_string(h.get(), "gridType");
    if (grid_type != "regular_ll")
      throw InputError(fmt::format("{}: {} ({}): grid type '{}' is not supported (only regular_ll, "
                                   "a regular latitude/longitude grid)",
                                   where, name, level_type, grid_type));
    RawGrid g;
    g.ni = static_cast<int>(get_long(h.get(), "Ni").value_or(0));
    g.nj = static_cast<int>(get_long(h.get(), "Nj").value_or(0));
    g.lat_first = get_double(h.get(), "latitudeOfFirstGridPointInDegrees").value_or(0.0);
    g.lat_last = get_double(h.get(), "latitudeOfLastGridPointInDegrees").value_or(0.0);
    g.lon_first = get_double(h.get(), "longitudeOfFirstGridPointInDegrees").value_or(0.0);
    g.lon_last = get_double(h.get(), "longitudeOfLastGridPointInDegrees").value_or(0.0);
    g.i_negative = get_long(h.get(), "iScansNegatively").value_or(0) != 0;
    g.j_consecutive = get_long(h.get(), "jPointsAreConsecutive").value_or(0) != 0;
    // ecCodes 2.28 never returns from validityTime when a GRIB2 message's
    // time unit is outside code table 4.4 (found by the grib fuzz target:
    // unit 71, 191, 200, 254 hang, grib_get too): refused before it is asked.
    if (get_long(h.get(), "edition").value_or(0) == 2) {
      const long unit = get_long(h.get(), "indicatorOfUnitOfTimeRange").value_or(1);
      if (!((unit >= 0 && unit <= 7) || (unit >= 10 && unit <= 13) || unit == 255))
        throw InputError(fmt::format(
            "{}: {}: time unit code {} (indicatorOfUnitOfTimeRange) is not in GRIB2 code table "
            "4.4 (expected 0-7, 10-13 or 255: a corrupt message)",
            where, name, unit));
    }
    const long vdate = get_long(h.get(), "validityDate").value_or(0);
    const long vtime = get_long(h.get(), "validityTime").value_or(0);
    double t_unix = 0.0;
    try {
      t_unix = unix_time(static_cast<int>(vdate / 10000), static_cast<int>(vdate / 100 % 100),
                         static_cast<int>(vdate % 100), static_cast<int>(vtime / 100),
                         static_cast<int>(vtime % 100));
    } catch (const std::exception&) {
      throw InputError(fmt::format("{}: {}: impossible validity date {} time {:04d}", where, name,
                                   vdate, vtime));
    }
    // The forecast cycle: the reference time of the data (analysis time of a forecast).
    double cycle_unix = std::numeric_limits<double>::quiet_NaN();
    if (const auto ddate = get_long(h.get(), "dataDate"); ddate && *ddate > 0) {
      const long dtime = get_long(h.get(), "dataTime").value_or(0);
      try {
        cycle_unix = unix_time(static_cast<int>(*ddate / 10000), static_cast<int>(*ddate / 100 % 100),
                               static_cast<int>(*ddate % 100), static_cast<int>(dtime / 100),
                               static_cast<int>(dtime % 100));
      } catch (const std::exception&) {
        throw InputError(fmt::format("{}: {}: impossible reference date {} time {:04d}", where,
                                     name, *ddate, dtime));
      }
    }
    const int member = static_cast<int>(
        get_long(h.get(), "number").value_or(get_long(h.get(), "perturbationNumber").value_or(0)));
    std::size_t size = 0;
    if (codes_get_size(h.get(), "values", &size) != CODES_SUCCESS ||
        size != static_cast<std::size_t>(g.ni) * static_cast<std::size_t>(g.nj))
      throw InputError(fmt::format("{}: {}: {} values for a grid of {} x {} points", where, name,
                                   size, g.ni, g.nj));
    values.resize(size);
    if (const int e = codes_get_double_array(h.get(), "values", values.data(), &size);
        e != CODES_SUCCESS)
      throw InputError(fmt::format("{}: {}: ecCodes cannot decode the values ({})", where, name,
                                   codes_get_error_message(e)));
    const bool bitmap = get_long(h.get(), "bitmapPresent").value_or(0) != 0;
    const double missing = get_double(h.get(), "missingValue").value_or(9999.0);
    if (scale != 1.0)
      for (double& x : values)
        if (!(bitmap && x == missing)) x *= scale;
    b.add(where, g, member, t_unix, *var, p_Pa, values.data(), bitmap, missing, cycle_unix);
  }
}

}  // namespace

}  // namespace sabat::atmosphere
