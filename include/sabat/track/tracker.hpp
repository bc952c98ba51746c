#pragma once
// The ensemble conditioned on a flight's telemetry (docs/tracking.md): every
// particle is a draw of the ensemble (weather draw x sampled parameters),
// flown from launch through the same member machinery as `sabat ensemble`
// (ensemble::run_ensemble), and weighted by the likelihood of the observed
// fixes under a Gaussian noise model. The posterior is reached by a
// tempered sequential Monte Carlo sampler (resample-move SMC, Del Moral,
// Doucet & Jasra 2006; adaptive tempering, Jasra et al. 2011):
//
//   weights w_j ~ L_j^phi, phi from 0 (the prior ensemble) to 1; each step
//   raises phi as far as keeps the effective sample size
//   ESS = (sum w)^2 / sum w^2 at ess_fraction N (bisection on phi), then
//   resamples (systematic) and moves every particle by Metropolis-Hastings
//   steps that leave the tempered posterior invariant: a random walk in the
//   normal scores z = Phi^-1(u) of its parameters (the prior is N(0, 1)
//   there; step 2.38 / sqrt(d) times the particles' spread) or, with
//   weather_move_probability, another weather draw of the ensemble (uniform).
//   The jitter is the regularisation; the MH acceptance keeps it exact.
//
// Everything is deterministic: flights per particle, reductions in particle
// order, every random number from the Philox stream of (seed, particle) or
// (seed, 0) for the resampling (streams in kTrackRngScheme): bitwise the same
// output for any thread count.

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "sabat/ensemble/runner.hpp"
#include "sabat/track/telemetry.hpp"

