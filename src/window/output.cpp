#include "sabat/window/output.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/core/version.hpp"
#include "sabat/ensemble/rng.hpp"
#include "sabat/ensemble/schema.hpp"
#include "sabat/ensemble/statistics_mcse.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/io/hdf5.hpp"
#include "sabat/io/output_file.hpp"

namespace sabat::window {

using ensemble::kUnixTimeUnits;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double scalar_mean(const ensemble::EnsembleStatistics& s, const char* name) {
  for (std::size_t k = 0; k < s.scalar_names.size(); ++k)
    if (s.scalar_names[k] == name) return s.scalars[k].n ? s.scalars[k].mean : kNaN;
  return kNaN;
}

// The 2-sigma landing ellipse (NaN when fewer than 2 landings).
ensemble::Ellipse ellipse2(const ensemble::LandingZone& z) {
  for (const ensemble::Ellipse& e : z.ellipses)
    if (e.sigma == 2.0 && z.n >= 2) return e;
  return {2.0, kNaN, kNaN, kNaN};
}

std::int64_t n_failed(const CandidateResult& c) {
  std::int64_t k = 0;
  for (const MemberOutcome& o : c.outcomes) k += o.evaluated ? 0 : 1;
  return k;
}
std::int64_t n_not_landed(const CandidateResult& c) {
  std::int64_t k = 0;
  for (const MemberOutcome& o : c.outcomes) k += (o.evaluated && !o.landed) ? 1 : 0;
  return k;
}

double shift_norm(const Proposal& q) {
  double s = 0.0;
  for (double v : q.shift) s += v * v;
  return std::sqrt(s);
}

std::string num(double v, int digits = 6) {
  if (!std::isfinite(v)) return "";
  return fmt::format("{:.{}g}", v, digits);
}

}  // namespace

std::string text_table(const PreparedWindow& w, const WindowResult& r) {
  const Mission& m = w.config.mission;
  std::string out;
  out += fmt::format(
      "Launch window: {} candidates x {} members{}, seed {}, go rule: {}\n", r.candidates.size(),
      w.config.ensemble.members,
      r.batch > 0 ? fmt::format(" at most (adaptive, batches of {})", r.batch) : std::string(),
      w.config.ensemble.seed,
      m.go_rule == GoRule::Upper ? "upper 95 % bound < threshold" : "estimate < threshold");
  out += "Risks [%] (threshold):";
  for (std::size_t k = 0; k < kNumRisks; ++k)
    if (risk_applicable(static_cast<Risk>(k), m))
      out += fmt::format(" {} ({:g})", kRiskNames[k], 100.0 * m.threshold[k]);
  out += "\n\n";
  std::string head = fmt::format("{:>4} {:<20} {:<5} {:<26}", "rank", "launch (UTC)", "go",
                                 "deciding risk [%, 95 % CI]");
  const char* short_names[kNumRisks] = {"low", "short", "outside", "sea", "forbid", "far"};
  for (std::size_t k = 0; k < kNumRisks; ++k)
    if (risk_applicable(static_cast<Risk>(k), m)) head += fmt::format(" {:>7}", short_names[k]);
  head += fmt::format(" {:>8} {:>7} {:>15}", "float_km", "float_h", "ellipse2s_km");
  out += head + "\n";
  std::size_t rank_no = 0;
  for (std::size_t i : r.ranking) {
    const CandidateResult& c = r.candidates[i];
    std::string deciding = "none";
    if (c.risks.deciding < kNumRisks) {
      const RiskEstimate& d = c.risks.risk[c.risks.deciding];
      deciding = fmt::format("{} {:.1f} [{:.1f}, {:.1f}]", kRiskNames[c.risks.deciding],
                             100.0 * d.p, 100.0 * d.ci.lo, 100.0 * d.ci.hi);
    }
    std::string line = fmt::format("{:>4} {:<20} {:<5} {:<26}", ++rank_no,
                                   iso8601(c.launch_time_unix), c.risks.go ? "GO" : "no", deciding);
    for (std::size_t k = 0; k < kNumRisks; ++k)
      if (risk_applicable(static_cast<Risk>(k), m))
        line += fmt::format(" {:>7.1f}", 100.0 * c.risks.risk[k].p);
    const ensemble::Ellipse e = ellipse2(c.statistics.landing);
    line += fmt::format(" {:>8.2f} {:>7.2f} {:>15}",
                        scalar_mean(c.statistics, "float_altitude_m") / 1000.0,
                        scalar_mean(c.statistics, "float_duration_s") / 3600.0,
                        std::isfinite(e.semi_major_km)
                            ? fmt::format("{:.0f} x {:.0f}", e.semi_major_km, e.semi_minor_km)
                            : std::string("-"));
    out += line + "\n";
  }
  std::size_t n_go = 0;
  for (const CandidateResult& c : r.candidates) n_go += c.risks.go ? 1 : 0;
  if (r.importance) {
    std::size_t n_is = 0;
    for (const CandidateResult& c : r.candidates) n_is += c.proposal.active() ? 1 : 0;
    out += fmt::format(
        "\nimportance sampling: {} of {} candidates judged on weighted members after their "
        "pilot of {} (risks estimated with standard errors; docs/window-file.md)\n",
        n_is, r.candidates.size(), r.batch);
  }
  out += fmt::format(
      "\n{} of {} candidates are go; {} flights in {:.1f} s ({:.0f} flights/s, {} "
      "threads)\n",
      n_go, r.candidates.size(), r.flights, r.wall_s,
      r.wall_s > 0 ? static_cast<double>(r.flights) / r.wall_s : 0.0, r.threads);
  return out;
}

