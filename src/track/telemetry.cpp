#include "sabat/track/telemetry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/ensemble/statistics.hpp"

namespace sabat::track {

namespace {

constexpr double kFootM = 0.3048;  // international foot (APRS /A= is in feet)

std::string trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return std::string(s.substr(a, b - a));
}

std::vector<std::string> split(std::string_view s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= s.size(); ++i)
    if (i == s.size() || s[i] == sep) {
      out.emplace_back(s.substr(start, i - start));
      start = i + 1;
    }
  return out;
}

//! A finite number filling the whole field, or nullopt.
std::optional<double> number(std::string_view s) {
  const std::string t = trim(s);
  if (t.empty()) return std::nullopt;
  double v = 0.0;
  const char* first = t.data();
  if (*first == '+') ++first;
  const auto [p, ec] = std::from_chars(first, t.data() + t.size(), v);
  if (ec != std::errc() || p != t.data() + t.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

//! Digits only, exactly n of them.
std::optional<int> digits(std::string_view s, std::size_t n) {
  if (s.size() != n) return std::nullopt;
  int v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return std::nullopt;
    v = v * 10 + (c - '0');
  }
  return v;
}

struct RowError {
  std::string reason;
};

//! Time of day [s] from "hhmmss[.sss]".
double time_of_day(std::string_view s) {
  if (s.size() < 6) throw RowError{fmt::format("time '{}': expected hhmmss[.ss]", s)};
  const auto hh = digits(s.substr(0, 2), 2), mm = digits(s.substr(2, 2), 2);
  const auto ss = number(s.substr(4));
  if (!hh || !mm || !ss || *hh > 23 || *mm > 59 || *ss < 0.0 || *ss >= 61.0)
    throw RowError{fmt::format("time '{}': expected hhmmss[.ss]", s)};
  return *hh * 3600.0 + *mm * 60.0 + *ss;
}

//! NMEA ddmm.mmmm / dddmm.mmmm with its hemisphere.
double nmea_angle(std::string_view value, std::string_view hemi, int deg_digits, double max_deg) {
  const std::string v = trim(value);
  const auto dot = v.find('.');
  const std::size_t int_len = dot == std::string::npos ? v.size() : dot;
  if (int_len != static_cast<std::size_t>(deg_digits + 2))
    throw RowError{fmt::format("angle '{}': expected {}mm.mmmm", v,
                               std::string(static_cast<std::size_t>(deg_digits), 'd'))};
  const auto d = digits(std::string_view(v).substr(0, static_cast<std::size_t>(deg_digits)),
                        static_cast<std::size_t>(deg_digits));
  const auto m = number(std::string_view(v).substr(static_cast<std::size_t>(deg_digits)));
  if (!d || !m || *m < 0.0 || *m >= 60.0)
    throw RowError{fmt::format("angle '{}': expected degrees and minutes", v)};
  double deg = *d + *m / 60.0;
  if (deg > max_deg) throw RowError{fmt::format("angle '{}': beyond {} degrees", v, max_deg)};
  const std::string h = trim(hemi);
  if (h == "S" || h == "W")
    deg = -deg;
  else if (h != "N" && h != "E")
    throw RowError{fmt::format("hemisphere '{}': expected N, S, E or W", h)};
  if ((deg_digits == 2) != (h == "N" || h == "S"))
    throw RowError{fmt::format("hemisphere '{}' does not fit the field", h)};
  return deg;
}

bool is_comment(const std::string& t) {
  return t.empty() || t[0] == '#';
}

// ---------------------------------------------------------------------------
// The reader shared by the formats: the order and jump checks.

class Collector {
 public:
  Collector(Telemetry& t, const TelemetryOptions& o) : t_(t), o_(o) {}
  void reject(std::size_t line, std::string reason) {
    t_.rejected.push_back({line, std::move(reason)});
  }
  void offer(Fix f) {
    if (!(f.lat_deg >= -90.0 && f.lat_deg <= 90.0))
      return reject(f.line, fmt::format("latitude {} outside [-90, 90]", f.lat_deg));
    if (!(f.lon_deg >= -180.0 && f.lon_deg <= 360.0))
      return reject(f.line, fmt::format("longitude {} outside [-180, 360]", f.lon_deg));
    if (f.lon_deg > 180.0) f.lon_deg -= 360.0;
    if (!(f.altitude_m >= -500.0 && f.altitude_m <= 60000.0))
      return reject(f.line, fmt::format("altitude {} m outside [-500, 60000] m", f.altitude_m));
    if (!t_.fixes.empty()) {
      const Fix& p = t_.fixes.back();
      const double dt = f.time_unix - p.time_unix;
      if (!(dt > 0.0))
        return reject(f.line, fmt::format("time {} is not after the previous fix ({}, line {})",
                                          iso8601(f.time_unix), iso8601(p.time_unix), p.line));
      const double dh =
          ensemble::geodesic_distance_km(p.lat_deg, p.lon_deg, f.lat_deg, f.lon_deg) * 1000.0;
      if (dh / dt > o_.max_horizontal_speed_mps)
        return reject(f.line,
                      fmt::format("impossible jump: {:.0f} m in {:.0f} s from line {} ({:.0f} m/s "
                                  "> max_horizontal_speed_mps = {})",
                                  dh, dt, p.line, dh / dt, o_.max_horizontal_speed_mps));
      const double vz = std::abs(f.altitude_m - p.altitude_m) / dt;
      if (vz > o_.max_vertical_speed_mps)
        return reject(f.line, fmt::format("impossible jump: {:.0f} m of altitude in {:.0f} s from "
                                          "line {} ({:.0f} m/s > max_vertical_speed_mps = {})",
                                          f.altitude_m - p.altitude_m, dt, p.line, vz,
                                          o_.max_vertical_speed_mps));
    }
    t_.fixes.push_back(f);
  }

 private:
  Telemetry& t_;
  const TelemetryOptions& o_;
};

// ---------------------------------------------------------------------------
// CSV

enum class Col { Time, Lat, Lon, Alt, Pressure, Ascent, GasT, FilmT, Ballast, Valve };
struct ColName {
  const char* name;
  Col col;
};
constexpr ColName kColumns[] = {
    {"time", Col::Time},
    {"latitude_deg", Col::Lat},
    {"longitude_deg", Col::Lon},
    {"altitude_m", Col::Alt},
    {"pressure_Pa", Col::Pressure},
    {"ascent_rate_mps", Col::Ascent},
    {"gas_temperature_K", Col::GasT},
    {"film_temperature_K", Col::FilmT},
    {"ballast_dropped_kg", Col::Ballast},
    {"valve_time_s", Col::Valve},
};

double csv_time(const std::string& s) {
  if (const auto v = number(s)) return *v;
  try {
    return parse_iso8601(trim(s));
  } catch (const std::exception&) {
    throw RowError{
        fmt::format("time '{}': expected ISO 8601 (2026-12-20T15:04:05Z) or Unix "
                    "seconds",
                    trim(s))};
  }
}

// Long function: one pass over the lines: the header's columns, then each row's validated fields.
void read_csv(const std::vector<std::string>& lines, Telemetry& t, Collector& c) {
  std::vector<std::optional<Col>> cols;
  std::size_t header_line = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string row = trim(lines[i]);
    if (is_comment(row)) continue;
    const std::size_t ln = i + 1;
    if (!header_line) {
      header_line = ln;
      for (const std::string& h : split(row, ',')) {
        const std::string name = trim(h);
        const auto it = std::find_if(std::begin(kColumns), std::end(kColumns),
                                     [&](const ColName& k) { return name == k.name; });
        if (it == std::end(kColumns)) {
          t.warnings.push_back(
              fmt::format("{}:{}: column '{}' is not read (known: time, "
                          "latitude_deg, longitude_deg, altitude_m, pressure_Pa, "
                          "ascent_rate_mps, gas_temperature_K, "
                          "film_temperature_K, ballast_dropped_kg, valve_time_s)",
                          t.source, ln, name));
          cols.emplace_back();
        } else {
          if (std::find(cols.begin(), cols.end(), std::optional<Col>(it->col)) != cols.end())
            throw InputError(fmt::format("{}:{}: column '{}' appears twice", t.source, ln, name));
          cols.emplace_back(it->col);
        }
      }
      for (const char* req : {"time", "latitude_deg", "longitude_deg", "altitude_m"}) {
        const auto it = std::find_if(std::begin(kColumns), std::end(kColumns),
                                     [&](const ColName& k) { return std::string(req) == k.name; });
        if (std::find(cols.begin(), cols.end(), std::optional<Col>(it->col)) == cols.end())
          throw InputError(
              fmt::format("{}:{}: the header has no '{}' column (required: time, "
                          "latitude_deg, longitude_deg, altitude_m)",
                          t.source, ln, req));
      }
      continue;
    }
    try {
      const std::vector<std::string> f = split(row, ',');
      if (f.size() != cols.size())
        throw RowError{fmt::format("{} fields, the header (line {}) has {}", f.size(), header_line,
                                   cols.size())};
      Fix x;
      x.line = ln;
      for (std::size_t k = 0; k < f.size(); ++k) {
        if (!cols[k]) continue;
        if (*cols[k] == Col::Time) {
          x.time_unix = csv_time(f[k]);
          continue;
        }
        const auto v = number(f[k]);
        const bool required = *cols[k] == Col::Lat || *cols[k] == Col::Lon || *cols[k] == Col::Alt;
        if (!v && (required || !trim(f[k]).empty()))
          throw RowError{fmt::format("field {} '{}': expected a number", k + 1, trim(f[k]))};
        const double val = v ? *v : kNoValue;
        switch (*cols[k]) {
          case Col::Lat:
            x.lat_deg = val;
            break;
          case Col::Lon:
            x.lon_deg = val;
            break;
          case Col::Alt:
            x.altitude_m = val;
            break;
          case Col::Pressure:
            x.pressure_Pa = val;
            break;
          case Col::Ascent:
            x.ascent_rate_mps = val;
            break;
          case Col::GasT:
            x.gas_temperature_K = val;
            break;
          case Col::FilmT:
            x.film_temperature_K = val;
            break;
          case Col::Ballast:
            x.ballast_dropped_kg = val;
            break;
          case Col::Valve:
            x.valve_time_s = val;
            break;
          case Col::Time:
            break;
        }
      }
      c.offer(x);
    } catch (const RowError& e) {
      c.reject(ln, e.reason);
    }
  }
  if (!header_line) throw InputError(fmt::format("{}: no header line", t.source));
}

