// Sobol' sensitivity indices (sensitivity.hpp): the Saltelli 2010 first-order
// and Jansen total-effect estimators on the design's own base points against
// the Ishigami function and a linear additive model (analytic indices), their
// bootstrap errors against the spread over independent seeds, and an
// end-to-end design run (structure, bounds, bitwise identity for 1 and 2
// threads).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "sabat/core/error.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/sensitivity.hpp"
#include "sabat/sabat.hpp"
#include "test_util.hpp"

using namespace sabat::ensemble;

namespace {
constexpr double kPi = std::numbers::pi;

// Evaluates f on the design of n rows built from base_point (the code the
// ensemble uses), k factors on streams 1000, 1001, ...
template <class F>
SobolIndices run_design(F f, std::size_t k, std::size_t n, SamplingMethod method,
                        std::uint64_t seed) {
  std::vector<std::uint64_t> streams;
  for (std::size_t i = 0; i < k; ++i) streams.push_back(1000 + i);
  std::vector<double> fA(n), fB(n), fAB(k * n);
  for (std::size_t j = 0; j < n; ++j) {
    const std::vector<double> a = base_point(method, seed, streams, j, 0);
    const std::vector<double> b = base_point(method, seed, streams, j, 1);
    fA[j] = f(a);
    fB[j] = f(b);
    for (std::size_t i = 0; i < k; ++i) {
      std::vector<double> ab = a;
      ab[i] = b[i];
      fAB[i * n + j] = f(ab);
    }
  }
  return sobol_indices(fA, fB, fAB, k, seed);
}

// Ishigami (a = 7, b = 0.1) on u in (0, 1)^3 mapped to (-pi, pi)^3.
constexpr double kA = 7.0, kB = 0.1;
double ishigami(const std::vector<double>& u) {
  const double x1 = -kPi + 2 * kPi * u[0], x2 = -kPi + 2 * kPi * u[1], x3 = -kPi + 2 * kPi * u[2];
  return std::sin(x1) + kA * std::sin(x2) * std::sin(x2) + kB * std::pow(x3, 4) * std::sin(x1);
}
// Analytic indices (Ishigami & Homma 1990; Saltelli et al. 2008, "Global
// Sensitivity Analysis. The Primer", Sect. 4.7).
struct Analytic {
  double s1[3], st[3];
};
Analytic ishigami_analytic() {
  const double pi4 = std::pow(kPi, 4), pi8 = std::pow(kPi, 8);
  const double v1 = 0.5 * (1 + kB * pi4 / 5) * (1 + kB * pi4 / 5);
  const double v2 = kA * kA / 8;
  const double v13 = kB * kB * pi8 * (1.0 / 18 - 1.0 / 50);
  const double v = v1 + v2 + v13;
  return {{v1 / v, v2 / v, 0.0}, {(v1 + v13) / v, v2 / v, v13 / v}};
}
}  // namespace

TEST(SobolIndices, IshigamiAnalyticValuesAreThePublishedOnes) {
  const Analytic a = ishigami_analytic();
  EXPECT_NEAR(a.s1[0], 0.3139, 1e-4);
  EXPECT_NEAR(a.s1[1], 0.4424, 1e-4);
  EXPECT_NEAR(a.st[0], 0.5576, 1e-4);
  EXPECT_NEAR(a.st[1], 0.4424, 1e-4);
  EXPECT_NEAR(a.st[2], 0.2437, 1e-4);
}

// N = 8192 rows (40 960 evaluations): every index within 4 of its own
// bootstrap sigmas of the analytic value, and those sigmas small enough
// (< 0.03) that the comparison means something. 4 sigma over 12 indices
// x 2 methods: a false failure has probability ~1e-3.
TEST(SobolIndices, IshigamiIndicesWithinTheirErrors) {
  const Analytic a = ishigami_analytic();
  for (const SamplingMethod m : {SamplingMethod::Random, SamplingMethod::Sobol}) {
    const SobolIndices s = run_design(ishigami, 3, 8192, m, 20191215);
    ASSERT_EQ(s.s1.size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) {
      SCOPED_TRACE(::testing::Message()
                   << (m == SamplingMethod::Sobol ? "sobol" : "random") << " factor " << i);
      EXPECT_LT(s.s1_se[i], 0.03);
      EXPECT_LT(s.st_se[i], 0.03);
      EXPECT_GT(s.s1_se[i], 0.0);
      EXPECT_NEAR(s.s1[i], a.s1[i], 4 * s.s1_se[i]);
      EXPECT_NEAR(s.st[i], a.st[i], 4 * s.st_se[i]);
    }
    EXPECT_NEAR(s.sum_s1, a.s1[0] + a.s1[1], 4 * s.sum_s1_se);
  }
}

