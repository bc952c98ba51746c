// GRIB editions 1 and 2 through ecCodes: the fields of grid.hpp, on
// regular latitude/longitude grids. Every message is decoded by ecCodes (no
// hand-written GRIB decoding); the fields sabat does not use are skipped
// without decoding their values.
#include <dlfcn.h>
#include <eccodes.h>
#include <sys/wait.h>

#include <atomic>

#include <bit>
#include <cerrno>
#include <csignal>
#include <cstdlib>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "grib_child.hpp"
#include "grid_builder.hpp"
#include "grid_readers.hpp"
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

//! Where the decoded fields go: the dataset builder (in this process) or
//! the pipe to the parent (in the decoder process).
class Sink {
 public:
  virtual ~Sink() = default;
  virtual void add(const std::string& where, const RawGrid& g, int member, double t_unix,
                   GridVar var, double p_Pa, const std::vector<double>& values, bool bitmap,
                   double missing, double cycle_unix) = 0;
  virtual void note_other_level(const std::string& where, const std::string& name,
                                const std::string& level_type) = 0;
  //! Message `k` is about to be decoded (for the crash report).
  virtual void decoding(int k) = 0;
  //! The builder the fields go to (in a decoder process, its copy): which
  //! fields it wants, and whether it wants their values (index mode).
  const GridDataset::Builder* filter = nullptr;
};

void read_grib_messages(const std::string& file, std::FILE* f, Sink& sink, int& n, int& current);

// ------------------------------------------------------------------------
// The structural walk: every message is checked against the WMO Manual on
// Codes (WMO-No. 306, Vol. I.2: FM 92 GRIB edition 2, and FM 92 GRIB
// edition 1) before ecCodes sees a byte of the file. Octet numbers below
// are the Manual's (1-based, within the section).

//! The largest field read: 5e7 points (a global 0.05 deg grid has 2.6e7).
constexpr std::uint64_t kMaxPoints = 50'000'000;
//! The largest bits per value: 32 (the fields are stored as float, a
//! 24-bit mantissa: more bits carry nothing sabat keeps).
constexpr unsigned kMaxBits = 32;

class Walk {
 public:
  Walk(const std::string& file, const std::vector<unsigned char>& d) : file_(file), d_(d) {}

  //! Returns whether a GRIB2 message holds several fields (sections 2-7,
  //! 3-7 or 4-7 repeated: ecCodes' multi-field support is needed).
  bool run() {
    bool multi = false;
    std::size_t pos = 0;
    for (;;) {
      // Bytes before "GRIB" (a WMO bulletin header) are skipped, as ecCodes does.
      std::size_t at = pos;
      while (at + 4 <= d_.size() && std::memcmp(d_.data() + at, "GRIB", 4) != 0) ++at;
      if (at + 4 > d_.size()) return multi;
      ++msg_;
      start_ = at;
      if (at + 8 > d_.size())
        fail(at, "the indicator section is cut off (expected 8 bytes or more)");
      const unsigned edition = d_[at + 7];
      std::uint64_t len = 0;
      if (edition == 1) {
        len = be(at + 4, 3);
        if (len & 0x800000)
          unsupported(at + 4,
                      "a GRIB1 message over 8 MB (ECMWF's large-message length encoding) is not "
                      "read (expected under 8 MB; convert the file to GRIB2 with grib_set -s "
                      "edition=2)");
      } else if (edition == 2) {
        if (at + 16 > d_.size()) fail(at, "the indicator section is cut off (expected 16 bytes)");
        len = be(at + 8, 8);
      } else {
        fail(at + 7, fmt::format("GRIB edition {} (expected 1 or 2)", edition));
      }
      if (len < (edition == 1 ? 8u : 16u) + 4u || len > d_.size() - at)
        fail(at, fmt::format("the message declares {} bytes, {} are left in the file (truncated "
                             "or corrupt)",
                             len, d_.size() - at));
      end_ = at + static_cast<std::size_t>(len) - 4;
      if (std::memcmp(d_.data() + end_, "7777", 4) != 0)
        fail(end_, fmt::format("no end section '7777' at the declared length of {} bytes", len));
      if (edition == 1)
        grib1(at + 8);
      else
        multi = grib2(at + 16) || multi;
      pos = at + static_cast<std::size_t>(len);
    }
  }

