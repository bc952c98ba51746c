#pragma once
// Importance sampling for a launch window's small risks (`sabat window
// --batch N --importance`, docs/window-file.md "Importance sampling").
//
// Standard-normal space. Every uncertain parameter is drawn by inverse CDF
// from one uniform u of its Philox stream (distribution.hpp, rng.hpp); a
// deviate group shares one stream. With z = Phi^-1(u) per distinct stream,
// the nominal draw is z ~ N(0, I) and x = F^-1(Phi(z)) whatever the
// distributions, so the density ratio of the parameters equals that of z
// (the Jacobian of the monotone map cancels) and is exact.
//
// Proposal: the defensive mixture (Hesterberg 1995, Technometrics 37:185)
//   q(z) = a phi(z) + (1 - a) phi(z - mu),   a = kDefensiveFraction,
// member m taking the shifted component when the uniform of its stream
// Stream::ImportanceChoice (rng.hpp numbering, 3) is >= a; then z = z0 + mu,
// z0 its nominal point (so a member of the nominal component is bitwise its
// plain draw). Weight
//   w(z) = phi(z) / q(z) = 1 / (a + (1 - a) exp(mu.z - |mu|^2 / 2)) <= 1 / a,
// so no weight exceeds 1/a and, for every risk, the variance of w f under q
// is at most 1/a times that of f under the nominal (E_q[w^2 f] <= E_p[f] / a).
// The weather draw (sounding date, forecast member) stays nominal and
// carries no weight.
//
// Fit (after a pilot of nominal members): a linear surrogate y = c + B z of
// each member's float altitude, float duration, landing latitude, longitude
// and distance (least squares over the pilot members that landed), plus a
// normal residual of each output's pilot residual spread; M points z_j of
// N(0, s^2 I) (s = kFitSpread, Philox stream Stream::ImportanceFit keyed by
// (seed, kFitMember)) judged through the surrogate by the window's own judge
// (judge_member); the shift is the cross-entropy optimum of a Gaussian mean,
// the nominal-weighted mean of the failing points:
//   mu = sum_j v_j f_j z_j / sum_j v_j f_j,   v_j = phi(z_j) / phi_s(z_j).
// Fewer than kFitMinHits failing points: no proposal (the candidate keeps
// plain sampling). The fit is a pure function of the pilot's members in
// member order and of the seed.
//
// Estimate: the members flown from the proposal only (the pilot fits, it is
// not reused, so the estimate is exactly unbiased: the proposal depends on
// the pilot alone), ordinary (not self-normalised) importance sampling:
//   p = (1/n) sum w_i f_i,   se = sqrt(sum (w_i f_i - p)^2 / (n (n - 1))),
// unbiased because the weights are exact ratios of normalised densities
// (self-normalising would add an O(1/n) bias for no gain here). Effective
// sample size (sum w)^2 / sum w^2. Interval: p +- 1.96 se (normal) when at
// least kNormalMinFailures members fail the risk; with fewer, the normal
// approximation of a few weighted terms is not trusted and the interval is
// [0, max(p + 1.96 se, min(1, wilson_hi(k, n) / a))]: since w <= 1/a,
// p <= P_q(fail) / a, and the Wilson bound bounds P_q(fail).

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "sabat/ensemble/runner.hpp"
#include "sabat/window/risk.hpp"

