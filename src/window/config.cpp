#include "sabat/window/config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "../io/toml_tables.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/keys.hpp"
#include "sabat/core/time.hpp"
#include "sabat/io/key_table.hpp"
#include "sabat/io/toml_reader.hpp"
#include "sabat/window/keys.hpp"

namespace sabat::window {

namespace {

std::filesystem::path resolve(const std::filesystem::path& base_dir, const std::string& p) {
  std::filesystem::path path(p);
  if (path.is_relative()) path = base_dir / path;
  return path.lexically_normal();
}

std::vector<std::string> string_or_list(io::TableReader& t, const std::string& key) {
  if (!t.has(key)) return {};
  const toml::node* n = t.raw().get(key);
  if (n->is_array()) {
    std::vector<std::string> v = *t.get_string_array(key);
    if (v.empty()) t.fail(key, "must not be empty (leave the key out instead)");
    return v;
  }
  return {*t.get_string(key)};
}

double parse_time(io::TableReader& t, const std::string& key, const std::string& text) {
  try {
    return parse_iso8601(text);
  } catch (const std::invalid_argument&) {
    t.fail(key, fmt::format("\"{}\" is not an ISO 8601 UTC time (2019-12-15T12:00:00Z)", text));
  }
}

void read_candidates(io::TableReader& t, WindowConfig& w) {
  Candidates& c = w.candidates;
  c.line = t.line_of("from")          ? t.line_of("from")
           : t.line_of("times")       ? t.line_of("times")
           : t.line_of("valid_times") ? t.line_of("valid_times")
                                      : t.line_of("month");
  const bool list = t.has("times"), range = t.has("from") || t.has("to"), month = t.has("month"),
             valid = t.has("valid_times");
  if (static_cast<int>(list) + static_cast<int>(range) + static_cast<int>(month) +
          static_cast<int>(valid) !=
      1)
    t.fail_table(
        "give exactly one of: times = [...]; from, to (and step_h); month (and hour_utc); "
        "valid_times = true (a gridded dataset's valid times)");
  if (valid) {
    if (!t.get_bool("valid_times", false))
      t.fail("valid_times", "set it to true, or give the candidates another way");
    c.valid_times = true;
    c.description = "candidates.valid_times (the gridded dataset's valid times)";
  } else if (list) {
    for (const std::string& s : string_or_list(t, "times"))
      c.times_unix.push_back(parse_time(t, "times", s));
    c.description = fmt::format("candidates.times ({} times)", c.times_unix.size());
  } else if (range) {
    const std::string a = t.require_string("from"), b = t.require_string("to");
    const double t0 = parse_time(t, "from", a), t1 = parse_time(t, "to", b);
    if (t1 < t0) t.fail("to", fmt::format("\"{}\" is before from = \"{}\"", b, a));
    io::read_key(t, window_key("candidates", "step_h"), w);
    const double step_h = c.step_h;
    const double n = std::floor((t1 - t0) / (step_h * 3600.0) + 1e-9);
    if (n > 1e5) t.fail("step_h", "more than 100 000 candidates");
    for (double k = 0; k <= n; k += 1.0) c.times_unix.push_back(t0 + k * step_h * 3600.0);
    c.description = fmt::format("candidates.from = \"{}\", to = \"{}\", step_h = {}", a, b, step_h);
  } else {
    io::read_key(t, window_key("candidates", "hour_utc"), w);
    const std::int64_t hour = c.hour_utc;
    for (const std::string& m : string_or_list(t, "month")) {
      int y = 0, mo = 0;
      char tail = 0;
      if (std::sscanf(m.c_str(), "%d-%d%c", &y, &mo, &tail) != 2 || mo < 1 || mo > 12)
        t.fail("month", fmt::format("\"{}\" is not a month \"YYYY-MM\"", m));
      for (int d = 1; valid_date(y, mo, d); ++d)
        c.times_unix.push_back(unix_time(y, mo, d, static_cast<int>(hour)));
    }
    c.description = fmt::format("candidates.month (every day at {:02d} UT)", hour);
  }
  std::sort(c.times_unix.begin(), c.times_unix.end());
  if (std::adjacent_find(c.times_unix.begin(), c.times_unix.end()) != c.times_unix.end())
    t.fail(list ? "times" : "month", "a launch time is given twice");
  if (valid && t.has("sounding_tolerance_h"))
    t.fail("sounding_tolerance_h", "applies to soundings: candidates.valid_times are the data's");
  io::read_key(t, window_key("candidates", "sounding_tolerance_h"), w);
  t.finish();
}

std::vector<geo::Area> read_areas(io::TableReader& t, const std::string& key,
                                  const std::filesystem::path& base_dir,
                                  std::vector<std::string>& files) {
  std::vector<geo::Area> out;
  for (const std::string& f : string_or_list(t, key)) {
    const std::filesystem::path path = resolve(base_dir, f);
    try {
      out.push_back(geo::read_geojson_file(path));
    } catch (const InputError& e) {
      t.fail(key, fmt::format("\"{}\": {}", f, e.what()));
    }
    files.push_back(path.string());
  }
  return out;
}

void read_mission(io::TableReader& t, WindowConfig& w, const std::filesystem::path& base_dir) {
  Mission& m = w.mission;
  io::read_keys(t, window_keys(), "mission", w);
  m.recovery = read_areas(t, "recovery_area", base_dir, m.recovery_files);
  m.forbidden = read_areas(t, "forbidden_zones", base_dir, m.forbidden_files);
  if (auto g = t.get_string("gshhg")) m.gshhg_file = resolve(base_dir, *g);
  try {
    m.shoreline = std::make_shared<const geo::Shoreline>(m.gshhg_file);
  } catch (const InputError& e) {
    t.fail("gshhg", e.what());
  }
  if (auto th = t.table("thresholds")) {
    io::read_keys(*th, window_keys(), "mission.thresholds", w);
    th->finish();
  }
  t.finish();
}

}  // namespace

WindowConfig parse_window_toml(const std::string& text, const std::string& source,
                               const std::filesystem::path& base_dir,
                               const ensemble::FlightAdjust& adjust_flight) {
  const toml::table tbl = io::parse_toml(text, source);
  io::check_input_kind(tbl, source, io::InputKind::Window);
  io::TableReader root(tbl, source);
  if (root.has("duration_s"))
    root.fail("duration_s",
              "a window sets the flight duration itself: mission.flight_time_s + "
              "mission.descent_allowance_s");
  auto ct = root.table("candidates");
  if (!ct) root.fail("candidates", "is required: a [candidates] table");
  auto mt = root.table("mission");
  if (!mt) root.fail("mission", "is required: a [mission] table");

  WindowConfig w;
  w.source = source;
  w.text = text;
  // The tables only a window file has; everything else is an ensemble file.
  w.ensemble = ensemble::parse_ensemble_toml(
      io::without_tables(text, tbl, {"candidates", "mission"}), source, base_dir, adjust_flight);
  w.ensemble.text = text;
  read_candidates(*ct, w);
  read_mission(*mt, w, base_dir);

  // The flight: cut down at flight_time_s, then descend; the simulation ends
  // descent_allowance_s later.
  ensemble::EnsembleConfig& e = w.ensemble;
  e.duration_s = w.mission.flight_time_s + w.mission.descent_allowance_s;
  e.flight.termination.max_flight_time_s = e.duration_s;
  e.flight.termination.cutdown_time_s = w.mission.flight_time_s;
  if (std::isfinite(w.mission.parachute_cd_area_m2))
    e.flight.termination.parachute_cd_area_m2 = w.mission.parachute_cd_area_m2;
  // Every member that flew counts: a flight that ends early is a risk, not noise.
  const toml::table* st = tbl.get_as<toml::table>("statistics");
  if (!st || !st->contains("discard_landed_before_s")) e.statistics.discard_landed_before_s = 0.0;
  // The mission judges land and sea (mission.gshhg, /risks); no second file.
  e.statistics.gshhg = "";
  return w;
}

WindowConfig load_window_file(const std::filesystem::path& path) {
  WindowConfig w = parse_window_toml(io::read_input_text(path, "a window file (TOML)"),
                                     path.string(), path.parent_path());
  w.ensemble.source = path;
  return w;
}

}  // namespace sabat::window
