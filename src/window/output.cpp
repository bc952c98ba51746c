#include "sabat/window/output.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "sabat/core/time.hpp"
#include "sabat/core/version.hpp"
#include "sabat/ensemble/rng.hpp"
#include "sabat/ensemble/schema.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/io/flight_output.hpp"
#include "sabat/io/output_file.hpp"
#include "sabat/io/hdf5.hpp"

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

std::string num(double v, int digits = 6) {
  if (!std::isfinite(v)) return "";
  return fmt::format("{:.{}g}", v, digits);
}

}  // namespace

std::string text_table(const PreparedWindow& w, const WindowResult& r) {
  const Mission& m = w.config.mission;
  std::string out;
  out += fmt::format(
      "Launch window: {} candidates x {} members, seed {}, go rule: {}\n", r.candidates.size(),
      w.config.ensemble.members, w.config.ensemble.seed,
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
      "landing_cep50_km,sounding_time,sounding_file\n";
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
        ",{},{},{},{},{},{},{},{},{},{}\n", num(scalar_mean(c.statistics, "float_altitude_m"), 8),
        num(scalar_mean(c.statistics, "float_duration_s"), 8), num(z.n ? z.mean_lat_deg : kNaN, 8),
        num(z.n ? z.mean_lon_deg : kNaN, 8), num(e.semi_major_km), num(e.semi_minor_km),
        num(e.azimuth_deg), num(z.n ? z.cep50_km : kNaN), iso8601(c.sounding.time_unix), file);
    out += line;
  }
  return out;
}

void write_window_csv(const std::filesystem::path& path, const PreparedWindow& w,
                      const WindowResult& r) {
  io::write_output_text(path, csv_table(w, r));
}

