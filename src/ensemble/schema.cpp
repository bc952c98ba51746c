#include "sabat/ensemble/schema.hpp"

#include <cmath>

#include "sabat/core/time.hpp"
#include "sabat/io/hdf5.hpp"

namespace sabat::ensemble {

const MemberField* find_member_field(std::string_view name) {
  for (const MemberField& f : kMemberFields)
    if (name == f.name) return &f;
  return nullptr;
}

void write_members(const io::H5Location& g, const EnsembleRun& r,
                   const std::vector<UncertainParameter>& uncertain) {
  const io::Dims member{"member"};
  std::vector<std::int64_t> id, di, kept, failed, rejected, status_code, steps, rhs;
  std::vector<std::string> status, message;
  for (const MemberRecord& m : r.members) {
    id.push_back(m.id);
    di.push_back(m.date_index);
    kept.push_back(m.kept ? 1 : 0);
    failed.push_back(m.failed ? 1 : 0);
    rejected.push_back(m.rejected ? 1 : 0);
    status_code.push_back(static_cast<std::int64_t>(m.summary.status));
    status.emplace_back(flight::to_string(m.summary.status));
    message.push_back(m.summary.message);
    steps.push_back(static_cast<std::int64_t>(m.summary.steps));
    rhs.push_back(static_cast<std::int64_t>(m.summary.rhs_evaluations));
  }
  g.write_int_coordinate("member", id, "1", "member id (RNG key; = id)");
  g.write("id", id, "1", "member id (RNG key)", member);
  g.write("sounding_index", di, "1", "index into /soundings of the member's date (-1: none)",
          member);
  g.write("kept", kept, "1", "1 when the member enters the statistics", member);
  g.write("failed", failed, "1", "1 for input or numerical failure", member);
  g.write("rejected", rejected, "1",
          "1 when the member flew but its launch C_d left statistics.launch_cd_min/max (the "
          "message says why); not kept, not failed",
          member);
  g.write("status_code", status_code, "1",
          "0 landed, 1 cut_down, 2 time_limit, 3 numerical_failure, 4 input_failure", member);
  g.write("status", status, "how the flight ended", member);
  g.write("message", message, "status message (failure reason)", member);
  g.write("steps", steps, "1", "accepted integrator steps", member);
  g.write("rhs_evaluations", rhs, "1", "right-hand-side evaluations of the flight", member);
  std::vector<std::string> names, units, long_names;
  for (const MemberField& f : kMemberFields) {
    std::vector<double> v;
    v.reserve(r.members.size());
    for (const MemberRecord& m : r.members) v.push_back(field_value(f, m));
    g.write(f.name, v, f.units, f.long_name, member);
    names.emplace_back(f.name);
    units.emplace_back(f.units);
    long_names.emplace_back(f.long_name);
  }
  g.attribute("fields", names);
  g.attribute("field_units", units);
  g.attribute("field_long_names", long_names);

  // Sampled parameters: [member][parameter].
  std::vector<std::string> pnames, punits, dists;
  for (const UncertainParameter& u : uncertain) {
    pnames.push_back(u.name);
    punits.push_back(u.unit);
    dists.push_back(u.distribution.describe());
  }
  const io::Dims parameter{"parameter"};
  g.write("parameter_names", pnames, "sampled parameters (flight-file keys), column order",
          parameter);
  g.write("parameter_units", punits, "unit of each sampled parameter", parameter);
  g.write("parameter_distributions", dists, "distribution of each sampled parameter", parameter);
  std::vector<double> sampled;
  sampled.reserve(r.members.size() * uncertain.size());
  for (const MemberRecord& m : r.members)
    for (std::size_t q = 0; q < uncertain.size(); ++q)
      sampled.push_back(q < m.sampled.size() ? m.sampled[q] : std::nan(""));
  // Each column has the unit of its parameter: no single unit applies.
  g.write_2d("sampled", sampled, r.members.size(), uncertain.size(), "see parameter_units",
             "sampled value of each parameter [member][parameter]", {"member", "parameter"});
}

namespace {

void write_grid(const io::H5Location& g, const std::string& what, const std::string& long_name,
                const std::string& over, const GridStats& s, std::size_t n_pct,
                const std::string& units, bool min_max) {
  const io::Dims time{"time"};
  g.write(what + "_mean", s.mean, units, long_name + ": mean " + over, time);
  g.write(what + "_std", s.std, units, long_name + ": sample standard deviation (n - 1) " + over,
          time);
  std::vector<double> se(s.mean.size(), std::nan(""));
  for (std::size_t k = 0; k < se.size(); ++k)
    if (k < s.n.size() && s.n[k] >= 2) se[k] = s.std[k] / std::sqrt(static_cast<double>(s.n[k]));
  g.write(what + "_mean_mcse", se, units,
          long_name + ": Monte Carlo standard error of the mean, std / sqrt(n) (iid) " + over,
          time);
  if (min_max) {
    g.write(what + "_min", s.min, units, long_name + ": minimum " + over, time);
    g.write(what + "_max", s.max, units, long_name + ": maximum " + over, time);
  }
  std::vector<double> pm;
  pm.reserve(s.mean.size() * n_pct);
  for (std::size_t k = 0; k < s.mean.size(); ++k)
    for (std::size_t q = 0; q < n_pct; ++q) pm.push_back(s.percentiles[q][k]);
  g.write_2d(what + "_percentiles", pm, s.mean.size(), n_pct, units,
             long_name + ": percentiles " + over + " [time][percentile]", {"time", "percentile"},
             true);
  std::vector<double> pe;
  pe.reserve(s.mean.size() * n_pct);
  for (std::size_t k = 0; k < s.mean.size(); ++k)
    for (std::size_t q = 0; q < n_pct; ++q)
      pe.push_back(q < s.percentiles_mcse.size() && k < s.percentiles_mcse[q].size()
                       ? s.percentiles_mcse[q][k]
                       : std::nan(""));
  g.write_2d(what + "_percentiles_mcse", pe, s.mean.size(), n_pct, units,
             long_name + ": Monte Carlo standard error of each percentile (order-statistic 95 % "
                         "interval / (2 x 1.96); NaN: too few members) " +
                 over + " [time][percentile]",
             {"time", "percentile"}, true);
}

}  // namespace

const char* const kAloft = "over the kept members aloft";
const char* const kAllHeld =
    "over all kept members, those on the ground held at their landing altitude with vertical "
    "speed 0";

void write_time_coordinates(const io::H5Location& g, const std::vector<double>& grid_t_s,
                            const std::vector<double>& percentiles) {
  g.write_coordinate("time", grid_t_s, "s", "time since launch (each member's own launch)");
  g.attribute_of("time", "axis", "T");
  g.write_coordinate("percentile", percentiles, "%", "percentile");
}

void write_timeseries(const io::H5Location& g, const std::vector<double>& grid_t_s,
                      const std::vector<double>& percentiles, const EnsembleStatistics& s) {
  write_time_coordinates(g, grid_t_s, percentiles);
  g.write("t_s", grid_t_s, "s", "time since launch of each grid point (= time)", {"time"});
  g.write("percentiles", percentiles, "%",
          "percentiles of the *_percentiles columns (= percentile)", {"percentile"});
  write_grid(g, "altitude", "altitude", kAloft, s.altitude, percentiles.size(), "m", false);
  write_grid(g, "v_up", "vertical speed", kAloft, s.v_up, percentiles.size(), "m/s", false);
  write_grid(g, "altitude_all", "altitude", kAllHeld, s.altitude_all, percentiles.size(), "m",
             true);
  write_grid(g, "v_up_all", "vertical speed", kAllHeld, s.v_up_all, percentiles.size(), "m/s",
             true);
  for (const char* a : {"altitude_mean", "altitude_all_mean", "altitude_all_min",
                        "altitude_all_max", "altitude_percentiles", "altitude_all_percentiles"})
    g.attribute_of(a, "standard_name", "height_above_reference_ellipsoid");
  g.write("n_aloft", s.altitude.n, "1", "kept members still aloft at each grid point", {"time"});
  g.write("n_all", s.altitude_all.n, "1",
          "kept members aloft or on the ground (the *_all statistics) at each grid point",
          {"time"});
}

std::vector<double> cell_centres(const std::vector<double>& edges) {
  std::vector<double> c;
  for (std::size_t i = 0; i + 1 < edges.size(); ++i) c.push_back(0.5 * (edges[i] + edges[i + 1]));
  return c;
}

void write_landing(const io::H5Location& g, const LandingZone& z) {
  g.write_scalar("n", static_cast<double>(z.n), "1",
                 "non-failed members that ended on the ground (landed or cut down)");
  g.write_scalar("mean_lat_deg", z.mean_lat_deg, "degrees_north",
                 "mean landing point, latitude (WGS84)");
  g.write_scalar("mean_lon_deg", z.mean_lon_deg, "degrees_east",
                 "mean landing point, longitude (WGS84)");
  g.write_2d("covariance_km2", {z.cov_ee_km2, z.cov_en_km2, z.cov_en_km2, z.cov_nn_km2}, 2, 2,
             "km^2", "covariance of (east, north) in the azimuthal equidistant frame at the mean",
             {"axis", "axis2"});
  std::vector<double> ks, a, b, az;
  for (const Ellipse& e : z.ellipses) {
    ks.push_back(e.sigma);
    a.push_back(e.semi_major_km);
    b.push_back(e.semi_minor_km);
    az.push_back(e.azimuth_deg);
  }
  g.write_coordinate("ellipse", ks, "1", "k of the k-sigma ellipse (= ellipse_sigma)");
  const io::Dims ellipse{"ellipse"};
  g.write("ellipse_sigma", ks, "1", "k of the k-sigma ellipses (Mahalanobis distance)", ellipse);
  g.write("ellipse_semi_major_km", a, "km", "semi-major axis of each ellipse", ellipse);
  g.write("ellipse_semi_minor_km", b, "km", "semi-minor axis of each ellipse", ellipse);
  g.write("ellipse_azimuth_deg", az, "degree",
          "major-axis azimuth, clockwise from north, in [0, 180)", ellipse);
  g.write_scalar("cep50_km", z.cep50_km, "km", "median geodesic distance from the mean point");
  g.write_scalar("cep90_km", z.cep90_km, "km", "90th percentile distance from the mean point");
  // Monte Carlo errors (statistics_mcse.hpp): asymptotic, deterministic.
  const LandingErrors e = landing_errors(z);
  g.write_scalar("mean_east_km_mcse", e.mean_east_mcse_km, "km",
                 "Monte Carlo standard error of the mean point, east (s_e / sqrt(n))");
  g.write_scalar("mean_north_km_mcse", e.mean_north_mcse_km, "km",
                 "Monte Carlo standard error of the mean point, north (s_n / sqrt(n))");
  const char* const order =
      "order-statistic (binomial) 95 % interval of the distances from the mean point";
  g.write_scalar("cep50_km_mcse", e.cep50.mcse, "km",
                 std::string("Monte Carlo standard error of cep50_km: ") + order + " / (2 x 1.96)");
  g.write_scalar("cep90_km_mcse", e.cep90.mcse, "km",
                 std::string("Monte Carlo standard error of cep90_km: ") + order + " / (2 x 1.96)");
  g.write("cep_ci95_km", std::vector<double>{e.cep50.lo, e.cep50.hi, e.cep90.lo, e.cep90.hi},
          "km", std::string("cep50 low, high, cep90 low, high: the ") + order, {"cep_bound"});
  std::vector<double> ea, eb, eaz;
  for (const EllipseError& x : e.ellipses) {
    ea.push_back(x.semi_major_mcse_km);
    eb.push_back(x.semi_minor_mcse_km);
    eaz.push_back(x.azimuth_mcse_deg);
  }
  g.write("ellipse_semi_major_km_mcse", ea, "km",
          "Monte Carlo standard error of each semi-major axis (delta method, sample fourth "
          "moments)",
          ellipse);
  g.write("ellipse_semi_minor_km_mcse", eb, "km",
          "Monte Carlo standard error of each semi-minor axis (delta method, sample fourth "
          "moments)",
          ellipse);
  g.write("ellipse_azimuth_deg_mcse", eaz, "degree",
          "Monte Carlo standard error of the major-axis azimuth (delta method)", ellipse);
  g.write("east_km", z.east_km, "km", "each landing, east of the mean point", {"landing"});
  g.write("north_km", z.north_km, "km", "each landing, north of the mean point", {"landing"});
  g.write_scalar("cell_km", z.cell_km, "km", "probability grid cell size");
  g.write("grid_east_edges_km", z.east_edges_km, "km", "cell edges, east", {"grid_east_edge"});
  g.write("grid_north_edges_km", z.north_edges_km, "km", "cell edges, north", {"grid_north_edge"});
  const std::size_t ne = z.east_edges_km.empty() ? 0 : z.east_edges_km.size() - 1;
  const std::size_t nn = z.north_edges_km.empty() ? 0 : z.north_edges_km.size() - 1;
  g.write_coordinate("grid_north", cell_centres(z.north_edges_km), "km",
                     "probability cell centre, north of the mean point");
  g.write_coordinate("grid_east", cell_centres(z.east_edges_km), "km",
                     "probability cell centre, east of the mean point");
  g.write_2d("probability", z.probability, nn, ne, "1",
             "fraction of the landings in each cell [north][east]", {"grid_north", "grid_east"});
  g.write_2d("probability_mcse", e.probability_mcse, nn, ne, "1",
             "Monte Carlo standard error of each cell's fraction, sqrt(p (1 - p) / n)",
             {"grid_north", "grid_east"});
}

}  // namespace sabat::ensemble

namespace sabat::io {

void write_launch_site(const H5Location& g, const flight::FlightConfig& cfg) {
  g.write_scalar("latitude_deg", cfg.launch.latitude_deg, "degrees_north",
                 "launch-site latitude (WGS84)");
  g.write_scalar("longitude_deg", cfg.launch.longitude_deg, "degrees_east",
                 "launch-site longitude (WGS84)");
  g.write_scalar("elevation_m", cfg.launch.elevation_m, "m",
                 "launch-site altitude above mean sea level");
  g.write_scalar("time_unix", cfg.launch.time_unix, "seconds since 1970-01-01T00:00:00Z",
                 "launch time (UTC) of the flight configuration");
  g.attribute("time", iso8601(cfg.launch.time_unix));
}

}  // namespace sabat::io
