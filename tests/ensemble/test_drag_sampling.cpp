// Drag-fit sampling (docs/physics.md §4): the December study's drag curves
// stay inside the fit's 1-sigma band (the SABAT paper's Fig. 1), members
// whose launch C_d leaves the physical range are rejected without killing the
// run, and the December ensemble climbs at physical speeds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/runner.hpp"
#include "sabat/ensemble/statistics.hpp"
#include "sabat/flight/config_toml.hpp"
#include "sabat/flight/flight.hpp"
#include "sabat/physics/drag.hpp"
#include "test_util.hpp"

using namespace sabat;
using namespace sabat::ensemble;

namespace {

// SABAT paper, Sec. 2.1: K_CD = 19.8 +- 1.2 m, k1 = (1.50 +- 0.78) 1e7,
// k2 = (0.86 +- 0.43) 1e-7 (1 sigma). The band's edges are the curves with
// every coefficient at mean -+ 1 sigma: Eq. 3 grows with each of them, so
// these are the extremes of the 1-sigma parameter box at every Reynolds number.
physics::DragParams paper_edge(double k) {
  physics::DragParams p;
  p.model = physics::DragModel::Variable;
  p.K_CD = 19.8 + k * 1.2;
  p.k1 = 1.50e7 + k * 0.78e7;
  p.k2 = 0.86e-7 + k * 0.43e-7;
  return p;
}

// Fraction of the members whose Eq. 3 curve leaves the band anywhere on a
// grid of speeds 0.1-50 m/s at the ground (rho 1.3) and at 30 km (rho 0.018),
// for a launch-sized and a full balloon. Relative tolerance 1e-12: the edges
// are reached exactly at z = -+1, where only rounding separates the curves.
double fraction_outside(const PreparedEnsemble& p, int n, double* z_lo, double* z_hi) {
  int outside = 0;
  *z_lo = 1e9;
  *z_hi = -1e9;
  const physics::DragParams lo = paper_edge(-1.0), hi = paper_edge(+1.0);
  for (int m = 0; m < n; ++m) {
    const flight::FlightConfig fc = member_config(p, m, nullptr, nullptr);
    physics::DragParams d = fc.drag;
    d.model = physics::DragModel::Variable;
    // The member's deviate, from K_CD (the three share it).
    const double z = (d.K_CD - 19.8) / 1.2;
    *z_lo = std::min(*z_lo, z);
    *z_hi = std::max(*z_hi, z);
    bool out = false;
    for (double rho : {1.3, 0.018})
      for (double A : {2000.0, 6000.0})
        for (double u = 0.1; u < 50.0; u *= 1.3) {
          const double dd = std::sqrt(4.0 * A / M_PI);
          auto cd = [&](const physics::DragParams& q) {
            return physics::variable_cd(q, u, rho, 1.7e-5, 9.8, A, 2000.0, dd);
          };
          const double c = cd(d), a = cd(lo), b = cd(hi);
          if (c < a * (1.0 - 1e-12) || c > b * (1.0 + 1e-12)) out = true;
        }
    outside += out ? 1 : 0;
  }
  return static_cast<double>(outside) / n;
}

}  // namespace

TEST(DragFitSampling, DecemberCurvesStayInsideTheFitBand) {
  const EnsembleConfig c =
      load_ensemble_file(std::string(SABAT_SOURCE_DIR) + "/ensembles/ny-alesund-december.toml");
  const PreparedEnsemble p = prepare_ensemble(c);
  double z_lo = 0, z_hi = 0;
  EXPECT_EQ(fraction_outside(p, 1000, &z_lo, &z_hi), 0.0);
  // The band is used, not collapsed: 1000 draws of a normal truncated to
  // [-1, 1] reach beyond +-0.95 on both sides (each side's probability of
  // staying inside is (1 - 0.0075/0.68)^1000 ~ 1e-5).
  EXPECT_LT(z_lo, -0.95);
  EXPECT_GT(z_hi, 0.95);
  // And every coefficient sits at the same deviate.
  for (int m = 0; m < 50; ++m) {
    const flight::FlightConfig fc = member_config(p, m, nullptr, nullptr);
    const double z = (fc.drag.K_CD - 19.8) / 1.2;
    EXPECT_NEAR((fc.drag.k1 - 1.50e7) / 0.78e7, z, 1e-9);
    EXPECT_NEAR((fc.drag.k2 - 0.86e-7) / 0.43e-7, z, 1e-9);
  }
}

