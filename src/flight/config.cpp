#include "sabat/flight/config.hpp"

#include <glob.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

#include <fmt/format.h>

#include "sabat/atmosphere/grid.hpp"
#include "sabat/core/constants.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/flight/config_toml.hpp"
#include "sabat/flight/keys.hpp"
#include "sabat/io/key_table.hpp"
#include "sabat/io/toml_reader.hpp"

namespace sabat::flight {

namespace c = sabat::constants;

std::string_view to_string(ThermalMode m) {
  return enum_name(kThermalModes, m);
}

double FlightConfig::gross_mass_kg() const {
  return balloon.film_mass_kg + payload_mass_kg + ballast.mass_kg;
}

double FlightConfig::launch_gas_mass_kg(double T_air, double p_air) const {
  (void)p_air;
  if (std::isfinite(gas.mass_kg)) return gas.mass_kg;
  const double T_gas = T_air + gas.temperature_offset_K;
  // Buoyancy minus gas weight per kg of gas (in kg of lift): R_He T_g/(R_air T_a) - 1.
  const double lift_per_kg = c::kRHelium * T_gas / (c::kRAir * T_air) - 1.0;
  return (1.0 + gas.free_lift) * gross_mass_kg() / lift_per_kg;
}

namespace {

// The files a path names: itself when it has no wildcard, else the sorted
// matches of the shell pattern (glob(3)); empty when nothing exists.
std::vector<std::filesystem::path> expand_file_glob(const std::filesystem::path& p) {
  const std::string s = p.string();
  if (s.find_first_of("*?[") == std::string::npos) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec)) return {p};
    return {};
  }
  glob_t g{};
  std::vector<std::filesystem::path> out;
  if (glob(s.c_str(), 0, nullptr, &g) == 0)
    for (std::size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  globfree(&g);
  return out;
}

//! Reads the numeric keys of one table into cfg (key table, keys.hpp),
//! checking each against its bounds as it is read.
void read_numbers(io::TableReader& t, std::string_view table, FlightConfig& cfg) {
  for (const FlightKey& k : flight_keys()) {
    if (k.table() != table || !k.in_file()) continue;
    const std::string key(k.key());
    if (const auto v = t.get_double(key)) {
      const std::string why = k.violation(*v);
      if (!why.empty()) t.fail(key, why);
      k.set(cfg, *v);
    }
  }
}

std::string source_name(const FlightConfig& cfg) {
  return cfg.source.empty() ? std::string("flight") : cfg.source.string();
}

[[noreturn]] void bad(const FlightConfig& cfg, const std::string& key, double v,
                      const std::string& what) {
  throw InputError(fmt::format("{}: {} = {}: {}", source_name(cfg), key, format_number(v), what));
}
double parse_time(io::TableReader& t, const char* key) {
  const std::string s = *t.get_string(key);
  try {
    return parse_iso8601(s);
  } catch (const std::invalid_argument& e) {
    t.fail(key, e.what());
  }
}

// The keys of [[ballast.rule]], [[ballast.drop]] and [[valve.open]]: their
// bounds, checked once here for the reader (which reports file and line) and
// for validate().
using Report = std::function<void(const std::string& key, double v, const std::string& why)>;

constexpr Bounds kRateBounds = Bounds::positive(100.0);  // hoppers drop ~0.1-1 kg/s
constexpr Bounds kSinkBounds = Bounds::positive(50.0);   // faster is a fall, not a sink
constexpr Bounds kStopSinkBounds = Bounds::nonnegative(50.0);
constexpr Bounds kFloorAltitudeBounds = Bounds::positive(6e4);  // highest balloon flight 53.7 km
constexpr Bounds kHysteresisBounds = Bounds::positive(1e4);
constexpr Bounds kEventTimeBounds = Bounds::nonnegative(60.0 * 86400.0);  // max_flight_time_s
constexpr Bounds kDurationBounds = Bounds::positive(60.0 * 86400.0);
constexpr Bounds kDropMassBounds = Bounds::positive(2e4);     // ballast.mass_kg
constexpr Bounds kMaxStepsBounds = Bounds::closed(1.0, 1e9);  // ~1 day of CPU at ~10 us/step

void check(const Bounds& b, const std::string& key, double v, const Report& report) {
  const std::string why = b.violation(v);
  if (!why.empty()) report(key, v, why);
}

