// `sabat fetch SOURCE --cycle latest|YYYY-MM-DDTHHZ --steps 0-120/3
//               [--members LIST] [--base-url URL] [--cache DIR] [--offline] -o DIR`
// (docs/fetch.md)
#include <fmt/format.h>

#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/fetch/fetch.hpp"

namespace sabat::cli {

namespace {

struct FetchArgs {
  fetch::FetchOptions o;
  std::string region, now;
  int retries = 5;
};

// The download, and where to point a flight or an ensemble at its files.
int fetch_action(const FetchArgs& a) {
  fetch::FetchOptions o = a.o;
  o.http.max_attempts = a.retries + 1;
  if (o.http.backoff_max_s < o.http.backoff_initial_s)
    o.http.backoff_max_s = o.http.backoff_initial_s;
  if (!a.region.empty()) o.region = fetch::parse_region(a.region);
  if (!a.now.empty()) {
    try {
      o.now_unix = parse_iso8601(a.now);
    } catch (const std::exception&) {
      throw InputError(fmt::format("--now {}: expected YYYY-MM-DDTHH:MMZ", quote_input(a.now)));
    }
  }
  const fetch::FetchResult r =
      fetch::run_fetch(o, [](const std::string& line) { print_note("fetch: " + line); });
  std::size_t cached = 0;
  for (const auto& f : r.files) cached += f.from_cache ? 1 : 0;
  std::printf(
      "sabat fetch: %s cycle %s: %zu file(s) in %s (%zu from the cache), %llu bytes "
      "downloaded in %llu request(s)\n",
      r.source.c_str(), r.cycle.c_str(), r.files.size(), o.out_dir.c_str(), cached,
      static_cast<unsigned long long>(r.bytes_downloaded),
      static_cast<unsigned long long>(r.requests));
  if (o.source == "era5")
    std::printf(
        "sabat fetch: for a flight or ensemble: [atmosphere] model = \"grid\", "
        "glob = \"%s/*.grib\"\n",
        o.out_dir.c_str());
  else if (o.source == "wyoming" || o.source == "igra2")
    std::printf("sabat fetch: for an ensemble: [soundings] folder = \"%s\"\n", o.out_dir.c_str());
  else
    std::printf(
        "sabat fetch: for a flight or ensemble: [atmosphere] model = \"grid\", "
        "glob = \"%s/*.grib2\"\n",
        o.out_dir.c_str());
  return 0;
}

}  // namespace

void register_fetch(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "fetch",
      "Download a forecast cycle (GFS, GEFS, ECMWF open data) for sabat's gridded "
      "weather: only the fields it reads, through a cache");
  auto a = std::make_shared<FetchArgs>();
  cmd->add_option("SOURCE", a->o.source,
                  "gfs, gfs-0p50, gefs, ecmwf, ecmwf-ens, era5; soundings: wyoming, igra2")
      ->required();
  cmd->add_option("--station", a->o.station,
                  "wyoming: WMO number (01004); igra2: station identifier (SVM00001004)");
  cmd->add_option("-o,--output", a->o.out_dir, "folder to write the files into")->required();
  cmd->add_option("--cycle", a->o.cycle,
                  "latest (the newest cycle with every requested step published) or "
                  "YYYY-MM-DDTHHZ")
      ->capture_default_str();
  cmd->add_option("--steps", a->o.steps, "forecast hours: FIRST-LAST/EVERY or a list")
      ->capture_default_str();
  cmd->add_option("--members", a->o.members,
                  "ensemble members (gefs 0-30, 0 = gec00; ecmwf-ens 0-50): a list or ranges; "
                  "default all");
  cmd->add_option(
      "--region", a->region,
      "N,W,S,E in degrees: crop (era5: by the CDS; the others with ecCodes after download)");
  cmd->add_option("--years", a->o.years,
                  "era5: years (2003-2016, 2010,2012) of --cycle's month, day and hour");
  cmd->add_option("--cds-poll-s", a->o.cds_poll_s, "era5: seconds between polls of a job")
      ->capture_default_str();
  cmd->add_option("--cds-max-wait-h", a->o.cds_max_wait_h, "era5: longest wait for a job")
      ->capture_default_str();
  cmd->add_option("--base-url", a->o.base_url, "server root of the provider's layout");
  cmd->add_option("--cache", a->o.cache_dir, "cache folder (default $XDG_CACHE_HOME/sabat)");
  cmd->add_flag("--offline", a->o.offline, "use the cache only, no network");
  cmd->add_option("--cache-max-gb", a->o.cache_max_gb,
                  "cache size limit; least recently used files evicted first (0: none)")
      ->capture_default_str();
  cmd->add_option("--lookback-h", a->o.lookback_h, "how far back latest looks")
      ->capture_default_str();
  cmd->add_option("--merge-gap-kb", a->o.merge_gap_kb,
                  "messages at most this far apart are fetched in one request (fewer requests)")
      ->capture_default_str();
  cmd->add_option("--now", a->now,
                  "the time latest counts back from (YYYY-MM-DDTHH:MMZ; default the clock)");
  cmd->add_option("--timeout-s", a->o.http.timeout_s, "longest time of one request")
      ->capture_default_str();
  cmd->add_option("--connect-timeout-s", a->o.http.connect_timeout_s, "longest time to connect")
      ->capture_default_str();
  cmd->add_option("--stall-s", a->o.http.stall_time_s,
                  "a transfer that stalls this long is cut and retried")
      ->capture_default_str();
  cmd->add_option("--retries", a->retries, "retries of a failed request")
      ->capture_default_str()
      ->check(CLI::Range(0, 99));
  cmd->add_option("--backoff-s", a->o.http.backoff_initial_s,
                  "wait before the first retry, doubled for each next")
      ->capture_default_str();
  cmd->callback([a, &action]() { action = [a]() { return fetch_action(*a); }; });
}

}  // namespace sabat::cli