std::string csv_table(const PreparedWindow& w, const WindowResult& r) {
  const Mission& m = w.config.mission;
  std::string out =
      "launch_time,rank,go,deciding_risk,members,members_evaluated,n_failed,"
      "n_not_landed";
  for (const char* k : kRiskNames) out += fmt::format(",p_{0},p_{0}_lo,p_{0}_hi", k);
  out +=
      ",float_altitude_mean_m,float_duration_mean_s,landing_mean_lat_deg,landing_mean_lon_deg,"
      "landing_ellipse2_major_km,landing_ellipse2_minor_km,landing_ellipse2_azimuth_deg,"
      "landing_cep50_km,sounding_time,sounding_file";
  // Importance sampling (--importance) only: its columns after the others.
  if (r.importance) {
    out += ",importance_risk,importance_pilot,importance_shift_norm,importance_ess";
    for (const char* k : kRiskNames) out += fmt::format(",p_{}_se", k);
  }
  out += "\n";
  std::size_t rank_no = 0;
  for (std::size_t i : r.ranking) {
    const CandidateResult& c = r.candidates[i];
    std::string line =
        fmt::format("{},{},{},{},{},{},{},{}", iso8601(c.launch_time_unix), ++rank_no,
                    c.risks.go ? "true" : "false", deciding_risk_name(c.risks), c.outcomes.size(),
                    c.risks.risk[0].n, n_failed(c), n_not_landed(c));
    for (std::size_t k = 0; k < kNumRisks; ++k) {
      const RiskEstimate& e = c.risks.risk[k];
      if (risk_applicable(static_cast<Risk>(k), m))
        line += fmt::format(",{},{},{}", num(e.p), num(e.ci.lo), num(e.ci.hi));
      else
        line += ",,,";
    }
    const ensemble::LandingZone& z = c.statistics.landing;
    const ensemble::Ellipse e = ellipse2(z);
    std::string file = c.sounding.file.string();
    if (file.find_first_of(",\"") != std::string::npos) {
      std::string q;
      for (char ch : file) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
      file = "\"" + q + "\"";
    }
    line += fmt::format(
        ",{},{},{},{},{},{},{},{},{},{}", num(scalar_mean(c.statistics, "float_altitude_m"), 8),
        num(scalar_mean(c.statistics, "float_duration_s"), 8), num(z.n ? z.mean_lat_deg : kNaN, 8),
        num(z.n ? z.mean_lon_deg : kNaN, 8), num(e.semi_major_km), num(e.semi_minor_km),
        num(e.azimuth_deg), num(z.n ? z.cep50_km : kNaN), iso8601(c.sounding.time_unix), file);
    if (r.importance) {
      const bool on = c.proposal.active();
      line += fmt::format(",{},{},{},{}", on ? kRiskNames[c.proposal.target] : "none", c.pilot,
                          on ? num(shift_norm(c.proposal)) : std::string(),
                          on ? num(c.risks.risk[0].ess) : std::string());
      for (std::size_t k = 0; k < kNumRisks; ++k) {
        line.append(1, ',');
        if (on && risk_applicable(static_cast<Risk>(k), m)) line.append(num(c.risks.risk[k].se));
      }
    }
    out += line + "\n";
  }
  return out;
}

