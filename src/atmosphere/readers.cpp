#include "sabat/atmosphere/readers.hpp"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>

#include "sabat/core/constants.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/keys.hpp"
#include "sabat/core/time.hpp"

namespace sabat::atmosphere {

namespace {
// The formats' names in messages and descriptions.
constexpr std::array<EnumName<SoundingFormat>, 4> kSoundingFormats = {{
    {SoundingFormat::WyomingList, "Wyoming TEXT:LIST", "University of Wyoming TEXT:LIST"},
    {SoundingFormat::WyomingCsv, "Wyoming TEXT:CSV", "University of Wyoming TEXT:CSV service"},
    {SoundingFormat::WyomingDerivedCsv, "Wyoming table saved as CSV",
     "a TEXT:LIST table re-saved as CSV"},
    {SoundingFormat::Igra2, "IGRA2 sounding data", "NOAA IGRA version 2"},
}};
}  // namespace

const char* format_name(SoundingFormat f) {
  const std::string_view name = enum_name(kSoundingFormats, f);
  return name.empty() ? "unknown" : name.data();  // the table's names are literals
}

namespace {

using constants::kCelsiusToKelvin;
using constants::kHpaToPa;
using constants::kKnotToMps;
//! R/cp of dry air as used for Wyoming's THTA (Poisson constant 0.2857).
constexpr double kKappa = 0.2857;

// ---------------------------------------------------------------- text utilities

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

bool starts_with(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && s.substr(0, prefix.size()) == prefix;
}

//! Characters [start, start + width) of a line; blanks beyond its end.
std::string_view field(std::string_view line, std::size_t start, std::size_t width) {
  if (start >= line.size()) return {};
  return line.substr(start, std::min(width, line.size() - start));
}

//! The line with every <...> tag removed.
std::string strip_tags(std::string_view line) {
  std::string out;
  out.reserve(line.size());
  bool in_tag = false;
  for (char c : line) {
    if (c == '<') {
      in_tag = true;
    } else if (c == '>' && in_tag) {
      in_tag = false;
    } else if (!in_tag) {
      out.push_back(c);
    }
  }
  return out;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t pos = s.find(sep, start);
    if (pos == std::string_view::npos) {
      out.push_back(s.substr(start));
      return out;
    }
    out.push_back(s.substr(start, pos - start));
    start = pos + 1;
  }
}

//! Lines of a text without their end-of-line characters (LF or CRLF).
std::vector<std::string_view> split_lines(const std::string& text) {
  std::vector<std::string_view> lines = split(text, '\n');
  if (!lines.empty() && lines.back().empty()) lines.pop_back();
  for (auto& l : lines) {
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
  }
  return lines;
}

// ---------------------------------------------------------------- errors and numbers

[[noreturn]] void fail(const std::string& file, int line, const std::string& what) {
  throw InputError(where(file, line) + ": " + what);
}

//! A blank field is missing (NaN); anything else must be a whole number.
double parse_number(std::string_view text, const std::string& file, int line, std::string_view what,
                    std::string_view expected) {
  const std::string_view t = trim(text);
  if (t.empty()) return kMissing;
  const char* first = t.data();
  if (*first == '+') ++first;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(first, t.data() + t.size(), value);
  if (ec != std::errc() || ptr != t.data() + t.size() || !std::isfinite(value)) {
    fail(file, line,
         fmt::format("{} '{}' is not a number (expected {})", what, quote_input(t), expected));
  }
  return value;
}

//! Wyoming station-block value: "******" and -9999 mean unknown.
double parse_station_value(std::string_view text, const std::string& file, int line,
                           std::string_view what, std::string_view expected) {
  const std::string_view t = trim(text);
  if (t.empty() || t.find_first_not_of('*') == std::string_view::npos) return kMissing;
  const double v = parse_number(t, file, line, what, expected);
  return v <= -9999.0 ? kMissing : v;
}

//! Checks a level in SI units against physical bounds.
void validate(const SoundingLevel& l, const std::string& file) {
  if (!std::isnan(l.p_Pa) && !(l.p_Pa > 0.0 && l.p_Pa < 1.2e5)) {
    fail(
        file, l.line,
        fmt::format("pressure {:g} hPa is out of range (expected 0 < p < 1200 hPa)", l.p_Pa / 100));
  }
  if (!std::isnan(l.T_K) && !(l.T_K > 100.0 && l.T_K < 400.0)) {
    fail(file, l.line,
         fmt::format("temperature {:g} degC is out of range (expected -173 .. 127 degC)",
                     l.T_K - kCelsiusToKelvin));
  }
  if (!std::isnan(l.z_gpm) && !(l.z_gpm > -1000.0 && l.z_gpm < 1.0e5)) {
    fail(file, l.line,
         fmt::format("height {:g} m is out of range (expected -1000 .. 100000 m)", l.z_gpm));
  }
  if (!std::isnan(l.wind_dir_deg) && !(l.wind_dir_deg >= 0.0 && l.wind_dir_deg <= 360.0)) {
    fail(file, l.line,
         fmt::format("wind direction {:g} deg is out of range (expected 0 .. 360 deg)",
                     l.wind_dir_deg));
  }
  if (!std::isnan(l.wind_speed_mps) && !(l.wind_speed_mps >= 0.0 && l.wind_speed_mps < 250.0)) {
    fail(file, l.line,
         fmt::format("wind speed {:g} m/s is out of range (expected 0 .. 250 m/s)",
                     l.wind_speed_mps));
  }
}

// ---------------------------------------------------------------- row checks

//! Rows a reader dropped as malformed, for one warning (or one error).
struct RowDrops {
  int rows = 0;  //!< data rows looked at
  std::vector<int> lines;
  std::string first_reason;
  void add(int line, const std::string& reason) {
    if (lines.empty()) first_reason = reason;
    lines.push_back(line);
  }
  //! Warns on the sounding, or throws when more than max(3, 10 %) of the rows are bad.
  void finish(Sounding& s, const std::string& file) const {
    if (lines.empty()) return;
    std::string list;
    for (std::size_t k = 0; k < lines.size() && k < 8; ++k)
      list += (k ? ", " : "") + std::to_string(lines[k]);
    if (lines.size() > 8) list += ", ...";
    const int limit = std::max(3, rows / 10);
    if (static_cast<int>(lines.size()) > limit) {
      fail(file, lines.front(),
           fmt::format("{} of {} data lines are malformed (lines {}; first: {}); at most {} may "
                       "be dropped",
                       lines.size(), rows, list, first_reason, limit));
    }
    s.warnings.push_back(
        fmt::format("{}: dropped {} malformed data line(s) of {} (lines {}; {}: {})", file,
                    lines.size(), rows, list, lines.front(), first_reason));
  }
};

//! Decimals of a Wyoming TEXT:LIST column (F7.1 -> 1, I7 -> 0), -1 when unknown.
int wyoming_decimals(const std::string& name) {
  static const std::map<std::string, int> k = {
      {"PRES", 1}, {"HGHT", 0}, {"TEMP", 1}, {"DWPT", 1}, {"FRPT", 1}, {"RELH", 0}, {"RELI", 0},
      {"MIXR", 2}, {"DRCT", 0}, {"SKNT", 0}, {"THTA", 1}, {"THTE", 1}, {"THTV", 1}};
  const auto it = k.find(name);
  return it == k.end() ? -1 : it->second;
}

//! Why a TEXT:LIST data line does not fit the column layout ("" when it does):
//! each non-blank 7-character field holds one right-justified number with
//! a blank before it and its column's decimals; nothing beyond the last column.
std::string wyoming_row_layout(std::string_view l, const std::map<std::string, std::size_t>& col,
                               const std::vector<int>& decimals) {
  const std::size_t ncol = decimals.size();
  if (l.size() > 7 * ncol && !trim(l.substr(7 * ncol)).empty()) {
    return fmt::format("{} characters, text beyond the last column (expected at most {})", l.size(),
                       7 * ncol);
  }
  for (std::size_t k = 0; k < ncol; ++k) {
    const std::string_view f = field(l, 7 * k, 7);
    const std::string_view t = trim(f);
    if (t.empty()) continue;
    std::string name;
    for (const auto& [nm, kk] : col)
      if (kk == k) name = nm;
    const std::string where_col =
        fmt::format("{} (columns {}-{})", name.empty() ? "field" : name, 7 * k + 1, 7 * k + 7);
    if (f.size() < 7 || f.back() == ' ' || f.front() != ' ' ||
        t.find(' ') != std::string_view::npos) {
      return fmt::format("{} holds '{}', not a number right-justified in its 7 columns", where_col,
                         quote_input(f));
    }
    if (decimals[k] < 0) continue;
    const std::size_t dot = t.find('.');
    const int got = dot == std::string_view::npos ? 0 : static_cast<int>(t.size() - dot - 1);
    if (got != decimals[k]) {
      return fmt::format(
          "{} holds '{}' with {} decimal(s), expected {} as in that column "
          "(a missing or extra field shifts the columns)",
          where_col, quote_input(t), got, decimals[k]);
    }
  }
  return "";
}

//! Why a level's values contradict each other ("" when they agree): the dew
//! point cannot exceed the temperature, and the potential temperature the
//! file lists must be T (1000 hPa / p)^kappa. Tolerances: 0.15 K on the dew
//! point (both are rounded to 0.1 K); for THTA 0.6 K + 0.1 % (the 0.1 K and
//! 0.1 hPa rounding of T, p and THTA is below 0.3 K, and kappa = R/cp of
//! 0.2857 against the 0.2854 of cp = 1005.7 J/(kg K) differs by 0.1 % of
//! theta at 10 hPa); a shifted column is off by many kelvin.
std::string row_consistency(const SoundingLevel& lv, double dew_K, double theta_K) {
  if (!std::isnan(lv.T_K) && !std::isnan(dew_K) && dew_K > lv.T_K + 0.15) {
    return fmt::format("dew point {:g} degC above the temperature {:g} degC",
                       dew_K - kCelsiusToKelvin, lv.T_K - kCelsiusToKelvin);
  }
  if (!std::isnan(lv.T_K) && !std::isnan(lv.p_Pa) && !std::isnan(theta_K) && lv.p_Pa > 0.0 &&
      lv.T_K > 0.0) {
    const double theta = lv.T_K * std::pow(1.0e5 / lv.p_Pa, kKappa);
    if (std::abs(theta - theta_K) > 0.6 + 1.0e-3 * theta) {
      return fmt::format(
          "potential temperature {:g} K disagrees with {:g} K from the pressure {:g} hPa and the "
          "temperature {:g} degC",
          theta_K, theta, lv.p_Pa / kHpaToPa, lv.T_K - kCelsiusToKelvin);
    }
  }
  return "";
}

// ---------------------------------------------------------------- file access

//! Whole content of a file, as bytes.
std::string read_bytes(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    fail(file, 0, "cannot open sounding file (no such regular file)");
  }
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (f == nullptr) fail(file, 0, "cannot open sounding file");
  std::string bytes;
  char buffer[1 << 16];
  while (true) {
    const std::size_t n = std::fread(buffer, 1, sizeof buffer, f);
    bytes.append(buffer, n);
    if (n < sizeof buffer) break;
  }
  const bool bad = std::ferror(f) != 0;
  std::fclose(f);
  if (bad) fail(file, 0, "cannot read sounding file (I/O error)");
  return bytes;
}

