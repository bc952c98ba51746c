// Importance sampling of small risks (window/importance.hpp) on cases with a
// known answer: the "risk" is an analytic function of parameters sampled
// exactly as an ensemble samples them (normal, uniform, lognormal, a
// deviate group), so its probability is exact, and the estimator's bias,
// its reported standard error and its variance reduction are measured over
// many seeds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "sabat/ensemble/parameters.hpp"
#include "sabat/ensemble/rng.hpp"
#include "sabat/window/importance.hpp"

namespace sw = sabat::window;
namespace se = sabat::ensemble;

namespace {

se::UncertainParameter parameter(const char* name, const se::Distribution& d,
                                 const char* deviate = "") {
  se::UncertainParameter u;
  const se::ParameterInfo* info = se::find_parameter(name);
  u.name = std::string(info->name);
  u.id = info->id;
  u.distribution = d;
  u.deviate = deviate;
  return u;
}

// Four parameters on three streams: drag.K_CD and drag.k1 a deviate group
// (one stream), a uniform and a lognormal.
se::EnsembleConfig config(std::uint64_t seed) {
  se::EnsembleConfig c;
  c.seed = seed;
  c.uncertain = {parameter("drag.K_CD", se::Distribution::normal(10.0, 2.0), "fit"),
                 parameter("balloon.c_add", se::Distribution::uniform(0.0, 1.0)),
                 parameter("drag.k1", se::Distribution::normal(5.0, 1.0), "fit"),
                 parameter("thermal.eps", se::Distribution::lognormal(1.0, 0.5))};
  return c;
}

constexpr double kT = 3.090232306167813;  // Q(kT) = 1e-3

struct Event {
  const char* name;
  double exact;
  // fails from the sampled values (file order)
  bool (*fails)(const std::vector<double>&);
};
const Event kEvents[] = {
    {"normal above mean + 3.09 sigma", 1e-3,
     [](const std::vector<double>& x) { return x[0] > 10.0 + 2.0 * kT; }},
    {"uniform above 0.999", 1e-3, [](const std::vector<double>& x) { return x[1] > 0.999; }},
    {"lognormal above median exp(3.09 sigma_ln)", 1e-3,
     [](const std::vector<double>& x) { return x[3] > std::exp(0.5 * kT); }},
};

// The surrogate outputs of a draw: the values themselves (the fit regresses
// them on z), the lognormal as its logarithm; landing longitude constant.
std::array<double, sw::kSurrogateOutputs> outputs(const std::vector<double>& x) {
  return {x[0], x[1], std::log(x[3]), 0.0, x[2]};
}
std::vector<double> values_of(const std::array<double, sw::kSurrogateOutputs>& y) {
  return {y[0], y[1], y[4], std::exp(y[2])};
}

// Surrogate points of the fit: fewer than the window's 20 000 (the fit
// only sets the proposal; the estimate is unbiased whatever it is), ~240
// failing points for these events.
constexpr std::int64_t kPoints = 4000;

struct SeedRun {
  sw::WeightedEstimate e;
  sw::Proposal q;
};

// One seed: a pilot of 20 nominal draws (members 0-19), the proposal fitted
// to them, then n draws from the proposal (members 20 ...).
SeedRun run_seed(std::uint64_t seed, const Event& ev, std::int64_t n) {
  const se::EnsembleConfig c = config(seed);
  const sw::StreamLayout l = sw::stream_layout(c);
  std::vector<std::vector<double>> z;
  std::vector<std::array<double, sw::kSurrogateOutputs>> y;
  const sw::Proposal none;
  for (std::int64_t m = 0; m < 20; ++m) {
    const sw::Draw d = sw::proposal_draw(c, l, none, m);
    z.push_back(d.z);
    y.push_back(outputs(d.values));
  }
  SeedRun r;
  r.q = sw::fit_proposal(
      z, y, l.random,
      [&ev](const std::array<double, sw::kSurrogateOutputs>& yy) {
        return ev.fails(values_of(yy));
      },
      seed, 0, kPoints);
  std::vector<double> w;
  std::vector<bool> f;
  for (std::int64_t m = 20; m < 20 + n; ++m) {
    const sw::Draw d = sw::proposal_draw(c, l, r.q, m);
    w.push_back(d.weight);
    f.push_back(ev.fails(d.values));
  }
  r.e = sw::weighted_estimate(w, f, r.q.defensive);
  return r;
}

}  // namespace