void write_window_csv(const std::filesystem::path& path, const PreparedWindow& w,
                      const WindowResult& r) {
  io::write_output_text(path, csv_table(w, r));
}

namespace {

using Shape = std::vector<std::size_t>;

// A table [candidate][inner...] filled candidate by candidate, padded with `pad`
// where a candidate has fewer values than the widest (landings, grid cells).
template <class T>
struct Stack {
  std::vector<std::vector<T>> rows;
  std::size_t width() const {
    std::size_t w = 0;
    for (const auto& r : rows) w = std::max(w, r.size());
    return w;
  }
  std::vector<T> flat(std::size_t w, const T& pad) const {
    std::vector<T> out;
    out.reserve(rows.size() * w);
    for (const auto& r : rows) {
      out.insert(out.end(), r.begin(), r.end());
      out.insert(out.end(), w - r.size(), pad);
    }
    return out;
  }
};

std::vector<std::int64_t> iota64(std::size_t n) {
  std::vector<std::int64_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::int64_t>(i);
  return v;
}

void candidate_coordinate(const io::H5Location& g, std::size_t n) {
  g.write_int_coordinate("candidate", iota64(n), "1",
                         "candidate index (row of /risks, launch-time order)");
}

// The candidates' launch times as a CF time along `candidate` (xarray decodes them to dates).
void candidate_times(const io::H5Location& g, const WindowResult& r) {
  std::vector<double> t;
  for (const CandidateResult& c : r.candidates) t.push_back(c.launch_time_unix);
  g.write("launch_time_unix", t, kUnixTimeUnits, "candidate launch time (UTC)", {"candidate"});
  g.attribute_of("launch_time_unix", "standard_name", "time");
}

void write_window_timeseries(const io::H5Location& g, const PreparedWindow& w,
                             const WindowResult& r) {
  const std::vector<double>& pct = w.config.ensemble.statistics.percentiles;
  const std::size_t nc = r.candidates.size(), nt = w.base.grid_t_s.size(), np = pct.size();
  candidate_coordinate(g, nc);
  ensemble::write_time_coordinates(g, w.base.grid_t_s, pct);
  candidate_times(g, r);
  const io::Dims ct{"candidate", "time"};
  const io::Dims ctp{"candidate", "time", "percentile"};
  // The ensemble file's statistics (ensemble/schema.hpp) stacked over the
  // candidates, those that kGridStatistics marks for the window file.
  for (std::size_t k = 0; k < std::size(ensemble::kGridMembers); ++k) {
    const ensemble::GridMembers& set = ensemble::kGridMembers[k];
    for (const ensemble::GridSeries& gs : ensemble::kGridSeries) {
      const ensemble::SeriesColumn& col = ensemble::series_column(gs.series);
      for (const ensemble::GridStatistic& x : ensemble::kGridStatistics) {
        if (!x.window || (x.held_only && !set.held)) continue;
        std::vector<double> v;
        for (const CandidateResult& c : r.candidates) {
          const std::vector<double> one =
              ensemble::grid_values(c.statistics.*(gs.stats[k]), x.stat, np);
          v.insert(v.end(), one.begin(), one.end());
        }
        const std::string name = ensemble::grid_dataset_name(col, set, x);
        const std::string ln = ensemble::grid_long_name(col, set, x);
        if (x.percentile)
          g.write_nd(name, v, {nc, nt, np}, col.units, ln + " [candidate][time][percentile]", ctp,
                     true);
        else
          g.write_nd(name, v, {nc, nt}, col.units, ln, ct, true);
      }
    }
  }
  for (std::size_t k = 0; k < std::size(ensemble::kGridMembers); ++k) {
    std::vector<std::int64_t> n;
    for (const CandidateResult& c : r.candidates) {
      const ensemble::GridStats& st = c.statistics.*(ensemble::kGridSeries[0].stats[k]);
      n.insert(n.end(), st.n.begin(), st.n.end());
    }
    g.write_nd(ensemble::kGridMembers[k].count_name, n, {nc, nt}, "1",
               ensemble::kGridMembers[k].count_long_name, ct, true);
  }
}

void write_window_scalars(const io::H5Location& g, const PreparedWindow& w, const WindowResult& r) {
  const std::vector<double>& pct = w.config.ensemble.statistics.percentiles;
  const std::size_t nc = r.candidates.size(), np = pct.size();
  const std::vector<std::string>& names = r.candidates.front().statistics.scalar_names;
  const std::size_t ns = names.size();
  candidate_coordinate(g, nc);
  g.write_coordinate("percentile", pct, "%", "percentile");
  std::vector<std::string> units;
  for (const std::string& nm : names) {
    const ensemble::MemberField* fld = ensemble::find_member_field(nm);
    units.emplace_back(fld != nullptr ? fld->units : "1");
  }
  const io::Dims scalar{"scalar"};
  g.write("name", names, "scalar outputs (members/ datasets), column order", scalar);
  g.write("units", units, "units of each scalar output (columns differ: see this)", scalar);
  std::vector<std::int64_t> sn;
  std::vector<double> mean, sd, mn, mx, pm;
  for (const CandidateResult& c : r.candidates) {
    const ensemble::EnsembleStatistics& s = c.statistics;
    if (s.scalar_names != names)
      throw RunError("window output: the candidates' scalar outputs differ");
    for (const ensemble::ScalarStats& x : s.scalars) {
      sn.push_back(static_cast<std::int64_t>(x.n));
      mean.push_back(x.mean);
      sd.push_back(x.std);
      mn.push_back(x.min);
      mx.push_back(x.max);
      for (std::size_t q = 0; q < np; ++q)
        pm.push_back(q < x.percentiles.size() ? x.percentiles[q] : kNaN);
    }
  }
  const io::Dims cs{"candidate", "scalar"};
  g.write_nd("n", sn, {nc, ns}, "1", "kept members with a value", cs);
  g.write_nd("mean", mean, {nc, ns}, "see units", "mean over the kept members", cs);
  g.write_nd("std", sd, {nc, ns}, "see units", "sample standard deviation (n - 1)", cs);
  g.write_nd("min", mn, {nc, ns}, "see units", "minimum", cs);
  g.write_nd("max", mx, {nc, ns}, "see units", "maximum", cs);
  g.write_nd("percentiles_value", pm, {nc, ns, np}, "see units",
             "percentiles [candidate][scalar][percentile]", {"candidate", "scalar", "percentile"});
}

// The ensemble file's /landing (ensemble::landing_datasets(), the same rows)
// with the dimension `candidate` first: each candidate's values, NaN padded
// to the widest candidate in every other dimension. The coordinates of the
// ensemble file (ellipse, the cell centres) are left out: each candidate's
// grid has its own edges.
void write_window_landing(const io::H5Location& g, const WindowResult& r) {
  const std::size_t nc = r.candidates.size();
  candidate_coordinate(g, nc);
  candidate_times(g, r);
  std::vector<ensemble::LandingErrors> errors;
  for (const CandidateResult& c : r.candidates)
    errors.push_back(ensemble::landing_errors(c.statistics.landing));
  for (const ensemble::LandingDataset& d : ensemble::landing_datasets()) {
    if (d.coordinate) continue;
    if (d.scalar != nullptr) {
      std::vector<double> v;
      for (std::size_t k = 0; k < nc; ++k)
        v.push_back(d.scalar(ensemble::LandingView{r.candidates[k].statistics.landing, errors[k]}));
      g.write(d.name, v, d.units, d.long_name, {"candidate"});
      continue;
    }
    io::Dims dims{"candidate"};
    for (std::string& dim : ensemble::landing_dims(d)) dims.push_back(std::move(dim));
    // Each candidate's values and lengths (a 1-d dataset: its values; 2-d:
    // ensemble::landing_dim_size), then the widest length per dimension.
    std::vector<std::vector<double>> values(nc);
    std::vector<std::vector<std::size_t>> lengths(nc);
    std::vector<std::size_t> shape(dims.size(), 0);
    shape[0] = nc;
    for (std::size_t k = 0; k < nc; ++k) {
      const ensemble::LandingZone& z = r.candidates[k].statistics.landing;
      values[k] = d.values(ensemble::LandingView{z, errors[k]});
      for (std::size_t j = 1; j < dims.size(); ++j) {
        lengths[k].push_back(dims.size() == 2 ? values[k].size()
                                              : ensemble::landing_dim_size(dims[j], z));
        shape[j] = std::max(shape[j], lengths[k].back());
      }
    }
    std::size_t row = 1;
    for (std::size_t j = 1; j < shape.size(); ++j) row *= shape[j];
    std::vector<double> flat(nc * row, kNaN);
    for (std::size_t k = 0; k < nc; ++k) {
      if (shape.size() == 2) {
        std::copy(values[k].begin(), values[k].end(), flat.begin() + static_cast<long>(k * row));
        continue;
      }
      const std::size_t n1 = lengths[k][1];  // [d1][d2] of this candidate into the widest d2
      for (std::size_t i = 0; i < values[k].size(); ++i)
        flat[k * row + (i / n1) * shape[2] + i % n1] = values[k][i];
    }
    g.write_nd(d.name, flat, shape, d.units,
               std::string(d.long_name) + " (per candidate, NaN padded to the widest)", dims, true);
  }
  g.attribute_of("mean_lat_deg", "standard_name", "latitude");
  g.attribute_of("mean_lon_deg", "standard_name", "longitude");
}

// Long function: a table: the /members datasets of docs/output-window.md, one call each
void write_window_members(const io::H5Location& g, const PreparedWindow& w, const WindowResult& r) {
  const std::size_t nc = r.candidates.size();
  std::size_t nm = 0;
  for (const CandidateResult& c : r.candidates) nm = std::max(nm, c.run.members.size());
  const std::vector<ensemble::UncertainParameter>& uncertain = w.config.ensemble.uncertain;
  const std::size_t npar = uncertain.size();
  candidate_coordinate(g, nc);
  // Every candidate flies the same member ids (common random numbers).
  std::vector<std::int64_t> ids(nm, -1);
  for (const CandidateResult& c : r.candidates)
    for (std::size_t i = 0; i < c.run.members.size(); ++i) ids[i] = c.run.members[i].id;
  g.write_int_coordinate("member", ids, "1", "member id (RNG key; the same in every candidate)");
  const io::Dims cm{"candidate", "member"};
  const Shape shape{nc, nm};
  auto ints = [&](const char* name, const char* units, const char* long_name, auto value) {
    std::vector<std::int64_t> v(nc * nm, -1);
    for (std::size_t k = 0; k < nc; ++k)
      for (std::size_t i = 0; i < r.candidates[k].run.members.size(); ++i)
        v[k * nm + i] = value(r.candidates[k], i);
    g.write_nd(name, v, shape, units, long_name, cm, true);
  };
  auto strings = [&](const char* name, const char* long_name, auto value) {
    std::vector<std::string> v(nc * nm);
    for (std::size_t k = 0; k < nc; ++k)
      for (std::size_t i = 0; i < r.candidates[k].run.members.size(); ++i)
        v[k * nm + i] = value(r.candidates[k].run.members[i]);
    g.write_nd(name, v, shape, long_name, cm);
  };
  using MR = ensemble::MemberRecord;
  using CR = CandidateResult;
  // The member table's integer and string datasets (ensemble::member_columns(),
  // as in the ensemble file), [candidate][member]; padding -1 and "".
  for (const ensemble::MemberColumn& col : ensemble::member_columns()) {
    if (col.integer != nullptr)
      ints(col.name, col.units, col.long_name,
           [&](const CR& c, std::size_t i) { return col.integer(c.run.members[i]); });
    else
      strings(col.name, col.long_name, [&](const MR& m) { return col.text(m); });
  }
  std::vector<std::string> fnames, funits, flong;
  for (const ensemble::MemberField& f : ensemble::kMemberFields) {
    std::vector<double> v(nc * nm, kNaN);
    for (std::size_t k = 0; k < nc; ++k)
      for (std::size_t i = 0; i < r.candidates[k].run.members.size(); ++i)
        v[k * nm + i] = ensemble::field_value(f, r.candidates[k].run.members[i]);
    g.write_nd(f.name, v, shape, f.units, f.long_name, cm, true);
    fnames.emplace_back(f.name);
    funits.emplace_back(f.units);
    flong.emplace_back(f.long_name);
  }
  for (const auto& [ds, standard] :
       {std::pair<const char*, const char*>{"final_lat_deg", "latitude"},
        {"final_lon_deg", "longitude"},
        {"landing_lat_deg", "latitude"},
        {"landing_lon_deg", "longitude"}})
    g.attribute_of(ds, "standard_name", standard);
  g.attribute("fields", fnames);
  g.attribute("field_units", funits);
  g.attribute("field_long_names", flong);
  // How each member fares against the mission.
  ints("landed", "1", "1 when on the ground with a landing point",
       [](const CR& c, std::size_t i) -> std::int64_t { return c.outcomes[i].landed ? 1 : 0; });
  ints("gshhg_level", "1",
       "GSHHG level at the landing point: 0 ocean, 1 land, 2 lake, 3 island, 4 pond, -1 no "
       "landing",
       [](const CR& c, std::size_t i) -> std::int64_t { return c.outcomes[i].gshhg_level; });
  ints(
      "in_recovery_area", "1", "1 when the landing counts as recovered",
      [](const CR& c, std::size_t i) -> std::int64_t { return c.outcomes[i].in_recovery ? 1 : 0; });
  ints("in_forbidden_zone", "1", "1 when the landing is in a forbidden zone",
       [](const CR& c, std::size_t i) -> std::int64_t {
         return c.outcomes[i].in_forbidden ? 1 : 0;
       });
  std::vector<double> fails(nc * nm * kNumRisks, kNaN), sampled(nc * nm * npar, kNaN);
  for (std::size_t k = 0; k < nc; ++k) {
    const CandidateResult& c = r.candidates[k];
    for (std::size_t i = 0; i < c.run.members.size(); ++i) {
      for (std::size_t q = 0; q < kNumRisks; ++q)
        fails[(k * nm + i) * kNumRisks + q] = c.outcomes[i].fails[q] ? 1.0 : 0.0;
      const std::vector<double>& sv = c.run.members[i].sampled;
      for (std::size_t q = 0; q < npar && q < sv.size(); ++q)
        sampled[(k * nm + i) * npar + q] = sv[q];
    }
  }
  g.write_nd("fails", fails, {nc, nm, kNumRisks}, "1",
             "1 when the member fails the risk [candidate][member][risk] (see /mission/risk_names)",
             {"candidate", "member", "risk"}, true);
  g.write_nd("sampled", sampled, {nc, nm, npar}, "see /parameter_units",
             "sampled value of each parameter [candidate][member][parameter]",
             {"candidate", "member", "parameter"}, true);
}

}  // namespace

