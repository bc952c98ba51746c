#pragma once
// A radiosonde sounding as read from a file, in SI units, before any
// cleaning or interpolation (that is profile.hpp's job).
//
// Every reader (readers.hpp) converts once, on reading: hPa -> Pa,
// degC -> K, knots or tenths of m/s -> m/s. Heights stay GEOPOTENTIAL
// metres here, as in every radiosonde archive; SoundingProfile converts them
// to geometric height. Missing values are NaN (kMissing); a level may hold
// only pressure and height, only wind, etc. Levels are kept in file order,
// including below-ground and repeated levels.

#include <limits>
#include <string>
#include <vector>

namespace sabat::atmosphere {

//! Marker of a missing value (test with std::isnan).
inline constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();

//! One level of a sounding.
struct SoundingLevel {
  double p_Pa = kMissing;            //!< [Pa] pressure
  double z_gpm = kMissing;           //!< [m'] geopotential height above mean sea level
  double T_K = kMissing;             //!< [K] temperature
  double wind_dir_deg = kMissing;    //!< [deg true] direction the wind comes FROM (0 = north)
  double wind_speed_mps = kMissing;  //!< [m/s] wind speed
  int line = 0;                      //!< 1-based line number in the source file
};

//! The layouts the readers understand (docs/sounding-formats.md).
enum class SoundingFormat {
  WyomingList,        //!< University of Wyoming TEXT:LIST (HTML page or saved text)
  WyomingCsv,         //!< University of Wyoming new TEXT:CSV service
  WyomingDerivedCsv,  //!< Wyoming TEXT:LIST table re-saved as CSV ("# title" + "p [hPa],...")
  Igra2               //!< NOAA IGRA version 2 sounding data (with or without '#' headers)
};

//! Name of a format ("Wyoming TEXT:LIST", ...).
const char* format_name(SoundingFormat f);

//! One sounding.
struct Sounding {
  std::string source;  //!< file path as given
  SoundingFormat format = SoundingFormat::WyomingList;
  std::string station_id;             //!< "01004", "SVM00001004", "72681"; empty when unknown
  std::string station_name;           //!< may be empty
  double lat_deg = kMissing;          //!< [deg] station latitude, north positive
  double lon_deg = kMissing;          //!< [deg] station longitude, east positive
  double elevation_m = kMissing;      //!< [m] station elevation above mean sea level
  double time_unix = kMissing;        //!< [s] nominal time UTC since the epoch (NaN when unknown)
  int first_line = 0;                 //!< 1-based line where this sounding starts in the file
  std::vector<SoundingLevel> levels;  //!< file order
  std::vector<std::string> warnings;  //!< what the reader noticed and tolerated
};

}  // namespace sabat::atmosphere
