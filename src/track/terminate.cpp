#include "sabat/track/terminate.hpp"

#include "sabat/io/hdf5.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <tuple>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/ensemble/statistics.hpp"
#include "sabat/geo/gshhg.hpp"
#include "sabat/geo/polygon.hpp"

namespace sabat::track {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kEarthRadiusKm = 6371.0088;
// sqrt of the chi^2 quantile of 2 degrees of freedom at 0.9: -2 ln(0.1).
const double kEllipse90 = std::sqrt(-2.0 * std::log(0.1));
// 97.5 % quantile of the standard normal (the 95 % interval).
constexpr double kZ95 = 1.959963984540054;

// Wilson score interval (Wilson 1927, JASA 22:209) of a weighted proportion
// p with the effective sample size n (Kish 1965) in place of the count.
std::pair<double, double> wilson(double p, double n) {
  if (!(n > 0.0) || !std::isfinite(p)) return {kNoValue, kNoValue};
  p = std::clamp(p, 0.0, 1.0);  // a sum of weights may exceed 1 by rounding
  const double z2 = kZ95 * kZ95, d = 1.0 + z2 / n;
  const double c = (p + z2 / (2.0 * n)) / d;
  const double h = kZ95 * std::sqrt(std::max(0.0, p * (1.0 - p) / n + z2 / (4.0 * n * n))) / d;
  // (the interval holds p: at p = 0 or 1 c - h or c + h is p up to rounding)
  return {std::clamp(c - h, 0.0, p), std::clamp(c + h, p, 1.0)};
}
}  // namespace

void TerminateOptions::validate() const {
  if (!(every_s > 0.0)) throw InputError(fmt::format("--every-min: must be > 0 ({} s)", every_s));
  if (!(horizon_s >= 0.0))
    throw InputError(fmt::format("--horizon-h: must be >= 0 ({} s)", horizon_s));
  if (!(max_risk >= 0.0 && max_risk <= 1.0))
    throw InputError(fmt::format("--max-risk {}: must be in [0, 1]", max_risk));
  for (const auto& [lat, lon] : recovery_points)
    if (!(lat >= -90.0 && lat <= 90.0 && std::isfinite(lon)))
      throw InputError(
          fmt::format("recovery point {}, {}: latitude must be in [-90, 90]", lat, lon));
}

