#include "sabat/ensemble/output.hpp"

#include <fmt/format.h>

#include <cmath>
#include <set>

#include "sabat/core/time.hpp"
#include "sabat/core/version.hpp"
#include "sabat/ensemble/rng.hpp"
#include "sabat/io/hdf5.hpp"

namespace sabat::ensemble {

namespace {

std::string pct_name(double p) {
  if (p == std::floor(p)) return fmt::format("p{:02d}", static_cast<int>(p));
  return fmt::format("p{}", p);
}

std::vector<double> to_double(const std::vector<float>& v) {
  return std::vector<double>(v.begin(), v.end());
}

template <class F>
std::vector<double> column(const EnsembleRun& r, F f) {
  std::vector<double> out;
  out.reserve(r.members.size());
  for (const MemberRecord& m : r.members) out.push_back(f(m));
  return out;
}

void write_grid(const io::H5Location& g, const std::string& what, const GridStats& s,
                const std::vector<double>& pct, const std::string& units) {
  g.write(what + "_mean", s.mean, units, what + ": mean over the kept members aloft");
  g.write(what + "_std", s.std, units, what + ": sample standard deviation (n - 1)");
  std::vector<double> pm;
  for (std::size_t k = 0; k < s.mean.size(); ++k)
    for (std::size_t q = 0; q < pct.size(); ++q) pm.push_back(s.percentiles[q][k]);
  g.write_2d(what + "_percentiles", pm, s.mean.size(), pct.size(), units,
             what + ": percentiles [grid point][percentile] (see percentiles)");
}

}  // namespace

void write_ensemble_hdf5(const std::filesystem::path& path, const PreparedEnsemble& p,
                         const EnsembleRun& r, const EnsembleStatistics& s) {
  const EnsembleConfig& c = p.config;
  const std::vector<double>& pct = c.statistics.percentiles;
  io::H5OutputFile f(path);
  f.attribute("file_type", std::string("sabat-ensemble"));
  f.attribute("format_version", kEnsembleFormatVersion);
  f.attribute("sabat_version", std::string(kVersion));
  f.attribute("git_describe", std::string(kGitDescribe));
  f.attribute("seed", static_cast<std::int64_t>(c.seed));
  f.attribute("rng_scheme", std::string(kRngScheme));
  f.attribute("ensemble_file", c.source.string());
  f.attribute("ensemble_file_text", c.text);
  f.attribute("flight_file", c.flight_file.string());
  f.attribute("flight_config", flight::to_toml(c.flight));
  f.attribute("name", c.name);
  f.attribute("members", static_cast<std::int64_t>(c.members));
  f.attribute("duration_s", c.duration_s);
  f.attribute("discard_landed_before_s", c.discard_before_s());
  f.attribute("n_members", static_cast<std::int64_t>(s.n_members));
  f.attribute("n_kept", static_cast<std::int64_t>(s.n_kept));
  f.attribute("n_failed", static_cast<std::int64_t>(s.n_failed));
  f.attribute("n_discarded", static_cast<std::int64_t>(s.n_discarded));

  {  // Soundings: the usable dates (what members draw from) and the excluded ones.
    io::H5Group g = f.group("soundings");
    std::vector<std::string> files, stations;
    std::vector<double> times;
    for (const SoundingDate& d : p.dates) {
      files.push_back(d.file.string());
      stations.push_back(d.station_id);
      times.push_back(d.time_unix);
    }
    g.write("file", files, "sounding file of each usable date (index = members/sounding_index)");
    g.write("station_id", stations, "station id of each usable date");
    g.write("time_unix", times, "s", "nominal time UTC of each usable date, since 1970-01-01");
    std::vector<std::string> atm;
    for (const auto& a : p.atmospheres) atm.push_back(a->describe());
    g.write("description", atm, "the atmosphere built from each usable sounding");
    std::vector<std::string> xf, xr;
    std::vector<double> xt;
    for (const ExcludedSounding& e : p.excluded) {
      xf.push_back(e.date.file.string());
      xt.push_back(e.date.time_unix);
      xr.push_back(e.reason);
    }
    g.write("excluded_file", xf, "selected soundings that were unusable (excluded from the draw)");
    g.write("excluded_time_unix", xt, "s", "nominal time UTC of each excluded sounding");
    g.write("excluded_reason", xr, "why each excluded sounding was unusable");
    g.write("warnings", p.warnings, "warnings raised while resolving the soundings");
  }

  {  // Per-member table.
    io::H5Group g = f.group("members");
    std::vector<std::int64_t> id, di, kept, failed, status_code;
    std::vector<std::string> status, message;
    for (const MemberRecord& m : r.members) {
      id.push_back(m.id);
      di.push_back(m.date_index);
      kept.push_back(m.kept ? 1 : 0);
      failed.push_back(m.failed ? 1 : 0);
      status_code.push_back(static_cast<std::int64_t>(m.summary.status));
      status.emplace_back(flight::to_string(m.summary.status));
      message.push_back(m.summary.message);
    }
    g.write("id", id, "-", "member id (RNG key)");
    g.write("sounding_index", di, "-", "index into /soundings of the member's date (-1: none)");
    g.write("kept", kept, "-", "1 when the member enters the statistics");
    g.write("failed", failed, "-", "1 for input or numerical failure");
    g.write("status_code", status_code, "-",
            "0 landed, 1 cut_down, 2 time_limit, 3 numerical_failure, 4 input_failure");
    g.write("status", status, "how the flight ended");
    g.write("message", message, "status message (failure reason)");
    auto col = [&](const char* name, auto fn, const char* units, const char* desc) {
      g.write(name, column(r, fn), units, desc);
    };
    using M = const MemberRecord&;
    col(
        "sounding_time_unix", [](M m) { return m.sounding_time_unix; }, "s",
        "nominal time of the member's sounding (UTC, since 1970-01-01)");
    col(
        "launch_time_unix", [](M m) { return m.launch_time_unix; }, "s",
        "launch time (sounding time + launch.time_offset_s)");
    col(
        "float_reached_s", [](M m) { return m.summary.float_reached_s; }, "s",
        "time of full inflation since launch (NaN: never)");
    col(
        "float_altitude_m", [](M m) { return m.summary.float_altitude_m; }, "m",
        "time-mean altitude over the float phase");
    col(
        "float_duration_s", [](M m) { return m.summary.float_duration_s; }, "s",
        "full inflation until 1 km below it (or the end)");
    col(
        "ceiling_m", [](M m) { return m.summary.ceiling_m; }, "m", "highest altitude");
    col(
        "ceiling_s", [](M m) { return m.summary.ceiling_s; }, "s", "time of the highest altitude");
    col(
        "max_ascent_speed_mps", [](M m) { return m.summary.max_ascent_speed_mps; }, "m/s",
        "maximum vertical speed before float");
    col(
        "flight_time_s", [](M m) { return m.summary.flight_time_s; }, "s",
        "until landing or the time limit");
    col(
        "final_altitude_m", [](M m) { return m.summary.final_altitude_m; }, "m",
        "altitude at the end of the flight");
    col(
        "final_lat_deg", [](M m) { return m.summary.final_lat_deg; }, "deg", "final latitude");
    col(
        "final_lon_deg", [](M m) { return m.summary.final_lon_deg; }, "deg", "final longitude");
    col(
        "landing_lat_deg", [](M m) { return m.summary.landing_lat_deg; }, "deg",
        "landing latitude (on the ground only, else NaN)");
    col(
        "landing_lon_deg", [](M m) { return m.summary.landing_lon_deg; }, "deg",
        "landing longitude (on the ground only, else NaN)");
    col(
        "landing_distance_km", [](M m) { return m.landing_distance_km; }, "km",
        "geodesic distance launch -> landing (on the ground only)");
    col(
        "final_distance_km", [](M m) { return m.final_distance_km; }, "km",
        "geodesic distance launch -> final position");
    col(
        "vented_gas_kg", [](M m) { return m.summary.vented_gas_kg; }, "kg", "gas vented");
    col(
        "valved_gas_kg", [](M m) { return m.summary.valved_gas_kg; }, "kg", "gas valved");
    col(
        "ballast_dropped_kg", [](M m) { return m.summary.ballast_dropped_kg; }, "kg",
        "ballast dropped");
    col(
        "launch_gas_mass_kg", [](M m) { return m.summary.launch_gas_mass_kg; }, "kg",
        "helium at launch");
    col(
        "free_lift", [](M m) { return m.summary.free_lift; }, "-",
        "free lift at launch as a fraction of the gross weight");
    col(
        "max_above_data_top_m", [](M m) { return m.summary.max_above_data_top_m; }, "m",
        "how far above the sounding's top the flight went");
    col(
        "steps", [](M m) { return static_cast<double>(m.summary.steps); }, "-",
        "accepted integrator steps");
    // Sampled parameters: [member][parameter].
    std::vector<std::string> names, units, dists;
    for (const UncertainParameter& u : c.uncertain) {
      names.push_back(u.name);
      units.push_back(u.unit);
      dists.push_back(u.distribution.describe());
    }
    g.write("parameter_names", names, "sampled parameters (flight-file keys), column order");
    g.write("parameter_units", units, "unit of each sampled parameter");
    g.write("parameter_distributions", dists, "distribution of each sampled parameter");
    std::vector<double> sampled;
    for (const MemberRecord& m : r.members)
      for (std::size_t q = 0; q < c.uncertain.size(); ++q)
        sampled.push_back(q < m.sampled.size() ? m.sampled[q] : std::nan(""));
    g.write_2d("sampled", sampled, r.members.size(), c.uncertain.size(), "see parameter_units",
               "sampled value of each parameter [member][parameter]");
  }

  {  // Time grid statistics.
    io::H5Group g = f.group("timeseries");
    g.write("t_s", p.grid_t_s, "s", "time since launch of each grid point");
    g.write("percentiles", pct, "%", "percentiles of the *_percentiles columns");
    write_grid(g, "altitude", s.altitude, pct, "m");
    write_grid(g, "v_up", s.v_up, pct, "m/s");
    g.write("n_aloft", s.altitude.n, "-", "kept members still aloft at each grid point");
  }

  {  // Scalar distributions over the kept members.
    io::H5Group g = f.group("distributions");
    g.write("percentiles", pct, "%", "percentiles of each /distributions/<key>/percentiles");
    for (std::size_t k = 0; k < s.scalar_names.size(); ++k) {
      const ScalarStats& st = s.scalars[k];
      const std::string& key = s.scalar_names[k];
      const std::string units = key.ends_with("_m")     ? "m"
                                : key.ends_with("_s")   ? "s"
                                : key.ends_with("_km")  ? "km"
                                : key.ends_with("_mps") ? "m/s"
                                                        : "-";
      io::H5Group h = g.group(key);
      h.write_scalar("n", static_cast<double>(st.n), "-", "kept members with a value");
      h.write_scalar("mean", st.mean, units, "mean");
      h.write_scalar("std", st.std, units, "sample standard deviation (n - 1)");
      h.write_scalar("min", st.min, units, "minimum");
      h.write_scalar("max", st.max, units, "maximum");
      h.write("percentiles", st.percentiles, units, "at /distributions/percentiles");
    }
  }

  {  // Landing zone.
    const LandingZone& z = s.landing;
    io::H5Group g = f.group("landing");
    g.write_scalar("n", static_cast<double>(z.n), "-",
                   "non-failed members that ended on the ground (landed or cut down)");
    g.write_scalar("mean_lat_deg", z.mean_lat_deg, "deg", "mean landing point, latitude (WGS84)");
    g.write_scalar("mean_lon_deg", z.mean_lon_deg, "deg", "mean landing point, longitude");
    g.write_2d("covariance_km2", {z.cov_ee_km2, z.cov_en_km2, z.cov_en_km2, z.cov_nn_km2}, 2, 2,
               "km^2",
               "covariance of (east, north) in the azimuthal equidistant frame at the mean");
    std::vector<double> ks, a, b, az;
    for (const Ellipse& e : z.ellipses) {
      ks.push_back(e.sigma);
      a.push_back(e.semi_major_km);
      b.push_back(e.semi_minor_km);
      az.push_back(e.azimuth_deg);
    }
    g.write("ellipse_sigma", ks, "-", "k of the k-sigma ellipses (Mahalanobis distance)");
    g.write("ellipse_semi_major_km", a, "km", "semi-major axis of each ellipse");
    g.write("ellipse_semi_minor_km", b, "km", "semi-minor axis of each ellipse");
    g.write("ellipse_azimuth_deg", az, "deg", "major-axis azimuth, clockwise from north [0, 180)");
    g.write_scalar("cep50_km", z.cep50_km, "km", "median geodesic distance from the mean point");
    g.write_scalar("cep90_km", z.cep90_km, "km", "90th percentile distance from the mean point");
    g.write("east_km", z.east_km, "km", "each landing, east of the mean point");
    g.write("north_km", z.north_km, "km", "each landing, north of the mean point");
    g.write_scalar("cell_km", z.cell_km, "km", "probability grid cell size");
    g.write("grid_east_edges_km", z.east_edges_km, "km", "cell edges, east");
    g.write("grid_north_edges_km", z.north_edges_km, "km", "cell edges, north");
    const std::size_t ne = z.east_edges_km.empty() ? 0 : z.east_edges_km.size() - 1;
    const std::size_t nn = z.north_edges_km.empty() ? 0 : z.north_edges_km.size() - 1;
    g.write_2d("probability", z.probability, nn, ne, "-",
               "fraction of the landings in each cell [north][east]");
  }

  {  // Sensitivity.
    io::H5Group g = f.group("sensitivity");
    std::vector<std::string> names;
    for (const UncertainParameter& u : c.uncertain) names.push_back(u.name);
    g.write("parameters", names, "rows: sampled parameters");
    g.write("outputs", s.sensitivity_outputs, "columns: outputs");
    g.write_2d("spearman", s.spearman, c.uncertain.size(), s.sensitivity_outputs.size(), "-",
               "Spearman rank correlation [parameter][output] (kept members; landing distance: "
               "members on the ground)");
    std::vector<double> n(s.spearman_n.begin(), s.spearman_n.end());
    g.write_2d("n", n, c.uncertain.size(), s.sensitivity_outputs.size(), "-",
               "pairs used for each correlation");
  }

  if (r.n_track > 0) {
    io::H5Group g = f.group("tracks");
    g.write("t_s", p.track_t_s, "s", "time since launch of each track point");
    const bool z = !r.members.empty();
    g.write_2d("lat_deg", to_double(r.track_lat_deg), r.members.size(), r.n_track, "deg",
               "latitude [member][point], NaN once ended", z);
    g.write_2d("lon_deg", to_double(r.track_lon_deg), r.members.size(), r.n_track, "deg",
               "longitude [member][point]", z);
    g.write_2d("altitude_m", to_double(r.track_alt_m), r.members.size(), r.n_track, "m",
               "altitude [member][point]", z);
  }
  f.commit();
}

nlohmann::json summary_json(const PreparedEnsemble& p, const EnsembleRun& r,
                            const EnsembleStatistics& s) {
  nlohmann::json j;
  j["n_members"] = s.n_members;
  j["n_kept"] = s.n_kept;
  j["n_failed"] = s.n_failed;
  j["threads"] = r.threads;
  j["seed"] = p.config.seed;
  j["wall_s"] = r.wall_s;
  auto num = [](double v) -> nlohmann::json {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
  };
  const std::vector<double>& pct = p.config.statistics.percentiles;
  for (std::size_t k = 0; k < s.scalar_names.size(); ++k) {
    const ScalarStats& st = s.scalars[k];
    nlohmann::json o;
    o["mean"] = num(st.mean);
    o["std"] = num(st.std);
    for (double want : {5.0, 16.0, 50.0, 84.0, 95.0}) {
      double v = std::nan("");
      for (std::size_t q = 0; q < pct.size(); ++q)
        if (pct[q] == want) v = st.percentiles[q];
      if (std::isnan(v) && st.n > 0) {  // not among the configured percentiles: compute it
        std::vector<double> x;
        for (const MemberRecord& m : r.members)
          if (m.kept) x.push_back(scalar_value(m, s.scalar_names[k]));
        v = describe(x, {want}).percentiles[0];
      }
      o[pct_name(want)] = num(v);
    }
    o["n"] = st.n;
    j[s.scalar_names[k]] = o;
  }
  return j;
}

std::string text_report(const PreparedEnsemble& p, const EnsembleRun& r,
                        const EnsembleStatistics& s) {
  const EnsembleConfig& c = p.config;
  std::string out;
  out += fmt::format(
      "ensemble {}: {} members on {} sounding date(s), {} thread(s), {:.1f} s wall "
      "({:.1f} flights/s)\n",
      c.name.empty() ? c.source.string() : c.name, s.n_members, p.dates.size(), r.threads, r.wall_s,
      r.wall_s > 0 ? static_cast<double>(s.n_members) / r.wall_s : 0.0);
  out +=
      fmt::format("kept {} / {}; discarded {} (on the ground before {:.1f} h); failed {}\n",
                  s.n_kept, s.n_members, s.n_discarded, c.discard_before_s() / 3600.0, s.n_failed);
  std::set<std::string> shown;
  for (const MemberRecord& m : r.members)
    if (m.failed && shown.size() < 5 && shown.insert(m.summary.message).second)
      out += fmt::format("  member {} {}: {}\n", m.id, flight::to_string(m.summary.status),
                         m.summary.message);
  auto pick = [&](const char* key) -> const ScalarStats& {
    for (std::size_t k = 0; k < s.scalar_names.size(); ++k)
      if (s.scalar_names[k] == key) return s.scalars[k];
    return s.scalars.front();
  };
  auto pc = [&](const ScalarStats& st, double want) {
    const auto& pct = c.statistics.percentiles;
    for (std::size_t q = 0; q < pct.size(); ++q)
      if (pct[q] == want) return st.percentiles[q];
    return std::nan("");
  };
  const ScalarStats& fa = pick("float_altitude_m");
  const ScalarStats& fr = pick("float_reached_s");
  const ScalarStats& vm = pick("max_ascent_speed_mps");
  const ScalarStats& fd = pick("float_duration_s");
  const ScalarStats& ff = pick("final_altitude_m");
  const bool paper = c.statistics.compare_with_paper;
  const char* hdr = paper ? "  {:<34} {:>26}   {}\n" : "  {:<34} {:>26}\n";
  out += fmt::format(fmt::runtime(hdr), "quantity (kept members)", "sabat",
                     "SABAT paper (15 Dec 12 UT, 2003-2016)");
  auto row = [&](const std::string& name, const std::string& ours, const std::string& theirs) {
    // A quantity no kept member has (all discarded, never floated) prints as "-".
    const bool missing = ours.find("nan") != std::string::npos;
    out += fmt::format(fmt::runtime(hdr), name, missing ? std::string("-") : ours, theirs);
  };
  row("float altitude, mean +- 1 sigma",
      fmt::format("{:.1f} +- {:.1f} km", fa.mean / 1000.0, fa.std / 1000.0), "27.3 +- 1.7 km");
  row("time to full inflation, mean (p50)",
      fmt::format("{:.2f} h ({:.2f} h)", fr.mean / 3600.0, pc(fr, 50.0) / 3600.0), "~2 h");
  row("max vertical speed, p50 +p84/-p16",
      fmt::format("{:.1f} +{:.1f}/-{:.1f} m/s", pc(vm, 50.0), pc(vm, 84.0) - pc(vm, 50.0),
                  pc(vm, 50.0) - pc(vm, 16.0)),
      "8.4 +3.3/-2.3 m/s");
  row("float duration, mean +- 1 sigma",
      fmt::format("{:.1f} +- {:.1f} h", fd.mean / 3600.0, fd.std / 3600.0), "~6 h");
  row("final altitude, mean +- 1 sigma",
      fmt::format("{:.1f} +- {:.1f} km", ff.mean / 1000.0, ff.std / 1000.0),
      "1 sigma up to ~18 km");
  row("flights kept",
      fmt::format("{} of {} ({:.0f} %)", s.n_kept, s.n_members,
                  100.0 * static_cast<double>(s.n_kept) /
                      static_cast<double>(std::max<std::size_t>(s.n_members, 1))),
      "11 of 14 (79 %)");
  if (s.landing.n > 0)
    out += fmt::format(
        "landing zone ({} on the ground): mean {:.3f} N {:.3f} E, CEP50 {:.1f} km, "
        "CEP90 {:.1f} km\n",
        s.landing.n, s.landing.mean_lat_deg, s.landing.mean_lon_deg, s.landing.cep50_km,
        s.landing.cep90_km);
  if (!c.uncertain.empty()) {
    out += "Spearman rank correlation with    float altitude  float duration  landing distance\n";
    auto rho = [](double v) { return std::isfinite(v) ? fmt::format("{:+.2f}", v) : std::string("-"); };
    for (std::size_t q = 0; q < c.uncertain.size(); ++q)
      out += fmt::format("  {:<28} {:>16} {:>15} {:>17}\n", c.uncertain[q].name, rho(s.spearman[q * 3]),
                         rho(s.spearman[q * 3 + 1]), rho(s.spearman[q * 3 + 2]));
    out += "  (-: no value, e.g. no member ended on the ground)\n";
  }
  return out;
}

}  // namespace sabat::ensemble
