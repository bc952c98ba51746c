#pragma once
// UTC civil time <-> seconds since the Unix epoch (proleptic Gregorian
// calendar, no leap seconds: the convention of radiosonde archives and of
// POSIX time). All times inside sabat are double seconds since
// 1970-01-01T00:00:00Z.

#include <cstdint>
#include <string>
#include <string_view>

namespace sabat {

struct CivilTime {
  int year = 1970;
  int month = 1;        //!< 1..12
  int day = 1;          //!< 1..31
  int hour = 0;         //!< 0..23
  int minute = 0;       //!< 0..59
  double second = 0.0;  //!< [0, 60)
};

//! Days since 1970-01-01 of a proleptic Gregorian date.
std::int64_t days_from_civil(int year, int month, int day);

//! [s] UTC seconds since the epoch. Throws std::invalid_argument on an
//! impossible date (month 13, 31 April, ...).
double unix_time(const CivilTime& c);
double unix_time(int year, int month, int day, int hour = 0, int minute = 0, double second = 0.0);

//! Civil time of a Unix time. Throws std::invalid_argument for a NaN, an
//! infinity or a time outside the years -9999..9999.
CivilTime civil_time(double t_unix);

//! Day of year, 1..366.
int day_of_year(double t_unix);

//! True when (year, month, day) exists.
bool valid_date(int year, int month, int day);

//! "2019-12-15T12:00:00Z" (seconds printed as integers unless fractional);
//! "(not a time: nan s)" for what civil_time refuses.
std::string iso8601(double t_unix);

//! Parses "YYYY-MM-DD", "YYYY-MM-DDTHH:MM[:SS[.s]][Z]" or with a space
//! instead of 'T'. Throws std::invalid_argument with the text on failure.
double parse_iso8601(std::string_view text);

}  // namespace sabat