// Y = 10 000 + X1 + 2 X2 + 3 X3, X uniform: S1 = ST = a_i^2 / sum a^2
// = 1/14, 4/14, 9/14. The offset is 10^4 standard deviations: an
// uncentred first-order estimator would be off by ~ offset * mean(f(A_B) -
// f(A)) / V, far outside the tolerance.
TEST(SobolIndices, LinearAdditiveModelSharesWithAnOffset) {
  auto f = [](const std::vector<double>& u) { return 1e4 + u[0] + 2 * u[1] + 3 * u[2]; };
  const SobolIndices s = run_design(f, 3, 2048, SamplingMethod::Random, 7);
  const double share[3] = {1.0 / 14, 4.0 / 14, 9.0 / 14};
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_LT(s.s1_se[i], 0.05);
    EXPECT_NEAR(s.s1[i], share[i], 4 * s.s1_se[i]) << i;
    EXPECT_NEAR(s.st[i], share[i], 4 * s.st_se[i]) << i;
  }
  // Additive: the first-order shares sum to one.
  EXPECT_NEAR(s.sum_s1, 1.0, 4 * s.sum_s1_se);
}

// The bootstrap sigma is the estimator's spread: over 40 independent seeds
// at N = 512 the standard deviation of the estimates and the mean bootstrap
// sigma agree within 35 % (the sample SD of 40 values is uncertain by
// ~11 %: 35 % is three of those).
TEST(SobolIndices, BootstrapErrorMatchesTheSpreadOverSeeds) {
  const std::size_t seeds = 40;
  std::vector<double> s1, st;
  double se1 = 0, set = 0;
  for (std::size_t q = 0; q < seeds; ++q) {
    const SobolIndices s = run_design(ishigami, 3, 512, SamplingMethod::Random, 100 + q);
    s1.push_back(s.s1[0]);
    st.push_back(s.st[2]);
    se1 += s.s1_se[0] / seeds;
    set += s.st_se[2] / seeds;
  }
  auto sd = [](const std::vector<double>& v) {
    double m = 0, ss = 0;
    for (double x : v) m += x / static_cast<double>(v.size());
    for (double x : v) ss += (x - m) * (x - m);
    return std::sqrt(ss / static_cast<double>(v.size() - 1));
  };
  EXPECT_NEAR(se1 / sd(s1), 1.0, 0.35);
  EXPECT_NEAR(set / sd(st), 1.0, 0.35);
}

TEST(SobolIndices, DegenerateInputs) {
  const std::vector<double> one = {1.0, 1.0, 1.0};
  const SobolIndices flat = sobol_indices(one, one, one, 1, 1);
  EXPECT_TRUE(std::isnan(flat.s1[0]));  // V = 0
  EXPECT_THROW(sobol_indices(one, one, std::vector<double>{1.0}, 1, 1), std::invalid_argument);
}

