#pragma once
// The risk arithmetic of a launch window: each member's outcome against the
// mission, the probability of each failure with its 95 % Wilson interval,
// go / no-go and the ranking of candidates. Pure functions.
//
// Wilson score interval (Wilson 1927, JASA 22:209; Agresti & Coull 1998,
// Am. Stat. 52:119): for k failures in n members, p = k / n,
//   centre = (p + z^2 / 2n) / (1 + z^2 / n),
//   half   = z / (1 + z^2 / n) * sqrt(p (1 - p) / n + z^2 / 4n^2),
// z = 1.959963984540054 (two-sided 95 %). Unlike the Wald interval it stays
// inside [0, 1] and does not collapse to a point at k = 0 or k = n (for
// k = 0 the upper end is z^2 / (n + z^2), 0.161 for n = 20).

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "sabat/ensemble/runner.hpp"
#include "sabat/window/config.hpp"

namespace sabat::window {

inline constexpr double kZ95 = 1.959963984540054;

struct Interval {
  double lo = 0.0, hi = 1.0;
};
//! Wilson score interval of k successes in n trials (n > 0, 0 <= k <= n);
//! [0, 1] for n = 0.
Interval wilson_interval(std::int64_t k, std::int64_t n, double z = kZ95);

//! One member judged against the mission.
struct MemberOutcome {
  bool evaluated = false;  //!< the flight ran (not an input or numerical failure)
  bool landed = false;     //!< on the ground with a landing point at the end
  int gshhg_level = -1;    //!< at the landing point (-1: no landing)
  bool in_recovery = false, in_forbidden = false;
  std::array<bool, kNumRisks> fails{};  //!< per risk (false when not evaluated)
};

//! The failures of one member. Not landed by the end of the simulation
//! counts as outside the recovery area and too far (it cannot be recovered);
//! at sea and forbidden zone need a landing point.
MemberOutcome judge_member(const ensemble::MemberRecord& m, const Mission& mission);

struct RiskEstimate {
  std::int64_t k = 0, n = 0;  //!< failures, members evaluated
  double p = 0.0;             //!< k / n (NaN for n = 0); importance sampling: the weighted estimate
  Interval ci;                //!< 95 % Wilson; importance sampling: importance.hpp's interval
  bool applicable = true;     //!< false when the mission sets no such requirement
  //! Importance sampling (importance.hpp): the estimate's standard error and
  //! the members' effective sample size; NaN for the plain estimate k / n.
  double se = std::numeric_limits<double>::quiet_NaN();
  double ess = std::numeric_limits<double>::quiet_NaN();
};

//! Whether a risk is judged at all (no recovery area: outside_recovery is
//! not applicable, ...). Not applicable risks are reported with k = 0.
bool risk_applicable(Risk r, const Mission& mission);

struct CandidateRisks {
  std::array<RiskEstimate, kNumRisks> risk;
  bool go = false;
  //! The risk closest to (or furthest over) its threshold; kNoDecidingRisk
  //! when every applicable risk is judged 0 (nothing stands in the way).
  std::size_t deciding = 0;
  double margin = 0.0;  //!< max over risks of p / threshold (the ranking key)
};

//! CandidateRisks::deciding when no risk decides: every applicable
//! probability (or, with go_rule = "upper", upper bound) is 0.
inline constexpr std::size_t kNoDecidingRisk = kNumRisks;
//! The name of the deciding risk: kRiskNames[deciding], or "none".
inline const char* deciding_risk_name(const CandidateRisks& c) {
  return c.deciding < kNumRisks ? kRiskNames[c.deciding] : "none";
}

//! Risks of a candidate from its member outcomes (member order).
CandidateRisks assess(const std::vector<MemberOutcome>& outcomes, const Mission& mission);
//! go, deciding and margin from the estimates of c.risk (what assess does
//! after counting; importance sampling fills the estimates its own way).
void decide(CandidateRisks& c, const Mission& mission);

//! Whether more members could still change the candidate's verdict: false
//! (settled) when some applicable risk's 95 % Wilson interval lies wholly
//! above its threshold (a no-go whatever the rest of the members do, under
//! either go rule), or every applicable risk's interval lies wholly below
//! its threshold (a go). Used by the adaptive allocation of run_window.
bool verdict_settled(const CandidateRisks& c, const Mission& mission);

//! The ranking: go first, then by margin, then by the sum of the
//! probabilities, then by launch time. Returns candidate indices, best first.
std::vector<std::size_t> rank(const std::vector<CandidateRisks>& c,
                              const std::vector<double>& launch_time_unix);

}  // namespace sabat::window
