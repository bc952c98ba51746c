#include "sabat/ensemble/statistics.hpp"

#include <GeographicLib/AzimuthalEquidistant.hpp>
#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/Geodesic.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

#include "sabat/core/constants.hpp"

namespace sabat::ensemble {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kZ95Interval = 1.959963984540054;  // = kZ95 of statistics_mcse.hpp
}  // namespace

namespace {
// The percentile of percentile_sorted from the order statistics of n values:
// at(k) is the k-th smallest (0-based).
template <class At>
double percentile_of(std::size_t n, double p, const At& at) {
  if (n == 0) return kNaN;
  if (n == 1) return at(0);
  const double h = (static_cast<double>(n) - 1.0) * p / 100.0;
  const double j = std::floor(h);
  const auto i = static_cast<std::size_t>(j);
  if (i + 1 >= n) return at(n - 1);
  const double g = h - j;
  return at(i) + g * (at(i + 1) - at(i));
}

// The ranks percentile_of reads for each percentile, ascending, once each.
void ranks_needed(std::size_t n, const std::vector<double>& percentiles,
                  std::vector<std::size_t>& out) {
  out.clear();
  out.push_back(0);
  out.push_back(n - 1);
  for (double p : percentiles)
    percentile_of(n, p, [&out](std::size_t k) {
      out.push_back(k);
      return 0.0;
    });
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

// Statistics of the finite values v (reordered): the mean and standard
// deviation summed in the given order, the minimum, maximum and
// percentiles from the order statistics found by successive selection
// (std::nth_element on what lies above the previous rank, or the least of
// it for the next rank): the values a full sort would put at those ranks,
// in O(n) per rank instead of O(n log n).
ScalarStats describe_finite(std::vector<double>& v, const std::vector<double>& percentiles,
                            std::vector<std::size_t>& ranks, std::vector<double>& at_rank) {
  ScalarStats s;
  s.n = v.size();
  s.percentiles.assign(percentiles.size(), kNaN);
  if (v.empty()) {
    s.mean = s.std = s.min = s.max = kNaN;
    return s;
  }
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  double ss = 0.0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.std = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : kNaN;
  const std::size_t n = v.size();
  ranks_needed(n, percentiles, ranks);
  at_rank.resize(ranks.size());
  // Invariant: after rank r, v[r + 1, n) holds exactly the values of ranks
  // r + 1 .. n - 1 (nth_element puts none smaller after its nth).
  std::size_t from = 0;
  for (std::size_t k = 0; k < ranks.size(); ++k) {
    const std::size_t r = ranks[k];
    const auto first = v.begin() + static_cast<std::ptrdiff_t>(from);
    const auto nth = v.begin() + static_cast<std::ptrdiff_t>(r);
    if (r == from)
      std::iter_swap(nth, std::min_element(first, v.end()));
    else
      std::nth_element(first, nth, v.end());
    at_rank[k] = *nth;
    from = r + 1;
  }
  const auto at = [&](std::size_t r) {
    return at_rank[static_cast<std::size_t>(std::lower_bound(ranks.begin(), ranks.end(), r) -
                                            ranks.begin())];
  };
  s.min = at(0);
  s.max = at(n - 1);
  for (std::size_t k = 0; k < percentiles.size(); ++k)
    s.percentiles[k] = percentile_of(n, percentiles[k], at);
  return s;
}
}  // namespace

double percentile_sorted(const std::vector<double>& sorted, double p) {
  return percentile_of(sorted.size(), p, [&sorted](std::size_t k) { return sorted[k]; });
}

ScalarStats describe(const std::vector<double>& values, const std::vector<double>& percentiles) {
  std::vector<double> v;
  v.reserve(values.size());
  for (double x : values)
    if (std::isfinite(x)) v.push_back(x);
  std::vector<std::size_t> ranks;
  std::vector<double> at_rank;
  return describe_finite(v, percentiles, ranks, at_rank);
}

std::vector<double> ranks(const std::vector<double>& x) {
  const std::size_t n = x.size();
  std::vector<std::size_t> idx(n);
  std::iota(idx.begin(), idx.end(), std::size_t{0});
  std::stable_sort(idx.begin(), idx.end(),
                   [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  std::vector<double> r(n);
  std::size_t i = 0;
  while (i < n) {
    std::size_t j = i;
    while (j + 1 < n && x[idx[j + 1]] == x[idx[i]]) ++j;
    const double rank = 0.5 * (static_cast<double>(i) + static_cast<double>(j)) + 1.0;
    for (std::size_t k = i; k <= j; ++k) r[idx[k]] = rank;
    i = j + 1;
  }
  return r;
}

double spearman(const std::vector<double>& x, const std::vector<double>& y, std::size_t* n_used) {
  std::vector<double> a, b;
  const std::size_t n = std::min(x.size(), y.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isfinite(x[i]) && std::isfinite(y[i])) {
      a.push_back(x[i]);
      b.push_back(y[i]);
    }
  }
  if (n_used) *n_used = a.size();
  if (a.size() < 3) return kNaN;
  const std::vector<double> ra = ranks(a), rb = ranks(b);
  const double m = (static_cast<double>(a.size()) + 1.0) / 2.0;  // mean rank
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (ra[i] - m) * (rb[i] - m);
    saa += (ra[i] - m) * (ra[i] - m);
    sbb += (rb[i] - m) * (rb[i] - m);
  }
  if (saa == 0.0 || sbb == 0.0) return kNaN;
  return sab / std::sqrt(saa * sbb);
}

GridStats empty_grid_stats(std::size_t n_grid, std::size_t n_percentiles) {
  GridStats g;
  g.mean.assign(n_grid, kNaN);
  g.std.assign(n_grid, kNaN);
  g.min.assign(n_grid, kNaN);
  g.max.assign(n_grid, kNaN);
  g.percentiles.assign(n_percentiles, std::vector<double>(n_grid, kNaN));
  g.percentiles_mcse.assign(n_percentiles, std::vector<double>(n_grid, kNaN));
  g.n.assign(n_grid, 0);
  return g;
}

void grid_stats_block(const float* values, std::size_t n_members, std::size_t n_cols,
                      std::size_t first, GridStats& g, const std::vector<double>& percentiles,
                      int threads) {
  // Each grid point's statistics read its column only: the points are
  // shared out among the threads with the same result for any count.
  const auto cols = static_cast<std::int64_t>(n_cols);
#pragma omp parallel num_threads(std::max(threads, 1))
  {
    std::vector<double> col;
    std::vector<std::size_t> ranks;
    std::vector<double> at_rank;
    std::vector<double> wanted;  // the percentiles, then the ends of their 95 % intervals
    col.reserve(n_members);
#pragma omp for schedule(static)
    for (std::int64_t ci = 0; ci < cols; ++ci) {
      const auto c = static_cast<std::size_t>(ci);
      const std::size_t k = first + c;
      col.clear();
      for (std::size_t m = 0; m < n_members; ++m) {
        const float v = values[m * n_cols + c];
        if (std::isfinite(v)) col.push_back(static_cast<double>(v));
      }
      // The order-statistic interval of percentile p (statistics_mcse.hpp):
      // the values at positions h -+ z sqrt(n q (1 - q)), h = (n - 1) q, are
      // themselves the percentiles 100 (h -+ ...) / (n - 1); selected with
      // the others (the percentiles' own values do not change).
      const std::size_t n = col.size();
      const std::size_t np = percentiles.size();
      wanted.assign(percentiles.begin(), percentiles.end());
      std::vector<bool> has_ci(np, false);
      for (std::size_t p = 0; p < np; ++p) {
        const double q = percentiles[p] / 100.0;
        const double h = (static_cast<double>(n) - 1.0) * q;
        const double half = kZ95Interval * std::sqrt(static_cast<double>(n) * q * (1.0 - q));
        has_ci[p] = n >= 2 && h - half >= 0.0 && h + half <= static_cast<double>(n - 1);
        const double scale = n >= 2 ? 100.0 / (static_cast<double>(n) - 1.0) : 0.0;
        wanted.push_back(has_ci[p] ? (h - half) * scale : 0.0);
        wanted.push_back(has_ci[p] ? (h + half) * scale : 0.0);
      }
      const ScalarStats s = describe_finite(col, wanted, ranks, at_rank);
      g.n[k] = static_cast<std::int64_t>(s.n);
      if (s.n == 0) continue;
      g.mean[k] = s.mean;
      g.std[k] = s.std;
      g.min[k] = s.min;
      g.max[k] = s.max;
      for (std::size_t p = 0; p < np; ++p) {
        g.percentiles[p][k] = s.percentiles[p];
        if (has_ci[p])
          g.percentiles_mcse[p][k] =
              (s.percentiles[np + 2 * p + 1] - s.percentiles[np + 2 * p]) / (2.0 * kZ95Interval);
      }
    }
  }
}

GridStats grid_stats(const std::vector<float>& values, std::size_t n_members, std::size_t n_grid,
                     const std::vector<double>& percentiles) {
  GridStats g = empty_grid_stats(n_grid, percentiles.size());
  grid_stats_block(values.data(), n_members, n_grid, 0, g, percentiles);
  return g;
}

double geodesic_distance_km(double lat1_deg, double lon1_deg, double lat2_deg, double lon2_deg) {
  double s12 = 0.0;
  GeographicLib::Geodesic::WGS84().Inverse(lat1_deg, lon1_deg, lat2_deg, lon2_deg, s12);
  return s12 / 1000.0;
}

// Long function: one computation in its mathematical steps (mean point, covariance, axes,
// probability grid).
LandingZone landing_zone(const std::vector<double>& lat_deg, const std::vector<double>& lon_deg,
                         double cell_km) {
  LandingZone z;
  z.cell_km = cell_km;
  z.n = std::min(lat_deg.size(), lon_deg.size());
  if (z.n == 0) {
    z.mean_lat_deg = z.mean_lon_deg = kNaN;
    z.cov_ee_km2 = z.cov_en_km2 = z.cov_nn_km2 = kNaN;
    z.cep50_km = z.cep90_km = kNaN;
    return z;
  }
  const auto& earth = GeographicLib::Geocentric::WGS84();
  // Start: normalised mean of the ECEF unit vectors (no antimeridian issue).
  double sx = 0.0, sy = 0.0, sz = 0.0;
  for (std::size_t i = 0; i < z.n; ++i) {
    double x = 0.0, y = 0.0, zz = 0.0;
    earth.Forward(lat_deg[i], lon_deg[i], 0.0, x, y, zz);
    const double r = std::sqrt(x * x + y * y + zz * zz);
    sx += x / r;
    sy += y / r;
    sz += zz / r;
  }
  double lat0 = std::atan2(sz, std::hypot(sx, sy)) * constants::kRadToDeg;  // geocentric, a start
  double lon0 = std::atan2(sy, sx) * constants::kRadToDeg;
  const GeographicLib::AzimuthalEquidistant aeqd(GeographicLib::Geodesic::WGS84());
  std::vector<double> e(z.n), n(z.n);
  for (int it = 0; it < 50; ++it) {
    double me = 0.0, mn = 0.0;
    for (std::size_t i = 0; i < z.n; ++i) {
      double azi = 0.0, rk = 0.0;
      aeqd.Forward(lat0, lon0, lat_deg[i], lon_deg[i], e[i], n[i], azi, rk);
      me += e[i];
      mn += n[i];
    }
    me /= static_cast<double>(z.n);
    mn /= static_cast<double>(z.n);
    if (std::hypot(me, mn) < 1e-3) break;
    double lat1 = 0.0, lon1 = 0.0, azi = 0.0, rk = 0.0;
    aeqd.Reverse(lat0, lon0, me, mn, lat1, lon1, azi, rk);
    lat0 = lat1;
    lon0 = lon1;
  }
  z.mean_lat_deg = lat0;
  z.mean_lon_deg = lon0;
  z.east_km.resize(z.n);
  z.north_km.resize(z.n);
  z.distance_km.resize(z.n);
  double me = 0.0, mn = 0.0;
  for (std::size_t i = 0; i < z.n; ++i) {
    double azi = 0.0, rk = 0.0, x = 0.0, y = 0.0;
    aeqd.Forward(lat0, lon0, lat_deg[i], lon_deg[i], x, y, azi, rk);
    z.east_km[i] = x / 1000.0;
    z.north_km[i] = y / 1000.0;
    z.distance_km[i] = std::hypot(x, y) / 1000.0;  // AEQD: exact geodesic distance from the centre
    me += z.east_km[i];
    mn += z.north_km[i];
  }
  me /= static_cast<double>(z.n);
  mn /= static_cast<double>(z.n);
  if (z.n > 1) {
    double see = 0.0, sen = 0.0, snn = 0.0;
    for (std::size_t i = 0; i < z.n; ++i) {
      const double de = z.east_km[i] - me, dn = z.north_km[i] - mn;
      see += de * de;
      sen += de * dn;
      snn += dn * dn;
    }
    const double d = static_cast<double>(z.n - 1);
    z.cov_ee_km2 = see / d;
    z.cov_en_km2 = sen / d;
    z.cov_nn_km2 = snn / d;
  } else {
    z.cov_ee_km2 = z.cov_en_km2 = z.cov_nn_km2 = kNaN;
  }
  // Eigen-decomposition of the symmetric 2x2 covariance.
  const double tr = z.cov_ee_km2 + z.cov_nn_km2;
  const double df = z.cov_ee_km2 - z.cov_nn_km2;
  const double disc = std::sqrt(0.25 * df * df + z.cov_en_km2 * z.cov_en_km2);
  const double l1 = std::max(0.5 * tr + disc, 0.0), l2 = std::max(0.5 * tr - disc, 0.0);
  // Major-axis direction (east, north) = angle theta from east: tan 2theta = 2 c_en / (c_ee -
  // c_nn).
  const double theta = 0.5 * std::atan2(2.0 * z.cov_en_km2, df);
  double azimuth = 90.0 - theta * constants::kRadToDeg;  // clockwise from north
  azimuth = std::fmod(std::fmod(azimuth, 180.0) + 180.0, 180.0);
  for (double k : {1.0, 2.0, 3.0})
    z.ellipses.push_back(Ellipse{k, k * std::sqrt(l1), k * std::sqrt(l2), azimuth});
  std::vector<double> sorted = z.distance_km;
  std::sort(sorted.begin(), sorted.end());
  z.cep50_km = percentile_sorted(sorted, 50.0);
  z.cep90_km = percentile_sorted(sorted, 90.0);
  // Probability grid: cells centred on the mean point (cell 0 spans [-c/2, c/2]).
  double emin = 0.0, emax = 0.0, nmin = 0.0, nmax = 0.0;
  for (std::size_t i = 0; i < z.n; ++i) {
    emin = std::min(emin, z.east_km[i]);
    emax = std::max(emax, z.east_km[i]);
    nmin = std::min(nmin, z.north_km[i]);
    nmax = std::max(nmax, z.north_km[i]);
  }
  auto cell_of = [&](double v) { return static_cast<long>(std::floor(v / cell_km + 0.5)); };
  const long ie0 = cell_of(emin), ie1 = cell_of(emax), in0 = cell_of(nmin), in1 = cell_of(nmax);
  const auto ne = static_cast<std::size_t>(ie1 - ie0 + 1);
  const auto nn = static_cast<std::size_t>(in1 - in0 + 1);
  for (long i = ie0; i <= ie1 + 1; ++i)
    z.east_edges_km.push_back((static_cast<double>(i) - 0.5) * cell_km);
  for (long i = in0; i <= in1 + 1; ++i)
    z.north_edges_km.push_back((static_cast<double>(i) - 0.5) * cell_km);
  z.probability.assign(ne * nn, 0.0);
  const double w = 1.0 / static_cast<double>(z.n);
  for (std::size_t i = 0; i < z.n; ++i) {
    const auto ce = static_cast<std::size_t>(cell_of(z.east_km[i]) - ie0);
    const auto cn = static_cast<std::size_t>(cell_of(z.north_km[i]) - in0);
    z.probability[cn * ne + ce] += w;
  }
  return z;
}

}  // namespace sabat::ensemble