// Long function: a linear sequence: areas read, each cut-down time's landing cloud and its risks.
TerminatePlan plan_termination(const TrackResult& tr, const TerminateOptions& o) {
  o.validate();
  TerminatePlan plan;
  plan.max_risk = o.max_risk;
  std::vector<geo::Area> recovery, forbidden;
  for (const auto& f : o.recovery) recovery.push_back(geo::read_geojson_file(f));
  for (const auto& f : o.forbidden) forbidden.push_back(geo::read_geojson_file(f));
  std::unique_ptr<geo::Shoreline> shore;
  if (!o.shoreline.empty()) shore = std::make_unique<geo::Shoreline>(o.shoreline);
  const double duration = tr.prepared.config.duration_s;
  const double t_now = tr.now_unix - tr.launch_time_unix;
  const std::size_t n = tr.particles.size();
  double sw2 = 0.0;
  for (const double w : tr.weight) sw2 += w * w;
  plan.ess = sw2 > 0.0 ? 1.0 / sw2 : kNoValue;
  for (double tc = t_now; tc <= std::min(duration, t_now + o.horizon_s) + 1e-9; tc += o.every_s) {
    // Time to land after the cut: a parachute from 40 km takes well under 2 h.
    const ensemble::EnsembleRun run = fly_particles(tr, tc + 7200.0, tc, o.threads);
    plan.flights += static_cast<int>(n);
    CutCandidate c;
    c.t_s = tc;
    c.t_unix = tr.launch_time_unix + tc;
    std::vector<double> lat(n, kNoValue), lon(n, kNoValue), dist(n, kNoValue);
    double pl = 0, ps = 0, po = 0, pf = 0, risk = 0;
    for (std::size_t j = 0; j < n; ++j) {
      const ensemble::MemberRecord& m = run.members[j];
      const double w = tr.weight[j];
      const bool landed = !m.failed && std::isfinite(m.summary.landing_lat_deg);
      bool bad = !landed;
      if (landed) {
        lat[j] = m.summary.landing_lat_deg;
        lon[j] = m.summary.landing_lon_deg;
        pl += w;
        const bool sea = shore && shore->level(lat[j], lon[j]) == 0;
        bool in_rec = recovery.empty();
        for (const geo::Area& a : recovery) in_rec = in_rec || a.contains(lat[j], lon[j]);
        bool in_forb = false;
        for (const geo::Area& a : forbidden) in_forb = in_forb || a.contains(lat[j], lon[j]);
        ps += sea ? w : 0.0;
        po += in_rec ? 0.0 : w;
        pf += in_forb ? w : 0.0;
        bad = sea || !in_rec || in_forb;
        for (const auto& [rl, rn] : o.recovery_points) {
          const double d = ensemble::geodesic_distance_km(lat[j], lon[j], rl, rn);
          dist[j] = std::isfinite(dist[j]) ? std::min(dist[j], d) : d;
        }
      }
      risk += bad ? w : 0.0;
    }
    c.p_landed = pl;
    c.p_sea = shore ? ps : kNoValue;
    c.p_outside_recovery = recovery.empty() ? kNoValue : po;
    c.p_forbidden = forbidden.empty() ? kNoValue : pf;
    c.risk = risk;
    std::tie(c.risk_lo, c.risk_hi) = wilson(risk, plan.ess);
    position_summary(lat, lon, tr.weight, c.landing);
    if (!o.recovery_points.empty()) c.distance_km = weighted_summary(dist, tr.weight).mean;
    // The weighted covariance of the landing points on the local plane.
    if (std::isfinite(c.landing.lat_deg)) {
      double sw = 0, sxx = 0, syy = 0, sxy = 0;
      const double cl = std::cos(c.landing.lat_deg * kDeg);
      for (std::size_t j = 0; j < n; ++j) {
        if (!std::isfinite(lat[j])) continue;
        double dl = lon[j] - c.landing.lon_deg;
        if (dl > 180) dl -= 360;
        if (dl < -180) dl += 360;
        const double x = dl * kDeg * cl * kEarthRadiusKm,
                     y = (lat[j] - c.landing.lat_deg) * kDeg * kEarthRadiusKm;
        const double w = tr.weight[j];
        sw += w;
        sxx += w * x * x;
        syy += w * y * y;
        sxy += w * x * y;
      }
      sxx /= sw;
      syy /= sw;
      sxy /= sw;
      const double tr2 = 0.5 * (sxx + syy),
                   det = std::sqrt(std::max(0.0, 0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy));
      c.major_km = kEllipse90 * std::sqrt(std::max(0.0, tr2 + det));
      c.minor_km = kEllipse90 * std::sqrt(std::max(0.0, tr2 - det));
      // Azimuth of the major axis, clockwise from north.
      const double ang = 0.5 * std::atan2(2.0 * sxy, sxx - syy);  // from east, counter-clockwise
      c.azimuth_deg = std::fmod(90.0 - ang / kDeg + 360.0, 180.0);
    }
    plan.candidates.push_back(c);
  }
  plan.ranked.resize(plan.candidates.size());
  std::iota(plan.ranked.begin(), plan.ranked.end(), std::size_t{0});
  std::stable_sort(plan.ranked.begin(), plan.ranked.end(), [&](std::size_t a, std::size_t b) {
    const CutCandidate &x = plan.candidates[a], &y = plan.candidates[b];
    if (x.risk != y.risk) return x.risk < y.risk;
    const double dx = std::isfinite(x.distance_km) ? x.distance_km : 0.0;
    const double dy = std::isfinite(y.distance_km) ? y.distance_km : 0.0;
    return dx < dy;
  });
  for (std::size_t k = 0; k < plan.candidates.size(); ++k)
    if (plan.candidates[k].risk <= o.max_risk) plan.last_safe = static_cast<std::ptrdiff_t>(k);
  return plan;
}

