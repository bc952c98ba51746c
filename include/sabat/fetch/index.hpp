#pragma once
// The index files that list a forecast file's GRIB messages with their byte
// offsets, the choice of the messages sabat's gridded reader uses, and the
// check that downloaded bytes are the messages the index promised.
//
//  - NOAA (GFS, GEFS): FILE.idx, wgrib2's inventory, one line per field:
//    "N[.M]:OFFSET:d=YYYYMMDDHH:VAR:LEVEL:FORECAST:" (N.M: the M-th field of
//    a multi-field message N, all at the same offset). A message ends where
//    the next message (next larger offset) begins; the last one at the end
//    of the file.
//  - ECMWF open data: FILE.index, JSON lines with "_offset", "_length",
//    "param", "levtype", "levelist", "number", ...
// docs/fetch.md gives the sources of both layouts.

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "sabat/fetch/http.hpp"

namespace sabat::fetch {

//! One field of an index.
struct IndexEntry {
  int line = 0;              //!< 1-based line in the index file
  std::string record;        //!< "12" or "12.2" (NOAA); the line number (ECMWF)
  std::uint64_t offset = 0;  //!< of its message in the file
  std::uint64_t length = 0;  //!< of its message (0: to the end of the file)
  std::string var;           //!< NOAA VAR ("HGT") or ECMWF param ("gh")
  std::string level;         //!< NOAA LEVEL ("500 mb") or ECMWF levtype ("pl", "sfc")
  std::string levelist;      //!< ECMWF levelist ("500"; empty on the surface)
  std::string forecast;      //!< NOAA FORECAST ("120 hour fcst")
  int number = 0;            //!< ECMWF ensemble number (0 without one)
};

//! Parses a NOAA .idx. InputError "URL line N: ..." on a malformed line or
//! offsets that decrease. Lengths filled from the next message's offset.
std::vector<IndexEntry> parse_noaa_idx(const std::string& text, const std::string& url);
//! Parses an ECMWF .index (JSON lines). InputError "URL line N: ..." on a
//! malformed line or a missing key.
std::vector<IndexEntry> parse_ecmwf_index(const std::string& text, const std::string& url);

//! What one wanted message must decode as (ecCodes keys).
struct ExpectedField {
  std::string label;       //!< "HGT:500 mb" / "gh pl 500": for messages
  std::string short_name;  //!< ecCodes shortName of its (first) field
  std::string level_type;  //!< ecCodes typeOfLevel (empty: not checked)
  long level = 0;          //!< ecCodes level (checked with level_type)
  int number = -1;         //!< ensemble number (-1: not checked)
  std::uint64_t offset = 0;
  std::uint64_t length = 0;  //!< 0: to the end of the file
};

//! The messages of a NOAA inventory that the gridded reader uses: HGT, TMP,
//! UGRD, VGRD on every pressure level ("N mb"), and at the surface HGT
//! (orography), PRES, TMP, TMP at 2 m, UGRD/VGRD at 10 m, ULWRF at the top of
//! the atmosphere, USWRF and DSWRF at the surface. A (VAR, LEVEL) listed
//! twice (an average and an instantaneous value) is taken once, the first.
//! RunError naming the URL when a pressure-level field is missing.
std::vector<ExpectedField> select_noaa(const std::vector<IndexEntry>& entries,
                                       const std::string& url);
//! The same for an ECMWF index: gh, t, u, v on pressure levels; sp, 2t,
//! 10u, 10v, skt, z (orography) at the surface; for the members in
//! `members` (empty: every number in the index).
std::vector<ExpectedField> select_ecmwf(const std::vector<IndexEntry>& entries,
                                        const std::set<int>& members, const std::string& url);

//! Messages merged into one byte range each when they are consecutive, or
//! when the bytes between them are at most max_gap_bytes (fetched and then
//! dropped): fewer requests, as servers that limit requests per minute
//! (NOMADS) ask.
struct RangeRequest {
  ByteRange range;
  std::vector<ExpectedField> fields;  //!< in file order
};
std::vector<RangeRequest> merge_ranges(std::vector<ExpectedField> fields,
                                       std::uint64_t max_gap_bytes = 0);

//! Checks that `bytes`, the body of `request`, holds its messages (the bytes
//! between them aside) and returns them, concatenated: each starts
//! with "GRIB" at the offset the index gave, has the GRIB length of the
//! index's extent (when known), ends with "7777", and decodes (ecCodes) as
//! the expected field. RunError "URL bytes A-B: message at offset O is ...,
//! the index says ..." otherwise.
std::string verify_messages(const std::string& bytes, const RangeRequest& request,
                            const std::string& url);

//! Crops every field of `grib` (regular_ll, the usual scanning) to the rows
//! and columns covering the box (one grid step beyond each edge at most; a
//! box across the antimeridian or 0 deg is one run of columns of a global
//! grid) with ecCodes, each field as one message (a multi-field message
//! becomes several). The values are repacked by ecCodes with the field's
//! packing: equal to the original's within its packing precision. RunError
//! naming `what` and the field otherwise.
std::string crop_grib(const std::string& grib, double north, double west, double south, double east,
                      const std::string& what);

}  // namespace sabat::fetch
