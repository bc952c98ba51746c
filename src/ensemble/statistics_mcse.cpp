#include "sabat/ensemble/statistics_mcse.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "sabat/core/constants.hpp"

namespace sabat::ensemble {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<double> finite_of(const std::vector<double>& v) {
  std::vector<double> out;
  out.reserve(v.size());
  for (double x : v)
    if (std::isfinite(x)) out.push_back(x);
  return out;
}

// Value at real 0-based position h of ascending data, linear between order statistics.
double at_position(const std::vector<double>& s, double h) {
  const double j = std::floor(h);
  const auto i = static_cast<std::size_t>(j);
  if (i + 1 >= s.size()) return s.back();
  return s[i] + (h - j) * (s[i + 1] - s[i]);
}
}  // namespace

double mean_mcse(const std::vector<double>& values) {
  const std::vector<double> v = finite_of(values);
  if (v.size() < 2) return kNaN;
  double sum = 0.0;
  for (double x : v) sum += x;
  const double n = static_cast<double>(v.size());
  const double m = sum / n;
  double ss = 0.0;
  for (double x : v) ss += (x - m) * (x - m);
  return std::sqrt(ss / (n - 1.0) / n);
}

double stratified_mean_mcse(const std::vector<double>& values,
                            const std::vector<std::int64_t>& strata, bool* stratified) {
  if (stratified) *stratified = false;
  if (strata.size() != values.size()) return mean_mcse(values);
  struct Acc {
    std::size_t n = 0;
    double sum = 0.0;
  };
  std::map<std::int64_t, Acc> acc;  // ordered: the sums below run in label order
  std::size_t n = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) continue;
    Acc& a = acc[strata[i]];
    ++a.n;
    a.sum += values[i];
    ++n;
  }
  bool ok = acc.size() >= 2;
  for (const auto& [label, a] : acc) ok = ok && a.n >= 2;
  if (!ok) return mean_mcse(values);
  std::map<std::int64_t, double> ss;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) continue;
    const Acc& a = acc[strata[i]];
    const double d = values[i] - a.sum / static_cast<double>(a.n);
    ss[strata[i]] += d * d;
  }
  double var = 0.0;  // sum_g n_g s_g^2 / n^2
  for (const auto& [label, a] : acc)
    var += static_cast<double>(a.n) * (ss[label] / static_cast<double>(a.n - 1));
  var /= static_cast<double>(n) * static_cast<double>(n);
  if (stratified) *stratified = true;
  return std::sqrt(var);
}

double replicate_mean_mcse(const std::vector<double>& values,
                           const std::vector<std::int64_t>& replicate) {
  if (replicate.size() != values.size()) return kNaN;
  std::map<std::int64_t, std::pair<std::size_t, double>> acc;  // label order
  std::size_t n = 0;
  double total = 0.0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) continue;
    auto& a = acc[replicate[i]];
    ++a.first;
    a.second += values[i];
    ++n;
    total += values[i];
  }
  const std::size_t R = acc.size();
  if (R < 2) return kNaN;
  const double mean = total / static_cast<double>(n);
  double var = 0.0;
  for (const auto& [label, a] : acc) {
    const double w = static_cast<double>(a.first) / static_cast<double>(n);
    const double d = a.second / static_cast<double>(a.first) - mean;
    var += w * w * d * d;
  }
  var *= static_cast<double>(R) / static_cast<double>(R - 1);
  return std::sqrt(var);
}

const char* mean_mcse_kind(const ScalarErrors& e) {
  return e.mean_replicates ? "replicates" : e.mean_stratified ? "stratified" : "iid";
}

double std_mcse(const std::vector<double>& values) {
  const std::vector<double> v = finite_of(values);
  if (v.size() < 4) return kNaN;
  const double n = static_cast<double>(v.size());
  double sum = 0.0;
  for (double x : v) sum += x;
  const double m = sum / n;
  double m2 = 0.0, m4 = 0.0;
  for (double x : v) {
    const double d2 = (x - m) * (x - m);
    m2 += d2;
    m4 += d2 * d2;
  }
  const double s2 = m2 / (n - 1.0);
  m4 /= n;
  if (!(s2 > 0.0)) return 0.0;
  const double var_s2 = std::max(0.0, (m4 - s2 * s2 * (n - 3.0) / (n - 1.0)) / n);
  return std::sqrt(var_s2 / (4.0 * s2));
}

PercentileError percentile_error(const std::vector<double>& sorted, double p, double z) {
  PercentileError e{kNaN, kNaN, kNaN};
  const std::size_t n = sorted.size();
  if (n < 2) return e;
  const double q = p / 100.0;
  const double h = (static_cast<double>(n) - 1.0) * q;
  const double half = z * std::sqrt(static_cast<double>(n) * q * (1.0 - q));
  const double lo = h - half, hi = h + half;
  if (lo < 0.0 || hi > static_cast<double>(n - 1)) return e;
  e.lo = at_position(sorted, lo);
  e.hi = at_position(sorted, hi);
  e.mcse = (e.hi - e.lo) / (2.0 * z);
  return e;
}

