// Distributed-run building blocks that need no MPI: static member blocks,
// block runs equal to the same slots of the full run, and the packed member
// image (what ranks send) reproducing records, grid samples and tracks bit
// for bit, failures and messages included.
#include <gtest/gtest.h>

#include <cstring>

#include "sabat/core/error.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/output.hpp"
#include "sabat/ensemble/run_buffer.hpp"
#include "sabat/ensemble/runner.hpp"
#include "test_util.hpp"

using namespace sabat;
using namespace sabat::ensemble;

namespace {

PreparedEnsemble prepare(const std::string& text) {
  return prepare_ensemble(parse_ensemble_toml(text, "test.toml", "."));
}

const char* kUncertain =
    "[[uncertain]]\nname = \"drag.K_CD\"\ndistribution = \"truncated-normal\"\nmean = 19.8\n"
    "sigma = 1.2\nmin = 0.0\n"
    "[[uncertain]]\nname = \"gas.free_lift\"\ndistribution = \"uniform\"\nmin = 0.12\nmax = 0.2\n";

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// Every field of two records, bit for bit.
void expect_same(const MemberRecord& a, const MemberRecord& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.date_index, b.date_index);
  EXPECT_TRUE(same_bits(a.sounding_time_unix, b.sounding_time_unix));
  EXPECT_TRUE(same_bits(a.launch_time_unix, b.launch_time_unix));
  EXPECT_EQ(a.failed, b.failed);
  EXPECT_EQ(a.kept, b.kept);
  EXPECT_TRUE(same_bits(a.landing_distance_km, b.landing_distance_km));
  EXPECT_TRUE(same_bits(a.final_distance_km, b.final_distance_km));
  EXPECT_TRUE(same_bytes(a.sampled, b.sampled));
  const flight::FlightSummary &x = a.summary, &y = b.summary;
  EXPECT_EQ(x.status, y.status);
  EXPECT_EQ(x.message, y.message);
  for (double flight::FlightSummary::*f : {&flight::FlightSummary::float_reached_s,
                                           &flight::FlightSummary::float_altitude_m,
                                           &flight::FlightSummary::float_duration_s,
                                           &flight::FlightSummary::ceiling_m,
                                           &flight::FlightSummary::ceiling_s,
                                           &flight::FlightSummary::max_ascent_speed_mps,
                                           &flight::FlightSummary::flight_time_s,
                                           &flight::FlightSummary::final_altitude_m,
                                           &flight::FlightSummary::final_lat_deg,
                                           &flight::FlightSummary::final_lon_deg,
                                           &flight::FlightSummary::landing_lat_deg,
                                           &flight::FlightSummary::landing_lon_deg,
                                           &flight::FlightSummary::vented_gas_kg,
                                           &flight::FlightSummary::valved_gas_kg,
                                           &flight::FlightSummary::ballast_dropped_kg,
                                           &flight::FlightSummary::launch_gas_mass_kg,
                                           &flight::FlightSummary::free_lift,
                                           &flight::FlightSummary::max_above_data_top_m,
                                           &flight::FlightSummary::max_below_data_bottom_m,
                                           &flight::FlightSummary::launch_cd,
                                           &flight::FlightSummary::launch_ascent_speed_mps,
                                           &flight::FlightSummary::drag_floor_time_s})
    EXPECT_TRUE(same_bits(x.*f, y.*f));
  EXPECT_EQ(a.rejected, b.rejected);
  EXPECT_EQ(x.steps, y.steps);
  EXPECT_EQ(x.rhs_evaluations, y.rhs_evaluations);
}

void expect_same_run(const EnsembleRun& a, const EnsembleRun& b) {
  ASSERT_EQ(a.members.size(), b.members.size());
  for (std::size_t i = 0; i < a.members.size(); ++i) expect_same(a.members[i], b.members[i]);
  EXPECT_EQ(a.n_grid, b.n_grid);
  EXPECT_EQ(a.n_track, b.n_track);
  EXPECT_TRUE(same_bytes(a.altitude_m, b.altitude_m));
  EXPECT_TRUE(same_bytes(a.v_up_mps, b.v_up_mps));
  EXPECT_TRUE(same_bytes(a.track_lat_deg, b.track_lat_deg));
  EXPECT_TRUE(same_bytes(a.track_lon_deg, b.track_lon_deg));
  EXPECT_TRUE(same_bytes(a.track_alt_m, b.track_alt_m));
}

}  // namespace