void check_rule(const BallastRule& r, const std::string& prefix, const Report& report) {
  check(kRateBounds, prefix + "rate_kgps", r.rate_kgps, report);
  if (r.kind == BallastRuleKind::SinkRate) {
    check(kSinkBounds, prefix + "sink_mps", r.sink_mps, report);
    check(kStopSinkBounds, prefix + "stop_sink_mps", r.stop_sink_mps, report);
    if (r.stop_sink_mps >= r.sink_mps)
      report(prefix + "stop_sink_mps", r.stop_sink_mps,
             fmt::format("must be < sink_mps = {}", format_number(r.sink_mps)));
  } else {
    if (std::isnan(r.altitude_m))
      report(prefix + "altitude_m", r.altitude_m, "is required for a floor rule");
    check(kFloorAltitudeBounds, prefix + "altitude_m", r.altitude_m, report);
    check(kHysteresisBounds, prefix + "hysteresis_m", r.hysteresis_m, report);
  }
}

void check_drop(const BallastDrop& d, const std::string& prefix, const Report& report) {
  check(kEventTimeBounds, prefix + "time_s", d.time_s, report);
  check(kDropMassBounds, prefix + "mass_kg", d.mass_kg, report);
}

void check_opening(const ValveOpening& o, const std::string& prefix, const Report& report) {
  check(kEventTimeBounds, prefix + "time_s", o.time_s, report);
  check(kDurationBounds, prefix + "duration_s", o.duration_s, report);
}

//! A reader's report: "FILE:LINE: prefix.key = value: why" (prefix from the reader).
Report reader_report(io::TableReader& t) {
  return [&t](const std::string& key, double, const std::string& why) {
    t.fail(key.substr(key.rfind('.') + 1), why);
  };
}
}  // namespace

void FlightConfig::validate() const {
  if (!std::isfinite(launch.time_unix))
    throw InputError(fmt::format(
        "{}: launch.time is missing: give [launch] time = \"2020-06-21T12:00:00Z\" (UTC)",
        source_name(*this)));
  FlightConfig& self = const_cast<FlightConfig&>(*this);  // read through the key table
  for (const FlightKey& k : flight_keys()) {
    if (!k.in_file()) continue;
    const double v = k.ref(self);
    const std::string why = k.violation(v);
    if (!why.empty()) bad(*this, std::string(k.name), v, why);
  }
  const bool has_fl = std::isfinite(gas.free_lift), has_m = std::isfinite(gas.mass_kg);
  if (has_fl == has_m)
    throw InputError(
        fmt::format("{}: [gas]: give exactly one of free_lift and mass_kg", source_name(*this)));
  if (thermal.alpha + thermal.tau_vis > 1.0)
    bad(*this, "thermal.alpha + thermal.tau_vis", thermal.alpha + thermal.tau_vis, "must be <= 1");
  if (thermal.eps + thermal.tau_ir > 1.0)
    bad(*this, "thermal.eps + thermal.tau_ir", thermal.eps + thermal.tau_ir, "must be <= 1");
  if (ballast.reserve_kg > ballast.mass_kg)
    bad(*this, "ballast.reserve_kg", ballast.reserve_kg,
        fmt::format("must be <= ballast.mass_kg = {}", ballast.mass_kg));
  const auto report = [this](const std::string& key, double v, const std::string& why) {
    bad(*this, key, v, why);
  };
  for (std::size_t i = 0; i < ballast.rules.size(); ++i)
    check_rule(ballast.rules[i], fmt::format("ballast.rule[{}].", i), report);
  for (std::size_t i = 0; i < ballast.drops.size(); ++i)
    check_drop(ballast.drops[i], fmt::format("ballast.drop[{}].", i), report);
  for (std::size_t i = 0; i < valve.openings.size(); ++i)
    check_opening(valve.openings[i], fmt::format("valve.open[{}].", i), report);
  if (!valve.openings.empty() && !(valve.area_m2 > 0.0))
    bad(*this, "valve.area_m2", valve.area_m2, "must be > 0 when valve openings are scheduled");
}

// ---------------------------------------------------------------------------
// TOML