ProportionError proportion_error(std::int64_t k, std::int64_t n, double z) {
  ProportionError e{kNaN, kNaN, 0.0, 1.0};
  if (n <= 0) return e;
  const double nn = static_cast<double>(n);
  e.p = static_cast<double>(k) / nn;
  e.mcse = std::sqrt(e.p * (1.0 - e.p) / nn);
  const double z2 = z * z;
  const double denom = 1.0 + z2 / nn;
  const double centre = (e.p + z2 / (2.0 * nn)) / denom;
  const double half = z / denom * std::sqrt(e.p * (1.0 - e.p) / nn + z2 / (4.0 * nn * nn));
  e.lo = k == 0 ? 0.0 : std::max(0.0, centre - half);
  e.hi = k == n ? 1.0 : std::min(1.0, centre + half);
  return e;
}

// Long function: one computation in its mathematical steps (centring, Gram-Schmidt, back
// substitution, error).
ControlVariateMean control_variate_mean(const std::vector<double>& y, const std::vector<double>& x,
                                        const std::vector<double>& mu,
                                        const std::vector<std::int64_t>& strata) {
  ControlVariateMean r{kNaN, kNaN, 0, kNaN};
  const std::size_t n = y.size(), d = mu.size();
  if (n < 3 || x.size() != n * d || (!strata.empty() && strata.size() != n)) return r;
  for (double v : y)
    if (!std::isfinite(v)) return r;
  for (double v : x)
    if (!std::isfinite(v)) return r;
  // Centre y and every column within its stratum (one stratum when iid).
  std::map<std::int64_t, std::size_t> index;
  std::vector<std::size_t> g(n, 0);
  if (!strata.empty())
    for (std::size_t i = 0; i < n; ++i) g[i] = index.emplace(strata[i], index.size()).first->second;
  const std::size_t G = strata.empty() ? 1 : index.size();
  std::vector<double> cnt(G, 0.0), ysum(G, 0.0), xsum(G * d, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    cnt[g[i]] += 1.0;
    ysum[g[i]] += y[i];
    for (std::size_t j = 0; j < d; ++j) xsum[g[i] * d + j] += x[i * d + j];
  }
  std::vector<double> yc(n), xc(n * d);
  double ybar = 0.0;
  std::vector<double> xbar(d, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    yc[i] = y[i] - ysum[g[i]] / cnt[g[i]];
    ybar += y[i];
    for (std::size_t j = 0; j < d; ++j) {
      xc[i * d + j] = x[i * d + j] - xsum[g[i] * d + j] / cnt[g[i]];
      xbar[j] += x[i * d + j];
    }
  }
  ybar /= static_cast<double>(n);
  for (double& v : xbar) v /= static_cast<double>(n);
  double base_ss = 0.0;
  for (double v : yc) base_ss += v * v;
  // Modified Gram-Schmidt on the centred columns: Xc[:, kept] = Q R; a
  // column whose remainder is below 1e-9 of its norm (constant, or a
  // deviate group's twin) is dropped.
  std::vector<std::vector<double>> q;
  std::vector<std::size_t> cols;
  std::vector<std::vector<double>> rmat;  // rmat[k][l], l <= k: R[l][k]
  for (std::size_t j = 0; j < d; ++j) {
    std::vector<double> v(n);
    double norm0 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      v[i] = xc[i * d + j];
      norm0 += v[i] * v[i];
    }
    norm0 = std::sqrt(norm0);
    if (!(norm0 > 0.0)) continue;
    std::vector<double> rcol(q.size() + 1, 0.0);
    for (std::size_t l = 0; l < q.size(); ++l) {
      double dot = 0.0;
      for (std::size_t i = 0; i < n; ++i) dot += q[l][i] * v[i];
      rcol[l] = dot;
      for (std::size_t i = 0; i < n; ++i) v[i] -= dot * q[l][i];
    }
    double norm = 0.0;
    for (double e : v) norm += e * e;
    norm = std::sqrt(norm);
    if (!(norm > 1e-9 * norm0)) continue;
    for (double& e : v) e /= norm;
    rcol[q.size()] = norm;
    q.push_back(std::move(v));
    cols.push_back(j);
    rmat.push_back(std::move(rcol));
  }
  const std::size_t k = q.size();
  const double dof = static_cast<double>(n) - static_cast<double>(G) - static_cast<double>(k);
  if (!(dof >= 1.0)) return r;
  std::vector<double> c(k, 0.0), res = yc;
  for (std::size_t l = 0; l < k; ++l) {
    for (std::size_t i = 0; i < n; ++i) c[l] += q[l][i] * yc[i];
    for (std::size_t i = 0; i < n; ++i) res[i] -= c[l] * q[l][i];
  }
  // b = R^-1 c (back substitution).
  std::vector<double> b(k, 0.0);
  for (std::size_t l = k; l-- > 0;) {
    double v = c[l];
    for (std::size_t m = l + 1; m < k; ++m) v -= rmat[m][l] * b[m];
    b[l] = v / rmat[l][l];
  }
  double shift = 0.0;
  for (std::size_t l = 0; l < k; ++l) shift += b[l] * (xbar[cols[l]] - mu[cols[l]]);
  double rss = 0.0;
  for (double e : res) rss += e * e;
  const double var_res = rss / dof;
  const double var_base = base_ss / (static_cast<double>(n) - static_cast<double>(G));
  r.mean = ybar - shift;
  r.mcse = std::sqrt(var_res / static_cast<double>(n));
  r.controls = k;
  r.variance_ratio = var_base > 0.0 ? var_res / var_base : kNaN;
  return r;
}

