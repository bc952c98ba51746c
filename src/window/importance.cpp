#include "sabat/window/importance.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "sabat/ensemble/rng.hpp"

namespace sabat::window {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kUMin = 0x1p-53, kUMax = 1.0 - 0x1p-53;

// Phi(z) kept in the open interval of the generator's uniforms (|z| > 8.2
// is clamped there: the inverse CDFs of distribution.hpp take u in (0, 1)).
double to_uniform(double z) {
  const double u = z < 0.0 ? ensemble::normal_cdf(z) : 1.0 - ensemble::normal_sf(z);
  return std::clamp(u, kUMin, kUMax);
}

ensemble::DrawMode draw_mode(const ensemble::EnsembleConfig& c) {
  return c.flight.atmosphere.model == flight::AtmosphereModel::Grid ? c.weather.draw
                                                                    : c.soundings.draw;
}
}  // namespace

StreamLayout stream_layout(const ensemble::EnsembleConfig& c) {
  StreamLayout l;
  for (const ensemble::UncertainParameter& u : c.uncertain) {
    int sid = u.id;
    if (!u.deviate.empty())
      for (const ensemble::UncertainParameter& o : c.uncertain)
        if (o.deviate == u.deviate) sid = std::min(sid, o.id);
    auto it = std::find(l.streams.begin(), l.streams.end(), sid);
    if (it == l.streams.end()) {
      l.streams.push_back(sid);
      l.random.push_back(false);
      it = l.streams.end() - 1;
    }
    const auto k = static_cast<std::size_t>(it - l.streams.begin());
    l.of_parameter.push_back(k);
    if (u.distribution.kind != ensemble::DistributionKind::Fixed) l.random[k] = true;
  }
  return l;
}

double likelihood_ratio(const Proposal& q, const std::vector<double>& z) {
  if (!q.active()) return 1.0;
  double dot = 0.0, mm = 0.0;
  for (std::size_t i = 0; i < q.shift.size(); ++i) {
    dot += q.shift[i] * z[i];
    mm += q.shift[i] * q.shift[i];
  }
  // phi(z - mu) / phi(z) = exp(mu.z - |mu|^2 / 2)
  return 1.0 / (q.defensive + (1.0 - q.defensive) * std::exp(dot - 0.5 * mm));
}

Draw proposal_draw(const ensemble::EnsembleConfig& c, const StreamLayout& layout, const Proposal& q,
                   std::int64_t member) {
  const ensemble::MemberRng rng(c.seed, static_cast<std::uint64_t>(member));
  Draw d;
  const std::size_t ns = layout.streams.size();
  std::vector<double> u(ns);
  d.z.resize(ns);
  for (std::size_t k = 0; k < ns; ++k) {
    u[k] = rng.uniform(static_cast<std::uint64_t>(ensemble::Stream::ParameterBase) +
                       static_cast<std::uint64_t>(layout.streams[k]));
    d.z[k] = ensemble::normal_quantile(u[k]);
  }
  if (q.active()) {
    d.shifted = rng.uniform(kImportanceChoiceStream) >= q.defensive;
    if (d.shifted)
      for (std::size_t k = 0; k < ns; ++k) {
        d.z[k] += q.shift[k];
        u[k] = to_uniform(d.z[k]);
      }
    d.weight = likelihood_ratio(q, d.z);
  }
  d.values.reserve(c.uncertain.size());
  for (std::size_t i = 0; i < c.uncertain.size(); ++i)
    d.values.push_back(c.uncertain[i].distribution.sample(u[layout.of_parameter[i]]));
  return d;
}

flight::FlightConfig proposal_member_config(const ensemble::PreparedEnsemble& p,
                                            const StreamLayout& layout, const Proposal& q,
                                            std::int64_t member, std::int64_t* date_index,
                                            std::vector<double>* sampled) {
  const ensemble::EnsembleConfig& c = p.config;
  const ensemble::MemberRng rng(c.seed, static_cast<std::uint64_t>(member));
  const auto n_dates = static_cast<std::uint64_t>(p.dates.size());
  // The weather draw exactly as ensemble::member_config's (random sampling).
  const std::uint64_t di =
      draw_mode(c) == ensemble::DrawMode::Each
          ? static_cast<std::uint64_t>(member) % n_dates
          : rng.index(static_cast<std::uint64_t>(ensemble::Stream::DateChoice), n_dates);
  if (date_index) *date_index = static_cast<std::int64_t>(di);
  Draw d = proposal_draw(c, layout, q, member);
  if (sampled) *sampled = d.values;
  return ensemble::draw_config(p, di, d.values, member);
}