//! Larger decompressed soundings are refused (a gzip bomb, not a sounding:
//! a whole IGRA2 station record is a few hundred MiB at most).
constexpr std::size_t kMaxDecompressedBytes = std::size_t{1} << 30;

bool is_gzip(std::string_view bytes) {
  return bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0x1f &&
         static_cast<unsigned char>(bytes[1]) == 0x8b;
}

// ---------------------------------------------------------------- Wyoming title

const char* const kMonths[12] = {"Jan", "Feb", "Mar", "Apr", "May", "Jun",
                                 "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"};

//! "<WMO> [<ID>] <Name> Observations at <HH>Z <DD> <Mon> <YYYY>".
void parse_wyoming_title(std::string_view title, Sounding& s, const std::string& file, int line) {
  const std::string_view t = trim(title);
  const std::size_t pos = t.find(" Observations at ");
  if (pos == std::string_view::npos) {
    fail(file, line,
         fmt::format("title '{}' lacks 'Observations at' (expected a Wyoming title)",
                     quote_input(t)));
  }
  const std::string_view head = trim(t.substr(0, pos));
  const std::size_t sp = head.find(' ');
  s.station_id = std::string(head.substr(0, sp));
  s.station_name = sp == std::string_view::npos ? "" : std::string(trim(head.substr(sp)));
  const std::string_view when = trim(t.substr(pos + 17));
  const std::vector<std::string_view> parts = split(when, ' ');
  const std::string bad =
      fmt::format("time '{}' in title is not 'HHZ DD Mon YYYY'", quote_input(when));
  if (parts.size() != 4 || parts[0].size() != 3 || parts[0][2] != 'Z') fail(file, line, bad);
  int month = 0;
  for (int m = 0; m < 12; ++m) {
    if (parts[2] == kMonths[m]) month = m + 1;
  }
  if (month == 0) fail(file, line, bad);
  const double hour = parse_number(parts[0].substr(0, 2), file, line, "hour", "HH");
  const double day = parse_number(parts[1], file, line, "day", "DD");
  const double year = parse_number(parts[3], file, line, "year", "YYYY");
  // Whole numbers in range before any conversion to int (a huge or negative
  // value was undefined behaviour or an exception of the wrong kind; found
  // by fuzzing). NaN fails every comparison.
  const auto whole_in = [](double v, double lo, double hi) {
    return v >= lo && v <= hi && v == std::floor(v);
  };
  if (!whole_in(hour, 0, 23) || !whole_in(day, 1, 31) || !whole_in(year, 1, 9999) ||
      !valid_date(static_cast<int>(year), month, static_cast<int>(day))) {
    fail(file, line, bad);
  }
  s.time_unix =
      unix_time(static_cast<int>(year), month, static_cast<int>(day), static_cast<int>(hour));
}