// The test can fail: the first release's independent draws (sigma/mean ~ 0.5,
// truncated at 0) put most curves outside the band somewhere.
TEST(DragFitSampling, IndependentDrawsLeaveTheBand) {
  const std::string text = test_util::small_ensemble_text(2, 600.0) +
                           "[[uncertain]]\nname = \"drag.K_CD\"\ndistribution = "
                           "\"truncated-normal\"\nmean = 19.8\nsigma = 1.2\nmin = 0.0\n"
                           "[[uncertain]]\nname = \"drag.k1\"\ndistribution = "
                           "\"truncated-normal\"\nmean = 1.5e7\nsigma = 0.78e7\nmin = 0.0\n"
                           "[[uncertain]]\nname = \"drag.k2\"\ndistribution = "
                           "\"truncated-normal\"\nmean = 0.86e-7\nsigma = 0.43e-7\nmin = 0.0\n";
  const PreparedEnsemble p = prepare_ensemble(parse_ensemble_toml(text, "t.toml", "."));
  double z_lo = 0, z_hi = 0;
  EXPECT_GT(fraction_outside(p, 200, &z_lo, &z_hi), 0.3);
}

// A member whose drag curve gives an unphysical launch C_d flies, is recorded
// with its launch C_d, and is rejected with the reason: not kept, not failed,
// counted in n_rejected; the run goes on. k1 = 1e6 and k2 = 1e-9 make Eq. 3
// fall to ~0.02 at the launch speed (far below the 0.2 floor).
TEST(DragFitSampling, UnphysicalLaunchDragIsRejectedNotFailed) {
  const std::string text = test_util::small_ensemble_text(4, 600.0) +
                           "[[uncertain]]\nname = \"drag.k1\"\ndistribution = \"fixed\"\n"
                           "value = 1e6\n"
                           "[[uncertain]]\nname = \"drag.k2\"\ndistribution = \"uniform\"\n"
                           "min = 1e-9\nmax = 2e-9\n";
  const PreparedEnsemble p = prepare_ensemble(parse_ensemble_toml(text, "t.toml", "."));
  const EnsembleRun r = run_ensemble(p, {});
  for (const MemberRecord& m : r.members) {
    EXPECT_TRUE(m.rejected);
    EXPECT_FALSE(m.failed);
    EXPECT_FALSE(m.kept);
    EXPECT_LT(m.summary.launch_cd, 0.2);
    EXPECT_NE(m.summary.message.find("launch C_d"), std::string::npos) << m.summary.message;
    EXPECT_NE(m.summary.message.find("launch_cd_min"), std::string::npos);
  }
  const EnsembleStatistics s = compute_statistics(p, r);
  EXPECT_EQ(s.n_rejected, 4u);
  EXPECT_EQ(s.n_failed, 0u);
  EXPECT_EQ(s.n_kept, 0u);
  EXPECT_EQ(s.n_discarded, 0u);

  // The nominal curve is kept, its launch C_d inside the range.
  const PreparedEnsemble q = prepare_ensemble(
      parse_ensemble_toml(test_util::small_ensemble_text(2, 600.0), "t.toml", "."));
  const EnsembleRun rq = run_ensemble(q, {});
  for (const MemberRecord& m : rq.members) {
    EXPECT_FALSE(m.rejected);
    EXPECT_GT(m.summary.launch_cd, 0.2);
    EXPECT_LE(m.summary.launch_cd, 1.6);  // the cap of the per-axis model is inside
  }
}

// The December study's climbs are physical: 140 members (10 per date) of
// ny-alesund-december.toml, 4 h each (the ascent is over by 3 h). Large
// zero-pressure balloons climb at 4-8 m/s; the paper's December ensemble
// reports 8.4 +3.3/-2.3 m/s (84th percentile 11.7 m/s). The lowest curve of
// the band (z = -1) gives a launch C_d of 0.28 and a terminal launch ascent
// of 13.2 m/s (1 000 members: 99th percentile 11.9 m/s, maximum 12.8 m/s);
// the independent draws gave a 99th percentile of 18 m/s and a maximum of
// 35 m/s. Bound: 99th percentile <= 13 m/s, maximum <= 14 m/s.
TEST(DragFitSampling, DecemberMaxAscentSpeedIsPhysical) {
  EnsembleConfig c =
      load_ensemble_file(std::string(SABAT_SOURCE_DIR) + "/ensembles/ny-alesund-december.toml");
  c.members = 140;
  c.duration_s = 4.0 * 3600.0;
  c.flight.termination.max_flight_time_s = c.duration_s;
  c.statistics.discard_landed_before_s = 0.0;
  const PreparedEnsemble p = prepare_ensemble(c);
  const EnsembleRun r = run_ensemble(p, {});
  std::vector<double> v;
  for (const MemberRecord& m : r.members) {
    ASSERT_FALSE(m.failed) << m.summary.message;
    EXPECT_FALSE(m.rejected) << m.summary.message;
    if (std::isfinite(m.summary.max_ascent_speed_mps)) v.push_back(m.summary.max_ascent_speed_mps);
  }
  ASSERT_GT(v.size(), 100u);
  const ScalarStats st = describe(v, {99.0});
  EXPECT_LE(st.percentiles[0], 13.0);
  EXPECT_LE(st.max, 14.0);
  EXPECT_GE(st.min, 3.0);
}

