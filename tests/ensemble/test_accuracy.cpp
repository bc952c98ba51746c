// Integration accuracy: the December study's balloon flown with the default
// integration stays within stated bounds of the reference integration
// (flight/reference.hpp), member by member, over whole 10 h flights; and the
// comparison itself against hand-computed cases.
#include <gtest/gtest.h>

#include <cmath>

#include "sabat/core/error.hpp"
#include "sabat/ensemble/accuracy.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/runner.hpp"
#include "sabat/flight/reference.hpp"

using namespace sabat;
using namespace sabat::ensemble;

namespace {

MemberRecord member(std::int64_t id, double float_alt, double reached, double lat, double lon,
                    double ascent) {
  MemberRecord m;
  m.id = id;
  m.failed = false;
  m.summary.status = flight::FlightStatus::TimeLimit;
  m.summary.float_altitude_m = float_alt;
  m.summary.float_reached_s = reached;
  m.summary.final_lat_deg = lat;
  m.summary.final_lon_deg = lon;
  m.summary.max_ascent_speed_mps = ascent;
  m.summary.steps = 100;
  return m;
}

}  // namespace

TEST(Accuracy, ComparisonOfHandMadeRuns) {
  EnsembleRun a, b;
  a.members = {member(0, 30000.0, 7000.0, 0.0, 10.0, 5.0),
               member(1, 30010.0, 7100.0, 0.0, 20.0, 6.0), member(2, 30020.0, NAN, 0.0, 30.0, 7.0)};
  b.members = {member(0, 30001.0, 7000.5, 1.0, 10.0, 5.0),
               member(1, 30007.0, 7100.0, 0.0, 20.0, 6.2),
               member(2, 30020.0, 7200.0, 0.0, 30.0, 7.0)};
  b.members[2].summary.steps = 400;
  const AccuracyReport r = compare_runs(a, b);
  EXPECT_EQ(r.n_members, 3);
  EXPECT_EQ(r.n_failed, 0);
  // Float altitude: deviations -1, +3, 0 m; reference values 30001, 30007, 30020 m.
  EXPECT_DOUBLE_EQ(r.float_altitude_m.max_abs, 3.0);
  EXPECT_EQ(r.float_altitude_m.worst_member, 1);
  EXPECT_NEAR(r.float_altitude_m.rms, std::sqrt(10.0 / 3.0), 1e-12);
  EXPECT_NEAR(r.float_altitude_m.reference_spread, 9.712534856, 1e-8);  // sample sigma
  // Full inflation: member 2 never inflates in the fast run: one-sided, not compared.
  EXPECT_EQ(r.float_reached_s.n, 2);
  EXPECT_EQ(r.float_reached_s.n_one_sided, 1);
  EXPECT_DOUBLE_EQ(r.float_reached_s.max_abs, 0.5);
  EXPECT_NEAR(r.max_ascent_speed_mps.max_abs, 0.2, 1e-12);
  // Final position: 1 degree of latitude at the equator on WGS84 is 110.574 km
  // (the meridian arc 0 -> 1 deg, e.g. the tables of any geodesy text).
  EXPECT_NEAR(r.final_position_km.max_abs, 110.574, 1e-3);
  EXPECT_EQ(r.final_position_km.worst_member, 0);
  EXPECT_NEAR(r.steps_ratio, 600.0 / 300.0, 1e-12);
  // Mismatched member lists are refused.
  b.members.pop_back();
  EXPECT_THROW(compare_runs(a, b), InputError);
}

TEST(Accuracy, ReferenceSettings) {
  flight::IntegratorConfig ic;
  ic.method = flight::IntegratorMethod::RK4;
  ic.output_interval_s = 60.0;
  flight::use_reference_integrator(ic);
  EXPECT_EQ(ic.method, flight::IntegratorMethod::DormandPrince54);
  EXPECT_EQ(ic.rtol, 1e-10);
  EXPECT_EQ(ic.max_step_s, 5.0);
  EXPECT_EQ(ic.output_interval_s, 60.0);  // the sampling is kept
}

// 12 members of ensembles/ny-alesund-december.toml (12 different soundings,
// every uncertain parameter sampled), 10 h each, default against reference.
// Measured (default rtol 3e-4, atol_scale 3e-6, max step 60 s, PI step
// control; main e30ea56): the largest deviations are 0.21 m in float
// altitude, 0.31 s in the time to full inflation, 0.087 km in the final
// position and 0.004 m/s in the maximum ascent speed (before the rounding
// changes of the right-hand side's speed-up: 0.26 m, 0.23 s, 0.18 km,
// 0.005 m/s; at the former rtol 1e-4, atol_scale 1e-6:
// 0.24 m, 0.09 s, 0.081 km, 0.002 m/s; at rtol 1e-6: 0.08 m, 0.08 s,
// 0.023 km, 6e-4 m/s). The bounds leave room for cheaper step control yet stay far
// below the ensemble's own spread (reference run, same 12 members): float
// altitude 5 m against a spread of 123 m (1 sigma), full inflation 30 s
// against 942 s, final position 1 km against 342 km (RMS distance from the
// mean final position), ascent speed 0.05 m/s against 2.2 m/s: each bound is
// at most 3 % of the spread, so no statistic of the study can move by more
// than a few percent of its width.
TEST(Accuracy, DefaultIntegrationAgainstReferenceDecember) {
  EnsembleConfig cfg =
      load_ensemble_file(std::string(SABAT_SOURCE_DIR) + "/ensembles/ny-alesund-december.toml");
  cfg.members = 12;
  ASSERT_EQ(cfg.duration_s, 36000.0);
  EnsembleConfig ref_cfg = cfg;
  flight::use_reference_integrator(ref_cfg.flight.integrator);
  const EnsembleRun fast = run_ensemble(prepare_ensemble(cfg));
  const EnsembleRun ref = run_ensemble(prepare_ensemble(ref_cfg));
  const AccuracyReport r = compare_runs(fast, ref);
  SCOPED_TRACE(accuracy_table(r));
  EXPECT_EQ(r.n_failed, 0);
  EXPECT_EQ(r.n_status_differs, 0);
  ASSERT_EQ(r.float_altitude_m.n, 12);
  ASSERT_EQ(r.float_reached_s.n, 12);
  ASSERT_EQ(r.final_position_km.n, 12);
  ASSERT_EQ(r.max_ascent_speed_mps.n, 12);
  EXPECT_LT(r.float_altitude_m.max_abs, 5.0);
  EXPECT_LT(r.float_reached_s.max_abs, 30.0);
  EXPECT_LT(r.final_position_km.max_abs, 1.0);
  EXPECT_LT(r.max_ascent_speed_mps.max_abs, 0.05);
  // The bounds are small against the spread (see above): at most 5 %.
  EXPECT_LT(5.0, 0.05 * r.float_altitude_m.reference_spread);
  EXPECT_LT(30.0, 0.05 * r.float_reached_s.reference_spread);
  EXPECT_LT(1.0, 0.05 * r.final_position_km.reference_spread);
  EXPECT_LT(0.05, 0.05 * r.max_ascent_speed_mps.reference_spread);
  // The reference is the tighter integration.
  EXPECT_GT(r.steps_ratio, 2.0);
}