// ---------------------------------------------------------------- Wyoming TEXT:LIST

bool is_dashes(std::string_view l) {
  const std::string_view t = trim(l);
  return t.size() >= 20 && t.find_first_not_of('-') == std::string_view::npos;
}

//! Inside a table every line is a data line until a blank line, a tag or the
//! station block (so that a malformed number is reported, not skipped).
bool is_wyoming_data_line(std::string_view l) {
  const std::string_view t = trim(l);
  if (t.empty() || t.front() == '<') return false;
  return t.find("Station information") == std::string_view::npos;
}

// Long function: one pass over the text list's lines, a state machine of its sections.
std::vector<Sounding> read_wyoming_list(const std::vector<std::string_view>& lines,
                                        const std::string& file) {
  std::vector<Sounding> out;
  const std::size_t n = lines.size();
  std::size_t i = 0;
  while (i < n) {
    const std::string text = strip_tags(lines[i]);
    const int lineno = static_cast<int>(i) + 1;
    if (text.find(" Observations at ") != std::string::npos) {
      Sounding s;
      s.source = file;
      s.format = SoundingFormat::WyomingList;
      s.first_line = lineno;
      parse_wyoming_title(text, s, file, lineno);
      out.push_back(std::move(s));
      ++i;
      continue;
    }
    const std::string_view tt = trim(text);
    if (starts_with(tt, "PRES ") && !out.empty()) {
      // Column names line: 7-character fields.
      const std::string_view names = lines[i];
      std::map<std::string, std::size_t> col;
      const std::size_t ncol = (names.size() + 6) / 7;
      for (std::size_t k = 0; k < ncol; ++k) col[std::string(trim(field(names, 7 * k, 7)))] = k;
      for (const char* need : {"PRES", "HGHT", "TEMP"}) {
        if (!col.count(need)) {
          fail(file, lineno,
               fmt::format("column header '{}' lacks {} (expected the Wyoming TEXT:LIST columns)",
                           quote_input(trim(names)), need));
        }
      }
      // Units line, then dashes, then data.
      std::size_t j = i + 1;
      if (j < n && !is_dashes(lines[j])) ++j;
      if (j < n && is_dashes(lines[j])) ++j;
      Sounding& s = out.back();
      std::vector<int> decimals(ncol, -1);  // -1: column of unknown format
      for (const auto& [name, k] : col) decimals[k] = wyoming_decimals(name);
      RowDrops drops;
      for (; j < n && is_wyoming_data_line(lines[j]); ++j) {
        const std::string_view l = lines[j];
        const int ln = static_cast<int>(j) + 1;
        ++drops.rows;
        if (const std::string bad = wyoming_row_layout(l, col, decimals); !bad.empty()) {
          drops.add(ln, bad);
          continue;
        }
        auto get = [&](const char* name, const char* what, const char* unit) {
          const auto it = col.find(name);
          if (it == col.end()) return kMissing;
          return parse_number(field(l, 7 * it->second, 7), file, ln, what, unit);
        };
        SoundingLevel lv;
        lv.line = ln;
        lv.p_Pa = get("PRES", "pressure", "hPa") * kHpaToPa;
        lv.z_gpm = get("HGHT", "height", "geopotential m");
        lv.T_K = get("TEMP", "temperature", "degC") + kCelsiusToKelvin;
        lv.wind_dir_deg = get("DRCT", "wind direction", "degrees");
        lv.wind_speed_mps = get("SKNT", "wind speed", "knots") * kKnotToMps;
        const double dew_K = get("DWPT", "dew point", "degC") + kCelsiusToKelvin;
        const double theta_K = get("THTA", "potential temperature", "K");
        if (const std::string bad = row_consistency(lv, dew_K, theta_K); !bad.empty()) {
          drops.add(ln, bad);
          continue;
        }
        validate(lv, file);
        s.levels.push_back(lv);
      }
      drops.finish(s, file);
      i = j;
      continue;
    }
    if (tt == "Station information and sounding indices" && !out.empty()) {
      Sounding& s = out.back();
      std::size_t j = i + 1;
      bool seen = false;
      for (; j < n; ++j) {
        const std::string l = strip_tags(lines[j]);
        const int ln = static_cast<int>(j) + 1;
        const std::size_t colon = l.find(':');
        if (trim(l).empty()) {
          if (seen) break;
          continue;
        }
        if (colon == std::string::npos) break;
        seen = true;
        const std::string_view label = trim(std::string_view(l).substr(0, colon));
        const std::string_view value = trim(std::string_view(l).substr(colon + 1));
        if (label == "Station latitude") {
          s.lat_deg = parse_station_value(value, file, ln, "station latitude", "degrees");
        } else if (label == "Station longitude") {
          s.lon_deg = parse_station_value(value, file, ln, "station longitude", "degrees");
        } else if (label == "Station elevation") {
          s.elevation_m = parse_station_value(value, file, ln, "station elevation", "m");
        } else if (label == "Station number" && value != s.station_id) {
          s.warnings.push_back(fmt::format("{}: station number {} differs from title {}",
                                           where(file, ln), quote_input(value),
                                           quote_input(s.station_id)));
        }
      }
      if (!std::isnan(s.lat_deg) && std::abs(s.lat_deg) > 90.0) s.lat_deg = kMissing;
      if (!std::isnan(s.lon_deg) && std::abs(s.lon_deg) > 360.0) s.lon_deg = kMissing;
      i = j;
      continue;
    }
    ++i;
  }
  return out;
}

