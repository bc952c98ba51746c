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
[[noreturn]] void bad(const FlightConfig& cfg, const std::string& key, double v,
                      const std::string& what) {
  const std::string src = cfg.source.empty() ? std::string("flight") : cfg.source.string();
  throw InputError(fmt::format("{}: {} = {}: {}", src, key, v, what));
}
void positive(const FlightConfig& cfg, const std::string& key, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) bad(cfg, key, v, "must be > 0");
}
void nonneg(const FlightConfig& cfg, const std::string& key, double v) {
  if (!(v >= 0.0) || !std::isfinite(v)) bad(cfg, key, v, "must be >= 0");
}
void range(const FlightConfig& cfg, const std::string& key, double v, double lo, double hi) {
  if (!(v >= lo && v <= hi)) bad(cfg, key, v, fmt::format("must be in [{}, {}]", lo, hi));
}
}  // namespace

void FlightConfig::validate() const {
  if (!std::isfinite(launch.time_unix)) bad(*this, "launch.time", launch.time_unix, "is required");
  range(*this, "launch.latitude_deg", launch.latitude_deg, -90.0, 90.0);
  range(*this, "launch.longitude_deg", launch.longitude_deg, -180.0, 360.0);
  range(*this, "launch.elevation_m", launch.elevation_m, -500.0, 6000.0);
  if (std::isfinite(launch.ground_elevation_m))
    range(*this, "launch.ground_elevation_m", launch.ground_elevation_m, -500.0, 6000.0);
  positive(*this, "balloon.volume_m3", balloon.volume_m3);
  positive(*this, "balloon.film_mass_kg", balloon.film_mass_kg);
  range(*this, "balloon.c_add", balloon.c_add, 0.0, 2.0);
  positive(*this, "balloon.c_top", balloon.geometry.c_top);
  positive(*this, "balloon.c_surface", balloon.geometry.c_surface);
  positive(*this, "balloon.vent_relaxation_s", balloon.vent_relaxation_s);
  nonneg(*this, "payload.mass_kg", payload_mass_kg);
  const bool has_fl = std::isfinite(gas.free_lift), has_m = std::isfinite(gas.mass_kg);
  if (has_fl == has_m) {
    throw InputError(fmt::format("{}: [gas]: give exactly one of free_lift and mass_kg",
                                 source.empty() ? "flight" : source.string()));
  }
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
  range(*this, "gas.temperature_offset_K", gas.temperature_offset_K, -50.0, 50.0);
  range(*this, "gas.film_temperature_offset_K", gas.film_temperature_offset_K, -50.0, 50.0);
  positive(*this, "drag.cd", drag.cd_constant);
  positive(*this, "drag.K_CD", drag.K_CD);
  positive(*this, "drag.k1", drag.k1);
  positive(*this, "drag.k2", drag.k2);
  positive(*this, "drag.cd_max", drag.cd_max);
  positive(*this, "drag.u_floor_mps", drag.u_floor);
  range(*this, "thermal.albedo", thermal.albedo, 0.0, 1.0);
  range(*this, "thermal.alpha", thermal.alpha, 0.0, 1.0);
  range(*this, "thermal.tau_vis", thermal.tau_vis, 0.0, 1.0);
  range(*this, "thermal.eps", thermal.eps, 0.0, 1.0);
  range(*this, "thermal.tau_ir", thermal.tau_ir, 0.0, 1.0);
  if (thermal.alpha + thermal.tau_vis > 1.0)
    bad(*this, "thermal.alpha + thermal.tau_vis", thermal.alpha + thermal.tau_vis, "must be <= 1");
  if (thermal.eps + thermal.tau_ir > 1.0)
    bad(*this, "thermal.eps + thermal.tau_ir", thermal.eps + thermal.tau_ir, "must be <= 1");
  if (std::isfinite(thermal.refl_vis))
    range(*this, "thermal.refl_vis", thermal.refl_vis, 0.0, 0.999);
  if (std::isfinite(thermal.refl_ir)) range(*this, "thermal.refl_ir", thermal.refl_ir, 0.0, 0.999);
  positive(*this, "thermal.c_film", thermal.c_film);
  range(*this, "thermal.eps_ground", thermal.eps_ground, 0.0, 1.0);
  if (std::isfinite(thermal.ground_temperature))
    range(*this, "thermal.ground_temperature_K", thermal.ground_temperature, 150.0, 350.0);
  positive(*this, "thermal.I0", thermal.I0);
  nonneg(*this, "ballast.mass_kg", ballast.mass_kg);
  nonneg(*this, "ballast.reserve_kg", ballast.reserve_kg);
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
  nonneg(*this, "valve.area_m2", valve.area_m2);
  range(*this, "valve.discharge_coefficient", valve.discharge_coefficient, 0.0, 1.0);
  for (std::size_t i = 0; i < valve.openings.size(); ++i) {
    nonneg(*this, fmt::format("valve.open[{}].time_s", i), valve.openings[i].time_s);
    positive(*this, fmt::format("valve.open[{}].duration_s", i), valve.openings[i].duration_s);
  }
  if (!valve.openings.empty() && !(valve.area_m2 > 0.0))
    bad(*this, "valve.area_m2", valve.area_m2, "must be > 0 when valve openings are scheduled");
  positive(*this, "termination.max_flight_time_s", termination.max_flight_time_s);
  if (termination.max_flight_time_s > 60.0 * 86400.0)
    bad(*this, "termination.max_flight_time_s", termination.max_flight_time_s,
        "must be <= 60 days");
  if (std::isfinite(termination.cutdown_time_s))
    positive(*this, "termination.cutdown_time_s", termination.cutdown_time_s);
  if (std::isfinite(termination.cutdown_below_m))
    positive(*this, "termination.cutdown_below_m", termination.cutdown_below_m);
  if (std::isfinite(termination.cutdown_distance_km))
    positive(*this, "termination.cutdown_distance_km", termination.cutdown_distance_km);
  positive(*this, "termination.parachute_cd_area_m2", termination.parachute_cd_area_m2);
  if (std::isfinite(termination.descent_mass_kg))
    positive(*this, "termination.descent_mass_kg", termination.descent_mass_kg);
  range(*this, "integrator.rtol", integrator.rtol, 1e-12, 1e-2);
  range(*this, "integrator.atol_scale", integrator.atol_scale, 1e-14, 1e-2);
  positive(*this, "integrator.max_step_s", integrator.max_step_s);
  positive(*this, "integrator.initial_step_s", integrator.initial_step_s);
  range(*this, "integrator.fixed_step_s", integrator.fixed_step_s, 1e-3, 600.0);
  positive(*this, "integrator.output_interval_s", integrator.output_interval_s);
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
    if (auto s = t->get_string("time")) {
      try {
        cfg.launch.time_unix = parse_iso8601(*s);
      } catch (const std::invalid_argument& e) {
        t->fail("time", e.what());
      }
    }
    cfg.launch.latitude_deg = t->get_double("latitude_deg", cfg.launch.latitude_deg);
    t->check_range("latitude_deg", cfg.launch.latitude_deg, -90.0, 90.0);
    cfg.launch.longitude_deg = t->get_double("longitude_deg", cfg.launch.longitude_deg);
    t->check_range("longitude_deg", cfg.launch.longitude_deg, -180.0, 360.0);
    cfg.launch.elevation_m = t->get_double("elevation_m", cfg.launch.elevation_m);
    t->check_range("elevation_m", cfg.launch.elevation_m, -500.0, 6000.0);
    cfg.launch.ground_elevation_m =
        t->get_double("ground_elevation_m", cfg.launch.ground_elevation_m);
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
    if (auto s = t->get_string("sounding_time")) {
      try {
        cfg.atmosphere.sounding_time_unix = parse_iso8601(*s);
      } catch (const std::invalid_argument& e) {
        t->fail("sounding_time", e.what());
      }
    }
    cfg.atmosphere.wind_e_mps = t->get_double("wind_east_mps", cfg.atmosphere.wind_e_mps);
    cfg.atmosphere.wind_n_mps = t->get_double("wind_north_mps", cfg.atmosphere.wind_n_mps);
    if (cfg.atmosphere.model == AtmosphereModel::Sounding && cfg.atmosphere.sounding_file.empty())
      t->fail_table("model = \"sounding\" needs file = \"path/to/sounding\"");
    if (cfg.atmosphere.model == AtmosphereModel::Sounding &&
        !std::filesystem::exists(cfg.atmosphere.sounding_file))
      t->fail("file", fmt::format("no such file ({})", cfg.atmosphere.sounding_file.string()));
    t->finish();
  }
  if (auto t = root.table("balloon")) {
    cfg.balloon.volume_m3 = t->get_double("volume_m3", cfg.balloon.volume_m3);
    t->check_positive("volume_m3", cfg.balloon.volume_m3);
    cfg.balloon.film_mass_kg = t->get_double("film_mass_kg", cfg.balloon.film_mass_kg);
    t->check_positive("film_mass_kg", cfg.balloon.film_mass_kg);
    cfg.balloon.c_add = t->get_double("c_add", cfg.balloon.c_add);
    t->check_range("c_add", cfg.balloon.c_add, 0.0, 2.0);
    cfg.balloon.geometry.c_top = t->get_double("c_top", cfg.balloon.geometry.c_top);
    t->check_positive("c_top", cfg.balloon.geometry.c_top);
    cfg.balloon.geometry.c_surface = t->get_double("c_surface", cfg.balloon.geometry.c_surface);
    t->check_positive("c_surface", cfg.balloon.geometry.c_surface);
    cfg.balloon.vent_relaxation_s =
        t->get_double("vent_relaxation_s", cfg.balloon.vent_relaxation_s);
    t->check_positive("vent_relaxation_s", cfg.balloon.vent_relaxation_s);
    t->finish();
  }
  if (auto t = root.table("payload")) {
    cfg.payload_mass_kg = t->get_double("mass_kg", cfg.payload_mass_kg);
    t->check_nonnegative("mass_kg", cfg.payload_mass_kg);
    t->finish();
  }
  if (auto t = root.table("gas")) {
    auto fl = t->get_double("free_lift");
    auto m = t->get_double("mass_kg");
    if (fl && m) t->fail_table("give exactly one of free_lift and mass_kg");
    if (fl) {
      if (!(*fl > 0.0))
        t->fail("free_lift",
                "must be > 0 (fraction of the gross weight; a balloon without free lift does not "
                "rise)");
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
    cfg.gas.temperature_offset_K =
        t->get_double("temperature_offset_K", cfg.gas.temperature_offset_K);
    cfg.gas.film_temperature_offset_K =
        t->get_double("film_temperature_offset_K", cfg.gas.film_temperature_offset_K);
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
    cfg.drag.cd_constant = t->get_double("cd", cfg.drag.cd_constant);
    t->check_positive("cd", cfg.drag.cd_constant);
    cfg.drag.K_CD = t->get_double("K_CD", cfg.drag.K_CD);
    t->check_positive("K_CD", cfg.drag.K_CD);
    cfg.drag.k1 = t->get_double("k1", cfg.drag.k1);
    t->check_positive("k1", cfg.drag.k1);
    cfg.drag.k2 = t->get_double("k2", cfg.drag.k2);
    t->check_positive("k2", cfg.drag.k2);
    cfg.drag.cd_max = t->get_double("cd_max", cfg.drag.cd_max);
    t->check_positive("cd_max", cfg.drag.cd_max);
    cfg.drag.u_floor = t->get_double("u_floor_mps", cfg.drag.u_floor);
    t->check_positive("u_floor_mps", cfg.drag.u_floor);
    t->finish();
  }
  if (auto t = root.table("thermal")) {
    auto& th = cfg.thermal;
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
    th.enabled = cfg.thermal_mode == ThermalMode::Farley;
    th.I0 = t->get_double("I0_Wm2", th.I0);
    th.eccentricity = t->get_double("eccentricity", th.eccentricity);
    th.albedo = t->get_double("albedo", th.albedo);
    t->check_range("albedo", th.albedo, 0.0, 1.0);
    th.alpha = t->get_double("alpha", th.alpha);
    t->check_range("alpha", th.alpha, 0.0, 1.0);
    th.tau_vis = t->get_double("tau_vis", th.tau_vis);
    t->check_range("tau_vis", th.tau_vis, 0.0, 1.0);
    th.refl_vis = t->get_double("refl_vis", th.refl_vis);
    th.eps = t->get_double("eps", th.eps);
    t->check_range("eps", th.eps, 0.0, 1.0);
    th.tau_ir = t->get_double("tau_ir", th.tau_ir);
    t->check_range("tau_ir", th.tau_ir, 0.0, 1.0);
    th.refl_ir = t->get_double("refl_ir", th.refl_ir);
    th.c_film = t->get_double("c_film_JkgK", th.c_film);
    t->check_positive("c_film_JkgK", th.c_film);
    th.eps_ground = t->get_double("eps_ground", th.eps_ground);
    th.ground_temperature = t->get_double("ground_temperature_K", th.ground_temperature);
    th.sky_ir_q0 = t->get_double("sky_ir_q0_Wm2", th.sky_ir_q0);
    th.sky_ir_slope = t->get_double("sky_ir_slope_Wm3", th.sky_ir_slope);
    th.sky_ir_min = t->get_double("sky_ir_min_Wm2", th.sky_ir_min);
    th.diffuse_fraction = t->get_double("diffuse_fraction", th.diffuse_fraction);
    t->check_range("diffuse_fraction", th.diffuse_fraction, 0.0, 1.0);
    t->finish();
  }
  if (auto t = root.table("ballast")) {
    cfg.ballast.mass_kg = t->get_double("mass_kg", cfg.ballast.mass_kg);
    t->check_nonnegative("mass_kg", cfg.ballast.mass_kg);
    cfg.ballast.reserve_kg = t->get_double("reserve_kg", cfg.ballast.reserve_kg);
    t->check_nonnegative("reserve_kg", cfg.ballast.reserve_kg);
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
    cfg.valve.area_m2 = t->get_double("area_m2", cfg.valve.area_m2);
    t->check_nonnegative("area_m2", cfg.valve.area_m2);
    cfg.valve.discharge_coefficient =
        t->get_double("discharge_coefficient", cfg.valve.discharge_coefficient);
    t->check_range("discharge_coefficient", cfg.valve.discharge_coefficient, 0.0, 1.0);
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
    auto& tm = cfg.termination;
    tm.max_flight_time_s = t->get_double("max_flight_time_s", tm.max_flight_time_s);
    t->check_positive("max_flight_time_s", tm.max_flight_time_s);
    tm.cutdown_time_s = t->get_double("cutdown_time_s", tm.cutdown_time_s);
    tm.cutdown_below_m = t->get_double("cutdown_below_m", tm.cutdown_below_m);
    tm.cutdown_distance_km = t->get_double("cutdown_distance_km", tm.cutdown_distance_km);
    tm.parachute_cd_area_m2 = t->get_double("parachute_cd_area_m2", tm.parachute_cd_area_m2);
    t->check_positive("parachute_cd_area_m2", tm.parachute_cd_area_m2);
    tm.descent_mass_kg = t->get_double("descent_mass_kg", tm.descent_mass_kg);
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
    in.rtol = t->get_double("rtol", in.rtol);
    t->check_range("rtol", in.rtol, 1e-12, 1e-2);
    in.atol_scale = t->get_double("atol_scale", in.atol_scale);
    in.max_step_s = t->get_double("max_step_s", in.max_step_s);
    t->check_positive("max_step_s", in.max_step_s);
    in.initial_step_s = t->get_double("initial_step_s", in.initial_step_s);
    in.fixed_step_s = t->get_double("fixed_step_s", in.fixed_step_s);
    t->check_positive("fixed_step_s", in.fixed_step_s);
    in.output_interval_s = t->get_double("output_interval_s", in.output_interval_s);
    t->check_positive("output_interval_s", in.output_interval_s);
    in.max_steps = static_cast<long>(t->get_int("max_steps", in.max_steps));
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
  auto put = [](toml::table& tb, const char* k, double v) {
    if (std::isfinite(v)) tb.insert_or_assign(k, v);
  };
  if (!cfg.name.empty()) t.insert_or_assign("name", cfg.name);
  toml::table launch;
  launch.insert_or_assign("time", iso8601(cfg.launch.time_unix));
  put(launch, "latitude_deg", cfg.launch.latitude_deg);
  put(launch, "longitude_deg", cfg.launch.longitude_deg);
  put(launch, "elevation_m", cfg.launch.elevation_m);
  put(launch, "ground_elevation_m", cfg.launch.ground_elevation_m);
  t.insert_or_assign("launch", launch);
  toml::table atm;
  atm.insert_or_assign("model",
                       cfg.atmosphere.model == AtmosphereModel::US76 ? "us76" : "sounding");
  if (!cfg.atmosphere.sounding_file.empty())
    atm.insert_or_assign("file", cfg.atmosphere.sounding_file.string());
  if (std::isfinite(cfg.atmosphere.sounding_time_unix))
    atm.insert_or_assign("sounding_time", iso8601(cfg.atmosphere.sounding_time_unix));
  put(atm, "wind_east_mps", cfg.atmosphere.wind_e_mps);
  put(atm, "wind_north_mps", cfg.atmosphere.wind_n_mps);
  t.insert_or_assign("atmosphere", atm);
  toml::table b;
  put(b, "volume_m3", cfg.balloon.volume_m3);
  put(b, "film_mass_kg", cfg.balloon.film_mass_kg);
  put(b, "c_add", cfg.balloon.c_add);
  put(b, "c_top", cfg.balloon.geometry.c_top);
  put(b, "c_surface", cfg.balloon.geometry.c_surface);
  put(b, "vent_relaxation_s", cfg.balloon.vent_relaxation_s);
  t.insert_or_assign("balloon", b);
  toml::table pl;
  put(pl, "mass_kg", cfg.payload_mass_kg);
  t.insert_or_assign("payload", pl);
  toml::table g;
  put(g, "free_lift", cfg.gas.free_lift);
  put(g, "mass_kg", cfg.gas.mass_kg);
  put(g, "temperature_offset_K", cfg.gas.temperature_offset_K);
  put(g, "film_temperature_offset_K", cfg.gas.film_temperature_offset_K);
  t.insert_or_assign("gas", g);
  toml::table d;
  d.insert_or_assign("model", std::string(physics::to_string(cfg.drag.model)));
  put(d, "cd", cfg.drag.cd_constant);
  put(d, "K_CD", cfg.drag.K_CD);
  put(d, "k1", cfg.drag.k1);
  put(d, "k2", cfg.drag.k2);
  put(d, "cd_max", cfg.drag.cd_max);
  put(d, "u_floor_mps", cfg.drag.u_floor);
  t.insert_or_assign("drag", d);
  toml::table th;
  th.insert_or_assign("model", std::string(to_string(cfg.thermal_mode)));
  put(th, "I0_Wm2", cfg.thermal.I0);
  put(th, "eccentricity", cfg.thermal.eccentricity);
  put(th, "albedo", cfg.thermal.albedo);
  put(th, "alpha", cfg.thermal.alpha);
  put(th, "tau_vis", cfg.thermal.tau_vis);
  put(th, "refl_vis", cfg.thermal.refl_vis);
  put(th, "eps", cfg.thermal.eps);
  put(th, "tau_ir", cfg.thermal.tau_ir);
  put(th, "refl_ir", cfg.thermal.refl_ir);
  put(th, "c_film_JkgK", cfg.thermal.c_film);
  put(th, "eps_ground", cfg.thermal.eps_ground);
  put(th, "ground_temperature_K", cfg.thermal.ground_temperature);
  put(th, "sky_ir_q0_Wm2", cfg.thermal.sky_ir_q0);
  put(th, "sky_ir_slope_Wm3", cfg.thermal.sky_ir_slope);
  put(th, "sky_ir_min_Wm2", cfg.thermal.sky_ir_min);
  put(th, "diffuse_fraction", cfg.thermal.diffuse_fraction);
  t.insert_or_assign("thermal", th);
  toml::table bl;
  put(bl, "mass_kg", cfg.ballast.mass_kg);
  put(bl, "reserve_kg", cfg.ballast.reserve_kg);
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
  if (!rules.empty()) bl.insert_or_assign("rule", rules);
  toml::array drops;
  for (const auto& dr : cfg.ballast.drops) {
    toml::table dt;
    put(dt, "time_s", dr.time_s);
    put(dt, "mass_kg", dr.mass_kg);
    drops.push_back(dt);
  }
  if (!drops.empty()) bl.insert_or_assign("drop", drops);
  t.insert_or_assign("ballast", bl);
  toml::table v;
  put(v, "area_m2", cfg.valve.area_m2);
  put(v, "discharge_coefficient", cfg.valve.discharge_coefficient);
  toml::array opens;
  for (const auto& o : cfg.valve.openings) {
    toml::table ot;
    put(ot, "time_s", o.time_s);
    put(ot, "duration_s", o.duration_s);
    opens.push_back(ot);
  }
  if (!opens.empty()) v.insert_or_assign("open", opens);
  t.insert_or_assign("valve", v);
  toml::table tm;
  put(tm, "max_flight_time_s", cfg.termination.max_flight_time_s);
  put(tm, "cutdown_time_s", cfg.termination.cutdown_time_s);
  put(tm, "cutdown_below_m", cfg.termination.cutdown_below_m);
  put(tm, "cutdown_distance_km", cfg.termination.cutdown_distance_km);
  put(tm, "parachute_cd_area_m2", cfg.termination.parachute_cd_area_m2);
  put(tm, "descent_mass_kg", cfg.termination.descent_mass_kg);
  t.insert_or_assign("termination", tm);
  toml::table in;
  in.insert_or_assign("method", cfg.integrator.method == IntegratorMethod::RK4 ? "rk4" : "dopri5");
  put(in, "rtol", cfg.integrator.rtol);
  put(in, "atol_scale", cfg.integrator.atol_scale);
  put(in, "max_step_s", cfg.integrator.max_step_s);
  put(in, "initial_step_s", cfg.integrator.initial_step_s);
  put(in, "fixed_step_s", cfg.integrator.fixed_step_s);
  put(in, "output_interval_s", cfg.integrator.output_interval_s);
  in.insert_or_assign("max_steps", static_cast<int64_t>(cfg.integrator.max_steps));
  t.insert_or_assign("integrator", in);
  std::ostringstream os;
  os << t;
  return os.str();
}

}  // namespace sabat::flight
