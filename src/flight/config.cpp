#include "sabat/flight/config.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "sabat/core/constants.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/flight/config_toml.hpp"
#include "sabat/io/toml_reader.hpp"

namespace sabat::flight {

namespace c = sabat::constants;

std::string_view to_string(ThermalMode m) {
  switch (m) {
    case ThermalMode::Farley:
      return "farley";
    case ThermalMode::Adiabatic:
      return "adiabatic";
    case ThermalMode::Isothermal:
      return "isothermal";
  }
  return "farley";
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

// ---------------------------------------------------------------------------
// The numeric keys of a flight file: one table serves the reader, the
// validation of configurations built in code (ensemble members) and the echo
// into output files. Keys with other types or constraints between keys are
// handled by hand below.

enum class Check { Any, Positive, NonNegative, Range };

struct NumberKey {
  const char* table;  //!< TOML table
  const char* key;    //!< key inside it (unit in the name)
  double& (*ref)(FlightConfig&);
  Check check = Check::Any;
  double lo = 0.0, hi = 0.0;  //!< for Check::Range, inclusive
  bool optional = false;      //!< NaN (unset) is allowed
};

#define SABAT_REF(member) [](FlightConfig& c) -> double& { return c.member; }
const NumberKey kNumberKeys[] = {
    {"launch", "latitude_deg", SABAT_REF(launch.latitude_deg), Check::Range, -90.0, 90.0},
    {"launch", "longitude_deg", SABAT_REF(launch.longitude_deg), Check::Range, -180.0, 360.0},
    {"launch", "elevation_m", SABAT_REF(launch.elevation_m), Check::Range, -500.0, 6000.0},
    {"launch", "ground_elevation_m", SABAT_REF(launch.ground_elevation_m), Check::Range, -500.0,
     6000.0, true},
    {"atmosphere", "wind_east_mps", SABAT_REF(atmosphere.wind_e_mps), Check::Range, -200.0, 200.0},
    {"atmosphere", "wind_north_mps", SABAT_REF(atmosphere.wind_n_mps), Check::Range, -200.0, 200.0},
    {"balloon", "volume_m3", SABAT_REF(balloon.volume_m3), Check::Positive},
    {"balloon", "film_mass_kg", SABAT_REF(balloon.film_mass_kg), Check::Positive},
    {"balloon", "c_add", SABAT_REF(balloon.c_add), Check::Range, 0.0, 2.0},
    {"balloon", "c_top", SABAT_REF(balloon.geometry.c_top), Check::Positive},
    {"balloon", "c_surface", SABAT_REF(balloon.geometry.c_surface), Check::Positive},
    {"balloon", "vent_relaxation_s", SABAT_REF(balloon.vent_relaxation_s), Check::Positive},
    {"payload", "mass_kg", SABAT_REF(payload_mass_kg), Check::NonNegative},
    {"gas", "temperature_offset_K", SABAT_REF(gas.temperature_offset_K), Check::Range, -50.0, 50.0},
    {"gas", "film_temperature_offset_K", SABAT_REF(gas.film_temperature_offset_K), Check::Range,
     -50.0, 50.0},
    {"drag", "cd", SABAT_REF(drag.cd_constant), Check::Positive},
    {"drag", "K_CD", SABAT_REF(drag.K_CD), Check::Positive},
    {"drag", "k1", SABAT_REF(drag.k1), Check::Positive},
    {"drag", "k2", SABAT_REF(drag.k2), Check::Positive},
    {"drag", "cd_max", SABAT_REF(drag.cd_max), Check::Positive},
    {"drag", "u_floor_mps", SABAT_REF(drag.u_floor), Check::Positive},
    {"thermal", "I0_Wm2", SABAT_REF(thermal.I0), Check::Positive},
    {"thermal", "eccentricity", SABAT_REF(thermal.eccentricity), Check::Range, 0.0, 0.5},
    {"thermal", "albedo", SABAT_REF(thermal.albedo), Check::Range, 0.0, 1.0},
    {"thermal", "alpha", SABAT_REF(thermal.alpha), Check::Range, 0.0, 1.0},
    {"thermal", "tau_vis", SABAT_REF(thermal.tau_vis), Check::Range, 0.0, 1.0},
    {"thermal", "refl_vis", SABAT_REF(thermal.refl_vis), Check::Range, 0.0, 0.999, true},
    {"thermal", "eps", SABAT_REF(thermal.eps), Check::Range, 0.0, 1.0},
    {"thermal", "tau_ir", SABAT_REF(thermal.tau_ir), Check::Range, 0.0, 1.0},
    {"thermal", "refl_ir", SABAT_REF(thermal.refl_ir), Check::Range, 0.0, 0.999, true},
    {"thermal", "c_film_JkgK", SABAT_REF(thermal.c_film), Check::Positive},
    {"thermal", "eps_ground", SABAT_REF(thermal.eps_ground), Check::Range, 0.0, 1.0},
    {"thermal", "ground_temperature_K", SABAT_REF(thermal.ground_temperature), Check::Range, 150.0,
     350.0, true},
    {"thermal", "sky_ir_q0_Wm2", SABAT_REF(thermal.sky_ir_q0), Check::NonNegative},
    {"thermal", "sky_ir_slope_Wm3", SABAT_REF(thermal.sky_ir_slope), Check::Any},
    {"thermal", "sky_ir_min_Wm2", SABAT_REF(thermal.sky_ir_min), Check::NonNegative},
    {"thermal", "diffuse_fraction", SABAT_REF(thermal.diffuse_fraction), Check::Range, 0.0, 1.0},
    {"ballast", "mass_kg", SABAT_REF(ballast.mass_kg), Check::NonNegative},
    {"ballast", "reserve_kg", SABAT_REF(ballast.reserve_kg), Check::NonNegative},
    {"valve", "area_m2", SABAT_REF(valve.area_m2), Check::NonNegative},
    {"valve", "discharge_coefficient", SABAT_REF(valve.discharge_coefficient), Check::Range, 0.0,
     1.0},
    {"termination", "max_flight_time_s", SABAT_REF(termination.max_flight_time_s), Check::Range,
     1.0, 60.0 * 86400.0},
    {"termination", "cutdown_time_s", SABAT_REF(termination.cutdown_time_s), Check::Positive, 0.0,
     0.0, true},
    {"termination", "cutdown_below_m", SABAT_REF(termination.cutdown_below_m), Check::Positive, 0.0,
     0.0, true},
    {"termination", "cutdown_distance_km", SABAT_REF(termination.cutdown_distance_km),
     Check::Positive, 0.0, 0.0, true},
    {"termination", "parachute_cd_area_m2", SABAT_REF(termination.parachute_cd_area_m2),
     Check::Positive},
    {"termination", "descent_mass_kg", SABAT_REF(termination.descent_mass_kg), Check::Positive, 0.0,
     0.0, true},
    {"integrator", "rtol", SABAT_REF(integrator.rtol), Check::Range, 1e-12, 1e-2},
    {"integrator", "atol_scale", SABAT_REF(integrator.atol_scale), Check::Range, 1e-14, 1e-2},
    {"integrator", "max_step_s", SABAT_REF(integrator.max_step_s), Check::Positive},
    {"integrator", "initial_step_s", SABAT_REF(integrator.initial_step_s), Check::Positive},
    {"integrator", "fixed_step_s", SABAT_REF(integrator.fixed_step_s), Check::Range, 1e-3, 600.0},
    {"integrator", "output_interval_s", SABAT_REF(integrator.output_interval_s), Check::Positive},
};
#undef SABAT_REF

//! The violated constraint, or "" when v satisfies the key's check.
std::string violation(const NumberKey& k, double v) {
  if (k.optional && std::isnan(v)) return "";
  if (!std::isfinite(v)) return "must be a finite number";
  switch (k.check) {
    case Check::Any:
      return "";
    case Check::Positive:
      return v > 0.0 ? "" : "must be > 0";
    case Check::NonNegative:
      return v >= 0.0 ? "" : "must be >= 0";
    case Check::Range:
      return (v >= k.lo && v <= k.hi) ? "" : fmt::format("must be in [{}, {}]", k.lo, k.hi);
  }
  return "";
}

//! Reads the numeric keys of one table into cfg, checking each as it is read.
void read_numbers(io::TableReader& t, const char* table, FlightConfig& cfg) {
  for (const NumberKey& k : kNumberKeys) {
    if (std::string_view(k.table) != table) continue;
    if (const auto v = t.get_double(k.key)) {
      const std::string why = violation(k, *v);
      if (!why.empty()) t.fail(k.key, why);
      k.ref(cfg) = *v;
    }
  }
}

std::string source_name(const FlightConfig& cfg) {
  return cfg.source.empty() ? std::string("flight") : cfg.source.string();
}

[[noreturn]] void bad(const FlightConfig& cfg, const std::string& key, double v,
                      const std::string& what) {
  throw InputError(fmt::format("{}: {} = {}: {}", source_name(cfg), key, v, what));
}
void positive(const FlightConfig& cfg, const std::string& key, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) bad(cfg, key, v, "must be > 0");
}
void nonneg(const FlightConfig& cfg, const std::string& key, double v) {
  if (!(v >= 0.0) || !std::isfinite(v)) bad(cfg, key, v, "must be >= 0");
}

double parse_time(io::TableReader& t, const char* key) {
  const std::string s = *t.get_string(key);
  try {
    return parse_iso8601(s);
  } catch (const std::invalid_argument& e) {
    t.fail(key, e.what());
  }
}

}  // namespace