// ---------------------------------------------------------------- CSV layouts

//! Column index of a header name, or npos.
std::size_t column(const std::vector<std::string_view>& header, std::string_view name) {
  for (std::size_t k = 0; k < header.size(); ++k) {
    if (trim(header[k]) == name) return k;
  }
  return std::string_view::npos;
}

std::size_t require_column(const std::vector<std::string_view>& header, std::string_view name,
                           const std::string& file, int line) {
  const std::size_t k = column(header, name);
  if (k == std::string_view::npos) {
    fail(file, line, fmt::format("CSV header lacks column '{}'", name));
  }
  return k;
}

std::vector<Sounding> read_wyoming_csv(const std::vector<std::string_view>& lines,
                                       const std::string& file) {
  const std::vector<std::string_view> header = split(lines[0], ',');
  const std::size_t c_time = require_column(header, "time", file, 1);
  const std::size_t c_lon = require_column(header, "longitude", file, 1);
  const std::size_t c_lat = require_column(header, "latitude", file, 1);
  const std::size_t c_p = require_column(header, "pressure_hPa", file, 1);
  const std::size_t c_z = require_column(header, "geopotential height_m", file, 1);
  const std::size_t c_T = require_column(header, "temperature_C", file, 1);
  const std::size_t c_dir = require_column(header, "wind direction_degree", file, 1);
  const std::size_t c_spd = require_column(header, "wind speed_m/s", file, 1);

  // The station is not in the content: a leading "<digits>_" in the name.
  std::string id;
  const std::string stem = std::filesystem::path(file).filename().string();
  const std::size_t us = stem.find('_');
  if (us != std::string::npos && us >= 4 &&
      std::all_of(stem.begin(), stem.begin() + static_cast<std::ptrdiff_t>(us),
                  [](unsigned char c) { return std::isdigit(c); })) {
    id = stem.substr(0, us);
  }

  std::vector<Sounding> out;
  std::string current_time;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const int ln = static_cast<int>(i) + 1;
    if (trim(lines[i]).empty()) continue;
    const std::vector<std::string_view> f = split(lines[i], ',');
    if (f.size() != header.size()) {
      fail(
          file, ln,
          fmt::format("row has {} fields (expected {} as in the header)", f.size(), header.size()));
    }
    const std::string t(trim(f[c_time]));
    if (out.empty() || t != current_time) {
      Sounding s;
      s.source = file;
      s.format = SoundingFormat::WyomingCsv;
      s.first_line = ln;
      s.station_id = id;
      if (id.empty()) {
        s.warnings.push_back(file + ": station id is not in a TEXT:CSV file and not in its name");
      } else {
        s.warnings.push_back(file + ": station id " + id + " taken from the file name");
      }
      try {
        s.time_unix = parse_iso8601(t);
      } catch (const std::invalid_argument&) {
        fail(file, ln,
             fmt::format("time '{}' is not a date (expected YYYY-MM-DD HH:MM:SS)", quote_input(t)));
      }
      const double lon = parse_number(f[c_lon], file, ln, "longitude", "degrees east");
      const double lat = parse_number(f[c_lat], file, ln, "latitude", "degrees north");
      // -99.99 marks an unknown position.
      s.lon_deg = (std::isnan(lon) || std::abs(lon + 99.99) < 1e-6 || std::abs(lon) > 360.0)
                      ? kMissing
                      : lon;
      s.lat_deg = (std::isnan(lat) || std::abs(lat + 99.99) < 1e-6 || std::abs(lat) > 90.0)
                      ? kMissing
                      : lat;
      current_time = t;
      out.push_back(std::move(s));
    }
    SoundingLevel lv;
    lv.line = ln;
    lv.p_Pa = parse_number(f[c_p], file, ln, "pressure", "hPa") * kHpaToPa;
    lv.z_gpm = parse_number(f[c_z], file, ln, "height", "geopotential m");
    lv.T_K = parse_number(f[c_T], file, ln, "temperature", "degC") + kCelsiusToKelvin;
    lv.wind_dir_deg = parse_number(f[c_dir], file, ln, "wind direction", "degrees");
    lv.wind_speed_mps = parse_number(f[c_spd], file, ln, "wind speed", "m/s");
    validate(lv, file);
    out.back().levels.push_back(lv);
  }
  return out;
}

