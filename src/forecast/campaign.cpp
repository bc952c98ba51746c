#include "sabat/forecast/campaign.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "../io/toml_tables.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/keys.hpp"
#include "sabat/core/time.hpp"
#include "sabat/flight/keys.hpp"
#include "sabat/io/toml_reader.hpp"

namespace sabat::forecast {

namespace {

// Bounds of the [data] numbers: those of `sabat fetch` (fetch.cpp, http.cpp).
constexpr Bounds kCacheGbBounds = Bounds::nonnegative(1e6);
constexpr Bounds kLookbackBounds = Bounds::closed(0.0, 720.0);
constexpr Bounds kMergeGapBounds = Bounds::closed(0.0, 1e6);
constexpr Bounds kTimeoutBounds = Bounds::positive(86400.0);
constexpr Bounds kBackoffBounds = Bounds::positive(120.0);  // the backoff's ceiling
//! A final ensemble of 10^7 members is far beyond a launch day's budget
//! (docs/performance.md: ~100 flights/s per core).
constexpr long long kMaxEnsembleMembers = 10'000'000;

Site read_site(io::TableReader& t) {
  Site s;
  s.name = t.get_string("name", "");
  for (const auto& [key, field] :
       {std::pair{"latitude_deg", &s.latitude_deg}, std::pair{"longitude_deg", &s.longitude_deg},
        std::pair{"elevation_m", &s.elevation_m}}) {
    const double v = t.require_double(key);
    t.check(key, v, flight::find_flight_key(std::string("launch.") + key)->bounds);
    *field = v;
  }
  t.finish();
  return s;
}

fetch::FetchOptions read_data(io::TableReader& t) {
  fetch::FetchOptions o;
  o.source = t.require_string("source");
  if (std::none_of(std::begin(kForecastSources), std::end(kForecastSources),
                   [&](const char* s) { return o.source == s; }))
    t.fail("source",
           "expected \"gfs\", \"gfs-0p50\", \"gefs\", \"ecmwf\" or \"ecmwf-ens\" (a gridded "
           "forecast; sabat fetch takes the reanalysis and soundings apart)");
  o.cycle = t.get_string("cycle", o.cycle);
  try {
    fetch::parse_cycle(o.cycle);
  } catch (const InputError&) {
    t.fail("cycle", "expected \"latest\" or \"YYYY-MM-DDTHHZ\" (HH 00, 06, 12 or 18)");
  }
  o.steps = t.get_string("steps", o.steps);
  try {
    fetch::parse_steps(o.steps);
  } catch (const InputError& e) {
    t.fail("steps", fmt::format("expected forecast hours FIRST-LAST/EVERY (0-48/3), a list "
                                "(0,6,12) or both ({})",
                                e.what()));
  }
  if (t.has("members")) {
    o.members = t.require_string("members");
    if (o.source != "gefs" && o.source != "ecmwf-ens")
      t.fail("members", fmt::format("{} is not an ensemble (gefs and ecmwf-ens are)", o.source));
    try {
      fetch::parse_members(o.members, o.source == "gefs" ? 30 : 50);
    } catch (const InputError& e) {
      t.fail("members", fmt::format("expected a list or ranges of member numbers ({})", e.what()));
    }
  }
  if (auto r = t.get_double_array("region")) {
    if (r->size() != 4) t.fail("region", "expected four numbers [N, W, S, E] in degrees");
    fetch::Region g{(*r)[0], (*r)[1], (*r)[2], (*r)[3]};
    if (!(g.south >= -90.0 && g.south < g.north && g.north <= 90.0))
      t.fail("region", "expected -90 <= S < N <= 90 ([N, W, S, E])");
    if (!(g.west >= -180.0 && g.west <= 360.0 && g.east >= -180.0 && g.east <= 360.0))
      t.fail("region", "W and E must lie in [-180, 360] ([N, W, S, E])");
    o.region = g;
  }
  o.base_url = t.get_string("base_url", "");
  if (auto c = t.get_string("cache")) {
    if (c->empty()) t.fail("cache", "must not be empty (leave the key out for the default)");
    o.cache_dir = *c;  // relative: to the working folder, as --cache
  }
  o.cache_max_gb = t.get_double("cache_max_gb", o.cache_max_gb, kCacheGbBounds);
  o.lookback_h = t.get_double("lookback_h", o.lookback_h, kLookbackBounds);
  o.merge_gap_kb = t.get_double("merge_gap_kb", o.merge_gap_kb, kMergeGapBounds);
  if (auto now = t.get_string("now")) {
    try {
      o.now_unix = parse_iso8601(*now);
    } catch (const std::exception&) {
      t.fail("now", "expected an ISO 8601 UTC time (2011-01-11T01:00Z)");
    }
  }
  o.http.timeout_s = t.get_double("timeout_s", o.http.timeout_s, kTimeoutBounds);
  o.http.connect_timeout_s =
      t.get_double("connect_timeout_s", o.http.connect_timeout_s, kTimeoutBounds);
  o.http.stall_time_s = t.get_double("stall_s", o.http.stall_time_s, kTimeoutBounds);
  const long long retries = t.get_int("retries", o.http.max_attempts - 1);
  if (retries < 0 || retries > 99) t.fail("retries", "must be in [0, 99]");
  o.http.max_attempts = static_cast<int>(retries) + 1;
  o.http.backoff_initial_s = t.get_double("backoff_s", o.http.backoff_initial_s, kBackoffBounds);
  t.finish();
  return o;
}

// The flight through the fetched weather, launched from the site.
ensemble::FlightAdjust adjust(const Site& site, const std::vector<std::filesystem::path>& files) {
  return [site, files](flight::FlightConfig& f) {
    f.launch.latitude_deg = site.latitude_deg;
    f.launch.longitude_deg = site.longitude_deg;
    f.launch.elevation_m = site.elevation_m;
    flight::AtmosphereConfig& a = f.atmosphere;
    const bool was_grid = a.model == flight::AtmosphereModel::Grid;
    const flight::AtmosphereConfig defaults;
    flight::AtmosphereConfig g = defaults;
    if (was_grid) {  // the grid keys of the flight file stay
      g.grid_region = a.grid_region;
      g.grid_max_time_offset_s = a.grid_max_time_offset_s;
      g.grid_radiation = a.grid_radiation;
      g.grid_max_bytes = a.grid_max_bytes;
      g.grid_window_slabs = a.grid_window_slabs;
      g.above_top = a.above_top;
    }
    g.model = flight::AtmosphereModel::Grid;
    g.grid_files = files;
    a = g;
  };
}

}  // namespace

Campaign load_campaign_file(const std::filesystem::path& path) {
  return parse_campaign(io::read_input_text(path, "a campaign file (TOML)"), path);
}

Campaign parse_campaign(const std::string& text, const std::filesystem::path& path) {
  Campaign c;
  c.source = path;
  c.text = text;
  const std::string src = path.string();
  const toml::table tbl = io::parse_toml(c.text, src);
  io::check_input_kind(tbl, src, io::InputKind::Campaign);
  io::TableReader root(tbl, src);
  c.name = root.get_string("name", "");
  auto site = root.table("site");
  if (!site)
    root.fail("site", "is required: a [site] table (latitude_deg, longitude_deg, elevation_m)");
  c.site = read_site(*site);
  if (c.site.name.empty()) c.site.name = c.name;
  auto data = root.table("data");
  if (!data) root.fail("data", "is required: a [data] table (source, cycle, steps, ...)");
  c.data = read_data(*data);
  if (auto f = root.table("forecast")) {
    if (auto o = f->get_string("output")) {
      if (o->empty()) f->fail("output", "must not be empty");
      c.output = *o;
    }
    if (auto m = f->get_int("ensemble_members")) {
      if (*m < 1 || *m > kMaxEnsembleMembers)
        f->fail("ensemble_members", fmt::format("must be in [1, {}]", kMaxEnsembleMembers));
      c.ensemble_members = *m;
    }
    f->finish();
  }
  // The rest is a window file, read by the window reader itself: checked
  // here with no weather files (nothing is loaded before the download).
  // The campaign's own tables blanked: the window reader sees the campaign's line numbers.
  c.window_text = io::without_tables(c.text, tbl, {"site", "data", "forecast"});
  c.checked = campaign_window(c, {});
  return c;
}

window::WindowConfig campaign_window(const Campaign& c,
                                     const std::vector<std::filesystem::path>& grid_files) {
  window::WindowConfig w = window::parse_window_toml(
      c.window_text, c.source.string(), c.source.parent_path(), adjust(c.site, grid_files));
  w.text = c.text;
  w.ensemble.text = c.text;
  w.ensemble.source = c.source;
  return w;
}

}  // namespace sabat::forecast
