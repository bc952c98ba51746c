#pragma once
// Readers of radiosonde sounding files (docs/sounding-formats.md).
//
// The layout is detected from the content, never from the file name:
//   * Wyoming TEXT:LIST: an "... Observations at HHZ DD Mon YYYY" title
//     (in <H2> tags or bare) followed by the 7-character-column table and,
//     optionally, the "Station information and sounding indices" block
//     (station latitude, longitude west negative, elevation; "******" and
//     -9999.0 mean unknown). A page may hold several soundings.
//   * Wyoming TEXT:CSV (new service): header "time,longitude,latitude,
//     pressure_hPa,...". Wind in m/s. The time column is the LAUNCH time,
//     used as the sounding's time. The station id is not in the content; it
//     is taken from a leading "<digits>_" in the file name when present
//     (with a warning), else left empty.
//   * Wyoming table re-saved as CSV (Ny-Alesund archive): "# <title>" then
//     "p [hPa],z [m],...". Station id, name and time come from the title;
//     station position and elevation are not in the file and stay NaN.
//   * IGRA v2 sounding data: '#' header records then NUMLEV data records,
//     fixed columns (fields may touch), -8888/-9999 missing, pressure in Pa,
//     temperature in tenths of degC, speed in tenths of m/s. A file with data
//     records but no header is one sounding with unknown station and time
//     (time_unix NaN: read_sounding_at cannot select it). A header that
//     announces more records than follow is kept with a "truncated" warning;
//     one with no record at all is skipped with a warning on the neighbouring
//     sounding. IGRA station elevation is not in the data file (NaN).
// Files compressed with gzip are read transparently (zlib; recognised by
// their magic bytes, not their name): every member must end with its
// trailer and match its CRC32 and length, so a truncated or corrupt .gz is
// an InputError, never a shorter sounding. A UTF-8 byte order mark at the
// start is skipped. Zip archives are not supported (InputError says so).
//
// Row checks (Wyoming TEXT:LIST): every non-blank value must sit
// right-justified in its 7-character column with its column's number of
// decimals (PRES F7.1, HGHT I7, ...); the potential temperature THTA must
// agree with PRES and TEMP and the dew point must not exceed the
// temperature. A row that fails (a field missing or added shifts the later
// columns) is dropped, and one warning counts the dropped lines and names
// the first; more than max(3, 10 %) dropped rows reject the file. (The
// re-saved CSV layout cannot shift columns, its field count is checked; its
// DWPT and THTA columns are not used for checks: its converter cut values
// of 7 characters, e.g. -100.9 degC became 100.9 and 1011.2 K 11.2.) IGRA *derived-parameter*
// files (-drvd.txt) are not sounding data and are rejected.
//
// Every error is an InputError "FILE:LINE: what was found, what was expected".

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sabat/atmosphere/sounding.hpp"

namespace sabat::atmosphere {

//! The data of a gzip file (all members). InputError naming `source` when
//! the stream is truncated, fails its CRC32 or length check, is followed by
//! other bytes, or decompresses to more than 1 GiB.
std::string gunzip(std::string_view data, const std::string& source);

//! Raw file bytes to text: gunzip when gzip, drop a UTF-8 BOM, refuse zip.
std::string decode_sounding_bytes(std::string bytes, const std::string& source);

//! read_sounding_file on bytes already in memory (source names them in
//! messages). `format` forces a layout instead of detecting it (fuzzing).
std::vector<Sounding> parse_sounding_bytes(std::string bytes, const std::string& source,
                                           std::optional<SoundingFormat> format = std::nullopt);

//! Every sounding in the file, in file order. Throws InputError when the file
//! cannot be read, is of an unknown or unsupported layout, holds a malformed
//! value, or holds no sounding at all.
std::vector<Sounding> read_sounding_file(const std::filesystem::path& path);

//! The sounding whose nominal time is closest to t_unix [s], if within
//! tolerance_s [s]. InputError naming the file, the requested time and the
//! times available when there is none.
Sounding read_sounding_at(const std::filesystem::path& path, double t_unix,
                          double tolerance_s = 3 * 3600);

//! (file, time, station) of one sounding, for ensemble date selection.
struct SoundingIndexEntry {
  std::filesystem::path file;
  double time_unix;        //!< [s] nominal time UTC (NaN when unknown)
  std::string station_id;  //!< may be empty
};

//! Metadata of every sounding in a file. IGRA files are scanned header by
//! header without parsing the data records; other layouts are small and are
//! read in full.
std::vector<SoundingIndexEntry> index_sounding_file(const std::filesystem::path& path);

}  // namespace sabat::atmosphere
