// RNG streams and distributions: known-answer vectors, reproducibility,
// stream independence and moments with statistically justified tolerances.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "sabat/ensemble/distribution.hpp"
#include "sabat/ensemble/parameters.hpp"
#include "sabat/ensemble/rng.hpp"

using namespace sabat::ensemble;

// Random123 kat_vectors for philox4x64 with 10 rounds (counter[4], key[2] -> 4 words).
TEST(Rng, PhiloxKnownAnswerVectors) {
  struct Kat {
    std::uint64_t ctr[4], key[2], out[4];
  };
  const Kat kats[] = {
      {{0, 0, 0, 0},
       {0, 0},
       {0x16554d9eca36314cULL, 0xdb20fe9d672d0fdcULL, 0xd7e772cee186176bULL,
        0x7e68b68aec7ba23bULL}},
      {{~0ULL, ~0ULL, ~0ULL, ~0ULL},
       {~0ULL, ~0ULL},
       {0x87b092c3013fe90bULL, 0x438c3c67be8d0224ULL, 0x9cc7d7c69cd777b6ULL,
        0xa09caebf594f0ba0ULL}},
      {{0x243f6a8885a308d3ULL, 0x13198a2e03707344ULL, 0xa4093822299f31d0ULL, 0x082efa98ec4e6c89ULL},
       {0x452821e638d01377ULL, 0xbe5466cf34e90c6cULL},
       {0xa528f45403e61d95ULL, 0x38c72dbd566e9788ULL, 0xa5a1610e72fd18b5ULL,
        0x57bd43b5e52b7fe6ULL}},
  };
  for (const Kat& k : kats) {
    const PhiloxBlock b = philox4x64_10(k.ctr, k.key);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(b.w[i], k.out[i]) << "word " << i;
  }
}

TEST(Rng, UniformIsOpenInterval) {
  EXPECT_GT(uniform_from_bits(0), 0.0);
  EXPECT_LT(uniform_from_bits(~0ULL), 1.0);
  EXPECT_EQ(uniform_from_bits(0), 0x1.0p-53);
  EXPECT_EQ(uniform_from_bits(~0ULL), 1.0 - 0x1.0p-53);
  EXPECT_EQ(uniform_from_bits(1ULL << 63), 0.5 + 0x1.0p-53);
}

TEST(Rng, ReproducibleAndStreamsIndependent) {
  const MemberRng a(42, 7), b(42, 7), other_member(42, 8), other_seed(43, 7);
  EXPECT_EQ(a.uniform(Stream::DateChoice, 3), b.uniform(Stream::DateChoice, 3));
  EXPECT_NE(a.uniform(Stream::DateChoice, 3), other_member.uniform(Stream::DateChoice, 3));
  EXPECT_NE(a.uniform(Stream::DateChoice, 3), other_seed.uniform(Stream::DateChoice, 3));
  EXPECT_NE(a.uniform(1000, 0), a.uniform(1001, 0));
  EXPECT_NE(a.uniform(1000, 0), a.uniform(1000, 1));
}

// Moments of n uniforms across members: mean 1/2 with sd 1/sqrt(12 n); 5 sd bound.
TEST(Rng, UniformAndNormalMoments) {
  const int n = 200000;
  double su = 0.0, sn = 0.0, sn2 = 0.0, corr = 0.0;
  for (int m = 0; m < n; ++m) {
    const MemberRng r(2024, static_cast<std::uint64_t>(m));
    const double u = r.uniform(1000, 0);
    const double v = r.uniform(1001, 0);
    su += u;
    corr += (u - 0.5) * (v - 0.5);
    const double z = r.normal(1002, 0);
    sn += z;
    sn2 += z * z;
  }
  const double dn = n;
  EXPECT_NEAR(su / dn, 0.5, 5.0 / std::sqrt(12.0 * dn));
  EXPECT_NEAR(sn / dn, 0.0, 5.0 / std::sqrt(dn));
  // var of z^2 is 2: mean of z^2 within 5 sqrt(2/n) of 1.
  EXPECT_NEAR(sn2 / dn, 1.0, 5.0 * std::sqrt(2.0 / dn));
  // Correlation of two streams: cov has sd (1/12)/sqrt(n).
  EXPECT_NEAR(corr / dn, 0.0, 5.0 / (12.0 * std::sqrt(dn)));
}