// ---------------------------------------------------------------------------
// NMEA 0183

//! The fields of a sentence after its checksum is checked.
std::vector<std::string> nmea_fields(const std::string& s) {
  if (s.empty() || s[0] != '$') throw RowError{"not an NMEA sentence (no leading '$')"};
  const auto star = s.find('*');
  if (star == std::string::npos) throw RowError{"no checksum ('*hh')"};
  const std::string body = s.substr(1, star - 1);
  const std::string hex = trim(s.substr(star + 1));
  unsigned given = 0;
  const auto [p, ec] = std::from_chars(hex.data(), hex.data() + hex.size(), given, 16);
  if (hex.size() != 2 || ec != std::errc() || p != hex.data() + hex.size())
    throw RowError{fmt::format("checksum '{}': expected two hex digits", hex)};
  const unsigned actual = nmea_checksum(body);
  if (actual != given)
    throw RowError{fmt::format("checksum {:02X} given, {:02X} computed", given, actual)};
  return split(body, ',');
}

void read_nmea(const std::vector<std::string>& lines, Collector& c, const TelemetryOptions& o) {
  double date = o.date_unix;  // UTC midnight of the current day
  double last_tod = kNoValue;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string row = trim(lines[i]);
    if (is_comment(row)) continue;
    const std::size_t ln = i + 1;
    try {
      const std::vector<std::string> f = nmea_fields(row);
      const std::string type = f[0].size() >= 5 ? f[0].substr(f[0].size() - 3) : "";
      if (type == "RMC") {
        if (f.size() < 10) throw RowError{"RMC with fewer than 10 fields"};
        const std::string d = trim(f[9]);
        const auto dd = digits(std::string_view(d).substr(0, 2), 2);
        const auto mo = d.size() == 6 ? digits(std::string_view(d).substr(2, 2), 2) : std::nullopt;
        const auto yy = d.size() == 6 ? digits(std::string_view(d).substr(4, 2), 2) : std::nullopt;
        if (!dd || !mo || !yy || !valid_date((*yy >= 80 ? 1900 : 2000) + *yy, *mo, *dd))
          throw RowError{fmt::format("RMC date '{}': expected ddmmyy", d)};
        // Two-digit years: 80-99 are 1980-1999 (GPS began in 1980), 00-79 2000-2079.
        date = unix_time((*yy >= 80 ? 1900 : 2000) + *yy, *mo, *dd);
        last_tod = kNoValue;
        continue;
      }
      if (type != "GGA") continue;  // GSV, GSA, VTG...: no position fix
      if (f.size() < 10) throw RowError{"GGA with fewer than 10 fields"};
      if (trim(f[6]) == "0" || trim(f[6]).empty()) throw RowError{"GGA fix quality 0 (no fix)"};
      if (!std::isfinite(date))
        throw RowError{"GGA without a date: no RMC before it and no --date given"};
      const double tod = time_of_day(trim(f[1]));
      // A time of day that goes back by more than 12 h: the day rolled over.
      if (std::isfinite(last_tod) && tod < last_tod - 43200.0) date += 86400.0;
      last_tod = tod;
      Fix x;
      x.line = ln;
      x.time_unix = date + tod;
      x.lat_deg = nmea_angle(f[2], f[3], 2, 90.0);
      x.lon_deg = nmea_angle(f[4], f[5], 3, 180.0);
      const auto alt = number(f[9]);
      if (!alt) throw RowError{fmt::format("GGA altitude '{}': expected a number", trim(f[9]))};
      if (f.size() > 10 && !trim(f[10]).empty() && trim(f[10]) != "M")
        throw RowError{fmt::format("GGA altitude unit '{}': expected M", trim(f[10]))};
      x.altitude_m = *alt;
      c.offer(x);
    } catch (const RowError& e) {
      c.reject(ln, e.reason);
    }
  }
}