namespace {

//! The keys of [atmosphere] model = "grid" (docs/gridded-weather.md).
template <class Resolve>
void read_grid_keys(io::TableReader& t, AtmosphereConfig& a, const Resolve& resolve) {
  const bool grid = a.model == AtmosphereModel::Grid;
  if (auto files = t.get_string_array("files")) {
    a.grid_files.clear();
    a.grid_glob.clear();
    for (const std::string& f : *files) {
      const std::filesystem::path p = resolve(f);
      if (grid && !std::filesystem::exists(p))
        t.fail("files", fmt::format("no such file ({})", p.string()));
      a.grid_files.push_back(p);
    }
    if (grid && a.grid_files.empty()) t.fail("files", "expected at least one file");
  }
  if (auto g = t.get_string("glob")) {
    if (t.has("files")) t.fail("glob", "give either files = [...] or glob = \"...\", not both");
    a.grid_glob = *g;
    a.grid_files = atmosphere::expand_glob(resolve(*g).string());
    if (grid && a.grid_files.empty())
      t.fail("glob", fmt::format("no file matches {}", resolve(*g).string()));
  }
  if (auto m = t.get_int("member")) {
    if (*m < 0 || *m > 100000) t.fail("member", "expected an ensemble member number 0 .. 100000");
    a.grid_member = static_cast<int>(*m);
  }
  if (auto r = t.get_double_array("region")) {
    if (r->size() != 4) t.fail("region", "expected [south, north, west, east] in degrees");
    t.check_range("region", (*r)[0], -90.0, 90.0);
    t.check_range("region", (*r)[1], -90.0, 90.0);
    t.check_range("region", (*r)[2], -180.0, 360.0);
    t.check_range("region", (*r)[3], -180.0, 360.0);
    if (!((*r)[0] < (*r)[1])) t.fail("region", "expected south < north");
    for (std::size_t i = 0; i < 4; ++i) a.grid_region[i] = (*r)[i];
  }
  if (auto r = t.get_bool("radiation")) a.grid_radiation = *r;
  if (auto h = t.get_double("max_time_offset_h")) {
    t.check_range("max_time_offset_h", *h, 0.0, 240.0);
    a.grid_max_time_offset_s = *h * 3600.0;
  }
  if (auto mb = t.get_double("max_grid_mb")) {
    if (!(std::isfinite(*mb) && *mb >= 0.0))
      t.fail("max_grid_mb", "expected a memory budget >= 0 MB (0: always a sliding window)");
    a.grid_max_bytes = *mb * 1e6;
  }
  if (auto k = t.get_int("window_slabs")) {
    if (*k < 2 || *k > 100000)
      t.fail("window_slabs",
             "expected 2 .. 100000 slabs (a flight between two valid times reads two)");
    a.grid_window_slabs = static_cast<int>(*k);
  }
  if (grid && a.grid_files.empty())
    t.fail_table("model = \"grid\" needs files = [\"...\"] or glob = \"...\"");
}

//! The [atmosphere] keys that contradict its model: said so rather than a
//! key ignored.
void check_model_keys(io::TableReader& t, const AtmosphereConfig& atm) {
  if (atm.model == AtmosphereModel::Sounding) {
    if (atm.sounding_file.empty())
      t.fail_table("model = \"sounding\" needs file = \"path/to/sounding\"");
    if (!std::filesystem::exists(atm.sounding_file))
      t.fail("file", fmt::format("no such file ({})", atm.sounding_file.string()));
    if (std::filesystem::is_directory(atm.sounding_file))
      t.fail("file", fmt::format("is a directory ({}); expected a sounding file",
                                 atm.sounding_file.string()));
    for (const char* w : {"wind_east_mps", "wind_north_mps"})
      if (t.has(w))
        t.fail(w,
               "applies to model = \"us76\" only: a sounding brings its own winds (remove "
               "the key)");
  } else if (atm.model == AtmosphereModel::Grid) {
    if (t.has("file"))
      t.fail("file",
             "applies to model = \"sounding\" only: a gridded atmosphere reads files = "
             "[...] or glob = \"...\"");
    if (t.has("sounding_time")) t.fail("sounding_time", "applies to model = \"sounding\" only");
    for (const char* w : {"wind_east_mps", "wind_north_mps"})
      if (t.has(w)) t.fail(w, "applies to model = \"us76\" only: the grid brings its own winds");
  } else {
    if (t.has("file"))
      t.fail("file",
             "is given but model is \"us76\": set model = \"sounding\" to fly through the "
             "sounding, or remove file");
    if (t.has("sounding_time")) t.fail("sounding_time", "applies to model = \"sounding\" only");
    for (const char* b : {"blend_in_time", "blend_files"})
      if (t.has(b)) t.fail(b, "applies to model = \"sounding\" only");
  }
}

//! [atmosphere]: the model, its files and keys, and the keys that contradict
//! the model.
template <class Resolve>
void read_atmosphere_table(io::TableReader& t, FlightConfig& cfg, const Resolve& resolve) {
  AtmosphereConfig& atm = cfg.atmosphere;
  io::read_enum(t, "model", kAtmosphereModels, atm.model);
  io::read_enum(t, "above_top", kAboveTopModes, atm.above_top);
  if (auto f = t.get_string("file")) atm.sounding_file = resolve(*f);
  if (t.has("sounding_time")) atm.sounding_time_unix = parse_time(t, "sounding_time");
  atm.blend_in_time = t.get_bool("blend_in_time", atm.blend_in_time);
  if (auto files = t.get_string_array("blend_files")) {
    atm.blend_files.clear();
    for (const std::string& f : *files) {
      const std::vector<std::filesystem::path> found = expand_file_glob(resolve(f));
      if (found.empty())
        t.fail("blend_files", fmt::format("\"{}\" ({}): no such file", f, resolve(f).string()));
      atm.blend_files.insert(atm.blend_files.end(), found.begin(), found.end());
    }
  }
  read_grid_keys(t, atm, resolve);
  read_numbers(t, "atmosphere", cfg);
  if (!atm.blend_files.empty() && !atm.blend_in_time)
    t.fail("blend_files", "given without blend_in_time = true");
  check_model_keys(t, atm);
}

//! [ballast]: its numbers, the [[ballast.rule]] and [[ballast.drop]] arrays.
void read_ballast_table(io::TableReader& t, FlightConfig& cfg) {
  read_numbers(t, "ballast", cfg);
  auto rules = t.table_array("rule");
  if (!rules.empty()) cfg.ballast.rules.clear();
  for (auto& r : rules) {
    BallastRule rule;
    rule.kind = io::require_enum(r, "type", kBallastRuleKinds);
    if (rule.kind == BallastRuleKind::SinkRate) {
      rule.sink_mps = r.get_double("sink_mps", rule.sink_mps);
      rule.stop_sink_mps = r.get_double("stop_sink_mps", rule.stop_sink_mps);
    } else {
      rule.altitude_m = r.require_double("altitude_m");
      rule.hysteresis_m = r.get_double("hysteresis_m", rule.hysteresis_m);
    }
    rule.rate_kgps = r.get_double("rate_kgps", rule.rate_kgps);
    rule.after_float_only = r.get_bool("after_float_only", rule.after_float_only);
    check_rule(rule, "", reader_report(r));
    r.finish();
    cfg.ballast.rules.push_back(rule);
  }
  auto drops = t.table_array("drop");
  if (!drops.empty()) cfg.ballast.drops.clear();
  for (auto& d : drops) {
    BallastDrop drop;
    drop.time_s = d.require_double("time_s");
    drop.mass_kg = d.require_double("mass_kg");
    check_drop(drop, "", reader_report(d));
    d.finish();
    cfg.ballast.drops.push_back(drop);
  }
}

//! [valve]: its numbers and the [[valve.open]] array.
void read_valve_table(io::TableReader& t, FlightConfig& cfg) {
  read_numbers(t, "valve", cfg);
  auto opens = t.table_array("open");
  if (!opens.empty()) cfg.valve.openings.clear();
  for (auto& o : opens) {
    ValveOpening op;
    op.time_s = o.require_double("time_s");
    op.duration_s = o.require_double("duration_s");
    check_opening(op, "", reader_report(o));
    o.finish();
    cfg.valve.openings.push_back(op);
  }
}

//! [integrator]: the method, the numbers and max_steps.
void read_integrator_table(io::TableReader& t, FlightConfig& cfg) {
  auto& in = cfg.integrator;
  io::read_enum(t, "method", kIntegratorMethods, in.method);
  read_numbers(t, "integrator", cfg);
  if (const auto n = t.get_int("max_steps")) {
    const std::string why = kMaxStepsBounds.violation(static_cast<double>(*n));
    if (!why.empty()) t.fail("max_steps", why);
    in.max_steps = static_cast<long>(*n);
  }
}

}  // namespace