std::string terminate_table(const TerminatePlan& p) {
  auto pct = [](double v) {
    return std::isfinite(v) ? fmt::format("{:.0f} %", 100.0 * v) : std::string("-");
  };
  std::string s = fmt::format(
      "{:>4} {:<22} {:>7} {:>7} {:>8} {:>9} {:>7} {:>9} {:>10} {:>8} {:>8}\n", "rank", "cut-down",
      "risk", "at sea", "outside", "forbidden", "landed", "lat", "lon", "r90 km", "dist km");
  for (std::size_t r = 0; r < p.ranked.size(); ++r) {
    const CutCandidate& c = p.candidates[p.ranked[r]];
    s += fmt::format(
        "{:>4} {:<22} {:>7} {:>7} {:>8} {:>9} {:>7} {:>9.4f} {:>10.4f} {:>8.1f} {:>8.1f}\n", r + 1,
        iso8601(c.t_unix), pct(c.risk), pct(c.p_sea), pct(c.p_outside_recovery), pct(c.p_forbidden),
        pct(c.p_landed), c.landing.lat_deg, c.landing.lon_deg, c.landing.r90_km, c.distance_km);
  }
  if (p.last_safe >= 0)
    s += fmt::format("last cut-down with risk <= {:.0f} %: {}\n", 100.0 * p.max_risk,
                     iso8601(p.candidates[static_cast<std::size_t>(p.last_safe)].t_unix));
  else
    s += fmt::format("no candidate keeps the risk at or below {:.0f} %\n", 100.0 * p.max_risk);
  return s;
}