 private:
  [[noreturn]] void fail(std::size_t at, const std::string& what) const {
    throw InputError(
        fmt::format("{}: corrupt GRIB message {} (starting at byte {}): at byte {}: {}", file_,
                    msg_, start_, at, what));
  }
  //! A valid message of a kind sabat does not read (another grid, packing, ...).
  [[noreturn]] void unsupported(std::size_t at, const std::string& what) const {
    throw InputError(
        fmt::format("{}: GRIB message {} (starting at byte {}) is not supported: at "
                    "byte {}: {}",
                    file_, msg_, start_, at, what));
  }
  std::uint64_t be(std::size_t at, int n) const {
    std::uint64_t v = 0;
    for (int k = 0; k < n; ++k) v = (v << 8) | d_[at + static_cast<std::size_t>(k)];
    return v;
  }
  //! Octet `o` (1-based) of the section at `s`.
  std::uint64_t oct(std::size_t s, int o, int n = 1) const {
    return be(s + static_cast<std::size_t>(o - 1), n);
  }
  //! Set bits among the first `n` bits at byte `at`.
  std::uint64_t ones(std::size_t at, std::uint64_t n) const {
    std::uint64_t c = 0;
    const std::size_t full = static_cast<std::size_t>(n / 8);
    for (std::size_t k = 0; k < full; ++k)
      c += static_cast<std::uint64_t>(std::popcount(d_[at + k]));
    if (const unsigned rest = static_cast<unsigned>(n % 8); rest > 0)
      c += static_cast<std::uint64_t>(
          std::popcount(static_cast<unsigned char>(d_[at + full] & (0xFFu << (8 - rest)))));
    return c;
  }
  static bool time_unit_grib2(std::uint64_t u) {
    // Code table 4.4 (255, missing, is not a unit: ecCodes 2.28 never
    // returns from validityDate for it, as for the codes outside the table).
    return u <= 7 || (u >= 10 && u <= 13);
  }

  // GRIB edition 1: sections 1 (PDS), 2 (GDS, required here), 3 (BMS,
  // optional), 4 (BDS), 5 ("7777"), each with a 3-octet length.
  void grib1(std::size_t q) {
    auto section = [&](const char* name, std::size_t min) {
      if (end_ - q < 3) fail(q, fmt::format("the {} is cut off by the end section", name));
      const std::uint64_t l = be(q, 3);
      if (l < min || l > end_ - q)
        fail(q, fmt::format("the {} declares {} bytes (expected {} to the {} left before '7777')",
                            name, l, min, end_ - q));
      return static_cast<std::size_t>(l);
    };
    const std::size_t pds = q, pds_len = section("product definition section (section 1)", 28);
    const unsigned flags = static_cast<unsigned>(oct(pds, 8));
    const std::uint64_t unit = oct(pds, 18);  // code table 4
    if (!(unit <= 7 || (unit >= 10 && unit <= 14) || unit == 254))
      fail(pds + 17, fmt::format("time unit {} (expected code table 4: 0-7, 10-14 or 254)", unit));
    if (!(flags & 0x80))
      unsupported(pds + 7,
                  "no grid description section (a catalogued grid; expected a regular "
                  "latitude/longitude grid described in the message)");
    q += pds_len;
    const std::size_t gds = q, gds_len = section("grid description section (section 2)", 32);
    if (const auto type = oct(gds, 6); type != 0)
      unsupported(gds + 5, fmt::format("data representation type {} (expected 0, a regular "
                                       "latitude/longitude grid)",
                                       type));
    const std::uint64_t ni = oct(gds, 7, 2), nj = oct(gds, 9, 2);
    if (ni == 0 || nj == 0 || ni == 0xFFFF || nj == 0xFFFF)
      fail(gds + 6, fmt::format("a grid of {} x {} points (expected a regular grid of at least one "
                                "point)",
                                ni, nj));
    const std::uint64_t npoints = ni * nj;
    if (npoints > kMaxPoints)
      fail(gds + 6, fmt::format("{} x {} points (expected at most {})", ni, nj, kMaxPoints));
    if (const std::uint64_t nv = oct(gds, 4), pv = oct(gds, 5);
        nv > 0 && pv != 255 && (pv == 0 || pv - 1 + 4 * nv > gds_len))
      fail(gds + 3, fmt::format("{} vertical coordinates at octet {} do not fit the {} bytes of "
                                "the section",
                                nv, pv, gds_len));
    q += gds_len;
    std::uint64_t nvalues = npoints;
    if (flags & 0x40) {
      const std::size_t bms = q, bms_len = section("bit-map section (section 3)", 6);
      if (const auto table = oct(bms, 5, 2); table != 0)
        unsupported(
            bms + 4,
            fmt::format("predefined bit map {} (expected 0, a bit map in the message)", table));
      const std::uint64_t bits = (bms_len - 6) * 8;
      if (bits < npoints)
        fail(bms, fmt::format("a bit map of {} bits for {} points", bits, npoints));
      nvalues = ones(bms + 6, npoints);
      q += bms_len;
    }
    const std::size_t bds = q, bds_len = section("binary data section (section 4)", 11);
    const unsigned bflags = static_cast<unsigned>(oct(bds, 4));
    if (bflags & 0x80)
      unsupported(bds + 3, "spherical harmonic coefficients (expected grid-point data)");
    if (bflags & 0xD0)
      unsupported(bds + 3, "complex or second-order packing (expected simple packing, flag 0)");
    const unsigned bpv = static_cast<unsigned>(oct(bds, 11));
    if (bpv > kMaxBits)
      fail(bds + 10, fmt::format("{} bits per value (expected 0 to {})", bpv, kMaxBits));
    const std::uint64_t unused = bflags & 0x0F;
    const std::uint64_t avail = (bds_len - 11) * 8 >= unused ? (bds_len - 11) * 8 - unused : 0;
    if (bpv > 0 && (avail < nvalues * bpv || avail / bpv != nvalues))
      fail(bds,
           fmt::format("{} bits of packed data for {} values of {} bits", avail, nvalues, bpv));
    if (bds + bds_len != end_)
      fail(bds + bds_len, fmt::format("{} bytes between the binary data section and '7777' "
                                      "(expected none)",
                                      end_ - bds - bds_len));
  }