TEST(Rng, NormalQuantileAccuracy) {
  EXPECT_NEAR(normal_quantile(0.975), 1.959963984540054, 1e-14);
  EXPECT_NEAR(normal_quantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(normal_quantile(0.84134474606854293), 1.0, 1e-13);
  EXPECT_NEAR(normal_quantile(1e-10), -6.361340902404056, 1e-12);
  EXPECT_NEAR(normal_quantile(1.0 - 1e-10), 6.361340889697422, 1e-6);  // 1 - 1e-10 is not exact
  for (double p : {1e-300, 1e-20, 1e-5, 0.01, 0.02425, 0.1, 0.3, 0.7, 0.9, 0.99}) {
    const double x = normal_quantile(p);
    EXPECT_NEAR(normal_cdf(x) / p, 1.0, 1e-13) << p;
  }
  EXPECT_TRUE(std::isinf(normal_quantile(0.0)));
  EXPECT_TRUE(std::isnan(normal_quantile(1.5)));
}

namespace {
void check_moments(const Distribution& d, int n = 100000) {
  ASSERT_EQ(d.check(), "");
  double s = 0.0, s2 = 0.0;
  for (int m = 0; m < n; ++m) {
    const double x = d.sample(MemberRng(7, static_cast<std::uint64_t>(m)).uniform(1000, 0));
    s += x;
    s2 += x * x;
    if (d.kind == DistributionKind::TruncatedNormal || d.kind == DistributionKind::Uniform) {
      ASSERT_GE(x, d.min);
      ASSERT_LE(x, d.max);
    }
  }
  const double mean = s / n;
  const double sd = std::sqrt(std::max(s2 / n - mean * mean, 0.0));
  const double sigma = d.theoretical_std();
  EXPECT_NEAR(mean, d.theoretical_mean(), 4.0 * sigma / std::sqrt(n) + 1e-15) << d.describe();
  // sd of the sample sd ~ sigma sqrt((kurtosis - 1) / 4n); 10 sigma/sqrt(n) covers the lognormal
  // used.
  EXPECT_NEAR(sd, sigma, 10.0 * sigma / std::sqrt(n) + 1e-15) << d.describe();
}
}  // namespace

TEST(Distribution, Moments) {
  check_moments(Distribution::fixed(3.5));
  check_moments(Distribution::normal(19.8, 1.2));
  check_moments(Distribution::truncated_normal(1.50e7, 0.78e7, 0.0, INFINITY));
  check_moments(Distribution::truncated_normal(0.86e-7, 0.43e-7, 0.0, INFINITY));
  check_moments(Distribution::truncated_normal(0.0, 1.0, 2.0, 3.0));  // upper tail only
  check_moments(Distribution::truncated_normal(0.0, 1.0, -1.0, 1.0));
  check_moments(Distribution::uniform(-600.0, 600.0));
  check_moments(Distribution::lognormal(2.0, 0.3));
}

TEST(Distribution, TruncatedFarTailStaysInside) {
  const Distribution d = Distribution::truncated_normal(0.0, 1.0, 8.0, INFINITY);
  ASSERT_EQ(d.check(), "");
  for (double u : {1e-12, 0.5, 1.0 - 1e-12}) {
    const double x = d.sample(u);
    EXPECT_GE(x, 8.0);
    EXPECT_LT(x, 12.0);
  }
}

TEST(Distribution, Validation) {
  EXPECT_NE(Distribution::normal(1.0, -1.0).check().find("sigma = -1"), std::string::npos);
  EXPECT_NE(Distribution::uniform(2.0, 1.0).check(), "");
  EXPECT_NE(Distribution::truncated_normal(0.0, 1.0, 1.0, 1.0).check(), "");
  EXPECT_NE(Distribution::truncated_normal(0.0, 1.0, 50.0, 60.0).check(), "");  // no mass
  EXPECT_NE(Distribution::lognormal(-1.0, 0.1).check(), "");
  EXPECT_NE(Distribution::lognormal(1.0, -0.1).check(), "");
  EXPECT_EQ(Distribution::normal(1.0, 0.0).check(), "");
  EXPECT_THROW(parse_distribution_kind("gauss"), std::invalid_argument);
  EXPECT_EQ(parse_distribution_kind("truncated-normal"), DistributionKind::TruncatedNormal);
}

TEST(Parameters, TableHasFixedUniqueIds) {
  const auto t = parameter_table();
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_EQ(t[i].id, static_cast<int>(i));
  ASSERT_NE(find_parameter("drag.K_CD"), nullptr);
  EXPECT_EQ(find_parameter("drag.kcd"), nullptr);
  sabat::flight::FlightConfig c;
  c.gas.mass_kg = 100.0;
  find_parameter("gas.free_lift")->apply(c, 0.1);
  EXPECT_EQ(c.gas.free_lift, 0.1);
  EXPECT_TRUE(std::isnan(c.gas.mass_kg));
  c.launch.time_unix = 1000.0;
  find_parameter("launch.time_offset_s")->apply(c, 60.0);
  EXPECT_EQ(c.launch.time_unix, 1060.0);
}
