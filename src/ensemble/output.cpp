#include "sabat/ensemble/output.hpp"

#include "sabat/geo/gshhg.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "sabat/core/keys.hpp"
#include "sabat/core/time.hpp"
#include "sabat/core/version.hpp"
#include "sabat/ensemble/rng.hpp"
#include "sabat/ensemble/schema.hpp"
#include "sabat/ensemble/sobol.hpp"
#include "sabat/io/hdf5.hpp"
#include "spread_output.hpp"

namespace sabat::ensemble {

namespace {

std::string pct_name(double p) {
  if (p == std::floor(p)) return fmt::format("p{:02d}", static_cast<int>(p));
  return fmt::format("p{}", p);
}

// "12.3" with `digits` decimals, "-" when not finite.
std::string err_text(double v, int digits) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, digits) : std::string("-");
}

// The Monte Carlo errors of the scalar statistics, one line per quantity in
// its display unit.
std::string mcse_report(const EnsembleConfig& c, const EnsembleStatistics& s) {
  struct Show {
    const char* key;
    const char* label;
    double scale;
    const char* unit;
    int digits;
  };
  static const Show rows[] = {{"float_altitude_m", "float altitude", 1e-3, "km", 3},
                              {"float_reached_s", "time to full inflation", 1.0 / 3600.0, "h", 3},
                              {"max_ascent_speed_mps", "max vertical speed", 1.0, "m/s", 2},
                              {"float_duration_s", "float duration", 1.0 / 3600.0, "h", 3},
                              {"final_altitude_m", "final altitude", 1e-3, "km", 3},
                              {"landing_distance_km", "landing distance", 1.0, "km", 1}};
  std::string out;
  std::string method = "iid";
  for (const Show& w : rows) {
    std::size_t k = 0;
    while (k < s.scalar_names.size() && s.scalar_names[k] != w.key) ++k;
    if (k == s.scalar_names.size() || s.scalars[k].n < 2) continue;
    const ScalarStats& st = s.scalars[k];
    const ScalarErrors& e = s.scalar_errors[k];
    if (e.mean_stratified) method = "stratified by weather draw";
    if (e.mean_replicates) method = "spread of the sobol replicates";
    auto v = [&](double x) { return err_text(x * w.scale, w.digits); };
    // Errors to two significant digits.
    auto se = [&](double x) {
      return std::isfinite(x) ? fmt::format("{:.2g}", x * w.scale) : std::string("-");
    };
    std::string line = fmt::format("  {:<24} mean {} +- {}, sigma {} +- {}", w.label, v(st.mean),
                                   se(e.mean_mcse), v(st.std), se(e.std_mcse));
    const auto& pct = c.statistics.percentiles;
    for (std::size_t q = 0; q < pct.size(); ++q)
      if (pct[q] == 5.0 || pct[q] == 50.0 || pct[q] == 95.0)
        line += fmt::format(", p{:02.0f} {} +- {}", pct[q], v(st.percentiles[q]),
                            se(e.percentiles_mcse[q]));
    if (std::isfinite(e.cv.mean))
      line += fmt::format("; control-variate mean {} +- {}", v(e.cv.mean), se(e.cv.mcse));
    out += line + fmt::format(" {}\n", w.unit);
  }
  if (out.empty()) return out;
  return fmt::format(
             "Monte Carlo standard errors (mean: {}; sigma: delta method; percentiles: "
             "order-statistic interval; -: too few members):\n",
             method) +
         out;
}