  // GRIB edition 2: sections 1 to 7 with a 4-octet length and their number
  // in octet 5, in the order 1, [2], 3, 4, 5, 6, 7, then again from 2, 3
  // or 4 (one more field), or the end section 8 ('7777').
  // Long function: the sections of GRIB edition 2 walked in the order the format gives them
  bool grib2(std::size_t q) {
    int prev = 0, fields = 0;
    std::uint64_t npoints = 0;  // section 3 in force
    bool have_grid = false, have_bitmap = false;
    std::uint64_t bitmap_ones = 0;  // of the last bitmap given (section 6 indicator 0)
    std::uint64_t nvalues = 0;      // section 5 in force
    std::size_t drs = 0;            // section 5 in force
    bool bitmap_now = false;
    while (q < end_) {
      if (end_ - q < 5) fail(q, "a section header is cut off by the end section '7777'");
      const std::uint64_t len = be(q, 4);
      const unsigned num = d_[q + 4];
      if (len < 5 || len > end_ - q)
        fail(q,
             fmt::format("section {} declares {} bytes (expected 5 to the {} left before '7777')",
                         num, len, end_ - q));
      const bool order_ok = (prev == 0 && num == 1) || (prev == 1 && (num == 2 || num == 3)) ||
                            (prev == 2 && num == 3) || (prev == 3 && num == 4) ||
                            (prev == 4 && num == 5) || (prev == 5 && num == 6) ||
                            (prev == 6 && num == 7) ||
                            (prev == 7 && (num == 2 || num == 3 || num == 4));
      if (!order_ok)
        fail(q + 4, fmt::format("section {} after section {} (expected {})", num, prev,
                                prev == 0   ? "1"
                                : prev == 1 ? "2 or 3"
                                : prev == 2 ? "3"
                                : prev == 7 ? "2, 3, 4 or the end '7777'"
                                            : std::to_string(prev + 1)));
      auto need = [&](std::uint64_t min, const std::string& what) {
        if (len < min)
          fail(q, fmt::format("section {} ({}) of {} bytes (expected at least {})", num, what, len,
                              min));
      };
      switch (num) {
        case 1:
          need(21, "identification");
          break;
        case 2:
          break;  // local use: the originating centre's
        case 3: {
          need(14, "grid definition");
          if (const auto src = oct(q, 6); src != 0)
            unsupported(q + 5,
                        fmt::format("source of grid definition {} (expected 0, a template)", src));
          if (const auto t = oct(q, 13, 2); t != 0)
            unsupported(q + 12,
                        fmt::format("grid definition template 3.{} (expected 3.0, a regular "
                                    "latitude/longitude grid)",
                                    t));
          if (const auto list = oct(q, 11); list != 0)
            unsupported(q + 10, fmt::format("a list of {}-octet numbers of points per row (a "
                                            "quasi-regular grid; expected none, a regular grid)",
                                            list));
          need(72, "grid definition template 3.0");
          npoints = oct(q, 7, 4);
          const std::uint64_t ni = oct(q, 31, 4), nj = oct(q, 35, 4);
          if (ni == 0 || nj == 0 || ni == 0xFFFFFFFF || nj == 0xFFFFFFFF || ni * nj != npoints)
            fail(q + 30, fmt::format("a grid of Ni x Nj = {} x {} points for {} data points "
                                     "(expected Ni Nj = the number of data points)",
                                     ni, nj, npoints));
          if (npoints > kMaxPoints)
            fail(q + 6, fmt::format("{} data points (expected at most {})", npoints, kMaxPoints));
          const std::uint64_t basic = oct(q, 39, 4), sub = oct(q, 43, 4);
          if (basic != 0 && basic != 0xFFFFFFFF && (sub == 0 || sub == 0xFFFFFFFF))
            fail(q + 42, fmt::format("basic angle {} with {} subdivisions (expected subdivisions "
                                     "when a basic angle is given)",
                                     basic, sub));
          have_grid = true;
          have_bitmap = false;  // a bit map given before belongs to another grid
          break;
        }
        case 4:
          product(q, static_cast<std::size_t>(len));
          break;
        case 5: {
          need(11, "data representation");
          drs = q;
          nvalues = oct(q, 6, 4);
          if (nvalues > npoints)
            fail(q + 5, fmt::format("{} values for {} data points (expected at most the points)",
                                    nvalues, npoints));
          representation(q, static_cast<std::size_t>(len));
          break;
        }
        case 6: {
          need(6, "bit map");
          const auto ind = oct(q, 6);
          if (ind == 0) {
            if ((len - 6) * 8 < npoints)
              fail(q,
                   fmt::format("a bit map of {} bits for {} data points", (len - 6) * 8, npoints));
            bitmap_ones = ones(q + 6, npoints);
            have_bitmap = true;
            bitmap_now = true;
          } else if (ind == 254) {
            if (!have_bitmap)
              fail(q + 5,
                   "bit map indicator 254 (the previous bit map) with no bit map before "
                   "it on this grid");
            bitmap_now = true;
          } else if (ind == 255) {
            bitmap_now = false;
          } else {
            unsupported(q + 5,
                        fmt::format("bit map indicator {} (a predefined bit map; expected 0, 254 "
                                    "or 255)",
                                    ind));
          }
          const std::uint64_t expect = bitmap_now ? bitmap_ones : npoints;
          if (nvalues != expect)
            fail(drs + 5,
                 fmt::format("{} values in section 5 for {} {} (expected equal)", nvalues, expect,
                             bitmap_now ? "points set in the bit map" : "data points"));
          break;
        }
        case 7:
          data(drs, q, static_cast<std::size_t>(len), nvalues);
          ++fields;
          break;
        default:
          fail(q + 4, fmt::format("section number {} (expected 1 to 7)", num));
      }
      (void)have_grid;
      prev = static_cast<int>(num);
      q += static_cast<std::size_t>(len);
    }
    if (prev != 7)
      fail(end_,
           fmt::format("the end section '7777' after section {} (expected after section 7)", prev));
    return fields > 1;
  }