// The uncapped "variable" model at the drag floor (docs/physics.md §4): above
// u_floor its drag is nearly independent of the speed (1/2 rho A pre k1 / a),
// so a balloon whose buoyancy falls below it stalls and creeps with
// |v_rel| < u_floor, where the explicit step is limited to ~ m_eff u_floor / D.
// The paper's US76 case with that model (isa-variable.toml, 4 h) stalls near
// 6 km: the summary shows the time at the floor, and the cost stays bounded
// and scales as 1/u_floor. Measured: 1.70 h at the floor, 8.7e5 evaluations;
// bound 1.2e6 (the flight must not creep towards the 2e6-step limit). With
// u_floor 4x larger the creep needs at least 2x fewer evaluations.
TEST(DragFloor, VariableModelCreepIsVisibleAndItsCostBounded) {
  const flight::FlightConfig fc =
      flight::load_flight_file(std::string(SABAT_SOURCE_DIR) + "/ensembles/isa-variable.toml");
  const auto atm = flight::make_atmosphere(fc);
  const flight::FlightResult r = flight::simulate_flight(fc, *atm, {false, false, true, nullptr});
  EXPECT_GT(r.summary.drag_floor_time_s, 1.0 * 3600.0);
  EXPECT_LT(r.summary.rhs_evaluations, 1200000);
  flight::FlightConfig f4 = fc;
  f4.drag.u_floor *= 4.0;
  const flight::FlightResult r4 = flight::simulate_flight(f4, *atm, {false, false, true, nullptr});
  EXPECT_LT(2 * r4.summary.rhs_evaluations, r.summary.rhs_evaluations);
  // The capped models never sit at the floor (C_d saturates first).
  flight::FlightConfig pa = fc;
  pa.drag.model = physics::DragModel::PerAxis;
  EXPECT_EQ(
      flight::simulate_flight(pa, *atm, {false, false, true, nullptr}).summary.drag_floor_time_s,
      0.0);
}

// [atmosphere] above_top = "none" (docs/physics.md §7): no air above each
// sounding's top. Every December 2019 date once (14 members, 5 h: the ascent
// and the first hours of float) with the drag fit of the study: no member
// rises above its data top, not by a metre (max_above_data_top_m is the
// largest of h - top over every step end and midpoint: 0 means never above).
// In the default mode the same members float above the three low tops (the
// test can fail), and the summary discloses it.
TEST(AboveTop, PaperModeNeverRisesAboveTheDataTop) {
  auto run = [](const char* file) {
    EnsembleConfig c = load_ensemble_file(std::string(SABAT_SOURCE_DIR) + "/ensembles/" + file);
    c.members = 14;
    c.duration_s = 5.0 * 3600.0;
    c.flight.termination.max_flight_time_s = c.duration_s;
    c.statistics.discard_landed_before_s = 0.0;
    const PreparedEnsemble p = prepare_ensemble(c);
    const EnsembleRun r = run_ensemble(p, {});
    return std::make_pair(r, compute_statistics(p, r));
  };
  const auto [paper, sp] = run("ny-alesund-december-paper.toml");
  for (const MemberRecord& m : paper.members) {
    ASSERT_FALSE(m.failed) << m.summary.message;
    EXPECT_EQ(m.summary.max_above_data_top_m, 0.0) << "member " << m.id;
  }
  EXPECT_EQ(sp.n_above_top, 0u);
  const auto [ext, se] = run("ny-alesund-december.toml");
  EXPECT_GE(se.n_above_top, 3u);
  EXPECT_GT(se.above_top_max_m, 1000.0);
  EXPECT_GT(se.above_top_mean_m, 0.0);
  EXPECT_LE(se.above_top_mean_m, se.above_top_max_m);
}