// The root attributes: what the file is, how it was made, the counts.
void write_root_attributes(const io::H5Location& f, const PreparedEnsemble& p,
                           const EnsembleStatistics& s) {
  const EnsembleConfig& c = p.config;
  f.attribute("file_type", std::string("sabat-ensemble"));
  f.attribute("format_version", kEnsembleFormatVersion);
  f.attribute("Conventions", std::string(io::kConventions));
  f.attribute("sabat_version", std::string(kVersion));
  f.attribute("git_describe", std::string(kGitDescribe));
  f.attribute("seed", static_cast<std::int64_t>(c.seed));
  f.attribute("rng_scheme", std::string(kRngScheme));
  f.attribute("sampling",
              c.sampling.method == SamplingMethod::Sobol
                  ? fmt::format("sobol: Boost.Random sobol points, {} replicates (member m: "
                                "replicate m mod {}, point m div {}), Matousek linear scramble "
                                "and digital shift keyed by Philox (seed, replicate), stream {}",
                                c.sampling.replicates, c.sampling.replicates, c.sampling.replicates,
                                kSobolScrambleStream)
                  : std::string("random: each uniform from its Philox stream (rng_scheme)"));
  f.attribute("config_file", c.source.string());
  f.attribute("config_toml", c.text);
  f.attribute("flight_file", c.flight_file.string());
  f.attribute("flight_config_toml", flight::to_toml(c.flight));
  f.attribute("name", c.name);
  f.attribute("members", static_cast<std::int64_t>(c.members));
  f.attribute("duration_s", c.duration_s);
  f.attribute("discard_landed_before_s", c.discard_before_s());
  f.attribute("gshhg_file", p.shoreline ? p.shoreline->file().string() : std::string());
  f.attribute("n_members", static_cast<std::int64_t>(s.n_members));
  f.attribute("n_kept", static_cast<std::int64_t>(s.n_kept));
  f.attribute("n_failed", static_cast<std::int64_t>(s.n_failed));
  f.attribute("n_discarded", static_cast<std::int64_t>(s.n_discarded));
  f.attribute("n_rejected", static_cast<std::int64_t>(s.n_rejected));
  f.attribute("n_above_data_top", static_cast<std::int64_t>(s.n_above_top));
  f.attribute("above_data_top_max_m", s.above_top_max_m);
  f.attribute("above_data_top_mean_m", s.above_top_mean_m);
  f.attribute("n_at_drag_floor", static_cast<std::int64_t>(s.n_at_drag_floor));
  f.attribute("drag_floor_max_s", s.drag_floor_max_s);
  f.attribute("drag_floor_mean_s", s.drag_floor_mean_s);
  f.attribute("n_left_grid", static_cast<std::int64_t>(s.n_left_grid));
  f.attribute("outside_grid_max_s", s.outside_grid_max_s);
  f.attribute("outside_grid_mean_s", s.outside_grid_mean_s);
  f.attribute("n_below_terrain", static_cast<std::int64_t>(s.n_below_terrain));
  f.attribute("below_terrain_max_m", s.below_terrain_max_m);
}

// Soundings: the usable dates (what members draw from) and the excluded ones.
void write_soundings(const io::H5Location& g, const PreparedEnsemble& p) {
  std::vector<std::string> files, stations;
  std::vector<double> times;
  for (const SoundingDate& d : p.dates) {
    files.push_back(d.file.string());
    stations.push_back(d.station_id);
    times.push_back(d.time_unix);
  }
  const io::Dims date{"date"};
  g.write("file", files, "sounding file of each usable date (index = members/sounding_index)",
          date);
  g.write("station_id", stations, "station id of each usable date", date);
  g.write("time_unix", times, kUnixTimeUnits, "nominal time (UTC) of each usable date", date);
  std::vector<std::string> atm;
  for (const auto& a : p.atmospheres) atm.push_back(a->describe());
  g.write("description", atm, "the atmosphere built from each usable sounding", date);
  std::vector<std::string> xf, xr;
  std::vector<double> xt;
  for (const ExcludedSounding& e : p.excluded) {
    xf.push_back(e.date.file.string());
    xt.push_back(e.date.time_unix);
    xr.push_back(e.reason);
  }
  const io::Dims excluded{"excluded"};
  g.write("excluded_file", xf, "selected soundings that were unusable (excluded from the draw)",
          excluded);
  g.write("excluded_time_unix", xt, kUnixTimeUnits, "nominal time (UTC) of each excluded sounding",
          excluded);
  g.write("excluded_reason", xr, "why each excluded sounding was unusable", excluded);
  g.write("warnings", p.warnings, "warnings raised while resolving the soundings", {"warning"});
  write_blend_dates(g, p);
}

// The rank correlations of the sampled parameters with the outputs.
void write_sensitivity(const io::H5Location& g, const EnsembleConfig& c,
                       const EnsembleStatistics& s) {
  std::vector<std::string> names;
  for (const UncertainParameter& u : c.uncertain) names.push_back(u.name);
  g.write("parameters", names, "rows: sampled parameters", {"parameter"});
  g.write("outputs", s.sensitivity_outputs, "columns: outputs", {"output"});
  g.write_2d("spearman", s.spearman, c.uncertain.size(), s.sensitivity_outputs.size(), "1",
             "Spearman rank correlation [parameter][output] (kept members; landing distance: "
             "members on the ground)",
             {"parameter", "output"});
  std::vector<double> n(s.spearman_n.begin(), s.spearman_n.end());
  g.write_2d("n", n, c.uncertain.size(), s.sensitivity_outputs.size(), "1",
             "pairs used for each correlation", {"parameter", "output"});
}

}  // namespace