ScalarErrors describe_errors(const std::vector<double>& values,
                             const std::vector<double>& percentiles,
                             const std::vector<std::int64_t>& strata, const std::vector<double>& x,
                             const std::vector<double>& mu, bool all_members,
                             const std::vector<std::int64_t>& replicates) {
  ScalarErrors e;
  if (!replicates.empty()) {
    e.mean_mcse = replicate_mean_mcse(values, replicates);
    e.mean_replicates = true;
  } else {
    e.mean_mcse = strata.empty() ? mean_mcse(values)
                                 : stratified_mean_mcse(values, strata, &e.mean_stratified);
  }
  e.std_mcse = std_mcse(values);
  std::vector<double> sorted = finite_of(values);
  std::sort(sorted.begin(), sorted.end());
  for (double p : percentiles) {
    const PercentileError pe = percentile_error(sorted, p);
    e.percentiles_mcse.push_back(pe.mcse);
    e.percentiles_lo.push_back(pe.lo);
    e.percentiles_hi.push_back(pe.hi);
  }
  e.cv = ControlVariateMean{kNaN, kNaN, 0, kNaN};
  if (!replicates.empty()) {
    e.cv_note = "not with sobol sampling (the regression's error assumes independent members)";
  } else if (mu.empty()) {
    e.cv_note = "no sampled parameters";
  } else if (!all_members) {
    e.cv_note = "not every member drawn has a value (failed, discarded or none)";
  } else {
    e.cv = control_variate_mean(values, x, mu,
                                e.mean_stratified ? strata : std::vector<std::int64_t>{});
    if (!std::isfinite(e.cv.mean)) e.cv_note = "too few members for the regression";
  }
  return e;
}

LandingErrors landing_errors(const LandingZone& z) {
  LandingErrors e;
  e.mean_east_mcse_km = mean_mcse(z.east_km);
  e.mean_north_mcse_km = mean_mcse(z.north_km);
  std::vector<double> sorted = z.distance_km;
  std::sort(sorted.begin(), sorted.end());
  e.cep50 = percentile_error(sorted, 50.0);
  e.cep90 = percentile_error(sorted, 90.0);
  const std::size_t n = z.n;
  e.probability_mcse.reserve(z.probability.size());
  for (double p : z.probability)
    e.probability_mcse.push_back(n > 0 ? std::sqrt(p * (1.0 - p) / static_cast<double>(n)) : kNaN);
  // Principal axes of the covariance (as landing_zone), then the fourth
  // moments of the coordinates along them.
  double se1 = kNaN, se2 = kNaN, sth = kNaN;
  if (n >= 4 && std::isfinite(z.cov_ee_km2)) {
    const double df = z.cov_ee_km2 - z.cov_nn_km2;
    const double tr = z.cov_ee_km2 + z.cov_nn_km2;
    const double disc = std::sqrt(0.25 * df * df + z.cov_en_km2 * z.cov_en_km2);
    const double l1 = std::max(0.5 * tr + disc, 0.0), l2 = std::max(0.5 * tr - disc, 0.0);
    const double theta = 0.5 * std::atan2(2.0 * z.cov_en_km2, df);
    const double ce = std::cos(theta), cn = std::sin(theta);
    double me = 0.0, mn = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      me += z.east_km[i];
      mn += z.north_km[i];
    }
    me /= static_cast<double>(n);
    mn /= static_cast<double>(n);
    double m14 = 0.0, m24 = 0.0, m1122 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double de = z.east_km[i] - me, dn = z.north_km[i] - mn;
      const double y1 = ce * de + cn * dn, y2 = -cn * de + ce * dn;
      m14 += y1 * y1 * y1 * y1;
      m24 += y2 * y2 * y2 * y2;
      m1122 += y1 * y1 * y2 * y2;
    }
    const double nn = static_cast<double>(n);
    m14 /= nn;
    m24 /= nn;
    m1122 /= nn;
    const double vl1 = std::max(0.0, m14 - l1 * l1) / nn;
    const double vl2 = std::max(0.0, m24 - l2 * l2) / nn;
    se1 = l1 > 0.0 ? std::sqrt(vl1) / (2.0 * std::sqrt(l1)) : kNaN;  // of sqrt(lambda_1)
    se2 = l2 > 0.0 ? std::sqrt(vl2) / (2.0 * std::sqrt(l2)) : kNaN;
    sth = l1 > l2 ? std::sqrt(m1122 / nn) / (l1 - l2) * constants::kRadToDeg : kNaN;
  }
  for (const Ellipse& el : z.ellipses)
    e.ellipses.push_back(EllipseError{el.sigma * se1, el.sigma * se2, sth});
  return e;
}

}  // namespace sabat::ensemble