std::vector<Sounding> read_wyoming_derived_csv(const std::vector<std::string_view>& lines,
                                               const std::string& file) {
  std::vector<Sounding> out;
  std::size_t c_p = 0, c_z = 0, c_T = 0, c_dir = 0, c_spd = 0, ncol = 0;
  bool have_header = false;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const int ln = static_cast<int>(i) + 1;
    const std::string_view l = lines[i];
    if (trim(l).empty()) continue;
    if (l[0] == '#') {
      Sounding s;
      s.source = file;
      s.format = SoundingFormat::WyomingDerivedCsv;
      s.first_line = ln;
      parse_wyoming_title(l.substr(1), s, file, ln);
      out.push_back(std::move(s));
      have_header = false;
      continue;
    }
    if (out.empty()) fail(file, ln, "data before the '# <title>' line");
    if (!have_header) {
      const std::vector<std::string_view> h = split(l, ',');
      c_p = require_column(h, "p [hPa]", file, ln);
      c_z = require_column(h, "z [m]", file, ln);
      c_T = require_column(h, "T [C]", file, ln);
      c_dir = require_column(h, "wdir [deg]", file, ln);
      c_spd = require_column(h, "SKNT [knot]", file, ln);
      ncol = h.size();
      have_header = true;
      continue;
    }
    const std::vector<std::string_view> f = split(l, ',');
    if (f.size() != ncol) {
      fail(file, ln,
           fmt::format("row has {} fields (expected {} as in the header)", f.size(), ncol));
    }
    SoundingLevel lv;
    lv.line = ln;
    lv.p_Pa = parse_number(f[c_p], file, ln, "pressure", "hPa") * kHpaToPa;
    lv.z_gpm = parse_number(f[c_z], file, ln, "height", "geopotential m");
    lv.T_K = parse_number(f[c_T], file, ln, "temperature", "degC") + kCelsiusToKelvin;
    lv.wind_dir_deg = parse_number(f[c_dir], file, ln, "wind direction", "degrees");
    lv.wind_speed_mps = parse_number(f[c_spd], file, ln, "wind speed", "knots") * kKnotToMps;
    validate(lv, file);
    out.back().levels.push_back(lv);
  }
  return out;
}

// ---------------------------------------------------------------- IGRA2

//! IGRA2 integer field: -8888 (removed by QA) and -9999 (missing) are NaN.
double igra_int(std::string_view line, std::size_t col1, std::size_t width, const std::string& file,
                int ln, const char* what, const char* unit) {
  const double v = parse_number(field(line, col1 - 1, width), file, ln, what, unit);
  if (std::isnan(v) || v == -8888.0 || v == -9999.0) return kMissing;
  // A field of `width` characters holds an integer of fewer than 10^width in
  // magnitude; a float spelling such as "1e48" in a 4-character year field
  // (found by fuzzing: UB in the int conversion) is no IGRA2 integer.
  if (v != std::floor(v) || std::abs(v) >= std::pow(10.0, static_cast<double>(width))) {
    fail(file, ln,
         fmt::format("{} '{}' is not an integer of at most {} digits (expected {})", what,
                     quote_input(trim(field(line, col1 - 1, width))), width, unit));
  }
  return v;
}

bool looks_like_igra_data(std::string_view l) {
  return l.size() >= 45 && l.size() <= 60 && (l[0] >= '1' && l[0] <= '3') &&
         (l[1] >= '0' && l[1] <= '2') && l[2] == ' ';
}

struct IgraHeader {
  std::string id;
  double time_unix = kMissing;
  double lat = kMissing, lon = kMissing;
  int numlev = 0;
  std::string warning;  //!< set when the time is unknown
};