// The file, one group at a time.
void write_ensemble_hdf5(const std::filesystem::path& path, const PreparedEnsemble& p,
                         const EnsembleRun& r, const EnsembleStatistics& s,
                         const EnsembleOutputExtras& extras) {
  const EnsembleConfig& c = p.config;
  const std::vector<double>& pct = c.statistics.percentiles;
  io::H5OutputFile f(path);
  write_root_attributes(f, p, s);
  io::write_launch_site(f.group("launch_site"), c.flight);
  write_soundings(f.group("soundings"), p);
  {
    io::H5Group g = f.group("members");
    write_members(g, r, c.uncertain);
    if (extras.members) extras.members(g);
    write_blend_weights(g, p, r);
  }
  write_timeseries(f.group("timeseries"), p.grid_t_s, pct, s);
  write_distributions(f.group("distributions"), s, pct);
  write_landing(f.group("landing"), s.landing);
  write_spread_split(f, s);
  write_sensitivity(f.group("sensitivity"), c, s);
  if (r.n_track > 0) write_tracks(f.group("tracks"), r, p.track_t_s);
  if (extras.root) extras.root(f);
  f.commit();
}

// Long function: a table: the JSON summary's keys in the order of docs/output-ensemble.md.
nlohmann::json summary_json(const PreparedEnsemble& p, const EnsembleRun& r,
                            const EnsembleStatistics& s) {
  nlohmann::json j;
  j["n_members"] = s.n_members;
  j["n_kept"] = s.n_kept;
  j["n_failed"] = s.n_failed;
  j["n_discarded"] = s.n_discarded;
  j["n_rejected"] = s.n_rejected;
  j["above_data_top"] = {
      {"n", s.n_above_top}, {"max_m", s.above_top_max_m}, {"mean_m", s.above_top_mean_m}};
  j["drag_floor"] = {
      {"n", s.n_at_drag_floor}, {"max_s", s.drag_floor_max_s}, {"mean_s", s.drag_floor_mean_s}};
  j["left_grid"] = {{"n", s.n_left_grid},
                    {"outside_max_s", s.outside_grid_max_s},
                    {"outside_mean_s", s.outside_grid_mean_s}};
  j["below_terrain"] = {{"n", s.n_below_terrain}, {"max_m", s.below_terrain_max_m}};
  if (s.landing.n > 0) {
    auto fin = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
    const LandingErrors& le = s.landing_errors;
    nlohmann::json lz = {{"n", s.landing.n},
                         {"mean_lat_deg", s.landing.mean_lat_deg},
                         {"mean_lon_deg", s.landing.mean_lon_deg},
                         {"mean_east_km_mcse", fin(le.mean_east_mcse_km)},
                         {"mean_north_km_mcse", fin(le.mean_north_mcse_km)},
                         {"cep50_km", s.landing.cep50_km},
                         {"cep50_km_mcse", fin(le.cep50.mcse)},
                         {"cep90_km", s.landing.cep90_km},
                         {"cep90_km_mcse", fin(le.cep90.mcse)}};
    nlohmann::json el = nlohmann::json::array();
    for (std::size_t q = 0; q < s.landing.ellipses.size(); ++q) {
      const Ellipse& e = s.landing.ellipses[q];
      const EllipseError& ee = le.ellipses[q];
      el.push_back({{"sigma", e.sigma},
                    {"semi_major_km", e.semi_major_km},
                    {"semi_major_km_mcse", fin(ee.semi_major_mcse_km)},
                    {"semi_minor_km", e.semi_minor_km},
                    {"semi_minor_km_mcse", fin(ee.semi_minor_mcse_km)},
                    {"azimuth_deg", e.azimuth_deg},
                    {"azimuth_deg_mcse", fin(ee.azimuth_mcse_deg)}});
    }
    lz["ellipses"] = el;
    lz["n_judged"] = s.n_landings_judged;
    lz["n_on_land"] = s.n_landed_on_land;
    lz["n_at_sea"] = s.n_landed_at_sea;
    lz["land_fraction"] = s.n_landings_judged > 0
                              ? nlohmann::json(static_cast<double>(s.n_landed_on_land) /
                                               static_cast<double>(s.n_landings_judged))
                              : nlohmann::json();
    lz["land_fraction_mcse"] =
        s.n_landings_judged > 0 ? fin(s.land_fraction.mcse) : nlohmann::json();
    lz["land_fraction_wilson95"] = s.n_landings_judged > 0
                                       ? nlohmann::json({s.land_fraction.lo, s.land_fraction.hi})
                                       : nlohmann::json();
    j["landing_zone"] = lz;
  } else {
    j["landing_zone"] = nullptr;
  }
  j["threads"] = r.threads;
  j["seed"] = p.config.seed;
  j["wall_s"] = r.wall_s;
  auto num = [](double v) -> nlohmann::json {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
  };
  const std::vector<double>& pct = p.config.statistics.percentiles;
  for (std::size_t k = 0; k < s.scalar_names.size(); ++k) {
    const ScalarStats& st = s.scalars[k];
    const ScalarErrors& e = s.scalar_errors[k];
    nlohmann::json o;
    o["mean"] = num(st.mean);
    o["mean_mcse"] = num(e.mean_mcse);
    o["std"] = num(st.std);
    o["std_mcse"] = num(e.std_mcse);
    o["mean_cv"] = num(e.cv.mean);
    o["mean_cv_mcse"] = num(e.cv.mcse);
    std::vector<double> sorted;  // for percentiles not among the configured ones
    for (double want : {5.0, 16.0, 50.0, 84.0, 95.0}) {
      double v = std::nan(""), se = std::nan("");
      for (std::size_t q = 0; q < pct.size(); ++q)
        if (pct[q] == want) {
          v = st.percentiles[q];
          se = e.percentiles_mcse[q];
        }
      if (std::isnan(v) && st.n > 0) {  // not among the configured percentiles: compute it
        if (sorted.empty()) {
          for (const MemberRecord& m : r.members)
            if (m.kept && std::isfinite(scalar_value(m, s.scalar_names[k])))
              sorted.push_back(scalar_value(m, s.scalar_names[k]));
          std::sort(sorted.begin(), sorted.end());
        }
        v = percentile_sorted(sorted, want);
        se = percentile_error(sorted, want).mcse;
      }
      o[pct_name(want)] = num(v);
      o[pct_name(want) + "_mcse"] = num(se);
    }
    o["n"] = st.n;
    o["mean_mcse_method"] = mean_mcse_kind(e);
    j[s.scalar_names[k]] = o;
  }
  j["mcse_methods"] = {
      {"mean",
       "iid s/sqrt(n), stratified by weather draw sum n_g s_g^2/n^2, or the spread of the sobol "
       "replicate means (mean_mcse_method)"},
      {"std", "delta method with the sample fourth moment"},
      {"percentiles", "asymptotic order-statistic (binomial) 95% interval / (2 x 1.96)"},
      {"mean_cv", "control variates: the sampled parameters with their known means"},
      {"cep", "order-statistic interval of the distances from the mean point"},
      {"ellipse", "delta method on the covariance eigen-decomposition, sample fourth moments"},
      {"land_fraction", "binomial sqrt(p(1-p)/n); 95% Wilson interval"}};
  return j;
}