  // Section 4: the product definition templates of analyses and forecasts
  // (4.0), ensemble members (4.1, 4.2), statistically processed fields
  // (4.8, 4.11, 4.12) and 4.15; the time unit (code table 4.4) checked.
  void product(std::size_t q, std::size_t len) {
    if (len < 9) fail(q, fmt::format("section 4 of {} bytes (expected at least 9)", len));
    const std::uint64_t nv = oct(q, 6, 2), t = oct(q, 8, 2);
    std::uint64_t min = 0;
    std::size_t ranges = 0, n_ranges = 0;
    switch (t) {
      case 0:
        min = 34;
        break;
      case 1:
        min = 37;
        break;
      case 2:
        min = 36;
        break;
      case 15:
        min = 37;
        break;
      case 8:
        ranges = 47, n_ranges = 42, min = 58;
        break;
      case 11:
        ranges = 50, n_ranges = 45, min = 61;
        break;
      case 12:
        ranges = 49, n_ranges = 44, min = 60;
        break;
      default:
        unsupported(q + 7,
                    fmt::format("product definition template 4.{} (expected 4.0, 4.1, 4.2, 4.8, "
                                "4.11, 4.12 or 4.15)",
                                t));
    }
    std::uint64_t n = 1;
    if (ranges > 0 && len >= n_ranges) {
      n = oct(q, static_cast<int>(n_ranges));
      if (n == 0) fail(q + n_ranges - 1, "0 time ranges (expected at least 1)");
      min += 12 * (n - 1);
    }
    min += 4 * nv;
    if (len < min)
      fail(q, fmt::format("section 4 (template 4.{}, {} coordinate values) of {} bytes (expected "
                          "{})",
                          t, nv, len, min));
    if (const auto u = oct(q, 18); !time_unit_grib2(u))
      fail(q + 17, fmt::format("time unit {} (indicatorOfUnitOfTimeRange; expected code table "
                               "4.4: 0-7 or 10-13)",
                               u));
    // Each time range: the unit of its length (octet 49 of 4.8) and of its
    // increment (octet 54), which may be missing (255).
    for (std::uint64_t k = 0; ranges > 0 && k < n; ++k) {
      const std::size_t r = q + ranges - 1 + 12 * static_cast<std::size_t>(k);
      if (!time_unit_grib2(d_[r + 2]))
        fail(r + 2, fmt::format("time unit {} of time range {} (expected code table 4.4: 0-7 or "
                                "10-13)",
                                d_[r + 2], k + 1));
      if (!time_unit_grib2(d_[r + 7]) && d_[r + 7] != 255)
        fail(r + 7, fmt::format("time increment unit {} of time range {} (expected code table "
                                "4.4: 0-7, 10-13 or 255)",
                                d_[r + 7], k + 1));
    }
  }

