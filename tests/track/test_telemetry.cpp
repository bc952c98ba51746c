// The telemetry readers (docs/tracking.md, "Telemetry"): CSV, NMEA GGA/RMC
// and APRS TNC2, with every bad row reported by line and left out.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/track/telemetry.hpp"

using namespace sabat;
using namespace sabat::track;

namespace {
bool has_rejected(const Telemetry& t, std::size_t line, const std::string& part) {
  for (const RejectedRow& r : t.rejected)
    if (r.line == line && r.reason.find(part) != std::string::npos) return true;
  return false;
}
}  // namespace

TEST(Telemetry, CsvIsoAndUnixTimesOptionalColumns) {
  const std::string text =
      "# balloon flight 2026-12-20\n"
      "time,latitude_deg,longitude_deg,altitude_m,pressure_Pa,gas_temperature_K,callsign\n"
      "2026-12-20T12:00:00Z,78.9230,11.9230,15.0,101000,,NYA\n"
      "1797768060,78.9240,11.9300,330.5,97300,255.1,NYA\n"  // 12:01:00
      "2026-12-20T12:02:00Z,78.9250,11.9400,640.0,,254.0,NYA\n";
  const Telemetry t = parse_telemetry(text, "flight.csv");
  EXPECT_EQ(t.format, TelemetryFormat::Csv);
  ASSERT_EQ(t.fixes.size(), 3u) << (t.rejected.empty() ? "" : t.rejected[0].reason);
  EXPECT_EQ(t.fixes[0].time_unix, unix_time(2026, 12, 20, 12));
  EXPECT_EQ(t.fixes[1].time_unix, unix_time(2026, 12, 20, 12, 1));
  EXPECT_EQ(t.fixes[1].line, 4u);
  EXPECT_DOUBLE_EQ(t.fixes[1].altitude_m, 330.5);
  EXPECT_DOUBLE_EQ(t.fixes[1].pressure_Pa, 97300.0);
  EXPECT_TRUE(std::isnan(t.fixes[0].gas_temperature_K));  // empty optional field
  EXPECT_TRUE(std::isnan(t.fixes[2].pressure_Pa));
  ASSERT_EQ(t.warnings.size(), 1u);  // the unknown column, named
  EXPECT_NE(t.warnings[0].find("flight.csv:2: column 'callsign'"), std::string::npos);
}

TEST(Telemetry, CsvBadRowsReportedAndLeftOut) {
  const std::string text =
      "time,latitude_deg,longitude_deg,altitude_m\n"
      "2026-12-20T12:00:00Z,78.9230,11.9230,15\n"
      "2026-12-20T12:01:00Z,78.9240,11.93x,330\n"     // 3: not a number
      "2026-12-20T11:59:30Z,78.9235,11.9260,170\n"    // 4: before the previous fix
      "2026-12-20T12:02:00Z,79.9250,11.9400,640\n"    // 5: 111 km in 2 min
      "2026-12-20T12:02:00Z,78.9250,11.9400,9640\n"   // 6: 80 m/s up
      "2026-13-20T12:03:00Z,78.9260,11.9500,950\n"    // 7: month 13
      "2026-12-20T12:03:00Z,78.9260,11.9500\n"        // 8: a field missing
      "2026-12-20T12:04:00Z,78.9270,11.9600,1260\n";  // 9: good
  const Telemetry t = parse_telemetry(text, "f.csv");
  // Line 6: 9625 m in 120 s = 80 m/s, below the 150 m/s bound: kept.
  ASSERT_EQ(t.fixes.size(), 3u);
  EXPECT_EQ(t.fixes[1].line, 6u);
  EXPECT_TRUE(has_rejected(t, 3, "expected a number"));
  EXPECT_TRUE(has_rejected(t, 4, "not after the previous fix"));
  EXPECT_TRUE(has_rejected(t, 5, "impossible jump"));
  EXPECT_TRUE(has_rejected(t, 7, "ISO 8601"));
  EXPECT_TRUE(has_rejected(t, 8, "3 fields, the header (line 1) has 4"));
  // Line 9 drops 8380 m in 120 s (70 m/s, kept) after line 6.
  EXPECT_EQ(t.fixes[2].line, 9u);
  EXPECT_EQ(t.rejection_messages()[0].rfind("f.csv:3: ", 0), 0u);
  // A tighter vertical bound rejects line 6's jump.
  TelemetryOptions o;
  o.max_vertical_speed_mps = 50.0;
  const Telemetry t2 = parse_telemetry(text, "f.csv", o);
  EXPECT_TRUE(has_rejected(t2, 6, "max_vertical_speed_mps = 50"));
}

