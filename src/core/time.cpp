#include "sabat/core/time.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <fmt/format.h>

namespace sabat {

namespace {
bool is_leap(int y) {
  return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
}
int days_in_month(int y, int m) {
  static constexpr int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return (m == 2 && is_leap(y)) ? 29 : kDays[m - 1];
}
}  // namespace

bool valid_date(int year, int month, int day) {
  return month >= 1 && month <= 12 && day >= 1 && day <= days_in_month(year, month);
}

// Howard Hinnant's days_from_civil algorithm (public domain description).
std::int64_t days_from_civil(int year, int month, int day) {
  const std::int64_t y = static_cast<std::int64_t>(year) - (month <= 2 ? 1 : 0);
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const std::int64_t yoe = y - era * 400;
  const std::int64_t mp = (month + 9) % 12;
  const std::int64_t doy = (153 * mp + 2) / 5 + day - 1;
  const std::int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

double unix_time(const CivilTime& c) {
  if (!valid_date(c.year, c.month, c.day) || c.hour < 0 || c.hour > 23 || c.minute < 0 ||
      c.minute > 59 || !(c.second >= 0.0 && c.second < 60.0)) {
    throw std::invalid_argument(
        fmt::format("invalid UTC time {:04d}-{:02d}-{:02d} {:02d}:{:02d}:{}", c.year, c.month,
                    c.day, c.hour, c.minute, c.second));
  }
  return static_cast<double>(days_from_civil(c.year, c.month, c.day)) * 86400.0 + c.hour * 3600.0 +
         c.minute * 60.0 + c.second;
}

double unix_time(int year, int month, int day, int hour, int minute, double second) {
  return unix_time(CivilTime{year, month, day, hour, minute, second});
}

namespace {
// [s] The largest |t_unix| civil_time accepts: 9999-12-31T23:59:59Z.
constexpr double kMaxCivilSeconds = 253402300799.0;
}  // namespace

CivilTime civil_time(double t_unix) {
  // Years -9999..9999 (int years, int64 days; a NaN or an infinity is no
  // time, and its cast to an integer would be undefined).
  if (!(std::fabs(t_unix) <= kMaxCivilSeconds))
    throw std::invalid_argument(
        fmt::format("{} s since 1970-01-01 is not a UTC time of years -9999 to 9999", t_unix));
  const double days_f = std::floor(t_unix / 86400.0);
  const std::int64_t z0 = static_cast<std::int64_t>(days_f);
  double sod = t_unix - days_f * 86400.0;
  // civil_from_days (inverse of the above)
  const std::int64_t z = z0 + 719468;
  const std::int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const std::int64_t doe = z - era * 146097;
  const std::int64_t yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const std::int64_t y = yoe + era * 400;
  const std::int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const std::int64_t mp = (5 * doy + 2) / 153;
  const std::int64_t d = doy - (153 * mp + 2) / 5 + 1;
  const std::int64_t m = mp < 10 ? mp + 3 : mp - 9;
  CivilTime c;
  c.year = static_cast<int>(y + (m <= 2 ? 1 : 0));
  c.month = static_cast<int>(m);
  c.day = static_cast<int>(d);
  c.hour = static_cast<int>(sod / 3600.0);
  sod -= c.hour * 3600.0;
  c.minute = static_cast<int>(sod / 60.0);
  c.second = sod - c.minute * 60.0;
  return c;
}

int day_of_year(double t_unix) {
  const CivilTime c = civil_time(t_unix);
  return static_cast<int>(days_from_civil(c.year, c.month, c.day) - days_from_civil(c.year, 1, 1)) +
         1;
}

std::string iso8601(double t_unix) {
  // Also inside error messages, about a corrupt time coordinate: what it
  // holds, not an exception or a garbled date.
  if (!(std::fabs(t_unix) <= kMaxCivilSeconds)) return fmt::format("(not a time: {} s)", t_unix);
  const CivilTime c = civil_time(t_unix);
  const double whole = std::floor(c.second);
  if (std::fabs(c.second - whole) < 1e-6) {
    return fmt::format("{:04d}-{:02d}-{:02d}T{:02d}:{:02d}:{:02d}Z", c.year, c.month, c.day, c.hour,
                       c.minute, static_cast<int>(whole));
  }
  return fmt::format("{:04d}-{:02d}-{:02d}T{:02d}:{:02d}:{:06.3f}Z", c.year, c.month, c.day, c.hour,
                     c.minute, c.second);
}

double parse_iso8601(std::string_view text) {
  const std::string s(text);
  int y = 0, mo = 0, d = 0, h = 0, mi = 0;
  double sec = 0.0;
  char sep = 0;
  int consumed = 0;
  auto fail = [&]() -> double {
    throw std::invalid_argument(
        fmt::format("'{}' is not a UTC time of the form YYYY-MM-DD[THH:MM[:SS]][Z]", s));
  };
  if (std::sscanf(s.c_str(), "%4d-%2d-%2d%n", &y, &mo, &d, &consumed) != 3 || consumed != 10)
    fail();
  std::size_t pos = 10;
  if (pos < s.size()) {
    sep = s[pos];
    if (sep != 'T' && sep != ' ') fail();
    ++pos;
    int n = 0;
    if (std::sscanf(s.c_str() + pos, "%2d:%2d%n", &h, &mi, &n) != 2 || n != 5) fail();
    pos += 5;
    if (pos < s.size() && s[pos] == ':') {
      ++pos;
      char* end = nullptr;
      sec = std::strtod(s.c_str() + pos, &end);
      if (end == s.c_str() + pos) fail();
      pos = static_cast<std::size_t>(end - s.c_str());
      if (!(sec >= 0.0 && sec < 60.0))
        throw std::invalid_argument(fmt::format(
            "'{}': the seconds must be in [0, 60) (leap seconds are not modelled: times are "
            "POSIX seconds, as in the soundings)",
            s));
    }
    if (pos < s.size() && s[pos] == 'Z') ++pos;
    if (pos != s.size()) fail();
  }
  try {
    return unix_time(y, mo, d, h, mi, sec);
  } catch (const std::invalid_argument&) {
    return fail();
  }
}

}  // namespace sabat
