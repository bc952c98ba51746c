#include "sabat/window/output.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "sabat/core/time.hpp"
#include "sabat/core/version.hpp"
#include "sabat/ensemble/rng.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/io/flight_output.hpp"
#include "sabat/io/hdf5.hpp"

namespace sabat::window {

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
    const RiskEstimate& d = c.risks.risk[c.risks.deciding];
    std::string line =
        fmt::format("{:>4} {:<20} {:<5} {:<26}", ++rank_no, iso8601(c.launch_time_unix),
                    c.risks.go ? "GO" : "no",
                    fmt::format("{} {:.1f} [{:.1f}, {:.1f}]", kRiskNames[c.risks.deciding],
                                100.0 * d.p, 100.0 * d.ci.lo, 100.0 * d.ci.hi));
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
                    c.risks.go ? "true" : "false", kRiskNames[c.risks.deciding], c.outcomes.size(),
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
  io::write_text_atomic(path, csv_table(w, r));
}

namespace {

void write_grid(const io::H5Location& g, const std::string& what, const ensemble::GridStats& s,
                const std::vector<double>& pct, const std::string& units) {
  g.write(what + "_mean", s.mean, units, what + ": mean over the members aloft");
  g.write(what + "_std", s.std, units, what + ": sample standard deviation (n - 1)");
  std::vector<double> pm;
  for (std::size_t k = 0; k < s.mean.size(); ++k)
    for (std::size_t q = 0; q < pct.size(); ++q) pm.push_back(s.percentiles[q][k]);
  g.write_2d(what + "_percentiles", pm, s.mean.size(), pct.size(), units,
             what + ": percentiles [grid point][percentile] (see /percentiles)", true);
  g.write(what + "_n", s.n, "-", what + ": members with a value at each grid point");
}

void write_candidate(const io::H5Group& g, const PreparedWindow& w, const CandidateResult& c) {
  const ensemble::EnsembleStatistics& s = c.statistics;
  const std::vector<double>& pct = w.config.ensemble.statistics.percentiles;
  g.attribute("launch_time", iso8601(c.launch_time_unix));
  g.attribute("launch_time_unix", c.launch_time_unix);
  g.attribute("sounding_file", c.sounding.file.string());
  g.attribute("sounding_time_unix", c.sounding.time_unix);
  g.attribute("go", static_cast<std::int64_t>(c.risks.go ? 1 : 0));
  g.attribute("deciding_risk", std::string(kRiskNames[c.risks.deciding]));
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
    rg.write("name", names, "risk names (row order)");
    rg.write("k", k, "-", "members failing this requirement");
    rg.write("n", n, "-", "members evaluated (flights that ran)");
    rg.write("applicable", app, "-", "0 when the mission sets no such requirement");
    rg.write("p", p, "-", "probability k / n");
    rg.write("p_lo", lo, "-", "lower end of the 95 % Wilson interval");
    rg.write("p_hi", hi, "-", "upper end of the 95 % Wilson interval");
  }
  {  // Ensemble statistics (the ensemble driver's, docs/output-ensemble.md).
    io::H5Group sg = g.group("statistics");
    write_grid(sg, "altitude", s.altitude, pct, "m");
    write_grid(sg, "v_up", s.v_up, pct, "m/s");
    std::vector<std::int64_t> sn;
    std::vector<double> mean, sd, mn, mx, pm;
    for (const ensemble::ScalarStats& x : s.scalars) {
      sn.push_back(static_cast<std::int64_t>(x.n));
      mean.push_back(x.mean);
      sd.push_back(x.std);
      mn.push_back(x.min);
      mx.push_back(x.max);
      for (std::size_t q = 0; q < pct.size(); ++q)
        pm.push_back(q < x.percentiles.size() ? x.percentiles[q] : kNaN);
    }
    sg.write("scalar_names", s.scalar_names, "scalar outputs (row order of the scalar_* sets)");
    sg.write("scalar_n", sn, "-", "members with a value");
    sg.write("scalar_mean", mean, "SI (see scalar_names)", "mean over the kept members");
    sg.write("scalar_std", sd, "SI", "sample standard deviation (n - 1)");
    sg.write("scalar_min", mn, "SI", "minimum");
    sg.write("scalar_max", mx, "SI", "maximum");
    sg.write_2d("scalar_percentiles", pm, s.scalars.size(), pct.size(), "SI",
                "percentiles [scalar][percentile] (see /percentiles)");
  }
  {  // Landing zone.
    const ensemble::LandingZone& z = s.landing;
    io::H5Group lg = g.group("landing");
    lg.attribute("n", static_cast<std::int64_t>(z.n));
    lg.write_scalar("mean_lat_deg", z.mean_lat_deg, "deg", "mean landing point, latitude");
    lg.write_scalar("mean_lon_deg", z.mean_lon_deg, "deg", "mean landing point, longitude");
    lg.write("covariance_km2", std::vector<double>{z.cov_ee_km2, z.cov_en_km2, z.cov_nn_km2},
             "km^2",
             "ee, en, nn covariance of the landings (azimuthal equidistant about the mean)");
    std::vector<double> ks, a, b, az;
    for (const ensemble::Ellipse& e : z.ellipses) {
      ks.push_back(e.sigma);
      a.push_back(e.semi_major_km);
      b.push_back(e.semi_minor_km);
      az.push_back(e.azimuth_deg);
    }
    lg.write("ellipse_sigma", ks, "-", "k of the k-sigma ellipses");
    lg.write("ellipse_semi_major_km", a, "km", "semi-major axis of each ellipse");
    lg.write("ellipse_semi_minor_km", b, "km", "semi-minor axis of each ellipse");
    lg.write("ellipse_azimuth_deg", az, "deg", "major-axis azimuth, clockwise from north");
    lg.write_scalar("cep50_km", z.cep50_km, "km", "median distance from the mean point");
    lg.write_scalar("cep90_km", z.cep90_km, "km", "90th percentile distance from the mean point");
  }
  {  // Members.
    io::H5Group mg = g.group("members");
    const ensemble::EnsembleRun& run = c.run;
    std::vector<std::int64_t> id, status, level, rec, forb, landed;
    std::vector<std::string> message;
    std::vector<double> fa, fd, ft, lat, lon, dist, sampled;
    std::vector<std::int64_t> fails;
    for (std::size_t i = 0; i < run.members.size(); ++i) {
      const ensemble::MemberRecord& m = run.members[i];
      const MemberOutcome& o = c.outcomes[i];
      id.push_back(m.id);
      status.push_back(static_cast<std::int64_t>(m.summary.status));
      message.push_back(m.summary.message);
      fa.push_back(m.summary.float_altitude_m);
      fd.push_back(m.summary.float_duration_s);
      ft.push_back(m.summary.flight_time_s);
      lat.push_back(m.summary.landing_lat_deg);
      lon.push_back(m.summary.landing_lon_deg);
      dist.push_back(m.landing_distance_km);
      landed.push_back(o.landed ? 1 : 0);
      level.push_back(o.gshhg_level);
      rec.push_back(o.in_recovery ? 1 : 0);
      forb.push_back(o.in_forbidden ? 1 : 0);
      for (bool f : o.fails) fails.push_back(f ? 1 : 0);
      for (std::size_t q = 0; q < w.config.ensemble.uncertain.size(); ++q)
        sampled.push_back(q < m.sampled.size() ? m.sampled[q] : kNaN);
    }
    mg.write("id", id, "-", "member id (RNG key; the same draws in every candidate)");
    mg.write("status_code", status, "-",
             "0 landed, 1 cut_down, 2 time_limit, 3 numerical_failure, 4 input_failure");
    mg.write("message", message, "status message (failure reason)");
    mg.write("float_altitude_m", fa, "m", "time-mean altitude over the float phase");
    mg.write("float_duration_s", fd, "s", "full inflation until 1 km below it (or cut-down)");
    mg.write("flight_time_s", ft, "s", "until landing or the time limit");
    mg.write("landing_lat_deg", lat, "deg", "landing latitude (NaN: not on the ground)");
    mg.write("landing_lon_deg", lon, "deg", "landing longitude");
    mg.write("landing_distance_km", dist, "km", "geodesic distance launch -> landing");
    mg.write("landed", landed, "-", "1 when on the ground with a landing point");
    mg.write("gshhg_level", level, "-",
             "GSHHG level at the landing point: 0 ocean, 1 land, 2 lake, 3 island, 4 pond, "
             "-1 no landing");
    mg.write("in_recovery_area", rec, "-", "1 when the landing counts as recovered");
    mg.write("in_forbidden_zone", forb, "-", "1 when the landing is in a forbidden zone");
    std::vector<double> fails_d(fails.begin(), fails.end());
    mg.write_2d("fails", fails_d, run.members.size(), kNumRisks, "-",
                "1 when the member fails the risk [member][risk] (see /mission/risk_names)");
    mg.write_2d("sampled", sampled, run.members.size(), w.config.ensemble.uncertain.size(),
                "see /parameter_units", "sampled parameters [member][parameter]");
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
  f.attribute("window_file", cfg.source);
  f.attribute("window_file_text", cfg.text);
  f.attribute("config_text", cfg.text);
  f.attribute("flight_config", flight::to_toml(e.flight));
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
    f.write("parameter_names", names, "sampled parameters, column order of members/sampled");
    f.write("parameter_units", pu, "unit of each sampled parameter");
    f.write("percentiles", e.statistics.percentiles, "%", "percentiles of the statistics");
    f.write("time_s", w.base.grid_t_s, "s", "common time grid of the altitude statistics");
    f.write("warnings", w.warnings, "warnings raised while preparing the window");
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
    g.write("risk_names", names, "the risks, in column order everywhere");
    g.write("threshold", std::vector<double>(m.threshold.begin(), m.threshold.end()), "-",
            "go when every applicable probability is below its threshold");
    g.write("applicable", app, "-", "0 when the mission sets no such requirement");
    g.write("recovery_area_files", m.recovery_files, "GeoJSON files of the recovery area");
    g.write("forbidden_zone_files", m.forbidden_files, "GeoJSON files of the forbidden zones");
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
      dec.emplace_back(kRiskNames[c.risks.deciding]);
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
    g.write("launch_time_unix", t, "s", "candidate launch time UTC since 1970-01-01");
    g.write("launch_time", ts, "candidate launch time, ISO 8601 UTC");
    g.write("sounding_time_unix", st, "s", "nominal time of the sounding flown");
    g.write("sounding_file", file, "the sounding flown");
    g.write("rank", rank_of, "-", "1 = best");
    g.write("ranking", ranking, "-", "candidate indices (rows), best first");
    g.write("go", go, "-", "1 when every applicable risk is below its threshold");
    g.write("deciding_risk", dec, "the risk closest to or furthest over its threshold");
    g.write("members", members, "-", "members flown");
    g.write("members_evaluated", evaluated, "-", "members whose flight ran (risk denominators)");
    g.write("n_failed", failed, "-", "members with an input or numerical failure");
    g.write("n_not_landed", not_landed, "-", "members still aloft at the end of the simulation");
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
      g.write("k_" + nm, k, "-", nm + ": members failing");
      g.write("p_" + nm, p, "-", nm + ": probability");
      g.write("p_" + nm + "_lo", plo, "-", nm + ": lower end of the 95 % Wilson interval");
      g.write("p_" + nm + "_hi", phi, "-", nm + ": upper end of the 95 % Wilson interval");
    }
    g.write("float_altitude_mean_m", fa, "m", "mean float altitude");
    g.write("float_duration_mean_s", fd, "s", "mean float duration");
    g.write("landing_mean_lat_deg", la, "deg", "mean landing point, latitude");
    g.write("landing_mean_lon_deg", lo, "deg", "mean landing point, longitude");
    g.write("landing_ellipse2_major_km", a, "km", "2-sigma landing ellipse, semi-major axis");
    g.write("landing_ellipse2_minor_km", b, "km", "2-sigma landing ellipse, semi-minor axis");
    g.write("landing_ellipse2_azimuth_deg", az, "deg", "2-sigma ellipse, major-axis azimuth");
    g.write("landing_cep50_km", cep, "km", "median landing distance from the mean point");
  }
  f.write("skipped_time_unix", w.skipped_time_unix, "s",
          "candidate launch times without a sounding (not flown)");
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