IgraHeader parse_igra_header(std::string_view l, const std::string& file, int ln) {
  if (l.size() > 100) {
    fail(file, ln,
         fmt::format("header of {} characters is an IGRA2 derived-parameter record (-drvd.txt: "
                     "sounding indices, not sounding data; expected a -data.txt file with "
                     "71-character headers)",
                     l.size()));
  }
  if (l.size() < 36) {
    fail(file, ln,
         fmt::format("IGRA2 header '{}' has {} characters (expected 71)", quote_input(trim(l)),
                     l.size()));
  }
  IgraHeader h;
  h.id = std::string(trim(field(l, 1, 11)));
  const double year = igra_int(l, 14, 4, file, ln, "year", "YYYY");
  const double month = igra_int(l, 19, 2, file, ln, "month", "MM");
  const double day = igra_int(l, 22, 2, file, ln, "day", "DD");
  double hour = igra_int(l, 25, 2, file, ln, "hour", "HH, 99 = missing");
  const double reltime = igra_int(l, 28, 4, file, ln, "release time", "HHMM, 9999 = missing");
  const double numlev = igra_int(l, 33, 4, file, ln, "number of levels", "integer");
  if (std::isnan(year) || std::isnan(month) || std::isnan(day) ||
      !valid_date(static_cast<int>(year), static_cast<int>(month), static_cast<int>(day))) {
    fail(file, ln,
         fmt::format("date '{}' is not a valid date (expected YYYY MM DD)",
                     quote_input(field(l, 13, 10))));
  }
  if (std::isnan(numlev) || numlev < 0) {
    fail(file, ln,
         fmt::format("NUMLEV '{}' is not a level count", quote_input(trim(field(l, 32, 4)))));
  }
  h.numlev = static_cast<int>(numlev);
  if ((std::isnan(hour) || hour == 99) && !std::isnan(reltime) && reltime != 9999) {
    hour = std::floor(reltime / 100);
  }
  if (std::isnan(hour) || hour < 0 || hour > 23) {
    h.warning =
        fmt::format("{}: nominal hour and release time unknown: time unknown", where(file, ln));
  } else {
    h.time_unix = unix_time(static_cast<int>(year), static_cast<int>(month), static_cast<int>(day),
                            static_cast<int>(hour));
  }
  const double lat = igra_int(l, 56, 7, file, ln, "latitude", "degrees x 10000");
  const double lon = igra_int(l, 64, 8, file, ln, "longitude", "degrees x 10000");
  if (!std::isnan(lat) && std::abs(lat) <= 900000) h.lat = lat / 1.0e4;
  if (!std::isnan(lon) && std::abs(lon) <= 1800000) h.lon = lon / 1.0e4;
  return h;
}

SoundingLevel parse_igra_level(std::string_view l, const std::string& file, int ln) {
  if (l.size() > 100) {
    fail(file, ln,
         fmt::format("record of {} characters is an IGRA2 derived-parameter record (-drvd.txt: "
                     "not sounding data; expected 51-character data records)",
                     l.size()));
  }
  if (!looks_like_igra_data(l)) {
    fail(file, ln,
         fmt::format("'{}' is not an IGRA2 data record (expected 51 characters, level type "
                     "digits in columns 1-2)",
                     quote_input(trim(l))));
  }
  SoundingLevel lv;
  lv.line = ln;
  lv.p_Pa = igra_int(l, 10, 6, file, ln, "pressure", "Pa");
  lv.z_gpm = igra_int(l, 17, 5, file, ln, "geopotential height", "m");
  lv.T_K = igra_int(l, 23, 5, file, ln, "temperature", "tenths of degC") / 10.0 + kCelsiusToKelvin;
  lv.wind_dir_deg = igra_int(l, 41, 5, file, ln, "wind direction", "degrees");
  lv.wind_speed_mps = igra_int(l, 47, 5, file, ln, "wind speed", "tenths of m/s") / 10.0;
  validate(lv, file);
  return lv;
}

std::vector<Sounding> read_igra2(const std::vector<std::string_view>& lines,
                                 const std::string& file) {
  std::vector<Sounding> out;
  std::vector<std::pair<std::size_t, std::string>> skipped;  // (index in out, message)
  Sounding cur;
  int announced = -1;  // -1: headerless
  bool open = false;
  auto finish = [&]() {
    if (!open) return;
    const int got = static_cast<int>(cur.levels.size());
    if (announced >= 0 && got == 0) {
      skipped.emplace_back(out.size(),
                           fmt::format("{}: truncated: header announces {} levels, 0 follow; "
                                       "sounding {} {} skipped",
                                       where(file, cur.first_line), announced, cur.station_id,
                                       std::isnan(cur.time_unix) ? std::string("(time unknown)")
                                                                 : iso8601(cur.time_unix)));
    } else {
      if (announced >= 0 && got < announced) {
        cur.warnings.push_back(fmt::format("{}: truncated: header announces {} levels, {} follow",
                                           where(file, cur.first_line), announced, got));
      } else if (announced >= 0 && got > announced) {
        cur.warnings.push_back(fmt::format("{}: header announces {} levels, {} follow",
                                           where(file, cur.first_line), announced, got));
      }
      out.push_back(std::move(cur));
    }
    cur = Sounding{};
    open = false;
  };
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const int ln = static_cast<int>(i) + 1;
    const std::string_view l = lines[i];
    if (trim(l).empty()) continue;
    if (l[0] == '#') {
      finish();
      const IgraHeader h = parse_igra_header(l, file, ln);
      cur.source = file;
      cur.format = SoundingFormat::Igra2;
      cur.first_line = ln;
      cur.station_id = h.id;
      cur.lat_deg = h.lat;
      cur.lon_deg = h.lon;
      cur.time_unix = h.time_unix;
      if (!h.warning.empty()) cur.warnings.push_back(h.warning);
      announced = h.numlev;
      open = true;
      continue;
    }
    if (!open) {
      if (!out.empty()) fail(file, ln, "data record outside a sounding");
      cur.source = file;
      cur.format = SoundingFormat::Igra2;
      cur.first_line = ln;
      cur.warnings.push_back(
          file + ": IGRA2 data without a '#' header line: station, position and time unknown");
      announced = -1;
      open = true;
    }
    cur.levels.push_back(parse_igra_level(l, file, ln));
  }
  finish();
  for (const auto& [index, msg] : skipped) {
    if (out.empty()) break;
    out[index > 0 ? index - 1 : 0].warnings.push_back(msg);
  }
  return out;
}