// Long function: a table: the report's lines in their printed order.
std::string text_report(const PreparedEnsemble& p, const EnsembleRun& r,
                        const EnsembleStatistics& s) {
  const EnsembleConfig& c = p.config;
  std::string out;
  out += fmt::format(
      "ensemble {}: {} members on {} sounding date(s), {} thread(s), {:.1f} s wall "
      "({:.1f} flights/s)\n",
      c.name.empty() ? c.source.string() : c.name, s.n_members, p.dates.size(), r.threads, r.wall_s,
      r.wall_s > 0 ? static_cast<double>(s.n_members) / r.wall_s : 0.0);
  out += fmt::format(
      "kept {} / {}; discarded {} ({}); rejected {} (launch C_d "
      "outside [{}, {}]); failed {}\n",
      s.n_kept, s.n_members, s.n_discarded,
      c.discard_before_s() > 0.0
          ? fmt::format("landed on their own before {:.1f} h", c.discard_before_s() / 3600.0)
          : std::string("no discard rule: statistics.discard_landed_before_s not set"),
      s.n_rejected, format_number(c.statistics.launch_cd_min),
      format_number(c.statistics.launch_cd_max), s.n_failed);
  std::set<std::string> shown;
  for (const MemberRecord& m : r.members)
    if ((m.failed || m.rejected) && shown.size() < 5 && shown.insert(m.summary.message).second)
      out += fmt::format("  member {} {}: {}\n", m.id, flight::to_string(m.summary.status),
                         m.summary.message);
  const std::size_t flew = s.n_members - s.n_failed;
  if (s.n_above_top > 0)
    out += fmt::format(
        "above the data top: {} of {} flying members rose above their atmosphere data's top "
        "(extrapolated air, [atmosphere] above_top), by {:.0f} m on average, {:.0f} m at most\n",
        s.n_above_top, flew, s.above_top_mean_m, s.above_top_max_m);
  else
    out += fmt::format("above the data top: none of {} flying members\n", flew);
  if (s.n_at_drag_floor > 0)
    out += fmt::format(
        "drag floor: {} of {} flying members spent time with the relative speed below "
        "drag.u_floor_mps ({:.2f} h on average, {:.2f} h at most; docs/physics.md §4)\n",
        s.n_at_drag_floor, flew, s.drag_floor_mean_s / 3600.0, s.drag_floor_max_s / 3600.0);
  if (s.n_left_grid > 0)
    out += fmt::format(
        "left the grid: {} of {} flying members left the weather grid or its region, where its "
        "edge values were held ({:.2f} h outside on average, {:.2f} h at most; members/"
        "outside_grid_s, left_grid_s)\n",
        s.n_left_grid, flew, s.outside_grid_mean_s / 3600.0, s.outside_grid_max_s / 3600.0);
  if (s.n_below_terrain > 0)
    out += fmt::format(
        "below the model terrain: {} of {} flying members launched below the weather model's "
        "terrain (by {:.0f} m at most; they land on it once above it)\n",
        s.n_below_terrain, flew, s.below_terrain_max_m);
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
  row("time to float, mean (p50)",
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
  out += mcse_report(c, s);
  if (s.landing.n > 0) {
    const LandingErrors& le = s.landing_errors;
    out += fmt::format(
        "landing zone ({} on the ground): mean {:.3f} N {:.3f} E (+- {} km E, +- {} km N), "
        "CEP50 {:.1f} +- {} km, CEP90 {:.1f} +- {} km\n",
        s.landing.n, s.landing.mean_lat_deg, s.landing.mean_lon_deg,
        err_text(le.mean_east_mcse_km, 1), err_text(le.mean_north_mcse_km, 1), s.landing.cep50_km,
        err_text(le.cep50.mcse, 1), s.landing.cep90_km, err_text(le.cep90.mcse, 1));
    for (std::size_t q = 0; q < s.landing.ellipses.size(); ++q) {
      const Ellipse& e = s.landing.ellipses[q];
      const EllipseError& ee = le.ellipses[q];
      if (e.sigma <= 2.0)
        out += fmt::format(
            "  {:.0f}-sigma ellipse: semi-axes {:.1f} +- {} km x {:.1f} +- {} km, major axis "
            "{:.0f} +- {} deg from north\n",
            e.sigma, e.semi_major_km, err_text(ee.semi_major_mcse_km, 1), e.semi_minor_km,
            err_text(ee.semi_minor_mcse_km, 1), e.azimuth_deg, err_text(ee.azimuth_mcse_deg, 0));
    }
    if (s.n_landings_judged > 0)
      out += fmt::format(
          "  on land {} of {} ({:.0f} %, 95 % Wilson {:.1f}-{:.1f} %), at sea {}, in lakes {} "
          "(GSHHG, {})\n",
          s.n_landed_on_land, s.n_landings_judged,
          100.0 * static_cast<double>(s.n_landed_on_land) /
              static_cast<double>(s.n_landings_judged),
          100.0 * s.land_fraction.lo, 100.0 * s.land_fraction.hi, s.n_landed_at_sea,
          s.n_landings_judged - s.n_landed_on_land - s.n_landed_at_sea,
          p.shoreline ? p.shoreline->file().filename().string() : std::string("?"));
    out +=
        "  (+-: Monte Carlo standard errors; CEP: order-statistic interval, ellipses: delta "
        "method)\n";
  }
  if (!c.uncertain.empty()) {
    out += "Spearman rank correlation with    float altitude  float duration  landing distance\n";
    auto rho = [](double v) {
      return std::isfinite(v) ? fmt::format("{:+.2f}", v) : std::string("-");
    };
    for (std::size_t q = 0; q < c.uncertain.size(); ++q)
      out += fmt::format("  {:<28} {:>16} {:>15} {:>17}\n", c.uncertain[q].name,
                         rho(s.spearman[q * 3]), rho(s.spearman[q * 3 + 1]),
                         rho(s.spearman[q * 3 + 2]));
    out += "  (-: no value, e.g. no member ended on the ground)\n";
  }
  if (p.dates.size() > 1) out += spread_split_report(s);
  return out;
}

}  // namespace sabat::ensemble
