#include "sabat/window/risk.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace sabat::window {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
bool on_ground(flight::FlightStatus s) {
  return s == flight::FlightStatus::Landed || s == flight::FlightStatus::CutDown;
}
}  // namespace

Interval wilson_interval(std::int64_t k, std::int64_t n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n);
  const double p = static_cast<double>(k) / nn;
  const double z2 = z * z;
  const double denom = 1.0 + z2 / nn;
  const double centre = (p + z2 / (2.0 * nn)) / denom;
  const double half = z / denom * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn));
  Interval i{std::max(0.0, centre - half), std::min(1.0, centre + half)};
  if (k == 0) i.lo = 0.0;
  if (k == n) i.hi = 1.0;
  return i;
}

bool risk_applicable(Risk r, const Mission& mission) {
  switch (r) {
    case Risk::FloatTooLow:
    case Risk::FloatTooShort:
    case Risk::AtSea:
      return true;
    case Risk::OutsideRecovery:
      return !mission.recovery.empty();
    case Risk::ForbiddenZone:
      return !mission.forbidden.empty();
    case Risk::TooFar:
      return std::isfinite(mission.max_landing_distance_km);
  }
  return true;
}

MemberOutcome judge_member(const ensemble::MemberRecord& m, const Mission& mission) {
  MemberOutcome o;
  if (m.failed || m.rejected) return o;  // no usable flight, or an unphysical drag curve
  o.evaluated = true;
  const flight::FlightSummary& s = m.summary;
  o.landed =
      on_ground(s.status) && std::isfinite(s.landing_lat_deg) && std::isfinite(s.landing_lon_deg);
  auto set = [&](Risk r, bool v) { o.fails[static_cast<std::size_t>(r)] = v; };
  set(Risk::FloatTooLow,
      !(std::isfinite(s.float_altitude_m) && s.float_altitude_m >= mission.min_float_altitude_m));
  set(Risk::FloatTooShort,
      !(std::isfinite(s.float_duration_s) && s.float_duration_s >= mission.min_float_duration_s));
  if (o.landed) {
    const double lat = s.landing_lat_deg, lon = s.landing_lon_deg;
    o.gshhg_level = mission.shoreline ? mission.shoreline->level(lat, lon) : -1;
    const bool land = o.gshhg_level >= 0 && o.gshhg_level % 2 == 1;
    o.in_recovery = mission.recovery.empty();
    for (const geo::Area& a : mission.recovery)
      if (a.contains(lat, lon)) o.in_recovery = true;
    if (mission.recovery_on_land && mission.shoreline) o.in_recovery = o.in_recovery && land;
    for (const geo::Area& a : mission.forbidden)
      if (a.contains(lat, lon)) o.in_forbidden = true;
    set(Risk::OutsideRecovery, risk_applicable(Risk::OutsideRecovery, mission) && !o.in_recovery);
    set(Risk::AtSea, o.gshhg_level == 0);
    set(Risk::ForbiddenZone, o.in_forbidden);
    set(Risk::TooFar, risk_applicable(Risk::TooFar, mission) &&
                          !(m.landing_distance_km <= mission.max_landing_distance_km));
  } else {
    set(Risk::OutsideRecovery, risk_applicable(Risk::OutsideRecovery, mission));
    set(Risk::TooFar, risk_applicable(Risk::TooFar, mission));
  }
  return o;
}

CandidateRisks assess(const std::vector<MemberOutcome>& outcomes, const Mission& mission) {
  CandidateRisks c;
  std::int64_t n = 0;
  for (const MemberOutcome& o : outcomes) n += o.evaluated ? 1 : 0;
  for (std::size_t r = 0; r < kNumRisks; ++r) {
    RiskEstimate& e = c.risk[r];
    e.applicable = risk_applicable(static_cast<Risk>(r), mission);
    e.n = n;
    for (const MemberOutcome& o : outcomes) e.k += (o.evaluated && o.fails[r]) ? 1 : 0;
    e.p = n > 0 ? static_cast<double>(e.k) / static_cast<double>(n) : kNaN;
    e.ci = wilson_interval(e.k, n);
  }
  decide(c, mission);
  return c;
}

void decide(CandidateRisks& c, const Mission& mission) {
  const std::int64_t n = c.risk[0].n;
  c.go = n > 0;
  c.margin = -1.0;
  c.deciding = 0;
  for (std::size_t r = 0; r < kNumRisks; ++r) {
    const RiskEstimate& e = c.risk[r];
    if (!e.applicable) continue;
    const double judged = mission.go_rule == GoRule::Upper ? e.ci.hi : e.p;
    const double th = mission.threshold[r];
    if (!(judged < th)) c.go = false;
    const double ratio = n == 0   ? std::numeric_limits<double>::infinity()
                         : th > 0 ? judged / th
                                  : (judged > 0 ? std::numeric_limits<double>::infinity() : 1.0);
    if (ratio > c.margin) {
      c.margin = ratio;
      c.deciding = r;
    }
  }
  // All judged 0 (a go day with no failure seen): no risk decides, rather
  // than the first in the table.
  if (!(c.margin > 0.0)) c.deciding = kNoDecidingRisk;
}

bool verdict_settled(const CandidateRisks& c, const Mission& mission) {
  bool all_below = true;
  bool any = false;
  for (std::size_t r = 0; r < kNumRisks; ++r) {
    const RiskEstimate& e = c.risk[r];
    if (!e.applicable) continue;
    if (e.n == 0) return false;  // nothing evaluated yet
    any = true;
    const double th = mission.threshold[r];
    if (e.ci.lo > th) return true;
    if (!(e.ci.hi < th)) all_below = false;
  }
  return any && all_below;
}

std::vector<std::size_t> rank(const std::vector<CandidateRisks>& c,
                              const std::vector<double>& launch_time_unix) {
  std::vector<std::size_t> idx(c.size());
  std::iota(idx.begin(), idx.end(), std::size_t{0});
  auto sum = [&](std::size_t i) {
    double s = 0.0;
    for (const RiskEstimate& e : c[i].risk)
      if (e.applicable && std::isfinite(e.p)) s += e.p;
    return s;
  };
  std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
    if (c[a].go != c[b].go) return c[a].go;
    if (c[a].margin != c[b].margin) return c[a].margin < c[b].margin;
    const double sa = sum(a), sb = sum(b);
    if (sa != sb) return sa < sb;
    return launch_time_unix[a] < launch_time_unix[b];
  });
  return idx;
}

}  // namespace sabat::window
