#include "sabat/ensemble/keys.hpp"

#include "sabat/flight/keys.hpp"

namespace sabat::ensemble {

namespace {

using C = EnsembleConfig;
using B = Bounds;
constexpr double kDay = 86400.0;

//! A key that sets a flight key: unit, bounds and their reason are the flight key's.
EnsembleKey like_flight(std::string_view table, std::string_view key, std::string_view flight_key,
                        io::KeySlot<C> slot, std::string_view description,
                        std::string_view default_text = "") {
  const flight::FlightKey& f = *flight::find_flight_key(flight_key);
  return {table, key, f.unit, f.bounds, slot, description, f.bound_reason, default_text};
}

//! The date lists of [soundings] and [weather] (a sounding's nominal time, a
//! dataset's valid time).
template <auto Sel>
std::vector<EnsembleKey> date_keys(std::string_view table) {
  return {
      {table, "years", "", B::closed(1900, 2200),
       io::KeySlot<C>([](C& c) -> std::vector<int>& { return (c.*Sel).years; }), "`[2019]`"},
      {table, "year_range", "", B::closed(1900, 2200), std::monostate{},
       "`[2003, 2016]`: first and last year, inclusive (instead of `years`)", "", "any",
       "[first, last]"},
      {table, "months", "", B::closed(1, 12),
       io::KeySlot<C>([](C& c) -> std::vector<int>& { return (c.*Sel).months; }), "months"},
      {table, "days", "", B::closed(1, 31),
       io::KeySlot<C>([](C& c) -> std::vector<int>& { return (c.*Sel).days; }),
       "days of the month"},
      {table, "hours", "", B::closed(0, 23),
       io::KeySlot<C>([](C& c) -> std::vector<int>& { return (c.*Sel).hours; }), "hours (UTC)"},
  };
}

//! The top level and [run].
std::vector<EnsembleKey> top_keys() {
  return {
      {"", "name", "", {}, SABAT_SLOT(C, name), "free text"},
      {"", "members", "", B::closed(1, kInf), SABAT_SLOT(C, members),
       "number of members (`--members` overrides)"},
      {"", "seed", "", B::closed(0, kInf), SABAT_SLOT(C, seed),
       "master seed of the RNG, up to 2^63 − 1 (`--seed` overrides, with the same range: every "
       "seed can be written "
       "in the file)"},
      {"", "duration_s", "s", B::positive(60.0 * kDay), SABAT_SLOT(C, duration_s),
       "flight duration limit; replaces the flight's `termination.max_flight_time_s`",
       "longer than the longest balloon flights (~55 days)"},
      {"",
       "flight",
       "",
       {},
       std::monostate{},
       "a flight file (docs/flight-file.md) by name, or an inline `[flight]` table with the same "
       "keys (`[flight.balloon]`, `[flight.gas]`, ...)",
       "",
       "required",
       "string or table"},
      like_flight("run", "max_memory_gb", "run.max_memory_gb",
                  SABAT_SLOT(C, flight.run.max_memory_gb),
                  "refuse the run, before any flight, when its memory estimate is larger (naming "
                  "the key that drives the estimate, e.g. `members`); `--max-memory` overrides it. "
                  "Replaces the flight's `[run] max_memory_gb`; a window file takes it too",
                  "3/4 of the machine's memory (physical, or the cgroup limit when lower)"),
  };
}

//! [soundings]: the source, the dates, and the flight's keys it replaces.
std::vector<EnsembleKey> sounding_keys() {
  std::vector<EnsembleKey> k;
  for (const auto& kind : kSoundingSourceKinds)
    k.push_back(
        {"soundings", kind.name, "", {}, std::monostate{}, kind.description, "", "-", "string"});
  k.back().description =
      "one file holding many soundings, e.g. an IGRA2 station file `SVM00001004-data.txt`";
  k[k.size() - 3].description =
      "every file of a folder (files that are not soundings are skipped with a warning)";
  k[k.size() - 2].description =
      "files matching a pattern; wildcards (`*`, `?`, `[...]`) in the file name only: "
      "`\"../soundings/ny-alesund/ID_01004_201912*\"`";
  for (EnsembleKey& d : date_keys<&C::soundings>("soundings")) k.push_back(d);
  const std::vector<EnsembleKey> more = {
      {"soundings",
       "blend_in_time",
       "",
       {},
       SABAT_SLOT(C, flight.atmosphere.blend_in_time),
       "blend each date's sounding in time with the next ones of the source (below); as, and in "
       "place of, the flight's `[atmosphere] blend_in_time`"},
      like_flight("soundings", "blend_max_gap_h", "atmosphere.blend_max_gap_h",
                  SABAT_SLOT(C, flight.atmosphere.blend_max_gap_h),
                  "soundings further apart are not blended; as, and in place of, the flight's "
                  "`[atmosphere] blend_max_gap_h`"),
      {"soundings",
       "above_top",
       "",
       {},
       SABAT_ENUM_SLOT(C, flight.atmosphere.above_top, flight::kAboveTopModes),
       "the air above each sounding's top, as, and in place of, the flight's `[atmosphere] "
       "above_top` ([flight-file.md](flight-file.md)); `ensembles/ny-alesund-december-paper.toml` "
       "uses `\"none\"`"},
      {"soundings", "min_top_m", "m", B::closed(0.0, 1e5), SABAT_SLOT(C, soundings.min_top_m),
       "soundings whose T/p data end below this geometric height are excluded from the draw, each "
       "with a warning naming its file and top (in `/soundings/excluded_*` too); a threshold that "
       "excludes every usable sounding is an error naming the key and the highest top",
       "", "none"},
      {"soundings",
       "draw",
       "",
       {},
       SABAT_ENUM_SLOT(C, soundings.draw, kDrawModes),
       "`\"each\"`: member m flies date m mod n_dates, every date equally often; `\"random\"`: "
       "each member draws a date uniformly (its own RNG stream)"},
  };
  k.insert(k.end(), more.begin(), more.end());
  return k;
}

//! [weather]: the draw from a gridded dataset.
std::vector<EnsembleKey> weather_keys() {
  std::vector<EnsembleKey> k;
  k.push_back({"weather", "members", "", B::closed(0, 255), SABAT_SLOT(C, weather.members),
               "forecast-ensemble members (GRIB `number` / `perturbationNumber`, the NetCDF member "
               "coordinate), each listed once: `[0, 1, 2]`",
               "GRIB2 perturbationNumber and GRIB1 number are one octet",
               "every member in the data"});
  k.push_back({"weather",
               "cycles",
               "",
               {},
               std::monostate{},
               "forecast cycles, the reference (analysis) times of GRIB `dataDate`/`dataTime`, "
               "ISO 8601 UTC, each listed once: `[\"2011-01-10T12:00:00Z\", "
               "\"2011-01-11T00:00:00Z\"]`. Each is loaded as its own dataset, so that two runs "
               "valid at the same time can be drawn from; without the key such fields are an error "
               "(\"given twice\"). NetCDF carries no cycle",
               "",
               "any (one)",
               "list of strings"});
  for (EnsembleKey& d : date_keys<&C::weather>("weather")) {
    d.description = d.key == "years"
                        ? "valid times to launch at, as in `[soundings]`: with any of the time "
                          "lists, the launch times are the dataset's valid times that match every "
                          "list, and every value listed must be matched by one"
                    : d.key == "year_range"
                        ? "as in `[soundings]`; a year without data is an error naming it (a "
                          "missing download)"
                        : "as `years`";
    d.default_text = "none: the flight's launch time";
    k.push_back(d);
  }
  k.push_back({"weather",
               "draw",
               "",
               {},
               SABAT_ENUM_SLOT(C, weather.draw, kDrawModes),
               "as in `[soundings]`: `\"each\"`: member m flies combination m mod n; `\"random\"`: "
               "each member draws one uniformly (RNG stream `date_choice`)"});
  return k;
}

//! [statistics].
std::vector<EnsembleKey> statistics_keys() {
  return {
      like_flight("statistics", "grid_step_s", "integrator.output_interval_s",
                  SABAT_SLOT(C, statistics.grid_step_s),
                  "common time grid (0, step, ..., duration) of the time series; it is the "
                  "flight's `integrator.output_interval_s` (hence its bounds)"),
      {"statistics", "percentiles", "%", B::closed(0.0, 100.0),
       SABAT_SLOT(C, statistics.percentiles), "percentiles of every distribution"},
      {"statistics", "discard_landed_before_s", "s", B::nonnegative(60.0 * kDay),
       SABAT_SLOT(C, statistics.discard_landed_before_s),
       "members that land on their own (status `landed`: the balloon came down without a "
       "cut-down) before this flight time are excluded from the statistics (the paper's \"flights "
       "that land before 10 h\"; the December study files set 36000); they stay in the member "
       "table with `kept` = 0. A member that ends by its own cut-down (status `cut_down`) is "
       "always "
       "kept: it did what its flight file asked. Unset or 0 keeps every member that flew",
       "as duration_s", "unset (nothing discarded)"},
      {"statistics", "max_failed_fraction", "-", B::closed(0.0, 1.0),
       SABAT_SLOT(C, statistics.max_failed_fraction),
       "the run ends with status \"failed\" (exit 1, after writing the output) when more members "
       "fail; the policy is the library's (`sabat::run_ensemble`)"},
      {"statistics", "landing_cell_km", "km", B::positive(10000.0),
       SABAT_SLOT(C, statistics.landing_cell_km), "cell of the landing-probability grid",
       "a quarter of the Earth's circumference per cell is no map"},
      {"statistics",
       "tracks",
       "",
       {},
       SABAT_SLOT(C, statistics.tracks),
       "store each member's track (lat, lon, altitude)"},
      {"statistics",
       "gshhg",
       "",
       {},
       std::monostate{},
       "GSHHG shoreline file (GMT's binned netCDF, as a window's `mission.gshhg`) that judges land "
       "or sea at each landing: `members/landing_gshhg_level` (0 ocean, 1 land, 2 lake, 3 island "
       "in a lake, 4 pond; NaN when not on the ground) and the landing zone's counts on land and "
       "at sea (report, summary JSON `landing_zone`). \"auto\": "
       "`/usr/share/gmt-gshhg/binned_GSHHS_i.nc` (intermediate resolution, ~1 km; Debian "
       "`gmt-gshhg-low`, installed by the set-up) when present, else none; \"\": none; a path that "
       "cannot be read is an error naming the key. Accuracy: that of the resolution; a landing "
       "within ~1 km of a coast may be judged either way. A window judges land and sea with its "
       "mission's file instead",
       "",
       "`\"auto\"`",
       "string"},
      like_flight("statistics", "track_step_s", "integrator.output_interval_s",
                  SABAT_SLOT(C, statistics.track_step_s), "track decimation"),
      {"statistics",
       "compare_with_paper",
       "",
       {},
       SABAT_SLOT(C, statistics.compare_with_paper),
       "print the SABAT paper's real-sounding results next to ours"},
      {"statistics", "launch_cd_min", "-", B::closed(0.0, 100.0),
       SABAT_SLOT(C, statistics.launch_cd_min),
       "a member whose launch C_d (`members/launch_cd`: the drag model's C_d at the terminal "
       "ascent "
       "speed that balances the free lift at the launch site) is below this flies but is "
       "rejected: not kept, not failed (it does not count towards `max_failed_fraction`), "
       "`members/rejected` = 1 and the message says why; counted as `n_rejected` in the summary. "
       "0.2: a smooth sphere in the drag crisis (Achenbach 1972) has less drag than any balloon "
       "(docs/physics.md §4)"},
      {"statistics", "launch_cd_max", "-", B::closed(0.0, 100.0),
       SABAT_SLOT(C, statistics.launch_cd_max),
       "above `launch_cd_min`: likewise above; 1.6 is the saturation of the Fitz 1974 data "
       "(`drag.cd_max`)"},
  };
}

//! [sampling].
std::vector<EnsembleKey> sampling_keys() {
  return {
      {"sampling",
       "method",
       "",
       {},
       SABAT_ENUM_SLOT(C, sampling.method, kSamplingMethods),
       "`\"random\"`: each member's weather draw and parameter uniforms from its Philox streams "
       "(below; with `draw = \"each\"` the weather draws are stratified: member m flies draw m mod "
       "n). `\"sobol\"`: randomised quasi-Monte Carlo: a member's uniforms, the weather draw first "
       "(draw = ⌊u₀ n⌋; `[soundings]`/`[weather]` `draw` is then ignored) and one per uncertain "
       "parameter (a deviate group's once) in file order, are the coordinates of one scrambled "
       "Sobol' point"},
      {"sampling", "replicates", "", B::closed(2, 4096), SABAT_SLOT(C, sampling.replicates),
       "with `\"sobol\"`: R independent scramblings; member m is point m div R of replicate m mod "
       "R"},
  };
}

std::vector<EnsembleKey> make_keys() {
  std::vector<EnsembleKey> k;
  for (auto part : {top_keys, sounding_keys, weather_keys, statistics_keys, sampling_keys}) {
    const std::vector<EnsembleKey> rows = part();
    k.insert(k.end(), rows.begin(), rows.end());
  }
  return k;
}

}  // namespace

std::span<const EnsembleKey> ensemble_keys() {
  static const std::vector<EnsembleKey> keys = make_keys();
  return keys;
}

const EnsembleKey& ensemble_key(std::string_view table, std::string_view key) {
  return io::find_key(ensemble_keys(), table, key);
}

std::vector<std::string_view> ensemble_key_tables() {
  return io::key_tables(ensemble_keys());
}

std::string ensemble_keys_markdown(std::string_view table) {
  return io::keys_markdown(ensemble_keys(), table);
}

}  // namespace sabat::ensemble