WeightedEstimate weighted_estimate(const std::vector<double>& weight,
                                   const std::vector<bool>& fails, double defensive, double z) {
  WeightedEstimate e;
  const std::size_t n = std::min(weight.size(), fails.size());
  e.n = static_cast<std::int64_t>(n);
  if (n == 0) {
    e.p = kNaN;
    e.se = kNaN;
    e.ci = {0.0, 1.0};
    return e;
  }
  double s = 0.0, sw = 0.0, sw2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (fails[i]) {
      s += weight[i];
      ++e.k;
    }
    sw += weight[i];
    sw2 += weight[i] * weight[i];
  }
  const double nn = static_cast<double>(n);
  e.p = s / nn;
  double ss = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = (fails[i] ? weight[i] : 0.0) - e.p;
    ss += t * t;
  }
  e.se = n > 1 ? std::sqrt(ss / (nn * (nn - 1.0))) : kNaN;
  e.ess = sw2 > 0.0 ? sw * sw / sw2 : 0.0;
  const double half = std::isfinite(e.se) ? z * e.se : 1.0;
  if (e.k >= kNormalMinFailures) {
    e.ci = {std::max(0.0, e.p - half), std::min(1.0, e.p + half)};
  } else {
    const double bound = std::min(1.0, wilson_interval(e.k, e.n, z).hi / defensive);
    e.ci = {0.0, std::min(1.0, std::max(e.p + half, bound))};
  }
  return e;
}

CandidateRisks assess_weighted(const std::vector<MemberOutcome>& outcomes,
                               const std::vector<double>& weight, const Mission& mission,
                               double defensive) {
  CandidateRisks c;
  std::vector<double> w;
  for (std::size_t i = 0; i < outcomes.size() && i < weight.size(); ++i)
    if (outcomes[i].evaluated) w.push_back(weight[i]);
  for (std::size_t r = 0; r < kNumRisks; ++r) {
    std::vector<bool> f;
    for (std::size_t i = 0; i < outcomes.size() && i < weight.size(); ++i)
      if (outcomes[i].evaluated) f.push_back(outcomes[i].fails[r]);
    const WeightedEstimate e = weighted_estimate(w, f, defensive);
    RiskEstimate& est = c.risk[r];
    est.applicable = risk_applicable(static_cast<Risk>(r), mission);
    est.k = e.k;
    est.n = e.n;
    est.p = e.p;
    est.ci = e.ci;
    est.se = e.se;
    est.ess = e.ess;
  }
  decide(c, mission);
  return c;
}

std::array<double, kSurrogateOutputs> surrogate_outputs(const ensemble::MemberRecord& m) {
  const flight::FlightSummary& s = m.summary;
  const bool ground =
      s.status == flight::FlightStatus::Landed || s.status == flight::FlightStatus::CutDown;
  if (m.failed || m.rejected || !ground) return {kNaN, kNaN, kNaN, kNaN, kNaN};
  return {s.float_altitude_m, s.float_duration_s, s.landing_lat_deg, s.landing_lon_deg,
          m.landing_distance_km};
}

ensemble::MemberRecord surrogate_member(const std::array<double, kSurrogateOutputs>& y) {
  ensemble::MemberRecord m;
  m.failed = false;
  m.kept = true;
  m.summary.status = flight::FlightStatus::Landed;
  m.summary.float_altitude_m = y[0];
  m.summary.float_duration_s = y[1];
  m.summary.landing_lat_deg = std::clamp(y[2], -90.0, 90.0);
  m.summary.landing_lon_deg = std::remainder(y[3], 360.0);
  m.landing_distance_km = std::max(0.0, y[4]);
  return m;
}