void FlightConfig::validate() const {
  if (!std::isfinite(launch.time_unix)) bad(*this, "launch.time", launch.time_unix, "is required");
  FlightConfig& self = const_cast<FlightConfig&>(*this);  // read through the key table
  for (const NumberKey& k : kNumberKeys) {
    const double v = k.ref(self);
    const std::string why = violation(k, v);
    if (!why.empty()) bad(*this, fmt::format("{}.{}", k.table, k.key), v, why);
  }
  const bool has_fl = std::isfinite(gas.free_lift), has_m = std::isfinite(gas.mass_kg);
  if (has_fl == has_m)
    throw InputError(
        fmt::format("{}: [gas]: give exactly one of free_lift and mass_kg", source_name(*this)));
  if (has_fl) {
    if (!(gas.free_lift > 0.0))
      bad(*this, "gas.free_lift", gas.free_lift,
          "must be > 0 (a balloon without free lift does not rise)");
    if (gas.free_lift > 2.0)
      bad(*this, "gas.free_lift", gas.free_lift,
          "must be <= 2 (fraction of the gross weight, not percent)");
  } else {
    positive(*this, "gas.mass_kg", gas.mass_kg);
  }
  if (thermal.alpha + thermal.tau_vis > 1.0)
    bad(*this, "thermal.alpha + thermal.tau_vis", thermal.alpha + thermal.tau_vis, "must be <= 1");
  if (thermal.eps + thermal.tau_ir > 1.0)
    bad(*this, "thermal.eps + thermal.tau_ir", thermal.eps + thermal.tau_ir, "must be <= 1");
  if (ballast.reserve_kg > ballast.mass_kg)
    bad(*this, "ballast.reserve_kg", ballast.reserve_kg,
        fmt::format("must be <= ballast.mass_kg = {}", ballast.mass_kg));
  for (std::size_t i = 0; i < ballast.rules.size(); ++i) {
    const BallastRule& r = ballast.rules[i];
    const std::string k = fmt::format("ballast.rule[{}]", i);
    positive(*this, k + ".rate_kgps", r.rate_kgps);
    if (r.kind == BallastRuleKind::SinkRate) {
      positive(*this, k + ".sink_mps", r.sink_mps);
      nonneg(*this, k + ".stop_sink_mps", r.stop_sink_mps);
      if (r.stop_sink_mps >= r.sink_mps)
        bad(*this, k + ".stop_sink_mps", r.stop_sink_mps, "must be < sink_mps");
    } else {
      if (!std::isfinite(r.altitude_m))
        bad(*this, k + ".altitude_m", r.altitude_m, "is required for a floor rule");
      positive(*this, k + ".hysteresis_m", r.hysteresis_m);
    }
  }
  for (std::size_t i = 0; i < ballast.drops.size(); ++i) {
    nonneg(*this, fmt::format("ballast.drop[{}].time_s", i), ballast.drops[i].time_s);
    positive(*this, fmt::format("ballast.drop[{}].mass_kg", i), ballast.drops[i].mass_kg);
  }
  for (std::size_t i = 0; i < valve.openings.size(); ++i) {
    nonneg(*this, fmt::format("valve.open[{}].time_s", i), valve.openings[i].time_s);
    positive(*this, fmt::format("valve.open[{}].duration_s", i), valve.openings[i].duration_s);
  }
  if (!valve.openings.empty() && !(valve.area_m2 > 0.0))
    bad(*this, "valve.area_m2", valve.area_m2, "must be > 0 when valve openings are scheduled");
}