void write_terminate_group(const io::H5Location& parent, const TerminatePlan& p) {
  io::H5Group g = parent.group("terminate");
  g.attribute("max_risk", p.max_risk);
  g.attribute("last_safe_index", static_cast<std::int64_t>(p.last_safe));
  g.attribute("last_safe_time",
              p.last_safe >= 0 ? iso8601(p.candidates[static_cast<std::size_t>(p.last_safe)].t_unix)
                               : std::string());
  g.attribute("interval", std::string("95 % Wilson score interval with n = effective sample size"));
  g.write_scalar("max_risk", p.max_risk, "1", "risk threshold of the last safe cut-down");
  g.write_scalar("effective_sample_size", p.ess, "1", "1 / sum w^2 of the particle weights");
  std::vector<double> tu, ts, risk, lo, hi, pl, psea, pout, pforb, lat, lon, r50, r90, dist, maj,
      mnr, az;
  std::vector<std::string> iso;
  for (const CutCandidate& c : p.candidates) {
    tu.push_back(c.t_unix);
    ts.push_back(c.t_s);
    iso.push_back(iso8601(c.t_unix));
    risk.push_back(c.risk);
    lo.push_back(c.risk_lo);
    hi.push_back(c.risk_hi);
    pl.push_back(c.p_landed);
    psea.push_back(c.p_sea);
    pout.push_back(c.p_outside_recovery);
    pforb.push_back(c.p_forbidden);
    lat.push_back(c.landing.lat_deg);
    lon.push_back(c.landing.lon_deg);
    r50.push_back(c.landing.r50_km);
    r90.push_back(c.landing.r90_km);
    dist.push_back(c.distance_km);
    maj.push_back(c.major_km);
    mnr.push_back(c.minor_km);
    az.push_back(c.azimuth_deg);
  }
  std::vector<std::int64_t> rank(p.candidates.size()), ranked;
  for (std::size_t r = 0; r < p.ranked.size(); ++r) {
    rank[p.ranked[r]] = static_cast<std::int64_t>(r + 1);
    ranked.push_back(static_cast<std::int64_t>(p.ranked[r]));
  }
  const io::Dims d{"candidate"};
  g.write("cutdown_time_unix", tu, "s", "candidate cut-down time (time order)", d);
  g.write("cutdown_time_s", ts, "s", "candidate cut-down time since launch", d);
  g.write("cutdown_time", iso, "candidate cut-down time, ISO 8601 UTC", d);
  g.write("risk", risk, "1", "weight failing any check (at sea, outside, forbidden, not landed)",
          d);
  g.write("risk_lo", lo, "1", "lower end of the 95 % interval of the risk", d);
  g.write("risk_hi", hi, "1", "upper end of the 95 % interval of the risk", d);
  g.write("p_landed", pl, "1", "weight on the ground at the end", d);
  g.write("p_sea", psea, "1", "weight landing at sea (NaN: not judged)", d);
  g.write("p_outside_recovery", pout, "1", "weight outside every recovery zone (NaN: none)", d);
  g.write("p_forbidden", pforb, "1", "weight inside a forbidden zone (NaN: none)", d);
  g.write("landing_lat_deg", lat, "degrees_north", "weighted mean landing latitude", d);
  g.write("landing_lon_deg", lon, "degrees_east", "weighted mean landing longitude", d);
  g.write("landing_r50_km", r50, "km", "50 % radius of the landing points", d);
  g.write("landing_r90_km", r90, "km", "90 % radius of the landing points", d);
  g.write("distance_km", dist, "km", "weighted mean distance to the nearest recovery point", d);
  g.write("ellipse90_major_km", maj, "km", "90 % landing ellipse, semi-major axis", d);
  g.write("ellipse90_minor_km", mnr, "km", "90 % landing ellipse, semi-minor axis", d);
  g.write("ellipse90_azimuth_deg", az, "degree", "major axis, clockwise from north", d);
  g.write("rank", rank, "1", "rank of each candidate (1: lowest risk, then distance)", d);
  g.write("ranked", ranked, "1", "candidate indices in rank order", d);
}

std::string terminate_geojson(const TerminatePlan& p) {
  std::string s = "{\"type\": \"FeatureCollection\", \"features\": [";
  bool first = true;
  for (const CutCandidate& c : p.candidates) {
    if (!std::isfinite(c.major_km)) continue;
    std::string ring;
    const double az = c.azimuth_deg * kDeg;
    for (int k = 0; k <= 64; ++k) {
      const double a = 2.0 * kPi * (k % 64) / 64.0;
      const double u = c.major_km * std::cos(a), v = c.minor_km * std::sin(a);
      // Major axis along the azimuth (clockwise from north).
      const double east = u * std::sin(az) + v * std::cos(az);
      const double north = u * std::cos(az) - v * std::sin(az);
      const double lat = c.landing.lat_deg + north / kEarthRadiusKm / kDeg;
      const double lon =
          c.landing.lon_deg + east / (kEarthRadiusKm * std::cos(c.landing.lat_deg * kDeg)) / kDeg;
      ring += fmt::format("{}[{:.5f}, {:.5f}]", k ? ", " : "", lon, lat);
    }
    s += fmt::format(
        "{}\n {{\"type\": \"Feature\", \"properties\": {{\"name\": \"cut-down {}\", "
        "\"cutdown_time\": "
        "\"{}\", \"risk\": {:.4f}, \"p_landed\": {:.4f}, \"major_km\": {:.2f}, \"minor_km\": "
        "{:.2f}}}, "
        "\"geometry\": {{\"type\": \"Polygon\", \"coordinates\": [[{}]]}}}}",
        first ? "" : ",", iso8601(c.t_unix), iso8601(c.t_unix), c.risk, c.p_landed, c.major_km,
        c.minor_km, ring);
    first = false;
  }
  return s + "\n]}\n";
}

}  // namespace sabat::track