namespace sabat::track {

inline constexpr const char* kTrackRngScheme =
    "Philox4x64-10 as the ensemble; key = (seed, particle); counter stream = 2000000 + 1000 "
    "stage + 10 move + purpose (0 kind, 1 proposal, 2 acceptance, 3 independent proposal's "
    "weather draw), draw = parameter group; "
    "systematic resampling: key (seed, 0), stream 3000000 + stage";

//! The measurement (and model) errors of the likelihood, 1 sigma.
struct NoiseModel {
  //! [m] altitude. GPS altitude is good to ~15 m, but a model balloon
  //! through sounding winds and temperatures does not follow a real one
  //! that closely: 100 m covers the float-altitude scatter of a night.
  double sigma_altitude_m = 100.0;
  //! [m/s] the mean vertical speed between consecutive fixes (and the
  //! ascent_rate_mps column). 15 m GPS noise on fixes 30 s apart alone gives
  //! 0.7 m/s: 1 m/s.
  double sigma_vertical_speed_mps = 1.0;
  //! [m] horizontal position: sounding winds vs the winds met.
  double sigma_horizontal_m = 2000.0;
  //! [K] lifting-gas temperature (the gas_temperature_K column) against the
  //! model's gas temperature at the fix: a gas thermistor's +-1-2 K plus the
  //! thermal model's own error, a few kelvin (its inputs, the sky and
  //! ground infrared and the optics, are sampled or climatological, not
  //! measured): 3 K. A judgment, not a calibration: no real record is shipped.
  double sigma_gas_temperature_K = 3.0;
  //! [K] film temperature (film_temperature_K): a film thermistor reads the
  //! film plus its own radiative heating (+-2 K and more in sunlight), and
  //! the film's balance is the most radiation-driven part of the model: 5 K.
  double sigma_film_temperature_K = 5.0;
  //! [s] correlation time of the model error: a fix following the previous
  //! one by dt counts with weight min(1, dt / decorrelation_s), so that
  //! dense telemetry does not claim more independent information than it has.
  double decorrelation_s = 600.0;
  //! [s] vertical speeds only from fixes at most this far apart.
  double max_speed_interval_s = 300.0;
  void validate() const;  //!< InputError naming the violated constraint
};

struct TrackOptions {
  NoiseModel noise;
  double launch_time_unix = kNoValue;  //!< [s] NaN: the first fix's time
  double now_unix = kNoValue;          //!< [s] NaN: the last fix's; later fixes are not used
  double ess_fraction = 0.5;           //!< (0, 1]: target ESS / N of each tempering step
  int max_stages = 40;                 //!< tempering steps at most (then it stops, with a warning)
  //! MH moves after each resampling: at least moves_per_stage, then more
  //! until the particles have moved moves_per_particle times on average
  //! (the sum of the moves' acceptance rates), at most max_moves_per_stage.
  int moves_per_stage = 2;
  double moves_per_particle = 1.0;
  //! Stop flying a Metropolis-Hastings proposal once its partial chi^2
  //! already fails the acceptance test (drawn before the flight): the same
  //! decisions, bitwise, as flying it to the end (docs/tracking.md,
  //! "Performance"). false: every proposal flies to now (for comparison).
  bool early_rejection = true;
  //! The random walk of the parameters' normal scores follows the particles'
  //! covariance (true) or steps each score by its own spread (false).
  bool covariance_proposal = true;
  int max_moves_per_stage = 8;
  //! Of a move proposing another weather draw (uniform over the draws),
  //! the parameters unchanged.
  double weather_move_probability = 0.2;
  //! Of a move proposing the weather draw from the particles' frequencies
  //! (mixed with 10 % uniform) and the normal scores from a Gaussian fitted
  //! to the particles of that draw, whatever the particle's (an independent
  //! proposal, South, Pettitt & Drovandi 2019); the rest of the moves are
  //! the random walk. 0 (and data_phases 1): the sampler before
  //! (docs/tracking.md, "Performance").
  double independent_move_probability = 0.6;
  //! Data-tempering phases M (Chopin 2002): the targets condition first on
  //! the fixes up to t_now / 2^(M-1), then up to t_now / 2^(M-2), ..., then
  //! on all, each phase tempered from phi = 0 to 1 on its new fixes, so that
  //! the early stages' flights stop at the earlier horizons. 1: every stage
  //! on all the fixes. A single phase when temperatures are in the likelihood.
  int data_phases = 3;
  //! A track is inconsistent with every particle when the best particle's
  //! chi^2 exceeds its expectation under the noise model by this many
  //! standard deviations.
  double consistency_sigmas = 5.0;
  std::vector<double> forecast_hours = {1, 2, 3, 4, 6, 8};  //!< [h] after now
  int threads = 0;
  void validate() const;
};

//! One particle: a weather draw and the normal score of each parameter group.
struct Particle {
  std::size_t date_index = 0;
  std::vector<double> z;  //!< per parameter group (TrackResult::groups)
};

struct StageInfo {
  double phi = 0.0;         //!< tempering exponent reached
  double ess = 0.0;         //!< effective sample size at phi, before resampling
  double acceptance = 0.0;  //!< of the MH moves after it (NaN: no move)
  double horizon_s = 0.0;   //!< [s] since launch: the fixes up to it are in its target
};

struct Summary {
  double mean = kNoValue, std = kNoValue, p05 = kNoValue, p50 = kNoValue, p95 = kNoValue;
};

struct ParameterPosterior {
  std::string name, unit;
  Summary prior, posterior;
};

//! A weighted position forecast: the weighted mean and the radii of the
//! circles about it holding 50 % and 90 % of the weight.
struct PositionForecast {
  double t_unix = kNoValue, t_since_launch_s = kNoValue;
  double lat_deg = kNoValue, lon_deg = kNoValue;
  double r50_km = kNoValue, r90_km = kNoValue;
  Summary altitude_m;
  double p_aloft = kNoValue;  //!< weight of the particles still flying then
};

struct TrackResult {
  ensemble::PreparedEnsemble prepared;      //!< the final flights' (full duration, tracks)
  ensemble::EnsembleRun run;                //!< the particles flown to the end, in particle order
  ensemble::EnsembleStatistics statistics;  //!< unweighted over the particles (ensemble schema)
  std::vector<Particle> particles;
  std::vector<std::vector<std::size_t>> groups;  //!< uncertain-parameter indices per group
  std::vector<double> weight;                    //!< normalised, sum 1
  std::vector<double> log_likelihood;            //!< of each final particle (full likelihood)
  std::vector<StageInfo> stages;
  std::vector<ParameterPosterior> parameters;
  std::vector<double> weather_probability;  //!< per date of prepared.dates
  std::vector<PositionForecast> forecast;   //!< at now + forecast_hours
  PositionForecast final_position;          //!< at the end of the flight (duration or landing)
  PositionForecast landing;                 //!< of the particles on the ground
  Summary float_duration_s;
  double ess = 0.0;
  double launch_time_unix = kNoValue, now_unix = kNoValue;
  std::size_t fixes_used = 0;
  double chi2_best = kNoValue, chi2_expected = kNoValue, chi2_sd = kNoValue;
  bool consistent = true;
  std::string consistency;  //!< the verdict in words
  std::vector<std::string> warnings;
  double wall_s = 0.0;
  int flights = 0;                 //!< particle flights in all
  int flights_rejected_early = 0;  //!< proposals whose flight stopped at their rejection
  long long rhs_evaluations = 0;   //!< of the flights' right-hand side, all flights (the work)
};

//! The ensemble (its config.members particles, its seed) conditioned on
//! the telemetry. InputError: no usable fix, or options out of range.
TrackResult run_track(const ensemble::PreparedEnsemble& prepared, const Telemetry& telemetry,
                      const TrackOptions& options = {});

struct TerminatePlan;

//! The ensemble file of the particles with /members/weight, and /track:
//! stages, posterior, forecasts, consistency (docs/tracking.md), and with a
//! plan /track/terminate (the cut-down candidates). Atomic.
void write_track_hdf5(const std::filesystem::path& path, const TrackResult& r,
                      const Telemetry& telemetry, const TrackOptions& options,
                      const TerminatePlan* plan = nullptr);

//! The particles of a track run flown again from launch to max_time_s after
//! it, cut down at cutdown_s after launch (NaN: no cut-down), coarse series
//! (the summaries are what counts: the termination planner).
ensemble::EnsembleRun fly_particles(const TrackResult& r, double max_time_s, double cutdown_s,
                                    int threads);

//! The text report of a track run.
std::string track_report(const TrackResult& r);

//! Sets f's weighted mean position and the radii r50/r90 of the circles
//! about it holding 50 % and 90 % of the weight (NaN positions skipped).
void position_summary(const std::vector<double>& lat, const std::vector<double>& lon,
                      const std::vector<double>& w, PositionForecast& f);

//! Weighted summary of values (NaN values skipped; weights renormalised).
Summary weighted_summary(const std::vector<double>& x, const std::vector<double>& w);

}  // namespace sabat::track