// The design through sabat's run: 2 sounding dates (the weather factor),
// free lift, payload and a two-parameter deviate group; 4 h flights, all
// of them at float by then.
TEST(SensitivityRun, DesignStructureBoundsAndThreadIdentity) {
  const std::string text =
      test_util::small_ensemble_text(12, 14400.0) +
      "[[uncertain]]\nname = \"gas.free_lift\"\ndistribution = \"uniform\"\nmin = 0.22\nmax = "
      "0.30\n"
      "[[uncertain]]\nname = \"payload.mass_kg\"\ndistribution = \"normal\"\nmean = 2000.0\n"
      "sigma = 100.0\n"
      "[[uncertain]]\nname = \"ballast.mass_kg\"\ndistribution = \"uniform\"\nmin = 350.0\n"
      "max = 450.0\ndeviate = \"mass\"\n"
      "[[uncertain]]\nname = \"balloon.film_mass_kg\"\ndistribution = \"uniform\"\nmin = 1350.0\n"
      "max = 1450.0\ndeviate = \"mass\"\n";
  const EnsembleConfig cfg = parse_ensemble_toml(text, "sens.toml", ".");
  sabat::RunSettings s1, s2;
  s1.threads = 1;
  s2.threads = 2;
  s1.sensitivity_base_points = s2.sensitivity_base_points = 8;
  const sabat::EnsembleOutcome o1 = sabat::run_ensemble(cfg, s1), o2 = sabat::run_ensemble(cfg, s2);
  ASSERT_TRUE(o1.sensitivity && o2.sensitivity);
  const SensitivityResult& r = *o1.sensitivity;
  // Factors: weather, free lift, payload, the "mass" group: k = 4, 8 x 6 flights.
  ASSERT_EQ(r.design.k(), 4u);
  EXPECT_EQ(r.design.factors[0], "weather");
  EXPECT_EQ(r.design.factors[3], "mass");
  EXPECT_EQ(r.design.factor_parameters[3], "ballast.mass_kg, balloon.film_mass_kg");
  ASSERT_EQ(o1.run.members.size(), 48u);
  // Pick-freeze: A_B^(i) has A's values except factor i, which is B's.
  const auto& m = o1.run.members;
  for (std::size_t j = 0; j < 8; ++j) {
    const MemberRecord &a = m[j * 6], &b = m[j * 6 + 1];
    for (std::size_t i = 0; i < 4; ++i) {
      const MemberRecord& ab = m[j * 6 + 2 + i];
      EXPECT_EQ(ab.date_index, i == 0 ? b.date_index : a.date_index);
      for (std::size_t q = 0; q < 4; ++q)
        EXPECT_EQ(ab.sampled[q], r.design.factor_of_parameter[q] == i ? b.sampled[q] : a.sampled[q])
            << j << " " << i << " " << q;
    }
  }
  EXPECT_EQ(r.rows_with_unkept, 0u);
  ASSERT_GE(r.outputs.size(), 4u);
  EXPECT_EQ(r.outputs[0], "float_altitude_m");
  for (std::size_t o = 0; o < r.outputs.size(); ++o) {
    const SobolIndices& x = r.indices[o];
    SCOPED_TRACE(r.outputs[o]);
    EXPECT_EQ(x.n, 8u);
    // Bounds within the estimators' own errors (3 sigma; N = 8 is small).
    EXPECT_LE(x.sum_s1, 1.0 + 3 * x.sum_s1_se);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_GE(x.st[i], x.s1[i] - 3 * std::hypot(x.s1_se[i], x.st_se[i]));
    }
    // Bitwise identical for 1 and 2 threads.
    const SobolIndices& y = o2.sensitivity->indices[o];
    EXPECT_EQ(std::memcmp(x.s1.data(), y.s1.data(), 4 * sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(x.st.data(), y.st.data(), 4 * sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(x.s1_se.data(), y.s1_se.data(), 4 * sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(x.st_se.data(), y.st_se.data(), 4 * sizeof(double)), 0);
  }
  // The payload mass sets the float altitude; the free lift barely does
  // (the float is where rho V = m_gross + m_gas): ST(payload) > ST(free lift).
  EXPECT_GT(r.indices[0].st[2], r.indices[0].st[1]);
  // The time to float is the free lift's.
  std::size_t fr = 0;
  while (fr < r.outputs.size() && r.outputs[fr] != "float_reached_s") ++fr;
  ASSERT_LT(fr, r.outputs.size());
  EXPECT_GT(r.indices[fr].st[1], 0.5);
  // A row with a flight not kept is dropped whole from every output, and counted.
  sabat::ensemble::EnsembleRun broken = o1.run;
  broken.members[3 * 6 + 4].failed = true;
  broken.members[3 * 6 + 4].kept = false;
  const SensitivityResult rb = compute_sensitivity(o1.prepared, r.design, broken);
  EXPECT_EQ(rb.rows_with_unkept, 1u);
  ASSERT_EQ(rb.outputs.size(), r.outputs.size());
  for (const SobolIndices& x : rb.indices) EXPECT_EQ(x.n, 7u);
  // Refused combinations name the option.
  sabat::RunSettings bad = s1;
  bad.only_member = 3;
  try {
    (void)sabat::run_ensemble(cfg, bad);
    FAIL() << "no error";
  } catch (const sabat::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--sensitivity with --member"), std::string::npos);
  }
}

TEST(SensitivityRun, NoFactorIsAnError) {
  std::string text = test_util::small_ensemble_text(4, 600.0);
  text.replace(text.find("days = [1, 2]"), 13, "days = [1]");
  const EnsembleConfig cfg = parse_ensemble_toml(text, "one.toml", ".");
  sabat::RunSettings s;
  s.sensitivity_base_points = 4;
  EXPECT_THROW((void)sabat::run_ensemble(cfg, s), sabat::InputError);
}