// ---------------------------------------------------------------- detection

SoundingFormat detect(const std::vector<std::string_view>& lines, const std::string& file) {
  std::size_t first = 0;
  while (first < lines.size() && trim(lines[first]).empty()) ++first;
  if (first == lines.size()) fail(file, 0, "file is empty (expected a sounding)");
  const std::string_view l0 = lines[first];
  const int ln = static_cast<int>(first) + 1;
  if (starts_with(l0, "time,longitude,latitude,")) return SoundingFormat::WyomingCsv;
  if (l0[0] == '#') {
    if (l0.find(" Observations at ") != std::string_view::npos) {
      return SoundingFormat::WyomingDerivedCsv;
    }
    return SoundingFormat::Igra2;
  }
  bool title = false, table = false;
  for (const auto& l : lines) {
    if (l.find(" Observations at ") != std::string_view::npos) title = true;
    if (l.find("PRES   HGHT") != std::string_view::npos) table = true;
    if (title && table) return SoundingFormat::WyomingList;
  }
  if (looks_like_igra_data(l0)) return SoundingFormat::Igra2;
  fail(file, ln,
       fmt::format("unknown sounding layout: first line '{}' (expected a Wyoming TEXT:LIST page, "
                   "a Wyoming CSV, or an IGRA2 data file)",
                   quote_input(trim(l0))));
}

std::vector<Sounding> parse_text(const std::string& text, const std::string& file,
                                 std::optional<SoundingFormat> format = std::nullopt) {
  const std::vector<std::string_view> lines = split_lines(text);
  if (lines.empty()) fail(file, 0, "file is empty (expected a sounding)");
  std::vector<Sounding> out;
  switch (format ? *format : detect(lines, file)) {
    case SoundingFormat::WyomingList:
      out = read_wyoming_list(lines, file);
      break;
    case SoundingFormat::WyomingCsv:
      out = read_wyoming_csv(lines, file);
      break;
    case SoundingFormat::WyomingDerivedCsv:
      out = read_wyoming_derived_csv(lines, file);
      break;
    case SoundingFormat::Igra2:
      out = read_igra2(lines, file);
      break;
  }
  // A title or header without data rows (a "Can't get ..." page, a file cut
  // after its column line) is not a sounding, in every layout: skipped with
  // a warning on a neighbouring sounding, an input error when none is left.
  std::vector<Sounding> kept;
  std::vector<std::string> orphans;  // warnings before the first kept sounding
  for (auto& s : out) {
    if (s.levels.empty()) {
      std::string w = fmt::format("{}: sounding '{} {}' has no data levels; skipped",
                                  where(file, s.first_line), s.station_id, s.station_name);
      (kept.empty() ? orphans : kept.back().warnings).push_back(std::move(w));
      continue;
    }
    kept.push_back(std::move(s));
  }
  if (kept.empty()) {
    fail(file, out.empty() ? 0 : out.front().first_line,
         out.empty() ? "holds no sounding with data levels"
                     : fmt::format("holds no sounding with data levels ({} title(s) without data "
                                   "rows)",
                                   out.size()));
  }
  kept.front().warnings.insert(kept.front().warnings.begin(), orphans.begin(), orphans.end());
  return kept;
}

}  // namespace

std::string gunzip(std::string_view data, const std::string& source) {
  // zlib's inflate with the gzip wrapper (window bits 16 + 15) checks each
  // member's trailer: CRC32 of the data and ISIZE (length mod 2^32). A
  // stream that ends before its trailer is a truncated file; bytes after the
  // last member must be another member (RFC 1952 §2.2), not garbage.
  std::string out;
  z_stream zs{};
  if (inflateInit2(&zs, 16 + MAX_WBITS) != Z_OK) fail(source, 0, "cannot start gzip decompression");
  struct Guard {
    z_stream* z;
    ~Guard() { inflateEnd(z); }
  } guard{&zs};
  std::size_t pos = 0;
  char buffer[1 << 16];
  int members = 0;
  while (pos < data.size()) {
    if (members > 0) {
      if (!is_gzip(data.substr(pos))) {
        fail(source, 0,
             fmt::format("{} byte(s) of data after the end of the gzip stream at byte {} (expected "
                         "another gzip member or the end of the file)",
                         data.size() - pos, pos));
      }
      inflateReset(&zs);
    }
    int rc = Z_OK;
    do {
      const std::size_t chunk = std::min<std::size_t>(data.size() - pos, 1u << 30);
      zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data() + pos));
      zs.avail_in = static_cast<uInt>(chunk);
      zs.next_out = reinterpret_cast<Bytef*>(buffer);
      zs.avail_out = sizeof buffer;
      rc = inflate(&zs, Z_NO_FLUSH);
      pos += chunk - zs.avail_in;
      out.append(buffer, sizeof buffer - zs.avail_out);
      if (out.size() > kMaxDecompressedBytes) {
        fail(source, 0,
             fmt::format("decompresses to more than {} MiB (expected a sounding file)",
                         kMaxDecompressedBytes >> 20));
      }
      if (rc == Z_DATA_ERROR) {
        const std::string msg = zs.msg ? zs.msg : "invalid data";
        if (msg == "incorrect data check") {
          fail(source, 0,
               "gzip CRC32 check failed (the data do not match the checksum in the trailer: the "
               "file is corrupt)");
        }
        if (msg == "incorrect length check") {
          fail(source, 0,
               "gzip length check failed (the data length does not match the ISIZE in the "
               "trailer: the file is corrupt)");
        }
        fail(source, 0, fmt::format("is not valid gzip data ({})", msg));
      }
      if (rc == Z_MEM_ERROR) fail(source, 0, "out of memory while decompressing");
      if (rc == Z_BUF_ERROR && pos == data.size() && zs.avail_out != 0) break;
    } while (rc != Z_STREAM_END && !(pos == data.size() && zs.avail_out != 0));
    if (rc != Z_STREAM_END) {
      fail(source, 0,
           fmt::format("gzip stream is truncated: it ends after {} compressed bytes without its "
                       "end-of-stream marker and 8-byte trailer (CRC32, length): the file is "
                       "incomplete",
                       data.size()));
    }
    ++members;
  }
  if (members == 0) fail(source, 0, "gzip stream is empty");
  return out;
}