// ---------------------------------------------------------------------------
// TOML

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
    const std::string model =
        t->get_string("model", cfg.atmosphere.model == AtmosphereModel::US76 ? "us76" : "sounding");
    if (model == "us76") {
      cfg.atmosphere.model = AtmosphereModel::US76;
    } else if (model == "sounding") {
      cfg.atmosphere.model = AtmosphereModel::Sounding;
    } else {
      t->fail("model", "expected \"us76\" or \"sounding\"");
    }
    if (auto f = t->get_string("file")) cfg.atmosphere.sounding_file = resolve(*f);
    if (t->has("sounding_time"))
      cfg.atmosphere.sounding_time_unix = parse_time(*t, "sounding_time");
    read_numbers(*t, "atmosphere", cfg);
    if (cfg.atmosphere.model == AtmosphereModel::Sounding && cfg.atmosphere.sounding_file.empty())
      t->fail_table("model = \"sounding\" needs file = \"path/to/sounding\"");
    if (cfg.atmosphere.model == AtmosphereModel::Sounding &&
        !std::filesystem::exists(cfg.atmosphere.sounding_file))
      t->fail("file", fmt::format("no such file ({})", cfg.atmosphere.sounding_file.string()));
    t->finish();
  }
  for (const char* table : {"balloon", "payload"}) {
    if (auto t = root.table(table)) {
      read_numbers(*t, table, cfg);
      t->finish();
    }
  }
  if (auto t = root.table("gas")) {
    auto fl = t->get_double("free_lift");
    auto m = t->get_double("mass_kg");
    if (fl && m) t->fail_table("give exactly one of free_lift and mass_kg");
    if (fl) {
      if (!(*fl > 0.0))
        t->fail("free_lift",
                "must be > 0 (fraction of the gross weight; a balloon without free lift does "
                "not rise)");
      if (*fl > 2.0)
        t->fail("free_lift", "must be <= 2 (a fraction of the gross weight, not a percentage)");
      cfg.gas.free_lift = *fl;
      cfg.gas.mass_kg = kUnset;
    }
    if (m) {
      t->check_positive("mass_kg", *m);
      cfg.gas.mass_kg = *m;
      cfg.gas.free_lift = kUnset;
    }
    read_numbers(*t, "gas", cfg);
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
    if (auto m = t->get_string("model")) {
      if (*m == "farley")
        cfg.thermal_mode = ThermalMode::Farley;
      else if (*m == "adiabatic")
        cfg.thermal_mode = ThermalMode::Adiabatic;
      else if (*m == "isothermal")
        cfg.thermal_mode = ThermalMode::Isothermal;
      else
        t->fail("model",
                "expected \"farley\" (full thermal model), \"adiabatic\" (no heat exchange) or "
                "\"isothermal\" (gas at air temperature)");
    }
    cfg.thermal.enabled = cfg.thermal_mode == ThermalMode::Farley;
    read_numbers(*t, "thermal", cfg);
    t->finish();
  }
  if (auto t = root.table("ballast")) {
    read_numbers(*t, "ballast", cfg);
    auto rules = t->table_array("rule");
    if (!rules.empty()) cfg.ballast.rules.clear();
    for (auto& r : rules) {
      BallastRule rule;
      const std::string type = r.require_string("type");
      if (type == "sink-rate") {
        rule.kind = BallastRuleKind::SinkRate;
        rule.sink_mps = r.get_double("sink_mps", rule.sink_mps);
        r.check_positive("sink_mps", rule.sink_mps);
        rule.stop_sink_mps = r.get_double("stop_sink_mps", rule.stop_sink_mps);
        r.check_nonnegative("stop_sink_mps", rule.stop_sink_mps);
        if (rule.stop_sink_mps >= rule.sink_mps) r.fail("stop_sink_mps", "must be < sink_mps");
      } else if (type == "floor") {
        rule.kind = BallastRuleKind::Floor;
        rule.altitude_m = r.require_double("altitude_m");
        r.check_positive("altitude_m", rule.altitude_m);
        rule.hysteresis_m = r.get_double("hysteresis_m", rule.hysteresis_m);
        r.check_positive("hysteresis_m", rule.hysteresis_m);
      } else {
        r.fail("type", "expected \"sink-rate\" or \"floor\"");
      }
      rule.rate_kgps = r.get_double("rate_kgps", rule.rate_kgps);
      r.check_positive("rate_kgps", rule.rate_kgps);
      rule.after_float_only = r.get_bool("after_float_only", rule.after_float_only);
      r.finish();
      cfg.ballast.rules.push_back(rule);
    }
    auto drops = t->table_array("drop");
    if (!drops.empty()) cfg.ballast.drops.clear();
    for (auto& d : drops) {
      BallastDrop drop;
      drop.time_s = d.require_double("time_s");
      d.check_nonnegative("time_s", drop.time_s);
      drop.mass_kg = d.require_double("mass_kg");
      d.check_positive("mass_kg", drop.mass_kg);
      d.finish();
      cfg.ballast.drops.push_back(drop);
    }
    t->finish();
  }
  if (auto t = root.table("valve")) {
    read_numbers(*t, "valve", cfg);
    auto opens = t->table_array("open");
    if (!opens.empty()) cfg.valve.openings.clear();
    for (auto& o : opens) {
      ValveOpening op;
      op.time_s = o.require_double("time_s");
      o.check_nonnegative("time_s", op.time_s);
      op.duration_s = o.require_double("duration_s");
      o.check_positive("duration_s", op.duration_s);
      o.finish();
      cfg.valve.openings.push_back(op);
    }
    t->finish();
  }
  if (auto t = root.table("termination")) {
    read_numbers(*t, "termination", cfg);
    t->finish();
  }
  if (auto t = root.table("integrator")) {
    auto& in = cfg.integrator;
    const std::string m =
        t->get_string("method", in.method == IntegratorMethod::RK4 ? "rk4" : "dopri5");
    if (m == "dopri5")
      in.method = IntegratorMethod::DormandPrince54;
    else if (m == "rk4")
      in.method = IntegratorMethod::RK4;
    else
      t->fail("method",
              "expected \"dopri5\" (adaptive Dormand-Prince 5(4)) or \"rk4\" (fixed step)");
    read_numbers(*t, "integrator", cfg);
    in.max_steps = static_cast<long>(t->get_int("max_steps", in.max_steps));
    if (in.max_steps < 1) t->fail("max_steps", "must be >= 1");
    t->finish();
  }
  return cfg;
}

