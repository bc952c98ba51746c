#pragma once
// `sabat fetch`: the newest (or a given) forecast cycle of GFS, GEFS or
// ECMWF open data, only the messages the gridded reader uses, by HTTP range
// requests against the providers' index files, through the cache; and
// radiosonde pages (University of Wyoming TEXT:LIST). The files written are
// ones an ensemble's or flight's `files` / `glob` key takes. URL layouts and
// their sources: docs/fetch.md.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "sabat/fetch/http.hpp"

namespace sabat::fetch {

//! A box in degrees, as the command line gives it: north, west, south, east.
struct Region {
  double north = 90.0;
  double west = -180.0;
  double south = -90.0;
  double east = 180.0;
};

struct FetchOptions {
  //! gfs (0.25 deg), gfs-0p50 (pgrb2full 0.5 deg), gefs (0.5 deg, a + b
  //! files), ecmwf (IFS HRES oper 0.25 deg), ecmwf-ens (IFS ENS enfo), wyoming.
  std::string source;
  std::string cycle = "latest";   //!< "latest" or "YYYY-MM-DDTHHZ"
  std::string steps = "0-120/3";  //!< hours: "0-120/3", "0,6,12", "24"
  std::string members;            //!< GEFS 0 (gec00) .. 30, ECMWF ENS 0 .. 50; empty: all
  std::optional<Region> region;   //!< crop (ecCodes) after download
  std::string base_url;           //!< server root; empty: the provider's
  std::filesystem::path out_dir;
  std::filesystem::path cache_dir;  //!< empty: default_cache_dir()
  bool offline = false;             //!< the cache only, no network
  double cache_max_gb = 50.0;       //!< cache size limit (0: none)
  double lookback_h = 48.0;         //!< how far back `latest` searches
  //! Messages at most this far apart [KiB] are fetched in one request (the
  //! bytes between them dropped): fewer requests for rate-limited servers.
  double merge_gap_kb = 512.0;
  std::optional<double> now_unix;  //!< the clock for `latest` (default: the system's)
  std::string station;             //!< wyoming: WMO number ("01004"); igra2: "SVM00001004"
  std::string years;               //!< era5: "2003-2016": --cycle's month, day, hour in each
  double cds_poll_s = 5.0;         //!< era5: wait between two polls of a CDS job
  double cds_max_wait_h = 12.0;    //!< era5: give up on a job queued longer
  HttpOptions http;
  //! InputError naming the option and what was expected.
  void validate() const;
};

struct FetchedFile {
  std::filesystem::path path;  //!< in out_dir
  std::string url;             //!< where the bytes came from
  bool from_cache = false;
  std::uint64_t bytes = 0;
  int step_h = 0;
  int member = 0;
};

struct FetchResult {
  std::string source;
  double cycle_unix = 0.0;
  std::string cycle;  //!< "2011-01-10T12Z"
  std::vector<FetchedFile> files;
  std::uint64_t bytes_downloaded = 0;
  std::uint64_t requests = 0;
};

using Log = std::function<void(const std::string&)>;

//! Runs the fetch. InputError (exit 2) for options and malformed index
//! files, RunError / HttpError (exit 1) for what the network did or did not
//! deliver; every message names the URL, the field and what was expected.
FetchResult run_fetch(const FetchOptions& options, const Log& log);

//! "0-120/3" -> 0, 3, ..., 120; "0,6,12"; "24". InputError naming --steps.
std::vector<int> parse_steps(const std::string& text);
//! "0-30", "1,2,5", "all" (empty: all) within [0, max]. InputError naming --members.
std::vector<int> parse_members(const std::string& text, int max);
//! "N,W,S,E". InputError naming --region.
Region parse_region(const std::string& text);
//! "latest" -> nullopt; "YYYY-MM-DDTHHZ" (HH a multiple of 6) -> its time.
std::optional<double> parse_cycle(const std::string& text);
//! "2011-01-10T12Z".
std::string cycle_name(double t_unix);

}  // namespace sabat::fetch