std::string decode_sounding_bytes(std::string bytes, const std::string& source) {
  if (bytes.size() >= 4 && bytes[0] == 'P' && bytes[1] == 'K' && bytes[2] == 3 && bytes[3] == 4) {
    fail(source, 0,
         "is a zip archive, which is not supported (expected a plain text or .gz file: "
         "unzip it first)");
  }
  if (is_gzip(bytes)) bytes = gunzip(bytes, source);
  // A UTF-8 byte order mark (editors on Windows write one) is not content.
  if (bytes.size() >= 3 && bytes.compare(0, 3, "\xEF\xBB\xBF") == 0) bytes.erase(0, 3);
  // No text sounding holds a NUL byte; kept, it would cut a station name or
  // a field short wherever a C string is made of it (HDF5 attributes).
  if (const std::size_t z = bytes.find('\0'); z != std::string::npos) {
    const auto line = static_cast<int>(std::count(
                          bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(z), '\n')) +
                      1;
    const std::size_t bol = bytes.rfind('\n', z);
    const std::size_t col = z - (bol == std::string::npos ? 0 : bol + 1) + 1;
    fail(source, line,
         fmt::format("a NUL byte at column {}: a text sounding holds none (expected plain text; "
                     "UTF-16 text, a binary file or a damaged download?)",
                     col));
  }
  return bytes;
}

std::vector<Sounding> parse_sounding_bytes(std::string bytes, const std::string& source,
                                           std::optional<SoundingFormat> format) {
  const std::string text = decode_sounding_bytes(std::move(bytes), source);
  return parse_text(text, source, format);
}

std::vector<Sounding> read_sounding_file(const std::filesystem::path& path) {
  return parse_sounding_bytes(read_bytes(path), path.string());
}

Sounding read_sounding_at(const std::filesystem::path& path, double t_unix, double tolerance_s) {
  std::vector<Sounding> all = read_sounding_file(path);
  std::size_t best = all.size();
  double best_dt = tolerance_s;
  for (std::size_t k = 0; k < all.size(); ++k) {
    if (std::isnan(all[k].time_unix)) continue;
    const double dt = std::abs(all[k].time_unix - t_unix);
    if (dt <= best_dt) {
      best_dt = dt;
      best = k;
    }
  }
  if (best == all.size()) {
    std::string have;
    for (std::size_t k = 0; k < all.size() && k < 5; ++k) {
      have += (k ? ", " : "") + (std::isnan(all[k].time_unix) ? std::string("time unknown")
                                                              : iso8601(all[k].time_unix));
    }
    if (all.size() > 5) have += fmt::format(", ... ({} soundings)", all.size());
    fail(path.string(), 0,
         fmt::format("no sounding at {} within {:g} h (file holds: {})", iso8601(t_unix),
                     tolerance_s / 3600.0, have));
  }
  return std::move(all[best]);
}

std::vector<SoundingIndexEntry> index_sounding_file(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::vector<SoundingIndexEntry> out;
  const std::string text = decode_sounding_bytes(read_bytes(path), file);
  const std::vector<std::string_view> lines = split_lines(text);
  if (detect(lines, file) == SoundingFormat::Igra2) {
    // Headers only; a header followed directly by another header (or the end)
    // announces a sounding without data, which read_sounding_file skips too.
    bool pending = false;
    SoundingIndexEntry e;
    bool headerless = true;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const std::string_view l = lines[i];
      if (trim(l).empty()) continue;
      if (l[0] == '#') {
        headerless = false;
        const IgraHeader h = parse_igra_header(l, file, static_cast<int>(i) + 1);
        e = SoundingIndexEntry{path, h.time_unix, h.id};
        pending = true;
      } else if (pending) {
        out.push_back(e);
        pending = false;
      }
    }
    if (headerless) out.push_back(SoundingIndexEntry{path, kMissing, ""});
    if (out.empty()) fail(file, 0, "holds no sounding with data levels");
    return out;
  }
  for (const Sounding& s : parse_text(text, file)) {
    out.push_back(SoundingIndexEntry{path, s.time_unix, s.station_id});
  }
  return out;
}

}  // namespace sabat::atmosphere