TEST(Telemetry, CsvMissingRequiredColumnIsAnInputError) {
  try {
    parse_telemetry("time,latitude_deg,altitude_m\n1,2,3\n", "x.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("x.csv:1: the header has no 'longitude_deg'"),
              std::string::npos);
  }
}

TEST(Telemetry, NmeaChecksumOfThePublishedExample) {
  // The GGA and RMC examples of the NMEA 0183 reference (gpsinformation.org,
  // Dale DePriest): "$GPGGA,123519,4807.038,N,...*47", "$GPRMC,...*6A".
  EXPECT_EQ(nmea_checksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"), 0x47u);
  EXPECT_EQ(nmea_checksum("GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W"),
            0x6Au);
  const Telemetry t = parse_telemetry(
      "$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A\n"
      "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\n",
      "ref.nmea");
  ASSERT_EQ(t.fixes.size(), 1u);
  EXPECT_EQ(t.fixes[0].time_unix, unix_time(1994, 3, 23, 12, 35, 19));
  EXPECT_NEAR(t.fixes[0].lat_deg, 48.0 + 7.038 / 60.0, 1e-12);
  EXPECT_NEAR(t.fixes[0].lon_deg, 11.0 + 31.0 / 60.0, 1e-12);
  EXPECT_DOUBLE_EQ(t.fixes[0].altitude_m, 545.4);
}

TEST(Telemetry, NmeaBadSentencesDateAndMidnight) {
  const std::string text =
      "$GPGGA,123519.00,7855.12345,N,01156.54321,E,1,09,0.9,1234.5,M,31.2,M,,*5C\n"   // 1 no date
      "$GPRMC,235950.00,A,7855.12345,N,01156.54321,E,022.4,084.4,201226,,,A*53\n"     // 2 date
      "$GPGGA,235950.00,7855.12345,N,01156.54321,E,1,09,0.9,1234.5,M,31.2,M,,*59\n"   // 3 ok
      "$GPGSV,3,1,11,03,03,111,00,04,15,270,00,06,01,010,00,13,06,292,00*74\n"        // 4 ignored
      "$GPGGA,123719.00,,,,,0,00,99.9,,M,,M,,*50\n"                                   // 5 no fix
      "$GPGGA,123619.00,7855.22345,N,01157.54321,E,1,09,0.9,1534.5,M,31.2,M,,*5B\n"   // 6 bad sum
      "GPGGA,123619.00,7855.22345,N,01157.54321\n"                                    // 7 no $
      "$GNGGA,000010.00,7855.32345,N,01158.54321,E,1,09,0.9,1834.5,M,31.2,M,,*48\n";  // 8 next day
  const Telemetry t = parse_telemetry(text, "g.nmea");
  EXPECT_EQ(t.format, TelemetryFormat::Nmea);
  ASSERT_EQ(t.fixes.size(), 2u);
  EXPECT_EQ(t.fixes[0].time_unix, unix_time(2026, 12, 20, 23, 59, 50));
  EXPECT_EQ(t.fixes[1].time_unix, unix_time(2026, 12, 21, 0, 0, 10));  // rolled over
  EXPECT_NEAR(t.fixes[1].lat_deg, 78.0 + 55.32345 / 60.0, 1e-12);
  EXPECT_TRUE(has_rejected(t, 1, "without a date"));
  EXPECT_TRUE(has_rejected(t, 5, "fix quality 0"));
  EXPECT_TRUE(has_rejected(t, 6, "checksum 5B given, 5A computed"));
  EXPECT_TRUE(has_rejected(t, 7, "no leading '$'"));
  EXPECT_EQ(t.rejected.size(), 4u);  // the GSV is not a fix, not an error
  // With the date given, line 1 is read (and line 3, 11 h later, too).
  TelemetryOptions o;
  o.date_unix = unix_time(2026, 12, 20);
  const Telemetry t2 = parse_telemetry(text, "g.nmea", o);
  ASSERT_EQ(t2.fixes.size(), 3u);
  EXPECT_EQ(t2.fixes[0].time_unix, unix_time(2026, 12, 20, 12, 35, 19));
}

TEST(Telemetry, AprsTnc2Reports) {
  const std::string text =
      // The APRS 1.0.1 specification's uncompressed position (p. 32) with
      // an altitude comment; dated by the log time before the packet.
      "2026-12-20T12:00:00Z SB1-11>APRS,WIDE2-1,qAR,LYR:!4903.50N/07201.75W>Test /A=001234\n"
      "2026-12-20 12:01:05: SB1-11>APRS,qAR,LYR:/120100h4903.60N/07201.65WO/A=003280 B=4.1V\n"
      "SB1-11>APRS,qAR,LYR:/201202z4903.70N/07201.55WO000/000/A=005000\n"  // 3 z: needs --date
      "2026-12-20T12:03:00Z SB1-11>APRS,qAR,LYR:!4903.80N/07201.45WO no altitude\n"
      "2026-12-20T12:04:00Z SB1-11>APRS,qAR,LYR:!/5L!!<*e7O   \n"                  // 5 compressed
      "2026-12-20T12:05:00Z SB1-11>APRS,qAR,LYR:>status text\n"                    // 6 status
      "2026-12-20T12:06:00Z SB1-11>APRS,qAR,LYR:!4903.  N/07201.  WO/A=006000\n";  // 7 ambiguity
  const Telemetry t = parse_telemetry(text, "lyr.log");
  EXPECT_EQ(t.format, TelemetryFormat::Aprs);
  ASSERT_EQ(t.fixes.size(), 2u);
  EXPECT_EQ(t.fixes[0].time_unix, unix_time(2026, 12, 20, 12));
  EXPECT_NEAR(t.fixes[0].lat_deg, 49.0 + 3.5 / 60.0, 1e-12);
  EXPECT_NEAR(t.fixes[0].lon_deg, -(72.0 + 1.75 / 60.0), 1e-12);
  EXPECT_NEAR(t.fixes[0].altitude_m, 1234 * 0.3048, 1e-9);
  EXPECT_EQ(t.fixes[1].time_unix, unix_time(2026, 12, 20, 12, 1, 0));  // the report's own time
  EXPECT_NEAR(t.fixes[1].altitude_m, 3280 * 0.3048, 1e-9);
  EXPECT_TRUE(has_rejected(t, 3, "no log time and no --date"));
  EXPECT_TRUE(has_rejected(t, 4, "no altitude"));
  EXPECT_TRUE(has_rejected(t, 5, "compressed"));
  EXPECT_TRUE(has_rejected(t, 6, "not a position report"));
  EXPECT_TRUE(has_rejected(t, 7, "ambiguity"));
  TelemetryOptions o;
  o.date_unix = unix_time(2026, 12, 20);
  const Telemetry t2 = parse_telemetry(text, "lyr.log", o);
  ASSERT_EQ(t2.fixes.size(), 3u);
  EXPECT_EQ(t2.fixes[2].time_unix, unix_time(2026, 12, 20, 12, 2));
}

TEST(Telemetry, FormatNamesAndOptions) {
  EXPECT_EQ(parse_telemetry_format("nmea"), TelemetryFormat::Nmea);
  EXPECT_THROW(parse_telemetry_format("gpx"), InputError);
  TelemetryOptions o;
  o.max_horizontal_speed_mps = 0.0;
  EXPECT_THROW(o.validate(), InputError);
  EXPECT_THROW(read_telemetry("/nonexistent/t.csv"), InputError);
}