// ---------------------------------------------------------------------------
// APRS (TNC2 monitor format)

//! "CALL-SSID>DEST,PATH:INFO" -> INFO position; optional log prefix time.
// Long function: one pass over the packets, the TNC2 format's fields parsed in order.
void read_aprs(const std::vector<std::string>& lines, Collector& c, const TelemetryOptions& o) {
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::string row = trim(lines[i]);
    if (is_comment(row)) continue;
    const std::size_t ln = i + 1;
    try {
      // An optional log time before the packet: "2026-12-20 15:04:05: CALL>...",
      // "2026-12-20T15:04:05Z CALL>..." or "1797778800 CALL>..." (Unix seconds).
      double log_time = kNoValue;
      const auto gt = row.find('>');
      if (gt == std::string::npos) throw RowError{"not a TNC2 packet (no 'CALL>PATH:')"};
      const auto space = row.rfind(' ', gt);
      if (space != std::string::npos) {
        std::string prefix = trim(row.substr(0, space));
        if (!prefix.empty() && prefix.back() == ':') prefix.pop_back();
        if (const auto u = number(prefix)) {
          log_time = *u;
        } else {
          try {
            log_time = parse_iso8601(prefix);
          } catch (const std::exception&) {
            throw RowError{fmt::format("log time '{}': expected ISO 8601 or Unix seconds", prefix)};
          }
        }
        row = trim(row.substr(space + 1));
      }
      const auto colon = row.find(':');
      if (colon == std::string::npos || colon < row.find('>'))
        throw RowError{"not a TNC2 packet (no ':' after the path)"};
      const std::string info = row.substr(colon + 1);
      if (info.empty()) throw RowError{"empty information field"};
      const char dti = info[0];
      std::size_t pos = 1;
      double time = log_time;
      if (dti == '/' || dti == '@') {
        if (info.size() < 8) throw RowError{"timestamped position too short"};
        const std::string ts = info.substr(1, 6);
        const char kind = info[7];
        pos = 8;
        const auto a = digits(std::string_view(ts).substr(0, 2), 2),
                   b = digits(std::string_view(ts).substr(2, 2), 2),
                   d = digits(std::string_view(ts).substr(4, 2), 2);
        if (!a || !b || !d) throw RowError{fmt::format("timestamp '{}': expected 6 digits", ts)};
        const double ref = std::isfinite(log_time) ? log_time : o.date_unix;
        if (kind == 'h') {
          if (*a > 23 || *b > 59 || *d > 59)
            throw RowError{fmt::format("timestamp '{}h': not a time of day", ts)};
          if (!std::isfinite(ref))
            throw RowError{"HHMMSS timestamp without a date: no log time and no --date given"};
          const double midnight = std::floor(ref / 86400.0) * 86400.0;
          time = midnight + *a * 3600.0 + *b * 60.0 + *d;
          // The report's time is before the log time: around midnight it is yesterday's.
          if (std::isfinite(log_time) && time > log_time + 43200.0) time -= 86400.0;
        } else if (kind == 'z') {
          if (!std::isfinite(ref))
            throw RowError{"DDHHMM timestamp without a month: no log time and no --date given"};
          const CivilTime cv = civil_time(ref);
          if (!valid_date(cv.year, cv.month, *a) || *b > 23 || *d > 59)
            throw RowError{fmt::format("timestamp '{}z': not a day, hour and minute", ts)};
          time = unix_time(cv.year, cv.month, *a, *b, *d);
        } else {
          throw RowError{
              fmt::format("timestamp kind '{}': only 'h' (HHMMSS UTC) and 'z' (DDHHMM "
                          "UTC) are read",
                          kind)};
        }
      } else if (dti != '!' && dti != '=') {
        throw RowError{fmt::format("data type '{}': not a position report (!, =, / or @)", dti)};
      }
      if (!std::isfinite(time))
        throw RowError{"position without a time: no timestamp and no log time"};
      if (info.size() > pos && !std::isdigit(static_cast<unsigned char>(info[pos])) &&
          info[pos] != ' ')
        throw RowError{"compressed position: not read (only uncompressed DDMM.mmN/DDDMM.mmE)"};
      if (info.size() < pos + 19) throw RowError{"position too short"};
      const std::string lat = info.substr(pos, 7), lat_h = info.substr(pos + 7, 1);
      const std::string lon = info.substr(pos + 9, 8), lon_h = info.substr(pos + 17, 1);
      if (lat.find(' ') != std::string::npos || lon.find(' ') != std::string::npos)
        throw RowError{"position ambiguity (spaces in the position): not precise enough to use"};
      Fix x;
      x.line = ln;
      x.time_unix = time;
      x.lat_deg = nmea_angle(lat, lat_h, 2, 90.0);
      x.lon_deg = nmea_angle(lon, lon_h, 3, 180.0);
      const auto a = info.find("/A=", pos + 19);
      if (a == std::string::npos) throw RowError{"no altitude ('/A=dddddd' in feet)"};
      std::string ft = info.substr(a + 3, 6);
      const bool neg = !ft.empty() && ft[0] == '-';
      const auto v = neg ? digits(std::string_view(ft).substr(1), 5) : digits(ft, 6);
      if (!v) throw RowError{fmt::format("altitude '/A={}': expected 6 digits (feet)", ft)};
      x.altitude_m = (neg ? -*v : *v) * kFootM;
      c.offer(x);
    } catch (const RowError& e) {
      c.reject(ln, e.reason);
    }
  }
}

