// Risk arithmetic: Wilson intervals against published values, member
// judgement and candidate assessment on synthetic members with known answers.
#include <gtest/gtest.h>

#include <cmath>

#include "sabat/window/risk.hpp"

namespace sw = sabat::window;

// Newcombe R. G. (1998), "Two-sided confidence intervals for the single
// proportion: comparison of seven methods", Statistics in Medicine 17,
// 857-872, Table I, method 3 (Wilson score interval without continuity
// correction), printed to 4 decimals: tolerance 5e-5 (half the last digit).
TEST(Wilson, NewcombeTableI) {
  struct Case {
    long k, n;
    double lo, hi;
  };
  const Case cases[] = {
      {81, 263, 0.2553, 0.3662},
      {15, 148, 0.0624, 0.1605},
      {0, 20, 0.0000, 0.1611},
      {1, 29, 0.0061, 0.1718},
  };
  for (const Case& c : cases) {
    const sw::Interval i = sw::wilson_interval(c.k, c.n);
    EXPECT_NEAR(i.lo, c.lo, 5e-5) << c.k << "/" << c.n;
    EXPECT_NEAR(i.hi, c.hi, 5e-5) << c.k << "/" << c.n;
  }
}

TEST(Wilson, EdgesAndSymmetry) {
  // k = 0: upper end z^2 / (n + z^2) exactly.
  const double z2 = sw::kZ95 * sw::kZ95;
  EXPECT_DOUBLE_EQ(sw::wilson_interval(0, 200).lo, 0.0);
  EXPECT_NEAR(sw::wilson_interval(0, 200).hi, z2 / (200.0 + z2), 1e-15);
  EXPECT_DOUBLE_EQ(sw::wilson_interval(200, 200).hi, 1.0);
  for (long k = 0; k <= 30; ++k) {
    const sw::Interval a = sw::wilson_interval(k, 30), b = sw::wilson_interval(30 - k, 30);
    EXPECT_NEAR(a.lo, 1.0 - b.hi, 1e-12);
    const double p = static_cast<double>(k) / 30.0;
    EXPECT_LE(a.lo, p);
    EXPECT_GE(a.hi, p);
  }
  const sw::Interval none = sw::wilson_interval(0, 0);
  EXPECT_EQ(none.lo, 0.0);
  EXPECT_EQ(none.hi, 1.0);
}

namespace {
sabat::ensemble::MemberRecord member(
    double float_alt, double float_dur, double lat, double lon, double dist_km,
    sabat::flight::FlightStatus st = sabat::flight::FlightStatus::CutDown) {
  sabat::ensemble::MemberRecord m;
  m.failed = false;
  m.summary.status = st;
  m.summary.float_altitude_m = float_alt;
  m.summary.float_duration_s = float_dur;
  if (st == sabat::flight::FlightStatus::CutDown || st == sabat::flight::FlightStatus::Landed) {
    m.summary.landing_lat_deg = lat;
    m.summary.landing_lon_deg = lon;
    m.landing_distance_km = dist_km;
  }
  return m;
}

sw::Mission square_mission() {
  sw::Mission m;
  m.min_float_altitude_m = 30000.0;
  m.min_float_duration_s = 20000.0;
  m.max_landing_distance_km = 300.0;
  sabat::geo::Area a;
  sabat::geo::Polygon p;
  p.outer = sabat::geo::make_ring({{0, 0}, {10, 0}, {10, 10}, {0, 10}, {0, 0}});
  a.polygons.push_back(p);
  m.recovery.push_back(a);
  m.recovery_on_land = false;
  m.shoreline = nullptr;  // no land/sea: at_sea never fails
  return m;
}
}  // namespace

TEST(Risk, JudgeMember) {
  const sw::Mission m = square_mission();
  using R = sw::Risk;
  auto f = [](const sw::MemberOutcome& o, R r) { return o.fails[static_cast<std::size_t>(r)]; };
  const sw::MemberOutcome good = sw::judge_member(member(31000, 25000, 5, 5, 100), m);
  for (std::size_t r = 0; r < sw::kNumRisks; ++r) EXPECT_FALSE(good.fails[r]) << r;
  const sw::MemberOutcome low = sw::judge_member(member(29000, 25000, 5, 5, 100), m);
  EXPECT_TRUE(f(low, R::FloatTooLow));
  EXPECT_FALSE(f(low, R::FloatTooShort));
  const sw::MemberOutcome never = sw::judge_member(member(NAN, NAN, 5, 5, 100), m);
  EXPECT_TRUE(f(never, R::FloatTooLow));
  EXPECT_TRUE(f(never, R::FloatTooShort));
  const sw::MemberOutcome out = sw::judge_member(member(31000, 25000, 15, 5, 400), m);
  EXPECT_TRUE(f(out, R::OutsideRecovery));
  EXPECT_TRUE(f(out, R::TooFar));
  EXPECT_FALSE(f(out, R::AtSea));
  const sw::MemberOutcome aloft =
      sw::judge_member(member(31000, 25000, 0, 0, 0, sabat::flight::FlightStatus::TimeLimit), m);
  EXPECT_FALSE(aloft.landed);
  EXPECT_TRUE(f(aloft, R::OutsideRecovery));
  EXPECT_TRUE(f(aloft, R::TooFar));
  EXPECT_FALSE(f(aloft, R::ForbiddenZone));
  sabat::ensemble::MemberRecord failed = member(31000, 25000, 5, 5, 100);
  failed.failed = true;
  EXPECT_FALSE(sw::judge_member(failed, m).evaluated);
}