FlightConfig parse_flight_toml(const std::string& text, const std::string& source,
                               const std::filesystem::path& base_dir) {
  const toml::table tbl = io::parse_toml(text, source);
  io::TableReader root(tbl, source);
  FlightConfig cfg = parse_flight_table(root, base_dir, nullptr);
  root.finish();
  cfg.validate();
  return cfg;
}

FlightConfig load_flight_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open flight file", path.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_flight_toml(ss.str(), path.string(), path.parent_path());
}

std::string to_toml(const FlightConfig& cfg) {
  toml::table t;
  auto section = [&t](const char* name) -> toml::table& {
    if (!t.contains(name)) t.insert_or_assign(name, toml::table{});
    return *t[name].as_table();
  };
  auto put = [](toml::table& tb, const char* k, double v) {
    if (std::isfinite(v)) tb.insert_or_assign(k, v);
  };
  FlightConfig& c = const_cast<FlightConfig&>(cfg);  // read through the key table
  for (const NumberKey& k : kNumberKeys) put(section(k.table), k.key, k.ref(c));

  if (!cfg.name.empty()) t.insert_or_assign("name", cfg.name);
  section("launch").insert_or_assign("time", iso8601(cfg.launch.time_unix));
  toml::table& atm = section("atmosphere");
  atm.insert_or_assign("model",
                       cfg.atmosphere.model == AtmosphereModel::US76 ? "us76" : "sounding");
  if (!cfg.atmosphere.sounding_file.empty())
    atm.insert_or_assign("file", cfg.atmosphere.sounding_file.string());
  if (std::isfinite(cfg.atmosphere.sounding_time_unix))
    atm.insert_or_assign("sounding_time", iso8601(cfg.atmosphere.sounding_time_unix));
  put(section("gas"), "free_lift", cfg.gas.free_lift);
  put(section("gas"), "mass_kg", cfg.gas.mass_kg);
  section("drag").insert_or_assign("model", std::string(physics::to_string(cfg.drag.model)));
  section("thermal").insert_or_assign("model", std::string(to_string(cfg.thermal_mode)));
  toml::array rules;
  for (const auto& r : cfg.ballast.rules) {
    toml::table rt;
    rt.insert_or_assign("type", r.kind == BallastRuleKind::SinkRate ? "sink-rate" : "floor");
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
  in.insert_or_assign("method", cfg.integrator.method == IntegratorMethod::RK4 ? "rk4" : "dopri5");
  in.insert_or_assign("max_steps", static_cast<int64_t>(cfg.integrator.max_steps));
  std::ostringstream os;
  os << t;
  return os.str();
}

}  // namespace sabat::flight