TelemetryFormat detect(const std::vector<std::string>& lines) {
  for (const std::string& l : lines) {
    const std::string s = trim(l);
    if (is_comment(s)) continue;
    if (s[0] == '$') return TelemetryFormat::Nmea;
    const auto gt = s.find('>'), colon = s.find(':', gt == std::string::npos ? 0 : gt);
    if (gt != std::string::npos && colon != std::string::npos && s.find(',') > gt)
      return TelemetryFormat::Aprs;
    return TelemetryFormat::Csv;
  }
  return TelemetryFormat::Csv;
}

}  // namespace

std::string to_string(TelemetryFormat f) {
  return std::string(enum_name(kTelemetryFormats, f));
}

TelemetryFormat parse_telemetry_format(const std::string& name) {
  if (const auto f = parse_enum(kTelemetryFormats, name)) return *f;
  throw InputError(
      fmt::format("telemetry format '{}': {}", name, enum_expected(kTelemetryFormats)));
}

std::vector<std::string> Telemetry::rejection_messages() const {
  std::vector<std::string> out;
  for (const RejectedRow& r : rejected)
    out.push_back(fmt::format("{}:{}: {}", source, r.line, r.reason));
  return out;
}

void TelemetryOptions::validate() const {
  if (!(max_horizontal_speed_mps > 0.0))
    throw InputError(
        fmt::format("max_horizontal_speed_mps = {}: must be > 0", max_horizontal_speed_mps));
  if (!(max_vertical_speed_mps > 0.0))
    throw InputError(
        fmt::format("max_vertical_speed_mps = {}: must be > 0", max_vertical_speed_mps));
}

unsigned nmea_checksum(const std::string& body) {
  unsigned x = 0;
  for (char ch : body) x ^= static_cast<unsigned char>(ch);
  return x;
}

Telemetry parse_telemetry(const std::string& text, const std::string& source,
                          const TelemetryOptions& options) {
  options.validate();
  Telemetry t;
  t.source = source;
  std::vector<std::string> lines = split(text, '\n');
  if (!lines.empty() && lines.back().empty()) lines.pop_back();
  t.lines = lines.size();
  t.format = options.format == TelemetryFormat::Auto ? detect(lines) : options.format;
  Collector c(t, options);
  switch (t.format) {
    case TelemetryFormat::Csv:
      read_csv(lines, t, c);
      break;
    case TelemetryFormat::Nmea:
      read_nmea(lines, c, options);
      break;
    case TelemetryFormat::Aprs:
      read_aprs(lines, c, options);
      break;
    case TelemetryFormat::Auto:
      break;
  }
  return t;
}

Telemetry read_telemetry(const std::filesystem::path& file, const TelemetryOptions& options) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open the telemetry file", file.string()));
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_telemetry(ss.str(), file.string(), options);
}

}  // namespace sabat::track