  // Section 5: simple (5.0), complex (5.2) and complex with spatial
  // differencing (5.3), IEEE (5.4), JPEG 2000 (5.40), PNG (5.41) and CCSDS
  // (5.42) packing.
  void representation(std::size_t q, std::size_t len) {
    const std::uint64_t t = oct(q, 10, 2);
    std::uint64_t min = 0;
    switch (t) {
      case 0:
      case 41:
        min = 21;
        break;
      case 2:
        min = 47;
        break;
      case 3:
        min = 49;
        break;
      case 4:
        min = 12;
        break;
      case 40:
        min = 23;
        break;
      case 42:
        min = 25;
        break;
      default:
        unsupported(q + 9,
                    fmt::format("data representation template 5.{} (expected 5.0, 5.2, 5.3, 5.4, "
                                "5.40, 5.41 or 5.42)",
                                t));
    }
    if (len < min)
      fail(q, fmt::format("section 5 (template 5.{}) of {} bytes (expected at least {})", t, len,
                          min));
    if (t == 4) {
      if (const auto prec = oct(q, 12); prec != 1 && prec != 2)
        fail(q + 11, fmt::format("IEEE precision {} (expected 1 or 2, 32 or 64 bits)", prec));
      return;
    }
    if (const auto bpv = oct(q, 20); bpv > kMaxBits)
      fail(q + 19, fmt::format("{} bits per value (expected 0 to {})", bpv, kMaxBits));
    if (t == 2 || t == 3) {
      if (const auto split = oct(q, 22); split > 1)
        fail(q + 21, fmt::format("group splitting method {} (expected 0 or 1)", split));
      if (const auto mv = oct(q, 23); mv > 2)
        fail(q + 22, fmt::format("missing value management {} (expected 0, 1 or 2)", mv));
      if (const auto wb = oct(q, 37); wb > kMaxBits)
        fail(q + 36, fmt::format("{} bits for the group widths (expected 0 to {})", wb, kMaxBits));
      if (const auto lb = oct(q, 47); lb > kMaxBits)
        fail(q + 46, fmt::format("{} bits for the group lengths (expected 0 to {})", lb, kMaxBits));
      if (const auto inc = oct(q, 42); inc == 0)
        fail(q + 41, "group length increment 0 (expected 1 or more)");
    }
    if (t == 3) {
      // Order 0 with no extra descriptors: no differencing applied (what
      // ecCodes writes when it repacks such a field).
      const auto order = oct(q, 48), nb = oct(q, 49);
      if (order > 2)
        fail(q + 47,
             fmt::format("order of spatial differencing {} (expected 1 or 2, or 0)", order));
      if (order == 0 ? nb != 0 : (nb < 1 || nb > 4))
        fail(q + 48, fmt::format("{} octets for the extra descriptors of order {} (expected 1 to "
                                 "4, or 0 for order 0)",
                                 nb, order));
    }
  }

  //! Reads `w` bits (w <= 32) at bit `pos` of the bytes [at, at + nbytes).
  std::uint64_t bits(std::size_t at, std::uint64_t pos, unsigned w) const {
    std::uint64_t v = 0;
    for (unsigned k = 0; k < w; ++k) {
      const std::uint64_t b = pos + k;
      v = (v << 1) | ((d_[at + static_cast<std::size_t>(b / 8)] >> (7 - b % 8)) & 1u);
    }
    return v;
  }