// Long function: a table: the window file's groups and datasets written in the order of
// docs/output-window.md
void write_window_hdf5(const std::filesystem::path& path, const PreparedWindow& w,
                       const WindowResult& r) {
  const WindowConfig& cfg = w.config;
  const ensemble::EnsembleConfig& e = cfg.ensemble;
  const Mission& m = cfg.mission;
  io::H5OutputFile f(path);
  f.attribute("file_type", std::string(kWindowFileType));
  f.attribute("format_version", kWindowFormatVersion);
  f.attribute("Conventions", std::string(io::kConventions));
  f.attribute("sabat_version", std::string(kVersion));
  f.attribute("git_describe", std::string(kGitDescribe));
  f.attribute("seed", static_cast<std::int64_t>(e.seed));
  f.attribute("rng_scheme", std::string(ensemble::kRngScheme) +
                                "; every candidate uses the master seed (common random numbers)");
  f.attribute("config_file", cfg.source);
  f.attribute("config_toml", cfg.text);
  f.attribute("flight_file", e.flight_file.string());
  f.attribute("flight_config_toml", flight::to_toml(e.flight));
  f.attribute("name", e.name);
  f.attribute("members_per_candidate", static_cast<std::int64_t>(e.members));
  // Adaptive allocation (sabat window --batch): 0 when every candidate flew
  // members_per_candidate; the members each flew are candidates/members.
  f.attribute("batch", r.batch);
  // Importance sampling (sabat window --importance; absent without it, so a
  // plain run's file is unchanged): the mixture's nominal share; the
  // per-candidate proposal is in /risks.
  if (r.importance) {
    f.attribute("importance", std::int64_t{1});
    f.attribute("importance_defensive_fraction", kDefensiveFraction);
  }
  f.attribute("n_candidates", static_cast<std::int64_t>(r.candidates.size()));
  f.attribute("duration_s", e.duration_s);
  {
    std::vector<std::string> names, pu;
    for (const ensemble::UncertainParameter& u : e.uncertain) {
      names.push_back(u.name);
      pu.push_back(u.unit);
    }
    const io::Dims parameter{"parameter"};
    f.write("parameter_names", names, "sampled parameters, column order of members/sampled",
            parameter);
    f.write("parameter_units", pu, "unit of each sampled parameter", parameter);
    f.write("percentiles", e.statistics.percentiles, "%", "percentiles of the statistics",
            {"percentile"});
    f.write("time_s", w.base.grid_t_s, "s", "common time grid of the altitude statistics",
            {"time"});
    f.write("warnings", w.warnings, "warnings raised while preparing the window", {"warning"});
  }
  {
    io::H5Group g = f.group("launch_site");
    io::write_launch_site(g, e.flight);
  }
  {
    io::H5Group g = f.group("mission");
    g.attribute("min_float_altitude_m", m.min_float_altitude_m);
    g.attribute("min_float_duration_s", m.min_float_duration_s);
    g.attribute("flight_time_s", m.flight_time_s);
    g.attribute("descent_allowance_s", m.descent_allowance_s);
    g.attribute("parachute_cd_area_m2", e.flight.termination.parachute_cd_area_m2);
    g.attribute("max_landing_distance_km", m.max_landing_distance_km);
    g.attribute("recovery_on_land", static_cast<std::int64_t>(m.recovery_on_land ? 1 : 0));
    g.attribute("go_rule", std::string(enum_name(kGoRules, m.go_rule)));
    g.attribute("gshhg_file", m.gshhg_file.string());
    g.attribute("gshhg_resolution", m.shoreline ? m.shoreline->resolution() : std::string("?"));
    g.attribute("gshhg_description", m.shoreline ? m.shoreline->description() : std::string());
    std::vector<std::string> names;
    std::vector<std::int64_t> app;
    for (std::size_t k = 0; k < kNumRisks; ++k) {
      names.emplace_back(kRiskNames[k]);
      app.push_back(risk_applicable(static_cast<Risk>(k), m) ? 1 : 0);
    }
    const io::Dims risk{"risk"};
    g.write("risk_names", names, "the risks, in column order everywhere", risk);
    g.write("threshold", std::vector<double>(m.threshold.begin(), m.threshold.end()), "1",
            "go when every applicable probability is below its threshold", risk);
    g.write("applicable", app, "1", "0 when the mission sets no such requirement", risk);
    g.write("recovery_area_files", m.recovery_files, "GeoJSON files of the recovery area",
            {"recovery_area_file"});
    g.write("forbidden_zone_files", m.forbidden_files, "GeoJSON files of the forbidden zones",
            {"forbidden_zone_file"});
  }
  {  // The risk table over the candidates, in launch-time order.
    io::H5Group g = f.group("risks");
    const std::size_t n = r.candidates.size();
    std::vector<double> t, st, fa, fd, la, lo, a, b, az, cep;
    std::vector<std::string> ts, dec, file;
    std::vector<std::int64_t> go, members, evaluated, failed, not_landed, rank_of(n, 0), ranking;
    for (std::size_t k = 0; k < r.ranking.size(); ++k) {
      rank_of[r.ranking[k]] = static_cast<std::int64_t>(k + 1);
      ranking.push_back(static_cast<std::int64_t>(r.ranking[k]));
    }
    for (const CandidateResult& c : r.candidates) {
      t.push_back(c.launch_time_unix);
      ts.push_back(iso8601(c.launch_time_unix));
      st.push_back(c.sounding.time_unix);
      file.push_back(c.sounding.file.string());
      go.push_back(c.risks.go ? 1 : 0);
      dec.emplace_back(deciding_risk_name(c.risks));
      members.push_back(static_cast<std::int64_t>(c.outcomes.size()));
      evaluated.push_back(c.risks.risk[0].n);
      failed.push_back(n_failed(c));
      not_landed.push_back(n_not_landed(c));
      fa.push_back(scalar_mean(c.statistics, "float_altitude_m"));
      fd.push_back(scalar_mean(c.statistics, "float_duration_s"));
      const ensemble::LandingZone& z = c.statistics.landing;
      const ensemble::Ellipse el = ellipse2(z);
      la.push_back(z.n ? z.mean_lat_deg : kNaN);
      lo.push_back(z.n ? z.mean_lon_deg : kNaN);
      a.push_back(el.semi_major_km);
      b.push_back(el.semi_minor_km);
      az.push_back(el.azimuth_deg);
      cep.push_back(z.n ? z.cep50_km : kNaN);
    }
    candidate_coordinate(g, n);
    const io::Dims cand{"candidate"};
    g.write("launch_time_unix", t, kUnixTimeUnits, "candidate launch time (UTC)", cand);
    g.attribute_of("launch_time_unix", "standard_name", "time");
    g.write("launch_time", ts, "candidate launch time, ISO 8601 UTC", cand);
    g.write("sounding_time_unix", st, kUnixTimeUnits, "nominal time of the sounding flown", cand);
    g.write("sounding_file", file, "the sounding flown", cand);
    g.write("rank", rank_of, "1", "1 = best", cand);
    g.write("ranking", ranking, "1", "candidate indices (rows), best first", cand);
    g.write("go", go, "1", "1 when every applicable risk is below its threshold", cand);
    g.write("deciding_risk", dec, "the risk closest to or furthest over its threshold", cand);
    g.write("members", members, "1", "members flown", cand);
    g.write("members_evaluated", evaluated, "1", "members whose flight ran (risk denominators)",
            cand);
    g.write("n_failed", failed, "1", "members with an input or numerical failure", cand);
    g.write("n_not_landed", not_landed, "1", "members still aloft at the end of the simulation",
            cand);
    for (std::size_t q = 0; q < kNumRisks; ++q) {
      std::vector<std::int64_t> k;
      std::vector<double> p, plo, phi;
      for (const CandidateResult& c : r.candidates) {
        const RiskEstimate& est = c.risks.risk[q];
        k.push_back(est.k);
        p.push_back(est.p);
        plo.push_back(est.ci.lo);
        phi.push_back(est.ci.hi);
      }
      const std::string nm = kRiskNames[q];
      g.write("k_" + nm, k, "1", nm + ": members failing", cand);
      g.write("p_" + nm, p, "1", nm + ": probability", cand);
      g.write("p_" + nm + "_lo", plo, "1", nm + ": lower end of the 95 % Wilson interval", cand);
      g.write("p_" + nm + "_hi", phi, "1", nm + ": upper end of the 95 % Wilson interval", cand);
      if (r.importance) {
        std::vector<double> sev;
        for (const CandidateResult& c : r.candidates) sev.push_back(c.risks.risk[q].se);
        g.write("p_" + nm + "_se", sev, "1",
                nm + ": standard error of the importance-sampling estimate (NaN: plain k/n)", cand);
      }
    }
    if (r.importance) {
      std::vector<std::string> target;
      std::vector<std::int64_t> pilot;
      std::vector<double> norm, ess;
      for (const CandidateResult& c : r.candidates) {
        const bool on = c.proposal.active();
        target.emplace_back(on ? kRiskNames[c.proposal.target] : "none");
        pilot.push_back(c.pilot);
        norm.push_back(on ? shift_norm(c.proposal) : kNaN);
        ess.push_back(on ? c.risks.risk[0].ess : kNaN);
      }
      g.write("importance_risk", target, "the risk the proposal was fitted for (none: plain)",
              cand);
      g.write("importance_pilot", pilot, "1", "members of the pilot (0: plain throughout)", cand);
      g.write("importance_shift_norm", norm, "1", "|mu|, the proposal's shift (standard units)",
              cand);
      g.write("importance_ess", ess, "1", "effective sample size of the weighted members", cand);
    }
    g.write("float_altitude_mean_m", fa, "m", "mean float altitude", cand);
    g.write("float_duration_mean_s", fd, "s", "mean float duration", cand);
    g.write("landing_mean_lat_deg", la, "degrees_north", "mean landing point, latitude", cand);
    g.write("landing_mean_lon_deg", lo, "degrees_east", "mean landing point, longitude", cand);
    g.write("landing_ellipse2_major_km", a, "km", "2-sigma landing ellipse, semi-major axis", cand);
    g.write("landing_ellipse2_minor_km", b, "km", "2-sigma landing ellipse, semi-minor axis", cand);
    g.write("landing_ellipse2_azimuth_deg", az, "degree", "2-sigma ellipse, major-axis azimuth",
            cand);
    g.write("landing_cep50_km", cep, "km", "median landing distance from the mean point", cand);
  }
  f.write("skipped_time_unix", w.skipped_time_unix, kUnixTimeUnits,
          "candidate launch times without a sounding (not flown)", {"skipped"});
  if (!r.candidates.empty()) {  // Each kind of data along the dimension `candidate`.
    {
      io::H5Group g = f.group("timeseries");
      write_window_timeseries(g, w, r);
    }
    {
      io::H5Group g = f.group("scalars");
      write_window_scalars(g, w, r);
    }
    {
      io::H5Group g = f.group("landing");
      write_window_landing(g, r);
    }
    {
      io::H5Group g = f.group("members");
      write_window_members(g, w, r);
    }
  }
  f.commit();
}

}  // namespace sabat::window