FlightConfig parse_flight_table(io::TableReader& root, const std::filesystem::path& base_dir,
                                const FlightConfig* base) {
  FlightConfig cfg = base ? *base : FlightConfig{};
  cfg.source = root.file();
  cfg.name = root.get_string("name", cfg.name);
  auto resolve = [&](const std::string& p) {
    std::filesystem::path path(p);
    if (path.is_relative()) path = base_dir / path;
    return path.lexically_normal();
  };

  if (auto t = root.table("launch")) {
    if (t->has("time")) cfg.launch.time_unix = parse_time(*t, "time");
    read_numbers(*t, "launch", cfg);
    t->finish();
  }
  if (auto t = root.table("atmosphere")) {
    read_atmosphere_table(*t, cfg, resolve);
    t->finish();
  }
  for (const char* table : {"balloon", "payload"}) {
    if (auto t = root.table(table)) {
      read_numbers(*t, table, cfg);
      if (std::string_view(table) == "balloon")
        cfg.balloon.fluid_acceleration =
            t->get_bool("fluid_acceleration", cfg.balloon.fluid_acceleration);
      t->finish();
    }
  }
  if (auto t = root.table("gas")) {
    if (t->has("free_lift") && t->has("mass_kg"))
      t->fail_table("give exactly one of free_lift and mass_kg");
    read_numbers(*t, "gas", cfg);  // setting one of them unsets the other
    t->finish();
  }
  if (auto t = root.table("drag")) {
    if (auto m = t->get_string("model")) {
      try {
        cfg.drag.model = physics::parse_drag_model(*m);
      } catch (const std::invalid_argument& e) {
        t->fail("model", e.what());
      }
    }
    read_numbers(*t, "drag", cfg);
    t->finish();
  }
  if (auto t = root.table("thermal")) {
    io::read_enum(*t, "model", kThermalModes, cfg.thermal_mode);
    cfg.thermal.enabled = cfg.thermal_mode == ThermalMode::Farley;
    read_numbers(*t, "thermal", cfg);
    t->finish();
  }
  if (auto t = root.table("ballast")) {
    read_ballast_table(*t, cfg);
    t->finish();
  }
  if (auto t = root.table("valve")) {
    read_valve_table(*t, cfg);
    t->finish();
  }
  if (auto t = root.table("termination")) {
    read_numbers(*t, "termination", cfg);
    t->finish();
  }
  if (auto t = root.table("integrator")) {
    read_integrator_table(*t, cfg);
    t->finish();
  }
  if (auto t = root.table("run")) {
    read_numbers(*t, "run", cfg);
    t->finish();
  }
  return cfg;
}