  // Section 7: the packed values fit the section.
  void data(std::size_t drs, std::size_t q, std::size_t len, std::uint64_t nvalues) {
    const std::uint64_t t = oct(drs, 10, 2);
    const std::uint64_t have = (len - 5) * 8;  // bits of data
    auto short_of = [&](std::uint64_t need_bits, const char* what) {
      if (need_bits > have)
        fail(q, fmt::format("section 7 holds {} bits of data, {} need {} ({} values)", have, what,
                            need_bits, nvalues));
    };
    if (t == 4) {
      short_of(nvalues * (oct(drs, 12) == 1 ? 32u : 64u), "the IEEE values");
      return;
    }
    const unsigned bpv = static_cast<unsigned>(oct(drs, 20));
    if (t == 0) {
      short_of(nvalues * bpv, "the packed values");
      return;
    }
    if (t != 2 && t != 3) {
      if (nvalues > 0 && len < 6) fail(q, "section 7 holds no data");
      return;  // compressed streams (JPEG 2000, PNG, CCSDS): their decoders' to check
    }
    // Complex packing (Manual on Codes, data templates 7.2 and 7.3): [7.3:
    // (order + 1) extra descriptors], NG group reference values of bpv bits,
    // NG group widths, NG group lengths (each list padded to an octet), then
    // each group's values of its width.
    const std::uint64_t ng = oct(drs, 32, 4);
    if (ng > nvalues || (ng == 0 && nvalues > 0))
      fail(drs + 31, fmt::format("{} groups for {} values (expected 1 to the number of values)", ng,
                                 nvalues));
    const std::size_t base = q + 5;
    std::uint64_t pos = 0;
    if (t == 3 && oct(drs, 48) > 0) pos = (oct(drs, 48) + 1) * oct(drs, 49) * 8;
    auto padded = [](std::uint64_t b) { return (b + 7) / 8 * 8; };
    const unsigned wbits = static_cast<unsigned>(oct(drs, 37));
    const unsigned lbits = static_cast<unsigned>(oct(drs, 47));
    const std::uint64_t refs = pos;
    pos += padded(ng * bpv);
    const std::uint64_t widths = pos;
    pos += padded(ng * wbits);
    const std::uint64_t lengths = pos;
    pos += padded(ng * lbits);
    short_of(pos, "the group descriptors");
    (void)refs;
    const std::uint64_t wref = oct(drs, 36), lref = oct(drs, 38, 4), linc = oct(drs, 42),
                        llast = oct(drs, 43, 4);
    std::uint64_t total = 0, packed = 0;
    for (std::uint64_t g = 0; g < ng; ++g) {
      const std::uint64_t w = wref + bits(base, widths + g * wbits, wbits);
      if (w > kMaxBits)
        fail(q, fmt::format("group {} of {} bits per value (expected at most {})", g + 1, w,
                            kMaxBits));
      const std::uint64_t l =
          g + 1 == ng ? llast : lref + linc * bits(base, lengths + g * lbits, lbits);
      total += l;
      if (total > nvalues)
        fail(q, fmt::format("the group lengths add up to more than the {} values", nvalues));
      packed += w * l;
    }
    if (total != nvalues)
      fail(q, fmt::format("the group lengths add up to {} values (expected {})", total, nvalues));
    short_of(pos + packed, "the groups' values");
  }

  const std::string& file_;
  const std::vector<unsigned char>& d_;
  int msg_ = 0;
  std::size_t start_ = 0, end_ = 0;
};

// ------------------------------------------------------------------------
// The decoder process: the child decodes the messages with ecCodes and
// writes each field to the pipe; the parent adds them to the builder.

enum class Record : char { Decoding = 'M', Field = 'F', Other = 'O', Error = 'E', Done = 'D' };

class PipeSink : public Sink {
 public:
  PipeSink(detail::ChildWriter& w, const GridDataset::Builder& b) : w_(w) { filter = &b; }
  void add(const std::string& where, const RawGrid& g, int member, double t_unix, GridVar var,
           double p_Pa, const std::vector<double>& values, bool bitmap, double missing,
           double cycle_unix) override {
    tag(Record::Field);
    str(where);
    w_.put(&g, sizeof g);
    w_.put(&member, sizeof member);
    w_.put(&t_unix, sizeof t_unix);
    w_.put(&var, sizeof var);
    w_.put(&p_Pa, sizeof p_Pa);
    const std::uint64_t n = values.size();
    w_.put(&n, sizeof n);
    w_.put(values.data(), n * sizeof(double));
    w_.put(&bitmap, sizeof bitmap);
    w_.put(&missing, sizeof missing);
    w_.put(&cycle_unix, sizeof cycle_unix);
  }
  void note_other_level(const std::string& where, const std::string& name,
                        const std::string& level_type) override {
    tag(Record::Other);
    str(where);
    str(name);
    str(level_type);
  }
  void decoding(int k) override {
    tag(Record::Decoding);
    w_.put(&k, sizeof k);
    // Test hook (GribWalk.DecoderProcessGivesTheSameGridAndSurvivesACrash):
    // the decoder process dies as a memory error in ecCodes would end it.
    if (const char* at = std::getenv("SABAT_TEST_GRIB_DECODER_CRASH_AT");
        at != nullptr && std::atoi(at) == k) {
      w_.flush();
      std::signal(SIGSEGV, SIG_DFL);
      std::raise(SIGSEGV);
    }
  }
  void error(const std::string& what) {
    tag(Record::Error);
    str(what);
  }
  void done(int n) {
    tag(Record::Done);
    w_.put(&n, sizeof n);
  }