TEST(MemberBlock, ContiguousBalancedCover) {
  for (std::int64_t n : {0, 1, 5, 40, 1000, 1001}) {
    for (int parts : {1, 2, 3, 7, 64}) {
      std::int64_t next = 0, lo = n, hi = 0;
      for (int k = 0; k < parts; ++k) {
        const MemberBlock b = member_block(n, parts, k);
        EXPECT_EQ(b.first, next) << n << " " << parts << " " << k;
        next += b.count;
        lo = std::min(lo, b.count);
        hi = std::max(hi, b.count);
      }
      EXPECT_EQ(next, n);
      EXPECT_LE(hi - lo, 1);
    }
  }
  EXPECT_THROW(member_block(10, 0, 0), std::invalid_argument);
  EXPECT_THROW(member_block(10, 2, 2), std::invalid_argument);
}

TEST(RunBuffer, BlocksPackedAndAppendedEqualTheFullRun) {
  const PreparedEnsemble p =
      prepare(test_util::small_ensemble_text(9, 2400.0) +  // ends in [statistics]
              "tracks = true\ntrack_step_s = 300.0\n" + kUncertain);
  ASSERT_GT(p.track_t_s.size(), 0u);
  RunOptions all;
  all.threads = 2;
  all.inject_failure = {4};  // a failed member with its message travels too
  const EnsembleRun full = run_ensemble(p, all);
  ASSERT_EQ(full.members.size(), 9u);
  EXPECT_TRUE(full.members[4].failed);

  // Three blocks, as three ranks would fly them; the first kept as is, the
  // others packed and appended in rank order.
  EnsembleRun joined;
  for (int k = 0; k < 3; ++k) {
    RunOptions o = all;
    o.threads = 1;
    const MemberBlock b = member_block(9, 3, k);
    o.first_member = b.first;
    o.member_count = b.count;
    EnsembleRun part = run_ensemble(p, o);
    ASSERT_EQ(part.members.size(), static_cast<std::size_t>(b.count));
    EXPECT_EQ(part.members.front().id, b.first);
    if (k == 0) {
      joined = std::move(part);
    } else {
      append_packed_members(pack_members(part), joined);
    }
  }
  expect_same_run(full, joined);
  // Same statistics, bit for bit.
  const EnsembleStatistics s1 = compute_statistics(p, full), s2 = compute_statistics(p, joined);
  EXPECT_TRUE(same_bytes(s1.altitude.mean, s2.altitude.mean));
  EXPECT_TRUE(same_bits(s1.scalars[0].mean, s2.scalars[0].mean));
  EXPECT_EQ(s1.n_failed, 1u);
  EXPECT_EQ(s2.n_failed, 1u);
}

TEST(RunBuffer, EmptyBlockAndBadImages) {
  const PreparedEnsemble p = prepare(test_util::small_ensemble_text(2, 600.0));
  RunOptions o;
  o.first_member = 2;
  o.member_count = 0;
  const EnsembleRun empty = run_ensemble(p, o);
  EXPECT_TRUE(empty.members.empty());
  EnsembleRun r = empty;
  append_packed_members(pack_members(empty), r);
  EXPECT_TRUE(r.members.empty());

  o.first_member = 0;
  o.member_count = 2;
  const std::vector<std::byte> img = pack_members(run_ensemble(p, o));
  EnsembleRun t = empty;
  EXPECT_THROW(append_packed_members(std::span(img).first(img.size() - 3), t), RunError);
  EnsembleRun u = empty;
  std::vector<std::byte> longer = img;
  longer.push_back(std::byte{0});
  EXPECT_THROW(append_packed_members(longer, u), RunError);
  EnsembleRun w = empty;
  w.n_grid += 1;  // another grid
  EXPECT_THROW(append_packed_members(img, w), RunError);
  std::vector<std::byte> junk(img.size(), std::byte{0x5a});
  EXPECT_THROW(append_packed_members(junk, u), RunError);
}

TEST(RunBuffer, MemberRangeIsChecked) {
  const PreparedEnsemble p = prepare(test_util::small_ensemble_text(4, 600.0));
  RunOptions o;
  o.first_member = 3;
  o.member_count = 2;
  EXPECT_THROW(run_ensemble(p, o), InputError);
  o.first_member = -1;
  o.member_count = 1;
  EXPECT_THROW(run_ensemble(p, o), InputError);
}
