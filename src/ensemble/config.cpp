#include "sabat/ensemble/config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "sabat/core/error.hpp"
#include "sabat/core/keys.hpp"
#include "sabat/core/time.hpp"
#include "sabat/ensemble/keys.hpp"
#include "sabat/ensemble/parameters.hpp"
#include "sabat/flight/config_toml.hpp"
#include "sabat/io/key_table.hpp"
#include "sabat/io/toml_reader.hpp"

namespace sabat::ensemble {

double EnsembleConfig::discard_before_s() const {
  // Unset: nothing is discarded (a landed member is a result, not a failure).
  return std::isfinite(statistics.discard_landed_before_s) ? statistics.discard_landed_before_s
                                                           : 0.0;
}

namespace {

using io::TableReader;

std::filesystem::path resolve(const std::filesystem::path& base_dir, const std::string& p) {
  std::filesystem::path path(p);
  if (path.is_relative()) path = base_dir / path;
  return path.lexically_normal();
}

//! The keys of a distribution (docs/ensemble-file.md, "Uncertain parameters").
Distribution read_distribution(TableReader& t) {
  Distribution d;
  d.kind = io::require_enum(t, "distribution", kDistributionKinds);
  auto need = [&](const char* key) { return t.require_double(key); };
  switch (d.kind) {
    case DistributionKind::Fixed:
      d.value = need("value");
      break;
    case DistributionKind::Normal:
      d.mean = need("mean");
      d.sigma = need("sigma");
      t.check_nonnegative("sigma", d.sigma);
      break;
    case DistributionKind::TruncatedNormal:
      d.mean = need("mean");
      d.sigma = need("sigma");
      t.check_positive("sigma", d.sigma);
      d.min = t.get_double("min", d.min);
      d.max = t.get_double("max", d.max);
      if (!t.has("min") && !t.has("max")) t.fail_table("truncated-normal needs min and/or max");
      break;
    case DistributionKind::Uniform:
      d.min = need("min");
      d.max = need("max");
      break;
    case DistributionKind::Lognormal:
      d.median = need("median");
      t.check_positive("median", d.median);
      d.sigma_ln = need("sigma_ln");
      t.check_nonnegative("sigma_ln", d.sigma_ln);
      break;
  }
  const std::string bad = d.check();
  if (!bad.empty()) t.fail("distribution", bad);
  return d;
}

//! A distribution whose every value lies outside the key's bounds is an
//! input error now; single draws outside them fail their member.
void check_reachable(TableReader& t, const UncertainParameter& p, const ParameterInfo& info) {
  const Distribution& d = p.distribution;
  const Bounds& b = info.key->bounds;
  switch (d.kind) {
    case DistributionKind::Fixed:
      if (const std::string why = info.violation(d.value); !why.empty())
        t.fail("value", fmt::format("{} = {}: {}", p.name, format_number(d.value), why));
      break;
    case DistributionKind::Uniform:
    case DistributionKind::TruncatedNormal:
      if ((std::isfinite(d.max) && d.max < b.lo) || (std::isfinite(d.min) && d.min > b.hi))
        t.fail_table(fmt::format("every value of [{}, {}] is outside the bounds of {} ({})",
                                 format_number(d.min), format_number(d.max), p.name, b.text()));
      break;
    case DistributionKind::Normal:
      if (d.sigma == 0.0)
        if (const std::string why = info.violation(d.mean); !why.empty())
          t.fail("mean", fmt::format("{} = {}: {}", p.name, format_number(d.mean), why));
      break;
    case DistributionKind::Lognormal:
      break;
  }
}

UncertainParameter read_parameter(TableReader& t, const std::string& name,
                                  const std::string& name_key, std::vector<std::string>& warnings) {
  UncertainParameter p;
  bool deprecated = false;
  const ParameterInfo* info = find_parameter(name, &deprecated);
  if (!info)
    t.fail(name_key, fmt::format("unknown parameter \"{}\"; valid names (the flight-file keys): {}",
                                 name, parameter_names()));
  if (deprecated)
    warnings.push_back(fmt::format(
        "{}: uncertain parameter \"{}\" is deprecated: it is the flight-file key \"{}\" "
        "(read as that; rename it)",
        where(t.file(), t.line_of(name_key)), name, info->name));
  p.name = std::string(info->name);
  p.id = info->id;
  p.unit = std::string(info->unit);
  if (auto dv = t.get_string("deviate")) {
    if (dv->empty()) t.fail("deviate", "must be a non-empty group name (or leave the key out)");
    p.deviate = *dv;
  }
  p.distribution = read_distribution(t);
  check_reachable(t, p, *info);
  return p;
}

//! [[uncertain]] name = "drag.K_CD" ... or [uncertain."drag.K_CD"] ...
void read_uncertain(TableReader& root, EnsembleConfig& c) {
  if (!root.has("uncertain")) return;
  std::set<std::string> seen;
  auto add = [&](UncertainParameter p, TableReader& t, const std::string& key) {
    if (!seen.insert(p.name).second) t.fail(key, "parameter given twice");
    c.uncertain.push_back(std::move(p));
  };
  const toml::node* n = root.raw().get("uncertain");
  if (n->is_array_of_tables()) {
    for (TableReader& t : root.table_array("uncertain")) {
      const std::string name = t.require_string("name");
      add(read_parameter(t, name, "name", c.warnings), t, "name");
      t.finish();
    }
  } else if (n->is_table()) {
    auto ut = root.table("uncertain");
    for (const auto& [k, v] : ut->raw()) {
      const std::string name(k.str());
      auto pt = ut->table(name);
      if (!pt) ut->fail(name, "expected a table");
      add(read_parameter(*pt, name, "distribution", c.warnings), *pt, "distribution");
      pt->finish();
    }
    ut->finish();
  } else {
    root.fail("uncertain", "expected [[uncertain]] tables or [uncertain.<name>] tables");
  }
}

//! year_range (instead of years) of [soundings] and [weather]; the other
//! date lists are rows of the key table.
void read_year_range(TableReader& t, std::string_view table, std::vector<int>& years) {
  const auto r = t.get_int_array("year_range");
  if (!r) return;
  const Bounds& b = ensemble_key(table, "years").bounds;
  if (!years.empty()) t.fail("year_range", "give years or year_range, not both");
  if (r->size() != 2 || (*r)[0] > (*r)[1])
    t.fail("year_range", "expected [first, last] with first <= last");
  if (!b.contains(static_cast<double>((*r)[0])) || !b.contains(static_cast<double>((*r)[1])))
    t.fail("year_range", fmt::format("years must be {}", b.text()));
  for (long long y = (*r)[0]; y <= (*r)[1]; ++y) years.push_back(static_cast<int>(y));
}

//! The flight: by reference or inline.
void read_flight(TableReader& root, EnsembleConfig& c, const std::filesystem::path& base_dir) {
  if (root.has("flight") && root.raw().get("flight")->is_string()) {
    const std::string ref = *root.get_string("flight");
    c.flight_file = resolve(base_dir, ref);
    std::string text_of_flight;
    try {
      text_of_flight = io::read_input_text(c.flight_file, "a flight file (TOML)");
    } catch (const InputError& e) {
      root.fail("flight", e.what());
    }
    const toml::table ft = io::parse_toml(text_of_flight, c.flight_file.string());
    TableReader fr(ft, c.flight_file.string());
    c.flight = flight::parse_flight_table(fr, c.flight_file.parent_path());
    fr.finish();
  } else if (auto ft = root.table("flight")) {
    c.flight = flight::parse_flight_table(*ft, base_dir);
    ft->finish();
  } else {
    root.fail("flight", "is required: a flight file name or a [flight] table");
  }
}

//! [weather] of a gridded ensemble (docs/ensemble-file.md).
void read_weather(TableReader& root, EnsembleConfig& c) {
  auto t = root.table("weather");
  if (!t) return;
  WeatherSelection& w = c.weather;
  io::read_keys(*t, ensemble_keys(), "weather", c);
  read_year_range(*t, "weather", w.years);
  if (std::set<int>(w.members.begin(), w.members.end()).size() != w.members.size())
    t->fail("members", "lists a member twice");
  if (auto cy = t->get_string_array("cycles")) {
    if (cy->empty()) t->fail("cycles", "must not be empty (leave the key out for any cycle)");
    for (const std::string& s : *cy) {
      try {
        w.cycles_unix.push_back(parse_iso8601(s));
      } catch (const std::invalid_argument& e) {
        t->fail("cycles", fmt::format("\"{}\": {}", s, e.what()));
      }
    }
    if (std::set<double>(w.cycles_unix.begin(), w.cycles_unix.end()).size() != w.cycles_unix.size())
      t->fail("cycles", "lists a cycle twice");
  }
  w.line = static_cast<std::size_t>(std::max(1, root.line_of("weather")));
  t->finish();
}

//! [soundings] of an ensemble through soundings (docs/ensemble-file.md).
void read_soundings(TableReader& root, EnsembleConfig& c, const std::filesystem::path& base_dir) {
  auto st = root.table("soundings");
  if (!st) root.fail("soundings", "is required: a [soundings] table");
  SoundingSelection& s = c.soundings;
  int n_src = 0;
  for (const auto& k : kSoundingSourceKinds) {
    if (auto v = st->get_string(std::string(k.name))) {
      ++n_src;
      s.path_text = *v;
      s.path = resolve(base_dir, *v);
      s.kind = k.value;
    }
  }
  if (n_src != 1) st->fail_table("give exactly one of folder, glob, file");
  // Dates, the draw, and the flight's blending in time and air above the
  // top (docs/physics.md §7), which these keys replace.
  io::read_keys(*st, ensemble_keys(), "soundings", c);
  read_year_range(*st, "soundings", s.years);
  st->finish();
}

//! The flight's weather: from soundings, or from its gridded dataset.
void read_weather_source(TableReader& root, EnsembleConfig& c,
                         const std::filesystem::path& base_dir) {
  if (c.flight.atmosphere.model == flight::AtmosphereModel::Grid) {
    if (root.has("soundings"))
      root.fail("soundings",
                "the flight's [atmosphere] model = \"grid\" draws its weather from the gridded "
                "data: select its valid times, members and cycles in [weather], not [soundings]");
    read_weather(root, c);
    return;
  }
  if (root.has("weather"))
    root.fail("weather",
              "[weather] selects the valid times and members of a gridded dataset: it needs the "
              "flight's [atmosphere] model = \"grid\" (a sounding ensemble selects its dates in "
              "[soundings])");
  read_soundings(root, c, base_dir);
}

void read_statistics(TableReader& root, EnsembleConfig& c, const std::filesystem::path& base_dir) {
  auto t = root.table("statistics");
  if (!t) return;
  StatisticsConfig& s = c.statistics;
  io::read_keys(*t, ensemble_keys(), "statistics", c);
  if (auto g = t->get_string("gshhg"))
    s.gshhg = (g->empty() || *g == "auto") ? *g : resolve(base_dir, *g).string();
  if (!(s.launch_cd_min < s.launch_cd_max))
    t->fail("launch_cd_max",
            fmt::format("must be above launch_cd_min = {}", format_number(s.launch_cd_min)));
  t->finish();
}

//! A table every key of which is a row of the key table ([run], [sampling]).
void read_plain_table(TableReader& root, const char* table, EnsembleConfig& c) {
  if (auto t = root.table(table)) {
    io::read_keys(*t, ensemble_keys(), table, c);
    t->finish();
  }
}

}  // namespace

EnsembleConfig parse_ensemble_toml(const std::string& text, const std::string& source,
                                   const std::filesystem::path& base_dir,
                                   const FlightAdjust& adjust_flight) {
  const toml::table tbl = io::parse_toml(text, source);
  io::check_input_kind(tbl, source, io::InputKind::Ensemble);
  TableReader root(tbl, source);
  EnsembleConfig c;
  c.source = source;
  c.text = text;
  read_flight(root, c, base_dir);
  if (adjust_flight) adjust_flight(c.flight);
  // The top level's keys, then the tables; [run] as the flight file's, in place of it.
  io::read_keys(root, ensemble_keys(), "", c);
  read_plain_table(root, "run", c);
  read_weather_source(root, c, base_dir);
  read_statistics(root, c, base_dir);
  read_plain_table(root, "sampling", c);
  if (c.duration_s / c.statistics.grid_step_s > 1e6)
    root.fail("duration_s", "more than 10^6 grid points: increase statistics.grid_step_s");
  read_uncertain(root, c);
  root.finish();

  // The flight file's own duration is replaced by the ensemble's.
  c.flight.termination.max_flight_time_s = c.duration_s;
  c.flight.integrator.output_interval_s = c.statistics.grid_step_s;
  return c;
}

EnsembleConfig load_ensemble_file(const std::filesystem::path& path) {
  EnsembleConfig c = parse_ensemble_toml(io::read_input_text(path, "an ensemble file (TOML)"),
                                         path.string(), path.parent_path());
  c.source = path;
  return c;
}

}  // namespace sabat::ensemble