TEST(Risk, AssessAndRank) {
  const sw::Mission m = square_mission();
  // 20 members: 3 too low, 1 outside and too far, 1 numerical failure.
  std::vector<sw::MemberOutcome> a;
  for (int i = 0; i < 20; ++i) {
    sabat::ensemble::MemberRecord r =
        member(i < 3 ? 25000 : 31000, 25000, i == 3 ? 20 : 5, 5, i == 3 ? 500 : 50);
    if (i == 19) r.failed = true;
    a.push_back(sw::judge_member(r, m));
  }
  const sw::CandidateRisks c = sw::assess(a, m);
  const sw::RiskEstimate& low = c.risk[static_cast<std::size_t>(sw::Risk::FloatTooLow)];
  EXPECT_EQ(low.n, 19);
  EXPECT_EQ(low.k, 3);
  EXPECT_DOUBLE_EQ(low.p, 3.0 / 19.0);
  EXPECT_DOUBLE_EQ(low.ci.lo, sw::wilson_interval(3, 19).lo);
  EXPECT_FALSE(c.risk[static_cast<std::size_t>(sw::Risk::ForbiddenZone)].applicable);
  EXPECT_FALSE(c.go);  // 3/19 = 0.158 > 0.1
  EXPECT_EQ(c.deciding, static_cast<std::size_t>(sw::Risk::FloatTooLow));
  EXPECT_NEAR(c.margin, (3.0 / 19.0) / 0.1, 1e-12);

  // All good: go; ranked before the no-go one.
  std::vector<sw::MemberOutcome> b;
  for (int i = 0; i < 20; ++i) b.push_back(sw::judge_member(member(31000, 25000, 5, 5, 50), m));
  const sw::CandidateRisks g = sw::assess(b, m);
  EXPECT_TRUE(g.go);
  // Every p = 0: no risk decides (not the first risk of the table).
  EXPECT_EQ(g.deciding, sw::kNoDecidingRisk);
  EXPECT_STREQ(sw::deciding_risk_name(g), "none");
  EXPECT_EQ(g.margin, 0.0);
  // One member too low: that risk decides, although the day stays go (1/20 < 0.1).
  std::vector<sw::MemberOutcome> one = b;
  one[7] = sw::judge_member(member(25000, 25000, 5, 5, 50), m);
  const sw::CandidateRisks g1 = sw::assess(one, m);
  EXPECT_TRUE(g1.go);
  EXPECT_STREQ(sw::deciding_risk_name(g1), "float_too_low");
  sw::Mission upper = m;
  upper.go_rule = sw::GoRule::Upper;  // 0/20: upper bound 0.16 > 0.1
  EXPECT_FALSE(sw::assess(b, upper).go);
  // With the upper bound every risk is judged > 0: one decides.
  EXPECT_LT(sw::assess(b, upper).deciding, sw::kNumRisks);
  const std::vector<std::size_t> order = sw::rank({c, g, c}, {1.0, 2.0, 0.5});
  ASSERT_EQ(order.size(), 3u);
  EXPECT_EQ(order[0], 1u);
  EXPECT_EQ(order[1], 2u);  // equal risks: the earlier launch first
  EXPECT_EQ(order[2], 0u);
}

// The adaptive allocation's stopping rule: a verdict is settled when some
// applicable risk's 95 % Wilson interval is wholly above its threshold
// (no-go), or every applicable one is wholly below (go). Hand-computed
// intervals: 3 of 19 failing gives [0.055, 0.376], straddling 0.1 (not
// settled); 19 of 19 gives [0.832, 1] > 0.1 (settled no-go); 0 of 20 gives
// [0, 0.161], not below 0.1 (not settled), 0 of 40 [0, 0.0876] < 0.1
// (settled go); nothing evaluated is never settled.
TEST(Risk, VerdictSettled) {
  sw::Mission m = square_mission();
  auto judged = [&](int n, int k_low) {
    std::vector<sw::MemberOutcome> v;
    for (int i = 0; i < n; ++i)
      v.push_back(sw::judge_member(member(i < k_low ? 25000 : 31000, 25000, 5, 5, 50), m));
    return sw::assess(v, m);
  };
  EXPECT_NEAR(sw::wilson_interval(3, 19).lo, 0.0552, 5e-4);
  EXPECT_FALSE(sw::verdict_settled(judged(19, 3), m));
  EXPECT_TRUE(sw::verdict_settled(judged(19, 19), m));
  EXPECT_FALSE(sw::verdict_settled(judged(20, 0), m));
  EXPECT_NEAR(sw::wilson_interval(0, 40).hi, 0.0876, 5e-4);
  EXPECT_TRUE(sw::verdict_settled(judged(40, 0), m));
  EXPECT_TRUE(judged(40, 0).go);
  EXPECT_FALSE(sw::verdict_settled(sw::assess({}, m), m));
  // A settled no-go stays a no-go under either go rule.
  m.go_rule = sw::GoRule::Upper;
  EXPECT_TRUE(sw::verdict_settled(judged(19, 19), m));
  EXPECT_FALSE(judged(19, 19).go);
}