namespace sabat::window {

inline constexpr double kDefensiveFraction = 0.5;  //!< a: the nominal component's share
//! Risks whose threshold is at most this are targeted ("a few per cent").
inline constexpr double kRareThreshold = 0.05;
inline constexpr std::uint64_t kImportanceChoiceStream = 3;         //!< mixture component
inline constexpr std::uint64_t kImportanceFitStream = 4;            //!< surrogate fit points
inline constexpr std::uint64_t kFitMember = 0xFFFFFFFFFFFFFFFFull;  //!< key of the fit's draws
inline constexpr double kFitSpread = 2.0;                           //!< s of the fit's N(0, s^2 I)
inline constexpr std::int64_t kFitPoints = 20000;                   //!< M
inline constexpr std::int64_t kFitMinHits = 20;  //!< failing surrogate points needed
inline constexpr std::int64_t kNormalMinFailures = 10;

//! The distinct RNG streams of the uncertain parameters (a deviate group's
//! lowest id), in file order of first appearance, and each parameter's
//! index into them.
struct StreamLayout {
  std::vector<int> streams;
  std::vector<std::size_t> of_parameter;
  std::vector<bool> random;  //!< per stream: some parameter on it is not fixed
};
StreamLayout stream_layout(const ensemble::EnsembleConfig& c);

struct Proposal {
  std::vector<double> shift;  //!< mu per distinct stream; empty: none (plain sampling)
  double defensive = kDefensiveFraction;
  std::size_t target = kNoDecidingRisk;  //!< the risk it was fitted for
  std::int64_t fit_hits = 0;             //!< failing surrogate points of the fit
  double fit_probability = 0.0;          //!< the surrogate's nominal probability of failure
  bool active() const { return !shift.empty(); }
};

//! A member's draw in standard-normal space: the nominal point (pilot) or
//! the proposal's (shifted when its component says so).
struct Draw {
  std::vector<double> z;       //!< per distinct stream
  std::vector<double> values;  //!< per uncertain parameter, file order
  bool shifted = false;
  double weight = 1.0;  //!< phi(z) / q(z) (1 without an active proposal)
};
Draw proposal_draw(const ensemble::EnsembleConfig& c, const StreamLayout& layout, const Proposal& q,
                   std::int64_t member);
//! phi(z) / q(z) of the defensive mixture.
double likelihood_ratio(const Proposal& q, const std::vector<double>& z);

//! The configuration member `member` flies under the proposal (the
//! ensemble::RunOptions::member_config of an importance batch): its nominal
//! weather draw and the proposal's parameter values.
flight::FlightConfig proposal_member_config(const ensemble::PreparedEnsemble& p,
                                            const StreamLayout& layout, const Proposal& q,
                                            std::int64_t member, std::int64_t* date_index,
                                            std::vector<double>* sampled);

//! The ordinary importance-sampling estimate of one probability.
struct WeightedEstimate {
  double p = 0.0, se = 0.0;
  Interval ci;
  double ess = 0.0;           //!< (sum w)^2 / sum w^2 over the members
  std::int64_t k = 0, n = 0;  //!< failing members, members
};
WeightedEstimate weighted_estimate(const std::vector<double>& weight,
                                   const std::vector<bool>& fails, double defensive,
                                   double z = kZ95);

//! A candidate's risks from the members flown from the proposal: outcomes
//! and weights in member order; each risk the weighted estimate over the
//! evaluated members (k, n: failing and evaluated members; se, ess set),
//! then decide().
CandidateRisks assess_weighted(const std::vector<MemberOutcome>& outcomes,
                               const std::vector<double>& weight, const Mission& mission,
                               double defensive);

//! The surrogate's outputs of one member (NaN when it did not land).
inline constexpr std::size_t kSurrogateOutputs = 5;
std::array<double, kSurrogateOutputs> surrogate_outputs(const ensemble::MemberRecord& m);
//! A surrogate member with these outputs (landed), for judge_member.
ensemble::MemberRecord surrogate_member(const std::array<double, kSurrogateOutputs>& y);

//! The cross-entropy shift for risk `target` from pilot points z (per
//! member, distinct streams) and outputs y; `fails` judges a surrogate
//! output; `points` surrogate points (M). Inactive (empty shift) when too few pilot members landed
//! or too few surrogate points fail.
Proposal fit_proposal(
    const std::vector<std::vector<double>>& z,
    const std::vector<std::array<double, kSurrogateOutputs>>& y,
    const std::vector<bool>& random_stream,
    const std::function<bool(const std::array<double, kSurrogateOutputs>&)>& fails,
    std::uint64_t seed, std::size_t target, std::int64_t points = kFitPoints);

}  // namespace sabat::window