TEST(Importance, StreamLayoutFollowsTheDeviateGroups) {
  const sw::StreamLayout l = sw::stream_layout(config(1));
  ASSERT_EQ(l.streams.size(), 3u);
  EXPECT_EQ(l.of_parameter, (std::vector<std::size_t>{0, 1, 0, 2}));
  EXPECT_EQ(l.streams[0],
            std::min(se::find_parameter("drag.K_CD")->id, se::find_parameter("drag.k1")->id));
}

// Without a proposal a draw is the ensemble's own (member_config's values,
// bitwise); with one, the members of the nominal component are too, the
// mixture's share is the defensive fraction, every weight is <= 1/a, and
// the weights average to 1 (E_q[phi/q] = 1 exactly).
TEST(Importance, DrawsAndWeights) {
  const se::EnsembleConfig c = config(7);
  const sw::StreamLayout l = sw::stream_layout(c);
  se::PreparedEnsemble p;
  p.config = c;
  sw::Proposal q;
  q.shift = {2.0, -1.0, 0.5};
  const std::int64_t n = 40000;
  double sw1 = 0.0, sw2 = 0.0;
  std::int64_t shifted = 0;
  for (std::int64_t m = 0; m < n; ++m) {
    const sw::Draw plain = sw::proposal_draw(c, l, sw::Proposal{}, m);
    const sw::Draw d = sw::proposal_draw(c, l, q, m);
    if (m < 50) {
      // the ensemble's member_config draws the same values (its private
      // sampling path; a Fixed-only base flight is enough for the values)
      const se::MemberRng rng(c.seed, static_cast<std::uint64_t>(m));
      for (std::size_t i = 0; i < c.uncertain.size(); ++i) {
        const double u = rng.uniform(static_cast<std::uint64_t>(se::Stream::ParameterBase) +
                                     static_cast<std::uint64_t>(l.streams[l.of_parameter[i]]));
        const double x = c.uncertain[i].distribution.sample(u);
        EXPECT_EQ(std::memcmp(&x, &plain.values[i], sizeof x), 0) << m << " " << i;
      }
    }
    EXPECT_EQ(plain.weight, 1.0);
    if (!d.shifted) {
      EXPECT_EQ(d.values, plain.values) << m;
    } else {
      ++shifted;
      for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(d.z[k], plain.z[k] + q.shift[k], 1e-12);
    }
    EXPECT_LE(d.weight, 1.0 / q.defensive);
    EXPECT_DOUBLE_EQ(d.weight, sw::likelihood_ratio(q, d.z));
    sw1 += d.weight;
    sw2 += d.weight * d.weight;
  }
  const double nn = static_cast<double>(n);
  const double mean = sw1 / nn, se_mean = std::sqrt((sw2 / nn - mean * mean) / nn);
  // 4 standard errors: a false failure once in ~16 000 runs.
  EXPECT_NEAR(mean, 1.0, 4.0 * se_mean);
  const double share = static_cast<double>(shifted) / nn;
  EXPECT_NEAR(share, 1.0 - q.defensive, 4.0 * std::sqrt(0.25 / nn));
}

// The estimator itself: weights 1 give k/n; a few failing members keep the
// interval's upper end at least at the defensive bound; at least
// kNormalMinFailures give the normal interval.
TEST(Importance, WeightedEstimateAndItsInterval) {
  std::vector<double> w(100, 1.0);
  std::vector<bool> f(100, false);
  for (int i = 0; i < 3; ++i) f[static_cast<std::size_t>(i)] = true;
  sw::WeightedEstimate e = sw::weighted_estimate(w, f, 0.5);
  EXPECT_DOUBLE_EQ(e.p, 0.03);
  EXPECT_EQ(e.k, 3);
  EXPECT_DOUBLE_EQ(e.ess, 100.0);
  EXPECT_NEAR(e.se, std::sqrt(0.03 * 0.97 / 99.0), 1e-12);
  EXPECT_EQ(e.ci.lo, 0.0);
  EXPECT_DOUBLE_EQ(e.ci.hi, std::min(1.0, sw::wilson_interval(3, 100).hi / 0.5));
  // No failure: p = 0, se = 0, yet the upper end is the bound, not 0.
  e = sw::weighted_estimate(w, std::vector<bool>(100, false), 0.5);
  EXPECT_EQ(e.p, 0.0);
  EXPECT_GT(e.ci.hi, 0.07);
  for (int i = 0; i < 20; ++i) f[static_cast<std::size_t>(i)] = true;
  e = sw::weighted_estimate(w, f, 0.5);
  EXPECT_NEAR(e.ci.lo, 0.2 - sw::kZ95 * e.se, 1e-15);
  EXPECT_NEAR(e.ci.hi, 0.2 + sw::kZ95 * e.se, 1e-15);
}