 private:
  void tag(Record r) { w_.put(&r, 1); }
  void str(const std::string& s) {
    const std::uint64_t n = s.size();
    w_.put(&n, sizeof n);
    w_.put(s.data(), s.size());
  }
  detail::ChildWriter& w_;
};

class BuilderSink : public Sink {
 public:
  explicit BuilderSink(GridDataset::Builder& b) : b_(b) { filter = &b; }
  void add(const std::string& where, const RawGrid& g, int member, double t_unix, GridVar var,
           double p_Pa, const std::vector<double>& values, bool bitmap, double missing,
           double cycle_unix) override {
    b_.add(where, g, member, t_unix, var, p_Pa, values.empty() ? nullptr : values.data(), bitmap,
           missing, cycle_unix);
  }
  void note_other_level(const std::string& where, const std::string& name,
                        const std::string& level_type) override {
    b_.note_other_level(where, name, level_type);
  }
  void decoding(int) override {}

 private:
  GridDataset::Builder& b_;
};

//! Decodes every message of the bytes (already walked) into the sink; n:
//! the number of GRIB messages. Errors are InputErrors naming the file.
int decode(const std::string& file, std::vector<unsigned char>& bytes, bool multi, Sink& sink) {
  std::unique_ptr<std::FILE, FileCloser> f(::fmemopen(bytes.data(), bytes.size(), "rb"));
  if (!f)
    throw InputError(fmt::format("{}: cannot read the GRIB file ({})", file, std::strerror(errno)));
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
    read_grib_messages(file, f.get(), sink, n, current);
  } catch (const EccodesAssertion& e) {
    throw InputError(
        fmt::format("{}: message {}: ecCodes cannot decode it: {} (a corrupt or "
                    "truncated message)",
                    file, current, e.what()));
  }
  return n;
}

//! The same in a child process: returns the number of messages; a crash of
//! the child is an InputError naming the file and the message.
int decode_in_child(const std::string& file, std::vector<unsigned char>& bytes, bool multi,
                    GridDataset::Builder& b) {
  int n = 0, current = 0;
  bool finished = false;
  std::string error;
  const int status = detail::run_in_child(
      [&](detail::ChildWriter& w) {
        PipeSink sink(w, b);
        try {
          const int k = decode(file, bytes, multi, sink);
          sink.done(k);
        } catch (const std::exception& e) {
          sink.error(e.what());
        }
      },
      [&](detail::ChildReader& r) {
        auto get_str = [&](std::string& s) {
          std::uint64_t len = 0;
          if (!r.get(&len, sizeof len)) return false;
          s.resize(static_cast<std::size_t>(len));
          return r.get(s.data(), s.size());
        };
        std::vector<double> values;
        std::string where, name, level_type;
        for (Record tag{}; r.get(&tag, 1);) {
          switch (tag) {
            case Record::Decoding:
              if (!r.get(&current, sizeof current)) return;
              break;
            case Record::Field: {
              RawGrid g;
              int member = 0;
              double t_unix = 0, p_Pa = 0, missing = 0, cycle_unix = 0;
              GridVar var{};
              bool bitmap = false;
              std::uint64_t count = 0;
              if (!get_str(where) || !r.get(&g, sizeof g) || !r.get(&member, sizeof member) ||
                  !r.get(&t_unix, sizeof t_unix) || !r.get(&var, sizeof var) ||
                  !r.get(&p_Pa, sizeof p_Pa) || !r.get(&count, sizeof count))
                return;
              values.resize(static_cast<std::size_t>(count));
              if (!r.get(values.data(), values.size() * sizeof(double)) ||
                  !r.get(&bitmap, sizeof bitmap) || !r.get(&missing, sizeof missing) ||
                  !r.get(&cycle_unix, sizeof cycle_unix))
                return;
              b.add(where, g, member, t_unix, var, p_Pa, count ? values.data() : nullptr, bitmap,
                    missing, cycle_unix);
              break;
            }
            case Record::Other:
              if (!get_str(where) || !get_str(name) || !get_str(level_type)) return;
              b.note_other_level(where, name, level_type);
              break;
            case Record::Error:
              if (get_str(error)) finished = true;
              return;
            case Record::Done:
              if (r.get(&n, sizeof n)) finished = true;
              return;
          }
        }
      });
  if (finished && !error.empty()) throw InputError(error);
  if (!finished || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw InputError(fmt::format(
        "the GRIB decoder crashed on {} (ecCodes, in its own process, ended with {} while "
        "decoding message {}): a corrupt message the structural check did not catch; no flight "
        "was run from it",
        file, detail::describe_wait_status(status), current));
  return n;
}

}  // namespace