namespace {

void write_candidate(const io::H5Group& g, const PreparedWindow& w, const CandidateResult& c) {
  const ensemble::EnsembleStatistics& s = c.statistics;
  const std::vector<double>& pct = w.config.ensemble.statistics.percentiles;
  g.attribute("launch_time", iso8601(c.launch_time_unix));
  g.attribute("launch_time_unix", c.launch_time_unix);
  g.attribute("sounding_file", c.sounding.file.string());
  g.attribute("sounding_time_unix", c.sounding.time_unix);
  g.attribute("go", static_cast<std::int64_t>(c.risks.go ? 1 : 0));
  g.attribute("deciding_risk", std::string(deciding_risk_name(c.risks)));
  g.attribute("n_members", static_cast<std::int64_t>(s.n_members));
  g.attribute("n_kept", static_cast<std::int64_t>(s.n_kept));
  g.attribute("n_failed", static_cast<std::int64_t>(s.n_failed));
  {  // Risk table of this candidate.
    io::H5Group rg = g.group("risks");
    std::vector<std::string> names;
    std::vector<std::int64_t> k, n, app;
    std::vector<double> p, lo, hi;
    for (std::size_t q = 0; q < kNumRisks; ++q) {
      const RiskEstimate& e = c.risks.risk[q];
      names.emplace_back(kRiskNames[q]);
      k.push_back(e.k);
      n.push_back(e.n);
      app.push_back(e.applicable ? 1 : 0);
      p.push_back(e.p);
      lo.push_back(e.ci.lo);
      hi.push_back(e.ci.hi);
    }
    const io::Dims risk{"risk"};
    rg.write("name", names, "risk names (row order)", risk);
    rg.write("k", k, "1", "members failing this requirement", risk);
    rg.write("n", n, "1", "members evaluated (flights that ran)", risk);
    rg.write("applicable", app, "1", "0 when the mission sets no such requirement", risk);
    rg.write("p", p, "1", "probability k / n", risk);
    rg.write("p_lo", lo, "1", "lower end of the 95 % Wilson interval", risk);
    rg.write("p_hi", hi, "1", "upper end of the 95 % Wilson interval", risk);
  }
  {  // Time-grid statistics (the ensemble file's /timeseries).
    io::H5Group tg = g.group("timeseries");
    ensemble::write_timeseries(tg, w.base.grid_t_s, pct, s);
  }
  {  // Scalar statistics over the kept members (the ensemble file's /distributions, as a table).
    io::H5Group sg = g.group("scalars");
    std::vector<std::int64_t> sn;
    std::vector<std::string> units;
    std::vector<double> mean, sd, mn, mx, pm;
    for (std::size_t i = 0; i < s.scalars.size(); ++i) {
      const ensemble::ScalarStats& x = s.scalars[i];
      const ensemble::MemberField* fld = ensemble::find_member_field(s.scalar_names[i]);
      units.emplace_back(fld != nullptr ? fld->units : "1");
      sn.push_back(static_cast<std::int64_t>(x.n));
      mean.push_back(x.mean);
      sd.push_back(x.std);
      mn.push_back(x.min);
      mx.push_back(x.max);
      for (std::size_t q = 0; q < pct.size(); ++q)
        pm.push_back(q < x.percentiles.size() ? x.percentiles[q] : kNaN);
    }
    const io::Dims scalar{"scalar"};
    sg.write("percentiles", pct, "%", "percentiles of the percentiles column", {"percentile"});
    sg.write("name", s.scalar_names, "scalar outputs (members/ datasets), row order", scalar);
    sg.write("units", units, "units of each scalar output (rows differ: see this)", scalar);
    sg.write("n", sn, "1", "kept members with a value", scalar);
    sg.write("mean", mean, "see units", "mean over the kept members", scalar);
    sg.write("std", sd, "see units", "sample standard deviation (n - 1)", scalar);
    sg.write("min", mn, "see units", "minimum", scalar);
    sg.write("max", mx, "see units", "maximum", scalar);
    sg.write_2d("percentiles_value", pm, s.scalars.size(), pct.size(), "see units",
                "percentiles [scalar][percentile]", {"scalar", "percentile"});
  }
  {
    io::H5Group lg = g.group("landing");
    ensemble::write_landing(lg, s.landing);
  }
  {  // Members: the ensemble file's members group, and how each member fares.
    io::H5Group mg = g.group("members");
    const ensemble::EnsembleRun& run = c.run;
    ensemble::write_members(mg, run, w.config.ensemble.uncertain);
    std::vector<std::int64_t> level, rec, forb, landed;
    std::vector<double> fails;
    for (std::size_t i = 0; i < run.members.size(); ++i) {
      const MemberOutcome& o = c.outcomes[i];
      landed.push_back(o.landed ? 1 : 0);
      level.push_back(o.gshhg_level);
      rec.push_back(o.in_recovery ? 1 : 0);
      forb.push_back(o.in_forbidden ? 1 : 0);
      for (bool f : o.fails) fails.push_back(f ? 1.0 : 0.0);
    }
    const io::Dims member{"member"};
    mg.write("landed", landed, "1", "1 when on the ground with a landing point", member);
    mg.write("gshhg_level", level, "1",
             "GSHHG level at the landing point: 0 ocean, 1 land, 2 lake, 3 island, 4 pond, "
             "-1 no landing",
             member);
    mg.write("in_recovery_area", rec, "1", "1 when the landing counts as recovered", member);
    mg.write("in_forbidden_zone", forb, "1", "1 when the landing is in a forbidden zone", member);
    mg.write_2d("fails", fails, run.members.size(), kNumRisks, "1",
                "1 when the member fails the risk [member][risk] (see /mission/risk_names)",
                {"member", "risk"});
  }
}

}  // namespace

void write_window_hdf5(const std::filesystem::path& path, const PreparedWindow& w,
                       const WindowResult& r) {
  const WindowConfig& cfg = w.config;
  const ensemble::EnsembleConfig& e = cfg.ensemble;
  const Mission& m = cfg.mission;
  io::H5OutputFile f(path);
  f.attribute("file_type", std::string(kWindowFileType));
  f.attribute("format_version", kWindowFormatVersion);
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
    g.attribute("go_rule", std::string(m.go_rule == GoRule::Upper ? "upper" : "estimate"));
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
    const io::Dims cand{"candidate"};
    g.write("launch_time_unix", t, kUnixTimeUnits, "candidate launch time (UTC)", cand);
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
  {
    io::H5Group g = f.group("candidates");
    for (std::size_t k = 0; k < r.candidates.size(); ++k) {
      io::H5Group cg = g.group(fmt::format("{:04d}", k));
      write_candidate(cg, w, r.candidates[k]);
    }
  }
  f.commit();
}

}  // namespace sabat::window
