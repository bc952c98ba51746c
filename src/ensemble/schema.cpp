#include "sabat/ensemble/schema.hpp"

#include <cmath>
#include <string_view>

#include <fmt/format.h>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/io/hdf5.hpp"

namespace sabat::ensemble {

const MemberField* find_member_field(std::string_view name) {
  for (const MemberField& f : kMemberFields)
    if (name == f.name) return &f;
  return nullptr;
}

namespace {

using MR = MemberRecord;

std::string status_codes() {
  std::string out;
  for (const auto& e : flight::kFlightStatuses)
    out += fmt::format("{}{} {}", out.empty() ? "" : ", ", static_cast<int>(e.value), e.name);
  return out;
}

std::int64_t flag(bool b) {
  return b ? 1 : 0;
}
const MemberColumn kMemberColumns[] = {
    {"id", "1", "member id (RNG key)", [](const MR& m) -> std::int64_t { return m.id; }},
    {"sounding_index", "1", "index into /soundings of the member's date (-1: none)",
     [](const MR& m) -> std::int64_t { return m.date_index; }},
    {"kept", "1", "1 when the member enters the statistics",
     [](const MR& m) { return flag(m.kept); }},
    {"failed", "1", "1 for input or numerical failure", [](const MR& m) { return flag(m.failed); }},
    {"rejected", "1",
     "1 when the member flew but its launch C_d left statistics.launch_cd_min/max (the message "
     "says why); not kept, not failed",
     [](const MR& m) { return flag(m.rejected); }},
    {"status_code", "1", status_code_long_name(),
     [](const MR& m) { return static_cast<std::int64_t>(m.summary.status); }},
    {"status", "1", "how the flight ended", nullptr,
     [](const MR& m) { return std::string(flight::to_string(m.summary.status)); }},
    {"message", "1", "status message (failure reason)", nullptr,
     [](const MR& m) { return m.summary.message; }},
    {"steps", "1", "accepted integrator steps",
     [](const MR& m) { return static_cast<std::int64_t>(m.summary.steps); }},
    {"rhs_evaluations", "1", "right-hand-side evaluations of the flight",
     [](const MR& m) { return static_cast<std::int64_t>(m.summary.rhs_evaluations); }},
};

// The sampled parameters: their names, units and distributions along
// `parameter`, the values [member][parameter].
void write_sampled(const io::H5Location& g, const EnsembleRun& r,
                   const std::vector<UncertainParameter>& uncertain) {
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

}  // namespace

const char* status_code_long_name() {
  static const std::string text = status_codes();
  return text.c_str();
}

std::span<const MemberColumn> member_columns() {
  return kMemberColumns;
}

void write_members(const io::H5Location& g, const EnsembleRun& r,
                   const std::vector<UncertainParameter>& uncertain) {
  const io::Dims member{"member"};
  std::vector<std::int64_t> id;
  for (const MemberRecord& m : r.members) id.push_back(m.id);
  g.write_int_coordinate("member", id, "1", "member id (RNG key; = id)");
  for (const MemberColumn& c : kMemberColumns) {
    if (c.integer != nullptr) {
      std::vector<std::int64_t> v;
      v.reserve(r.members.size());
      for (const MemberRecord& m : r.members) v.push_back(c.integer(m));
      g.write(c.name, v, c.units, c.long_name, member);
    } else {
      std::vector<std::string> v;
      v.reserve(r.members.size());
      for (const MemberRecord& m : r.members) v.push_back(c.text(m));
      g.write(c.name, v, c.long_name, member);
    }
  }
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
  write_sampled(g, r, uncertain);
}

std::string grid_dataset_name(const SeriesColumn& c, const GridMembers& m,
                              const GridStatistic& st) {
  return std::string(c.name) + m.suffix + "_" + st.name;
}

std::string grid_long_name(const SeriesColumn& c, const GridMembers& m, const GridStatistic& st) {
  return std::string(c.long_name) + ": " + st.phrase + " " + m.over;
}

std::vector<double> grid_values(const GridStats& s, GridStat stat, std::size_t n_pct) {
  const std::size_t nt = s.mean.size();
  switch (stat) {
    case GridStat::Mean:
      return s.mean;
    case GridStat::Std:
      return s.std;
    case GridStat::MeanMcse: {
      std::vector<double> se(nt, std::nan(""));
      for (std::size_t k = 0; k < nt; ++k)
        if (k < s.n.size() && s.n[k] >= 2)
          se[k] = s.std[k] / std::sqrt(static_cast<double>(s.n[k]));
      return se;
    }
    case GridStat::Min:
      return s.min;
    case GridStat::Max:
      return s.max;
    case GridStat::Percentiles: {
      std::vector<double> pm;
      pm.reserve(nt * n_pct);
      for (std::size_t k = 0; k < nt; ++k)
        for (std::size_t q = 0; q < n_pct; ++q) pm.push_back(s.percentiles[q][k]);
      return pm;
    }
    case GridStat::PercentilesMcse: {
      std::vector<double> pe;
      pe.reserve(nt * n_pct);
      for (std::size_t k = 0; k < nt; ++k)
        for (std::size_t q = 0; q < n_pct; ++q)
          pe.push_back(q < s.percentiles_mcse.size() && k < s.percentiles_mcse[q].size()
                           ? s.percentiles_mcse[q][k]
                           : std::nan(""));
      return pe;
    }
  }
  return {};
}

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
  const std::size_t n_pct = percentiles.size();
  for (std::size_t k = 0; k < std::size(kGridMembers); ++k) {
    const GridMembers& set = kGridMembers[k];
    for (const GridSeries& gs : kGridSeries) {
      const SeriesColumn& c = series_column(gs.series);
      const GridStats& st = s.*(gs.stats[k]);
      for (const GridStatistic& x : kGridStatistics) {
        if (x.held_only && !set.held) continue;
        const std::string name = grid_dataset_name(c, set, x);
        const std::vector<double> v = grid_values(st, x.stat, n_pct);
        if (x.percentile)
          g.write_2d(name, v, st.mean.size(), n_pct, c.units,
                     grid_long_name(c, set, x) + " [time][percentile]", {"time", "percentile"},
                     true);
        else
          g.write(name, v, c.units, grid_long_name(c, set, x), {"time"});
      }
    }
  }
  for (std::size_t k = 0; k < std::size(kGridMembers); ++k)
    for (const GridSeries& gs : kGridSeries) {
      const SeriesColumn& c = series_column(gs.series);
      if (*c.standard_name == '\0') continue;
      for (const GridStatistic& x : kGridStatistics)
        if (x.value && !(x.held_only && !kGridMembers[k].held))
          g.attribute_of(grid_dataset_name(c, kGridMembers[k], x), "standard_name",
                         c.standard_name);
    }
  // The counts: members with a value, of the first grid series.
  for (std::size_t k = 0; k < std::size(kGridMembers); ++k)
    g.write(kGridMembers[k].count_name, (s.*(kGridSeries[0].stats[k])).n, "1",
            std::string(kGridMembers[k].count_long_name) + " at each grid point", {"time"});
}

std::vector<double> cell_centres(const std::vector<double>& edges) {
  std::vector<double> c;
  for (std::size_t i = 0; i + 1 < edges.size(); ++i) c.push_back(0.5 * (edges[i] + edges[i + 1]));
  return c;
}

namespace {

using SS = ScalarStats;
using SE = ScalarErrors;
const DistributionDataset kDistributionDatasets[] = {
    {"n", true, "kept members with a value",
     [](const SS& st, const SE&) { return static_cast<double>(st.n); }},
    {"mean", false, "mean of {key}", [](const SS& st, const SE&) { return st.mean; }},
    {"std", false, "sample standard deviation (n - 1) of {key}",
     [](const SS& st, const SE&) { return st.std; }},
    {"min", false, "minimum of {key}", [](const SS& st, const SE&) { return st.min; }},
    {"max", false, "maximum of {key}", [](const SS& st, const SE&) { return st.max; }},
    {"percentiles", false, "{key} at /distributions/percentiles", nullptr,
     [](const SS& st, const SE&) -> const std::vector<double>& { return st.percentiles; }},
    // Monte Carlo errors (statistics_mcse.hpp, docs/output-ensemble.md).
    {"mean_mcse", false, "Monte Carlo standard error of mean ({method})",
     [](const SS&, const SE& e) { return e.mean_mcse; }},
    {"std_mcse", false, "Monte Carlo standard error of std (delta method, sample fourth moment)",
     [](const SS&, const SE& e) { return e.std_mcse; }},
    {"percentiles_mcse", false,
     "Monte Carlo standard error of each percentile: order-statistic (binomial) 95 % interval / "
     "(2 x 1.96); NaN: too few members",
     nullptr,
     [](const SS&, const SE& e) -> const std::vector<double>& { return e.percentiles_mcse; }},
    {"percentiles_ci95_low", false, "low end of each percentile's order-statistic 95 % interval",
     nullptr,
     [](const SS&, const SE& e) -> const std::vector<double>& { return e.percentiles_lo; }},
    {"percentiles_ci95_high", false, "high end of each percentile's order-statistic 95 % interval",
     nullptr,
     [](const SS&, const SE& e) -> const std::vector<double>& { return e.percentiles_hi; }},
    {"mean_cv", false, "control-variate mean (the sampled parameters as controls); NaN: {cv_note}",
     [](const SS&, const SE& e) { return e.cv.mean; }},
    {"mean_cv_mcse", false, "Monte Carlo standard error of mean_cv (regression residuals)",
     [](const SS&, const SE& e) { return e.cv.mcse; }},
    {"cv_variance_ratio", true,
     "residual variance of the control-variate fit / the variance behind mean_mcse (< 1: the "
     "gain)",
     [](const SS&, const SE& e) { return e.cv.variance_ratio; }},
};

std::string mean_mcse_method(const ScalarErrors& e) {
  return e.mean_replicates   ? "sobol replicates, the spread of the replicate means"
         : e.mean_stratified ? "stratified by weather draw, sum n_g s_g^2 / n^2"
                             : "iid, s / sqrt(n)";
}

// One scalar output's distribution over the kept members, with its Monte Carlo errors.
void write_distribution(const io::H5Location& g, const std::string& key, const ScalarStats& st,
                        const ScalarErrors& e, const std::vector<double>& pct) {
  const MemberField* field = find_member_field(key);
  const std::string units = field != nullptr ? field->units : "1";
  const std::string method = mean_mcse_method(e);
  const std::string note = e.cv_note.empty() ? std::string("not applicable") : e.cv_note;
  io::H5Group h = g.group(key);
  h.write_coordinate("percentile", pct, "%", "percentile");
  for (const DistributionDataset& d : kDistributionDatasets) {
    const std::string u = d.dimensionless ? "1" : units;
    const std::string ln = fmt::format(fmt::runtime(d.long_name), fmt::arg("key", key),
                                       fmt::arg("method", method), fmt::arg("cv_note", note));
    if (d.scalar != nullptr)
      h.write_scalar(d.name, d.scalar(st, e), u, ln);
    else
      h.write(d.name, d.values(st, e), u, ln, {"percentile"});
  }
  h.attribute("long_name", field != nullptr ? std::string(field->long_name) : key);
}

}  // namespace

std::span<const DistributionDataset> distribution_datasets() {
  return kDistributionDatasets;
}

void write_distributions(const io::H5Location& g, const EnsembleStatistics& s,
                         const std::vector<double>& pct) {
  g.write_coordinate("percentile", pct, "%", "percentile");
  g.write("percentiles", pct, "%", "percentiles of each /distributions/<key>/percentiles",
          {"percentile"});
  for (std::size_t k = 0; k < s.scalar_names.size(); ++k)
    write_distribution(g, s.scalar_names[k], s.scalars[k], s.scalar_errors[k], pct);
}

namespace {

using LV = LandingView;
template <class T, class F>
std::vector<double> each(const std::vector<T>& xs, F f) {
  std::vector<double> v;
  v.reserve(xs.size());
  for (const T& x : xs) v.push_back(f(x));
  return v;
}

const LandingDataset kLandingDatasets[] = {
    {"n", "1", "non-failed members that ended on the ground (landed or cut down)", "",
     [](const LV& l) { return static_cast<double>(l.zone.n); }},
    {"mean_lat_deg", "degrees_north", "mean landing point, latitude (WGS84)", "",
     [](const LV& l) { return l.zone.mean_lat_deg; }},
    {"mean_lon_deg", "degrees_east", "mean landing point, longitude (WGS84)", "",
     [](const LV& l) { return l.zone.mean_lon_deg; }},
    {"covariance_km2", "km^2",
     "covariance of (east, north) in the azimuthal equidistant frame at the mean", "axis, axis2",
     nullptr,
     [](const LV& l) {
       const LandingZone& z = l.zone;
       return std::vector<double>{z.cov_ee_km2, z.cov_en_km2, z.cov_en_km2, z.cov_nn_km2};
     }},
    {"ellipse", "1", "k of the k-sigma ellipse (= ellipse_sigma)", "ellipse", nullptr,
     [](const LV& l) { return each(l.zone.ellipses, [](const Ellipse& e) { return e.sigma; }); },
     true},
    {"ellipse_sigma", "1", "k of the k-sigma ellipses (Mahalanobis distance)", "ellipse", nullptr,
     [](const LV& l) { return each(l.zone.ellipses, [](const Ellipse& e) { return e.sigma; }); }},
    {"ellipse_semi_major_km", "km", "semi-major axis of each ellipse", "ellipse", nullptr,
     [](const LV& l) {
       return each(l.zone.ellipses, [](const Ellipse& e) { return e.semi_major_km; });
     }},
    {"ellipse_semi_minor_km", "km", "semi-minor axis of each ellipse", "ellipse", nullptr,
     [](const LV& l) {
       return each(l.zone.ellipses, [](const Ellipse& e) { return e.semi_minor_km; });
     }},
    {"ellipse_azimuth_deg", "degree", "major-axis azimuth, clockwise from north, in [0, 180)",
     "ellipse", nullptr,
     [](const LV& l) {
       return each(l.zone.ellipses, [](const Ellipse& e) { return e.azimuth_deg; });
     }},
    {"cep50_km", "km", "median geodesic distance from the mean point", "",
     [](const LV& l) { return l.zone.cep50_km; }},
    {"cep90_km", "km", "90th percentile distance from the mean point", "",
     [](const LV& l) { return l.zone.cep90_km; }},
    // Monte Carlo errors (statistics_mcse.hpp): asymptotic, deterministic.
    {"mean_east_km_mcse", "km",
     "Monte Carlo standard error of the mean point, east (s_e / sqrt(n))", "",
     [](const LV& l) { return l.errors.mean_east_mcse_km; }},
    {"mean_north_km_mcse", "km",
     "Monte Carlo standard error of the mean point, north (s_n / sqrt(n))", "",
     [](const LV& l) { return l.errors.mean_north_mcse_km; }},
    {"cep50_km_mcse", "km",
     "Monte Carlo standard error of cep50_km: order-statistic (binomial) 95 % interval of the "
     "distances from the mean point / (2 x 1.96)",
     "", [](const LV& l) { return l.errors.cep50.mcse; }},
    {"cep90_km_mcse", "km",
     "Monte Carlo standard error of cep90_km: order-statistic (binomial) 95 % interval of the "
     "distances from the mean point / (2 x 1.96)",
     "", [](const LV& l) { return l.errors.cep90.mcse; }},
    {"cep_ci95_km", "km",
     "cep50 low, high, cep90 low, high: the order-statistic (binomial) 95 % interval of the "
     "distances from the mean point",
     "cep_bound", nullptr,
     [](const LV& l) {
       const LandingErrors& e = l.errors;
       return std::vector<double>{e.cep50.lo, e.cep50.hi, e.cep90.lo, e.cep90.hi};
     }},
    {"ellipse_semi_major_km_mcse", "km",
     "Monte Carlo standard error of each semi-major axis (delta method, sample fourth moments)",
     "ellipse", nullptr,
     [](const LV& l) {
       return each(l.errors.ellipses, [](const EllipseError& e) { return e.semi_major_mcse_km; });
     }},
    {"ellipse_semi_minor_km_mcse", "km",
     "Monte Carlo standard error of each semi-minor axis (delta method, sample fourth moments)",
     "ellipse", nullptr,
     [](const LV& l) {
       return each(l.errors.ellipses, [](const EllipseError& e) { return e.semi_minor_mcse_km; });
     }},
    {"ellipse_azimuth_deg_mcse", "degree",
     "Monte Carlo standard error of the major-axis azimuth (delta method)", "ellipse", nullptr,
     [](const LV& l) {
       return each(l.errors.ellipses, [](const EllipseError& e) { return e.azimuth_mcse_deg; });
     }},
    {"east_km", "km", "each landing, east of the mean point", "landing", nullptr,
     [](const LV& l) { return l.zone.east_km; }},
    {"north_km", "km", "each landing, north of the mean point", "landing", nullptr,
     [](const LV& l) { return l.zone.north_km; }},
    {"cell_km", "km", "probability grid cell size", "", [](const LV& l) { return l.zone.cell_km; }},
    {"grid_east_edges_km", "km", "cell edges, east", "grid_east_edge", nullptr,
     [](const LV& l) { return l.zone.east_edges_km; }},
    {"grid_north_edges_km", "km", "cell edges, north", "grid_north_edge", nullptr,
     [](const LV& l) { return l.zone.north_edges_km; }},
    {"grid_north", "km", "probability cell centre, north of the mean point", "grid_north", nullptr,
     [](const LV& l) { return cell_centres(l.zone.north_edges_km); }, true},
    {"grid_east", "km", "probability cell centre, east of the mean point", "grid_east", nullptr,
     [](const LV& l) { return cell_centres(l.zone.east_edges_km); }, true},
    {"probability", "1", "fraction of the landings in each cell [north][east]",
     "grid_north, grid_east", nullptr, [](const LV& l) { return l.zone.probability; }},
    {"probability_mcse", "1",
     "Monte Carlo standard error of each cell's fraction, sqrt(p (1 - p) / n)",
     "grid_north, grid_east", nullptr, [](const LV& l) { return l.errors.probability_mcse; }},
};

}  // namespace

std::span<const LandingDataset> landing_datasets() {
  return kLandingDatasets;
}

std::vector<std::string> landing_dims(const LandingDataset& d) {
  std::string_view dims = d.dims;
  io::Dims out;
  while (!dims.empty()) {
    const std::size_t comma = dims.find(',');
    out.emplace_back(dims.substr(0, comma));
    dims = comma == std::string_view::npos ? std::string_view() : dims.substr(comma + 2);
  }
  return out;
}

std::size_t landing_dim_size(std::string_view dim, const LandingZone& z) {
  const auto cells = [](const std::vector<double>& edges) {
    return edges.empty() ? std::size_t{0} : edges.size() - 1;
  };
  if (dim == "grid_north") return cells(z.north_edges_km);
  if (dim == "grid_east") return cells(z.east_edges_km);
  return 2;  // axis, axis2: east, north
}

void write_landing(const io::H5Location& g, const LandingZone& z) {
  const LandingErrors e = landing_errors(z);
  const LandingView view{z, e};
  for (const LandingDataset& d : kLandingDatasets) {
    if (d.scalar != nullptr) {
      g.write_scalar(d.name, d.scalar(view), d.units, d.long_name);
      continue;
    }
    const io::Dims dims = landing_dims(d);
    if (d.coordinate)
      g.write_coordinate(d.name, d.values(view), d.units, d.long_name);
    else if (dims.size() == 2)
      g.write_2d(d.name, d.values(view), landing_dim_size(dims[0], z), landing_dim_size(dims[1], z),
                 d.units, d.long_name, dims);
    else
      g.write(d.name, d.values(view), d.units, d.long_name, dims);
  }
}

void write_tracks(const io::H5Location& g, const EnsembleRun& r,
                  const std::vector<double>& track_t_s) {
  std::vector<std::int64_t> ids;
  for (const MemberRecord& m : r.members) ids.push_back(m.id);
  g.write_int_coordinate("member", ids, "1", "member id (RNG key)");
  g.write_coordinate("time", track_t_s, "s", "time since launch (each member's own launch)");
  g.attribute_of("time", "axis", "T");
  g.write("t_s", track_t_s, "s", "time since launch of each track point (= time)", {"time"});
  const bool compress = !r.members.empty();
  for (const SeriesColumn& c : kSeriesColumns)
    if (!c.on_grid)
      g.write_2d(c.name, series_doubles(r, c.series), r.members.size(), r.n_track, c.units,
                 c.long_name, {"member", "time"}, compress);
  for (const SeriesColumn& c : kSeriesColumns)
    if (!c.on_grid && *c.standard_name != '\0')
      g.attribute_of(c.name, "standard_name", c.standard_name);
}

namespace {

std::string members_markdown() {
  std::string out = "| dataset | dims | units | meaning |\n|---|---|---|---|\n";
  out += "| `member` | member | 1 | coordinate variable: the member ids (= `id`) |\n";
  for (const MemberColumn& c : kMemberColumns)
    out += fmt::format("| `{}` | member | {} | {}: {} |\n", c.name, c.units,
                       c.integer != nullptr ? "int64" : "string", c.long_name);
  for (const MemberField& f : kMemberFields)
    out += fmt::format("| `{}` | member | {} | {} |\n", f.name, f.units, f.long_name);
  return out;
}

std::string timeseries_markdown() {
  std::string out = "| dataset | dims | units | meaning |\n|---|---|---|---|\n";
  out +=
      "| `time` | time | s | coordinate variable: time since each member's launch, 0, step, "
      "..., duration (`axis = \"T\"`) |\n"
      "| `percentile` | percentile | % | coordinate variable: the percentiles of the "
      "`*_percentiles` columns |\n"
      "| `t_s`, `percentiles` | time, percentile | s, % | the same values under their "
      "format-2 names |\n";
  for (std::size_t k = 0; k < std::size(kGridMembers); ++k) {
    const GridMembers& set = kGridMembers[k];
    for (const GridSeries& gs : kGridSeries) {
      const SeriesColumn& c = series_column(gs.series);
      for (const GridStatistic& x : kGridStatistics) {
        if (x.held_only && !set.held) continue;
        const bool standard = x.value && *c.standard_name != '\0';
        out += fmt::format(
            "| `{}` | {} | {} | {}{}{} |\n", grid_dataset_name(c, set, x),
            x.percentile ? "time, percentile" : "time", c.units, grid_long_name(c, set, x),
            x.percentile ? "; chunked, deflate-compressed" : "",
            standard ? fmt::format("; `standard_name = \"{}\"`", c.standard_name) : std::string());
      }
    }
    out += fmt::format("| `{}` | time | 1 | {} at each grid point |\n", set.count_name,
                       set.count_long_name);
  }
  return out;
}

// The window file's /timeseries: the kGridStatistics marked for it, stacked over the candidates.
std::string window_timeseries_markdown() {
  std::string out = "| dataset | dims | units | meaning |\n|---|---|---|---|\n";
  out +=
      "| `candidate`, `time`, `percentile` | candidate, time, percentile | 1, s, % | "
      "coordinate variables |\n"
      "| `launch_time_unix` | candidate | seconds since 1970-01-01T00:00:00Z | candidate "
      "launch time (UTC) |\n";
  for (std::size_t k = 0; k < std::size(kGridMembers); ++k) {
    const GridMembers& set = kGridMembers[k];
    for (const GridSeries& gs : kGridSeries) {
      const SeriesColumn& c = series_column(gs.series);
      for (const GridStatistic& x : kGridStatistics) {
        if (!x.window || (x.held_only && !set.held)) continue;
        out += fmt::format("| `{}` | {} | {} | {} |\n", grid_dataset_name(c, set, x),
                           x.percentile ? "candidate, time, percentile" : "candidate, time",
                           c.units, grid_long_name(c, set, x));
      }
    }
    out +=
        fmt::format("| `{}` | candidate, time | 1 | {} |\n", set.count_name, set.count_long_name);
  }
  return out;
}

std::string distributions_markdown() {
  std::string out = "| dataset | dims | units | meaning |\n|---|---|---|---|\n";
  out += "| `percentile` | percentile | % | coordinate variable: the percentiles |\n";
  for (const DistributionDataset& d : kDistributionDatasets)
    out += fmt::format("| `{}` | {} | {} | {} |\n", d.name, d.scalar != nullptr ? "" : "percentile",
                       d.dimensionless ? "1" : "the key's",
                       fmt::format(fmt::runtime(d.long_name), fmt::arg("key", "`<key>`"),
                                   fmt::arg("method", "iid, stratified or sobol replicates"),
                                   fmt::arg("cv_note", "why not applicable")));
  return out;
}

std::string landing_markdown() {
  std::string out = "| dataset | dims | units | meaning |\n|---|---|---|---|\n";
  for (const LandingDataset& d : kLandingDatasets)
    out += fmt::format("| `{}` | {} | {} | {}{} |\n", d.name, d.dims, d.units,
                       d.coordinate ? "coordinate variable: " : "", d.long_name);
  return out;
}

std::string tracks_markdown() {
  std::string out = "| dataset | dims | units | meaning |\n|---|---|---|---|\n";
  out +=
      "| `member` | member | 1 | coordinate variable: member id (RNG key) |\n"
      "| `time` | time | s | coordinate variable: time since each member's launch, every "
      "`track_step_s` (`axis = \"T\"`) |\n"
      "| `t_s` | time | s | the same values (= `time`) |\n";
  for (const SeriesColumn& c : kSeriesColumns)
    if (!c.on_grid)
      out += fmt::format(
          "| `{}` | member, time | {} | {}; chunked, deflate-compressed; "
          "`standard_name = \"{}\"` |\n",
          c.name, c.units, c.long_name, c.standard_name);
  return out;
}

}  // namespace

std::string datasets_markdown(std::string_view table) {
  if (table == "members") return members_markdown();
  if (table == "timeseries") return timeseries_markdown();
  if (table == "distributions") return distributions_markdown();
  if (table == "window_timeseries") return window_timeseries_markdown();
  if (table == "landing") return landing_markdown();
  if (table == "tracks") return tracks_markdown();
  throw InputError(
      fmt::format("no dataset table '{}' (members, timeseries, distributions, landing, tracks, "
                  "window_timeseries)",
                  table));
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
