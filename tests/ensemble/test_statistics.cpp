// Statistics against hand-computed small cases and synthetic landing zones.
#include <gtest/gtest.h>

#include <GeographicLib/AzimuthalEquidistant.hpp>
#include <GeographicLib/Geodesic.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "sabat/ensemble/rng.hpp"
#include "sabat/ensemble/statistics.hpp"

using namespace sabat::ensemble;

TEST(Statistics, PercentilesType7) {
  const std::vector<double> x = {1, 2, 3, 4, 10};
  EXPECT_DOUBLE_EQ(percentile_sorted(x, 50), 3.0);
  EXPECT_DOUBLE_EQ(percentile_sorted(x, 0), 1.0);
  EXPECT_DOUBLE_EQ(percentile_sorted(x, 100), 10.0);
  EXPECT_DOUBLE_EQ(percentile_sorted(x, 95), 4.0 + 0.8 * 6.0);  // h = 3.8 (numpy: 8.8)
  EXPECT_DOUBLE_EQ(percentile_sorted(x, 16), 1.64);             // h = 0.64
  EXPECT_TRUE(std::isnan(percentile_sorted({}, 50)));
}

TEST(Statistics, DescribeSkipsNaN) {
  const ScalarStats s = describe({2.0, NAN, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0});
  EXPECT_EQ(s.n, 8u);
  EXPECT_DOUBLE_EQ(s.mean, 5.0);
  EXPECT_NEAR(s.std, std::sqrt(32.0 / 7.0), 1e-14);
  EXPECT_DOUBLE_EQ(s.percentiles[2], 4.5);
  const ScalarStats e = describe({NAN});
  EXPECT_EQ(e.n, 0u);
  EXPECT_TRUE(std::isnan(e.mean));
}

TEST(Statistics, RanksAndSpearman) {
  const std::vector<double> r = ranks({10, 20, 20, 5});
  EXPECT_EQ(r, (std::vector<double>{2, 3.5, 3.5, 1}));
  // Monotone -> +1 / -1.
  EXPECT_NEAR(spearman({1, 2, 3, 4, 5}, {1, 4, 9, 16, 100}), 1.0, 1e-15);
  EXPECT_NEAR(spearman({1, 2, 3, 4, 5}, {5, 4, 3, 2, 1}), -1.0, 1e-15);
  // Hand case: d = (0, -1, 1, 0, 0) -> rho = 1 - 6*2/(5*24) = 0.9.
  EXPECT_NEAR(spearman({1, 2, 3, 4, 5}, {1, 3, 2, 4, 5}), 0.9, 1e-15);
  std::size_t n = 0;
  EXPECT_NEAR(spearman({1, 2, NAN, 3, 4, 5}, {1, 3, 7, 2, 4, 5}, &n), 0.9, 1e-15);
  EXPECT_EQ(n, 5u);
  EXPECT_TRUE(std::isnan(spearman({1, 1, 1, 1}, {1, 2, 3, 4})));
}

TEST(Statistics, GridStats) {
  // 3 members x 2 grid points; member 2 has landed at point 1.
  const std::vector<float> v = {1.0f, 10.0f, 2.0f, 20.0f, 3.0f, NAN};
  const GridStats g = grid_stats(v, 3, 2);
  EXPECT_EQ(g.n, (std::vector<std::int64_t>{3, 2}));
  EXPECT_DOUBLE_EQ(g.mean[0], 2.0);
  EXPECT_DOUBLE_EQ(g.mean[1], 15.0);
  EXPECT_DOUBLE_EQ(g.std[0], 1.0);
  EXPECT_DOUBLE_EQ(g.percentiles[2][1], 15.0);
}

// describe finds its order statistics by selection: the same values, bit for
// bit, as percentile_sorted on the fully sorted data, for sizes 1..300, many
// ties, and percentiles at the ends, on the ranks and between them.
TEST(Statistics, DescribeSelectionEqualsFullSort) {
  std::mt19937_64 gen(20191215);
  std::normal_distribution<double> nd(0.0, 100.0);
  const std::vector<double> pct = {0.0, 0.1, 5.0, 16.0, 33.3, 50.0, 50.0, 84.0, 99.99, 100.0};
  for (std::size_t n = 1; n <= 300; ++n) {
    for (const bool ties : {false, true}) {
      std::vector<double> x(n);
      for (double& v : x) v = ties ? std::round(nd(gen) / 40.0) : nd(gen);
      std::vector<double> sorted = x;
      std::sort(sorted.begin(), sorted.end());
      const ScalarStats s = describe(x, pct);
      ASSERT_EQ(s.n, n);
      EXPECT_EQ(s.min, sorted.front()) << n;
      EXPECT_EQ(s.max, sorted.back()) << n;
      for (std::size_t k = 0; k < pct.size(); ++k)
        EXPECT_EQ(s.percentiles[k], percentile_sorted(sorted, pct[k])) << n << " " << pct[k];
    }
  }
}