Proposal fit_proposal(
    const std::vector<std::vector<double>>& z,
    const std::vector<std::array<double, kSurrogateOutputs>>& y,
    const std::vector<bool>& random_stream,
    const std::function<bool(const std::array<double, kSurrogateOutputs>&)>& fails,
    std::uint64_t seed, std::size_t target, std::int64_t points) {
  Proposal q;
  q.target = target;
  const std::size_t d = random_stream.size();
  std::vector<std::size_t> cols;  // the streams that vary
  for (std::size_t k = 0; k < d; ++k)
    if (random_stream[k]) cols.push_back(k);
  std::vector<std::size_t> rows;  // pilot members with every output finite
  for (std::size_t i = 0; i < y.size() && i < z.size(); ++i) {
    bool ok = z[i].size() == d;
    for (double v : y[i]) ok = ok && std::isfinite(v);
    if (ok) rows.push_back(i);
  }
  const std::size_t p = cols.size() + 1;
  if (cols.empty() || rows.size() < p + 2) return q;
  // Longitudes unwrapped around the first landing.
  const double lon0 = y[rows.front()][3];
  Eigen::MatrixXd X(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(p));
  Eigen::MatrixXd Y(static_cast<Eigen::Index>(rows.size()),
                    static_cast<Eigen::Index>(kSurrogateOutputs));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const auto ri = static_cast<Eigen::Index>(r);
    X(ri, 0) = 1.0;
    for (std::size_t j = 0; j < cols.size(); ++j)
      X(ri, static_cast<Eigen::Index>(j + 1)) = z[rows[r]][cols[j]];
    for (std::size_t o = 0; o < kSurrogateOutputs; ++o) {
      double v = y[rows[r]][o];
      if (o == 3) v = lon0 + std::remainder(v - lon0, 360.0);
      Y(ri, static_cast<Eigen::Index>(o)) = v;
    }
  }
  const Eigen::MatrixXd B = X.colPivHouseholderQr().solve(Y);
  const Eigen::MatrixXd R = Y - X * B;
  const double dof = static_cast<double>(rows.size()) - static_cast<double>(p);
  std::array<double, kSurrogateOutputs> sigma{};
  for (std::size_t o = 0; o < kSurrogateOutputs; ++o)
    sigma[o] = std::sqrt(R.col(static_cast<Eigen::Index>(o)).squaredNorm() / dof);
  // Cross-entropy over the surrogate: nominal-weighted mean of the failing points.
  const ensemble::MemberRng rng(seed, kFitMember);
  const double s2 = kFitSpread * kFitSpread;
  const auto ncols = static_cast<double>(cols.size());
  std::vector<double> num(d, 0.0);
  double den = 0.0, vsum = 0.0;
  std::vector<double> zj(cols.size());
  const std::uint64_t per = cols.size() + kSurrogateOutputs;
  for (std::int64_t j = 0; j < points; ++j) {
    const auto base = static_cast<std::uint64_t>(j) * per;
    double zz = 0.0;
    for (std::size_t k = 0; k < cols.size(); ++k) {
      zj[k] = kFitSpread * rng.normal(kImportanceFitStream, base + k);
      zz += zj[k] * zj[k];
    }
    // phi(z) / phi_s(z) = s^d exp(-|z|^2 (1 - 1/s^2) / 2)
    const double v = std::pow(kFitSpread, ncols) * std::exp(-0.5 * zz * (1.0 - 1.0 / s2));
    vsum += v;
    std::array<double, kSurrogateOutputs> yy{};
    for (std::size_t o = 0; o < kSurrogateOutputs; ++o) {
      const auto oi = static_cast<Eigen::Index>(o);
      double pred = B(0, oi);
      for (std::size_t k = 0; k < cols.size(); ++k)
        pred += B(static_cast<Eigen::Index>(k + 1), oi) * zj[k];
      yy[o] = pred + sigma[o] * rng.normal(kImportanceFitStream, base + cols.size() + o);
    }
    if (!fails(yy)) continue;
    ++q.fit_hits;
    den += v;
    for (std::size_t k = 0; k < cols.size(); ++k) num[cols[k]] += v * zj[k];
  }
  q.fit_probability = vsum > 0.0 ? den / vsum : 0.0;
  if (q.fit_hits < kFitMinHits || !(den > 0.0)) return q;
  q.shift.assign(d, 0.0);
  for (std::size_t k = 0; k < d; ++k) q.shift[k] = num[k] / den;
  return q;
}

}  // namespace sabat::window