FlightConfig parse_flight_toml(const std::string& text, const std::string& source,
                               const std::filesystem::path& base_dir) {
  const toml::table tbl = io::parse_toml(text, source);
  io::check_input_kind(tbl, source, io::InputKind::Flight);
  io::TableReader root(tbl, source);
  FlightConfig cfg = parse_flight_table(root, base_dir, nullptr);
  root.finish();
  cfg.validate();
  return cfg;
}

FlightConfig load_flight_file(const std::filesystem::path& path) {
  return parse_flight_toml(io::read_input_text(path, "a flight file (TOML)"), path.string(),
                           path.parent_path());
}

// Long function: a table: the keys that are not one value of kFlightKeys, written in the file's
// order.
std::string to_toml(const FlightConfig& cfg) {
  toml::table t;
  auto section = [&t](std::string_view name) -> toml::table& {
    if (!t.contains(name)) t.insert_or_assign(name, toml::table{});
    return *t[name].as_table();
  };
  auto put = [](toml::table& tb, std::string_view k, double v) {
    if (std::isfinite(v)) tb.insert_or_assign(k, v);
  };
  FlightConfig& c = const_cast<FlightConfig&>(cfg);  // read through the key table
  const bool sounding = cfg.atmosphere.model == AtmosphereModel::Sounding;
  for (const FlightKey& k : flight_keys()) {
    if (!k.in_file()) continue;
    if (sounding && k.name.starts_with("atmosphere.wind_")) continue;  // us76 only
    if (!cfg.atmosphere.blend_in_time && k.name == "atmosphere.blend_max_gap_h") continue;
    put(section(k.table()), k.key(), k.ref(c));
  }

  if (!cfg.name.empty()) t.insert_or_assign("name", cfg.name);
  // Unset (NaN) in a prepared ensemble whose members take their launch time
  // from their soundings: no key then.
  if (std::isfinite(cfg.launch.time_unix))
    section("launch").insert_or_assign("time", iso8601(cfg.launch.time_unix));
  toml::table& atm = section("atmosphere");
  atm.insert_or_assign("model", std::string(enum_name(kAtmosphereModels, cfg.atmosphere.model)));
  if (cfg.atmosphere.model == AtmosphereModel::Grid) {
    toml::array files;
    for (const auto& f : cfg.atmosphere.grid_files) files.push_back(f.string());
    atm.insert_or_assign("files", files);
    atm.insert_or_assign("member", cfg.atmosphere.grid_member);
    if (std::isfinite(cfg.atmosphere.grid_region[0])) {
      toml::array r;
      for (double x : cfg.atmosphere.grid_region) r.push_back(x);
      atm.insert_or_assign("region", r);
    }
    atm.insert_or_assign("max_time_offset_h", cfg.atmosphere.grid_max_time_offset_s / 3600.0);
    atm.insert_or_assign("radiation", cfg.atmosphere.grid_radiation);
    // The window's keys only when set (they change the memory, never the values).
    if (cfg.atmosphere.grid_max_bytes != AtmosphereConfig{}.grid_max_bytes)
      atm.insert_or_assign("max_grid_mb", cfg.atmosphere.grid_max_bytes / 1e6);
    if (cfg.atmosphere.grid_window_slabs != AtmosphereConfig{}.grid_window_slabs)
      atm.insert_or_assign("window_slabs", cfg.atmosphere.grid_window_slabs);
  }
  if (!cfg.atmosphere.sounding_file.empty())
    atm.insert_or_assign("file", cfg.atmosphere.sounding_file.string());
  if (std::isfinite(cfg.atmosphere.sounding_time_unix))
    atm.insert_or_assign("sounding_time", iso8601(cfg.atmosphere.sounding_time_unix));
  if (cfg.atmosphere.above_top != atmosphere::AboveTop::Extend)
    atm.insert_or_assign("above_top",
                         std::string(enum_name(kAboveTopModes, cfg.atmosphere.above_top)));
  if (cfg.atmosphere.blend_in_time) {
    atm.insert_or_assign("blend_in_time", true);
    if (!cfg.atmosphere.blend_files.empty()) {
      toml::array files;
      for (const auto& f : cfg.atmosphere.blend_files) files.push_back(f.string());
      atm.insert_or_assign("blend_files", std::move(files));
    }
  }
  if (!cfg.balloon.fluid_acceleration)
    section("balloon").insert_or_assign("fluid_acceleration", false);
  section("drag").insert_or_assign("model", std::string(physics::to_string(cfg.drag.model)));
  section("thermal").insert_or_assign("model", std::string(to_string(cfg.thermal_mode)));
  toml::array rules;
  for (const auto& r : cfg.ballast.rules) {
    toml::table rt;
    rt.insert_or_assign("type", std::string(enum_name(kBallastRuleKinds, r.kind)));
    put(rt, "rate_kgps", r.rate_kgps);
    if (r.kind == BallastRuleKind::SinkRate) {
      put(rt, "sink_mps", r.sink_mps);
      put(rt, "stop_sink_mps", r.stop_sink_mps);
    } else {
      put(rt, "altitude_m", r.altitude_m);
      put(rt, "hysteresis_m", r.hysteresis_m);
    }
    rt.insert_or_assign("after_float_only", r.after_float_only);
    rules.push_back(rt);
  }
  if (!rules.empty()) section("ballast").insert_or_assign("rule", rules);
  toml::array drops;
  for (const auto& dr : cfg.ballast.drops) {
    toml::table dt;
    put(dt, "time_s", dr.time_s);
    put(dt, "mass_kg", dr.mass_kg);
    drops.push_back(dt);
  }
  if (!drops.empty()) section("ballast").insert_or_assign("drop", drops);
  toml::array opens;
  for (const auto& o : cfg.valve.openings) {
    toml::table ot;
    put(ot, "time_s", o.time_s);
    put(ot, "duration_s", o.duration_s);
    opens.push_back(ot);
  }
  if (!opens.empty()) section("valve").insert_or_assign("open", opens);
  toml::table& in = section("integrator");
  in.insert_or_assign("method", std::string(enum_name(kIntegratorMethods, cfg.integrator.method)));
  in.insert_or_assign("max_steps", static_cast<int64_t>(cfg.integrator.max_steps));
  std::ostringstream os;
  os << t;
  return os.str();
}

}  // namespace sabat::flight