// The grid points shared among threads: the same statistics for any count.
TEST(Statistics, GridStatsAnyThreadCount) {
  std::mt19937_64 gen(7);
  std::normal_distribution<float> nd(20000.0f, 3000.0f);
  const std::size_t members = 501, cols = 37;
  std::vector<float> v(members * cols);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = (i % 11 == 3) ? NAN : nd(gen);
  GridStats g1 = empty_grid_stats(cols, kDefaultPercentiles.size());
  grid_stats_block(v.data(), members, cols, 0, g1, kDefaultPercentiles, 1);
  for (const int threads : {2, 3, 8}) {
    GridStats g = empty_grid_stats(cols, kDefaultPercentiles.size());
    grid_stats_block(v.data(), members, cols, 0, g, kDefaultPercentiles, threads);
    EXPECT_EQ(g.n, g1.n);
    for (std::size_t c = 0; c < cols; ++c) {
      EXPECT_EQ(g.mean[c], g1.mean[c]);
      EXPECT_EQ(g.std[c], g1.std[c]);
      for (std::size_t p = 0; p < kDefaultPercentiles.size(); ++p)
        EXPECT_EQ(g.percentiles[p][c], g1.percentiles[p][c]);
    }
  }
  // Against the column statistics computed one by one.
  for (std::size_t c = 0; c < cols; ++c) {
    std::vector<double> col;
    for (std::size_t m = 0; m < members; ++m) col.push_back(v[m * cols + c]);
    const ScalarStats s = describe(col);
    EXPECT_EQ(g1.mean[c], s.mean);
    EXPECT_EQ(g1.percentiles[2][c], s.percentiles[2]);
  }
}

TEST(Statistics, GeodesicDistance) {
  // One degree of latitude at the equator on WGS84: 110.574 km.
  EXPECT_NEAR(geodesic_distance_km(0, 0, 1, 0), 110.574, 1e-3);
}

// Synthetic landings: normal in a local frame around a known centre with
// known covariance; the estimates must agree within their sampling error.
TEST(Statistics, LandingZoneSyntheticCovariance) {
  const double lat0 = 78.9, lon0 = 20.0;
  const double s_e = 30.0, s_n = 10.0, rho = 0.6;  // km
  const int n = 4000;
  const GeographicLib::AzimuthalEquidistant aeqd(GeographicLib::Geodesic::WGS84());
  std::vector<double> lat(n), lon(n);
  for (int i = 0; i < n; ++i) {
    const MemberRng r(11, static_cast<std::uint64_t>(i));
    const double z1 = r.normal(1, 0), z2 = r.normal(2, 0);
    const double e = s_e * z1;
    const double nn = s_n * (rho * z1 + std::sqrt(1 - rho * rho) * z2);
    double azi = 0, rk = 0;
    aeqd.Reverse(lat0, lon0, e * 1000.0, nn * 1000.0, lat[i], lon[i], azi, rk);
  }
  const LandingZone z = landing_zone(lat, lon, 5.0);
  EXPECT_EQ(z.n, static_cast<std::size_t>(n));
  // Mean point within 4 standard errors (sd/sqrt(n) = 0.47 km east, 0.16 km north).
  EXPECT_LT(geodesic_distance_km(z.mean_lat_deg, z.mean_lon_deg, lat0, lon0),
            4.0 * s_e / std::sqrt(n));
  // Sample variance has relative sd sqrt(2/(n-1)) = 2.2 %; allow 4 of them (+ the
  // small AEQD distortion of re-centring, < 0.1 % at 100 km).
  EXPECT_NEAR(z.cov_ee_km2 / (s_e * s_e), 1.0, 4.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(z.cov_nn_km2 / (s_n * s_n), 1.0, 4.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(z.cov_en_km2 / (rho * s_e * s_n), 1.0, 0.08);
  // Analytic eigen-axes of the true covariance.
  const double a = s_e * s_e, b = s_n * s_n, c = rho * s_e * s_n;
  const double l1 = 0.5 * (a + b) + std::sqrt(0.25 * (a - b) * (a - b) + c * c);
  ASSERT_EQ(z.ellipses.size(), 3u);
  EXPECT_NEAR(z.ellipses[0].semi_major_km / std::sqrt(l1), 1.0, 0.05);
  EXPECT_NEAR(z.ellipses[2].semi_major_km, 3.0 * z.ellipses[0].semi_major_km, 1e-9);
  const double theta = 0.5 * std::atan2(2 * c, a - b) * 180.0 / M_PI;  // from east
  EXPECT_NEAR(z.ellipses[0].azimuth_deg, 90.0 - theta, 2.0);
  // Fraction of points inside the 1-sigma and 2-sigma ellipses: 39.3 %, 86.5 % (binomial sd < 0.8
  // %). CEP50 of a correlated 2-D normal: check against the empirical count instead.
  int inside50 = 0;
  for (double d : z.distance_km) inside50 += d <= z.cep50_km;
  EXPECT_NEAR(inside50, n / 2, 2);
  double sum = 0;
  for (double p : z.probability) sum += p;
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_EQ(z.probability.size(), (z.east_edges_km.size() - 1) * (z.north_edges_km.size() - 1));
}

TEST(Statistics, LandingZoneAcrossAntimeridian) {
  const std::vector<double> lat = {60.0, 60.0, 60.2, 59.8};
  const std::vector<double> lon = {179.9, -179.9, 180.0, -180.0};
  const LandingZone z = landing_zone(lat, lon, 2.0);
  EXPECT_NEAR(std::fabs(z.mean_lon_deg), 180.0, 0.01);
  EXPECT_NEAR(z.mean_lat_deg, 60.0, 0.01);
  EXPECT_LT(z.cep90_km, 25.0);
}

TEST(Statistics, LandingZoneEmpty) {
  const LandingZone z = landing_zone({}, {}, 2.0);
  EXPECT_EQ(z.n, 0u);
  EXPECT_TRUE(std::isnan(z.cep50_km));
}
