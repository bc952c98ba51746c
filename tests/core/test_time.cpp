#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

#include "sabat/core/time.hpp"

using namespace sabat;

// Reference values: POSIX `date -u -d ... +%s`.
TEST(Time, UnixTimeMatchesPosix) {
  EXPECT_DOUBLE_EQ(unix_time(1970, 1, 1), 0.0);
  EXPECT_DOUBLE_EQ(unix_time(2019, 12, 15, 12), 1576411200.0);
  EXPECT_DOUBLE_EQ(unix_time(2000, 2, 29, 0), 951782400.0);
  EXPECT_DOUBLE_EQ(unix_time(2003, 10, 17, 19, 30, 30.0), 1066419030.0);
}

TEST(Time, RoundTripAndDayOfYear) {
  for (double t : {0.0, 951782400.0, 1576411200.5, 4102444799.0, -86400.0}) {
    EXPECT_NEAR(unix_time(civil_time(t)), t, 1e-6) << t;
  }
  EXPECT_EQ(day_of_year(unix_time(2019, 12, 31)), 365);
  EXPECT_EQ(day_of_year(unix_time(2020, 12, 31)), 366);
  EXPECT_EQ(day_of_year(unix_time(2020, 1, 1, 23)), 1);
}

TEST(Time, ParsesAndRejects) {
  EXPECT_DOUBLE_EQ(parse_iso8601("2019-12-15T12:00:00Z"), 1576411200.0);
  EXPECT_DOUBLE_EQ(parse_iso8601("2019-12-15 12:00"), 1576411200.0);
  EXPECT_DOUBLE_EQ(parse_iso8601("2019-12-15"), 1576368000.0);
  EXPECT_EQ(iso8601(1576411200.0), "2019-12-15T12:00:00Z");
  EXPECT_THROW(parse_iso8601("2019-02-30"), std::invalid_argument);
  EXPECT_THROW(parse_iso8601("2019-12-15T25:00"), std::invalid_argument);
  EXPECT_THROW(parse_iso8601("15/12/2019"), std::invalid_argument);
  EXPECT_THROW(parse_iso8601("2019-12-15T12:00junk"), std::invalid_argument);
}

// A NaN, an infinity or a time beyond the year 9999 is no civil time: its
// conversion to whole days would be undefined behaviour (UBSan's
// float-cast-overflow). civil_time refuses it; iso8601, used inside error
// messages about corrupt time coordinates, says what it holds. The limits:
// 9999-12-31T23:59:59Z (POSIX date -u -d 9999-12-31T23:59:59Z +%s) and its
// negative.
TEST(Time, NoCivilTimeOutsideTheYearsOfFourDigits) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (double t : {nan, inf, -inf, 253402300800.0, -253402300800.0, 1e300})
    EXPECT_THROW(civil_time(t), std::invalid_argument) << t;
  EXPECT_EQ(iso8601(253402300799.0), "9999-12-31T23:59:59Z");
  EXPECT_EQ(iso8601(nan), "(not a time: nan s)");
  EXPECT_EQ(iso8601(1e300), "(not a time: 1e+300 s)");
  EXPECT_THROW(day_of_year(nan), std::invalid_argument);
}