namespace {
//! ecCodes has decoded in this process (not only in decoder processes).
std::atomic<bool> eccodes_in_this_process{false};

//! LLVM's OpenMP runtime (libomp, the clang builds) is the one loaded: its
//! fork handler drops the locks made before the fork, among them ecCodes'
//! context lock once ecCodes has run in this process, so that a decoder
//! process forked after that dies on its first ecCodes call. (GCC's libgomp,
//! the Release build, keeps them.)
bool llvm_openmp() {
  static const bool yes = ::dlsym(RTLD_DEFAULT, "__kmpc_global_thread_num") != nullptr;
  return yes;
}
}  // namespace

void read_grib_file(const std::string& file, GridDataset::Builder& b, bool decoder_process) {
  // See llvm_openmp(): such a process decodes in-process from then on (the
  // walk still runs first).
  if (decoder_process && eccodes_in_this_process.load() && llvm_openmp()) decoder_process = false;
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(file.c_str(), "rb"));
  if (!f) throw InputError(fmt::format("{}: cannot open the GRIB file", file));
  std::vector<unsigned char> bytes;
  {
    unsigned char buf[1 << 16];
    for (std::size_t k; (k = std::fread(buf, 1, sizeof buf, f.get())) > 0;)
      bytes.insert(bytes.end(), buf, buf + k);
    if (std::ferror(f.get())) throw InputError(fmt::format("{}: cannot read the GRIB file", file));
  }
  f.reset();
  const bool multi = Walk(file, bytes).run();
  int n = 0;
  if (decoder_process) {
    n = decode_in_child(file, bytes, multi, b);
  } else {
    // ecCodes' multi-field switch is process-wide state: one GRIB file at a time.
    static std::mutex multi_mutex;
    const std::lock_guard<std::mutex> lock(multi_mutex);
    BuilderSink sink(b);
    eccodes_in_this_process = true;
    n = decode(file, bytes, multi, sink);
  }
  if (n == 0)
    throw InputError(fmt::format("{}: not a GRIB or NetCDF file (no GRIB message)", file));
}

namespace {

// n: messages read so far; current: the one being decoded (for the error).
// Long function: a linear sequence of ecCodes keys read and validated per message
void read_grib_messages(const std::string& file, std::FILE* fp, Sink& b, int& n, int& current) {
  std::vector<double> values;
  for (;;) {
    int err = 0;
    current = n + 1;
    b.decoding(current);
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
      throw InputError(
          fmt::format("{}: {} ({}): grid type '{}' is not supported (only regular_ll, "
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
      if (!((unit >= 0 && unit <= 7) || (unit >= 10 && unit <= 13)))
        throw InputError(fmt::format(
            "{}: {}: time unit code {} (indicatorOfUnitOfTimeRange) is not in GRIB2 code table "
            "4.4 (expected 0-7 or 10-13: a corrupt message)",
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
        cycle_unix = unix_time(static_cast<int>(*ddate / 10000),
                               static_cast<int>(*ddate / 100 % 100), static_cast<int>(*ddate % 100),
                               static_cast<int>(dtime / 100), static_cast<int>(dtime % 100));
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
    // The sliding window (docs/gridded-weather.md, "Memory"): a slab decodes
    // only its own fields; the index records the fields without values.
    if (b.filter && !b.filter->wants(member, t_unix, *var)) continue;
    if (b.filter && b.filter->header_only) {
      values.clear();
      b.add(where, g, member, t_unix, *var, p_Pa, values, false, 0.0, cycle_unix);
      continue;
    }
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
    b.add(where, g, member, t_unix, *var, p_Pa, values, bitmap, missing, cycle_unix);
  }
}

}  // namespace

}  // namespace sabat::atmosphere