// Unbiasedness on P(X > t) = 1e-3 for a normal, a uniform and a lognormal
// parameter: 400 seeds of (20-member pilot, fitted proposal, 2 000 members
// from it; the fit on 4 000 surrogate points). The mean of the 400 estimates is within 4 of its
// standard errors of the exact p (a false failure once in ~16 000 runs); the reported standard
// errors (rms over seeds) match the spread of the estimates over seeds within 15 % (the spread's
// own sampling error over 400 seeds is ~4-8 % for these weight distributions); the 95 % interval
// covers p in at least 90 % of the seeds; and the variance is below plain
// Monte Carlo's p(1 - p)/n by at least 60x, 25x and 50x (measured 128x,
// 54x and 114x, docs/window-file.md; the factor's own sampling error over
// 400 seeds is ~15 %, so half the measured factor fails only on a real loss).
TEST(Importance, UnbiasedWithCalibratedErrorsOnKnownAnswers) {
  const int seeds = 400;
  const std::int64_t n = 2000;
  const double min_vrf[] = {60.0, 25.0, 50.0};
  for (std::size_t k = 0; k < 3; ++k) {
    const Event& ev = kEvents[k];
    double s = 0.0, s2 = 0.0, sse2 = 0.0;
    int covered = 0, active = 0;
    for (int i = 0; i < seeds; ++i) {
      const SeedRun r = run_seed(1000u + static_cast<std::uint64_t>(i), ev, n);
      active += r.q.active() ? 1 : 0;
      s += r.e.p;
      s2 += r.e.p * r.e.p;
      sse2 += r.e.se * r.e.se;
      covered += (r.e.ci.lo <= ev.exact && ev.exact <= r.e.ci.hi) ? 1 : 0;
    }
    const double ns = seeds;
    const double mean = s / ns;
    const double sd = std::sqrt((s2 / ns - mean * mean) * ns / (ns - 1.0));
    const double rms_se = std::sqrt(sse2 / ns);
    const double vrf = ev.exact * (1.0 - ev.exact) / static_cast<double>(n) / (sd * sd);
    std::printf(
        "%s: active %d/%d, mean %.4g (exact %.4g, %.2f se), sd %.3g, rms se %.3g "
        "(ratio %.3f), coverage %.3f, variance reduction %.1fx\n",
        ev.name, active, seeds, mean, ev.exact, (mean - ev.exact) / (sd / std::sqrt(ns)), sd,
        rms_se, rms_se / sd, covered / ns, vrf);
    EXPECT_EQ(active, seeds) << ev.name;
    EXPECT_NEAR(mean, ev.exact, 4.0 * sd / std::sqrt(ns)) << ev.name;
    EXPECT_NEAR(rms_se / sd, 1.0, 0.15) << ev.name;
    EXPECT_GE(covered / ns, 0.90) << ev.name;
    EXPECT_GE(vrf, min_vrf[k]) << ev.name;
  }
}

// The fit is a pure function of the pilot and the seed; a risk the
// surrogate never reaches gives no proposal (plain sampling).
TEST(Importance, FitIsDeterministicAndDeclinesWhenNothingFails) {
  const SeedRun a = run_seed(5, kEvents[0], 100), b = run_seed(5, kEvents[0], 100);
  ASSERT_TRUE(a.q.active());
  EXPECT_EQ(a.q.shift, b.q.shift);
  EXPECT_EQ(std::memcmp(&a.e.p, &b.e.p, sizeof(double)), 0);
  // The normal event's optimal mean shift is E[z | z > 3.09] = phi(t)/Q(t)
  // = 3.367 on the drag stream, 0 on the others.
  EXPECT_NEAR(a.q.shift[0], 3.367, 0.1);
  EXPECT_NEAR(a.q.shift[1], 0.0, 0.1);
  const Event never{"never", 0.0, [](const std::vector<double>& x) { return x[1] > 100.0; }};
  const SeedRun c = run_seed(5, never, 100);
  EXPECT_FALSE(c.q.active());
  EXPECT_EQ(c.q.fit_hits, 0);
  EXPECT_EQ(c.e.p, 0.0);
}
