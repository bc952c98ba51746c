#pragma once
// Variance-based (Sobol') sensitivity indices of an ensemble's headline
// outputs (`sabat ensemble FILE --sensitivity N`, docs/ensemble-file.md).
//
// Factors: the weather draw (the sounding date or the gridded weather's
// (cycle, valid time, forecast member) combination, PreparedEnsemble::dates,
// drawn uniformly; a factor only when there is more than one) and each
// uncertain parameter, a deviate group (config.hpp) being one factor: k
// factors, each one uniform u in (0, 1) per point (the weather index is
// floor(u n_draws), a parameter its distribution's inverse CDF at u).
//
// Design (Saltelli 2002; Saltelli et al. 2010, Comput. Phys. Commun. 181,
// 259-270): two N x k matrices A and B of independent base points and, for
// each factor i, A_B^(i): A with column i taken from B. N (k + 2) flights;
// design flight id m is row j = m div (k + 2) of matrix c = m mod (k + 2)
// (0: A, 1: B, 2 + i: A_B^(i)), so every row is k + 2 consecutive ids.
//   base points  [sampling] method = "random": row j of A is the Philox
//                uniforms of key (seed, j), draw 0 of each factor's stream
//                (rng.hpp: date_choice, parameter 1000 + id), B the same
//                streams' draw 1; method = "sobol": point j of ONE scrambled
//                Sobol' sequence of dimension 2k (sobol.hpp, replicate 0),
//                coordinates 0..k-1 for A, k..2k-1 for B.
//   estimators   V = sample variance of the 2N values f(A), f(B);
//                first order (Saltelli 2010, Table 2 (b))
//                  S_i  = (1/N) sum_j f(B)_j (f(A_B^i)_j - f(A)_j) / V,
//                with f centred on the mean of f(A), f(B) (the estimator is
//                shift-invariant only in expectation: uncentred, its noise
//                grows with the mean squared, e.g. 30 km floats spread by
//                0.1 km; SALib centres likewise);
//                total effect (Jansen 1999; Saltelli 2010, Table 2 (f))
//                  ST_i = (1/2N) sum_j (f(A)_j - f(A_B^i)_j)^2 / V.
//   errors       bootstrap over the N rows: kBootstrapResamples resamples,
//                row indices from Philox4x64-10 with key (seed, 0), counter
//                (stream 3, resample, q div 4, 0), word q mod 4 for the q-th
//                row drawn (index = floor(u N)); the error is the standard
//                deviation of the resampled indices (one sigma).
//   failures     a row enters an output's indices only when all its k + 2
//                flights are kept and have a finite value of that output;
//                the others are dropped whole and counted.
// Everything is a function of (config, seed, N) computed in row order after
// the flights: bitwise identical for any thread count.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sabat/ensemble/runner.hpp"

namespace sabat::io {
class H5Location;
}

namespace sabat::ensemble {

inline constexpr std::uint64_t kSensitivityBootstrapStream = 3;
inline constexpr std::size_t kBootstrapResamples = 1000;
inline constexpr const char* kFirstOrderEstimator =
    "Saltelli et al. 2010 Table 2 (b): V_i = (1/N) sum f(B) (f(A_B^i) - f(A)), f centred on the "
    "mean of f(A) and f(B)";
inline constexpr const char* kTotalEstimator =
    "Jansen 1999 (Saltelli et al. 2010 Table 2 (f)): V_Ti = (1/2N) sum (f(A) - f(A_B^i))^2";
inline constexpr const char* kSensitivityErrorMethod =
    "bootstrap over the N base rows (1000 resamples, Philox key (seed, 0), stream 3): one-sigma "
    "standard deviation of the resampled indices";

//! The first-order and total indices of one output, with their errors.
struct SobolIndices {
  std::size_t n = 0;      //!< rows used
  double variance = 0.0;  //!< V, sample variance of f(A) and f(B) (divisor 2n - 1)
  std::vector<double> s1, s1_se, st, st_se;  //!< per factor
  double sum_s1 = 0.0, sum_s1_se = 0.0;      //!< sum of the first-order indices
};

//! The estimators on n rows: fA, fB [n], fAB [k][n] (factor i's A_B^(i)).
//! NaN indices when n < 2 or V = 0. `seed` keys the bootstrap.
SobolIndices sobol_indices(std::span<const double> fA, std::span<const double> fB,
                           std::span<const double> fAB, std::size_t k, std::uint64_t seed,
                           std::size_t resamples = kBootstrapResamples);

//! Base points of the design: the k uniforms of row j of A (matrix 0) or
//! B (matrix 1), Philox streams `streams` (method random) or the
//! scrambled Sobol' sequence of dimension 2k (method sobol).
std::vector<double> base_point(SamplingMethod method, std::uint64_t seed,
                               const std::vector<std::uint64_t>& streams, std::uint64_t j,
                               int matrix);

//! The design of an ensemble.
struct SensitivityDesign {
  std::int64_t base_points = 0;      //!< N
  bool weather_factor = false;       //!< factor 0 is the weather draw
  std::vector<std::string> factors;  //!< k names: "weather", a parameter, or a deviate group
  std::vector<std::string> factor_parameters;  //!< the parameters of each factor ("" weather)
  std::vector<std::uint64_t> streams;          //!< per factor, its RNG stream (rng.hpp)
  //! per uncertain parameter (file order), its factor
  std::vector<std::size_t> factor_of_parameter;
  std::size_t k() const { return factors.size(); }
  std::int64_t flights() const { return base_points * static_cast<std::int64_t>(k() + 2); }
};

//! The design of `base_points` rows over p's factors; InputError when there
//! is no factor or base_points < 2.
SensitivityDesign make_sensitivity_design(const PreparedEnsemble& p, std::int64_t base_points);

//! The configuration design flight `id` flies (RunOptions::member_config).
flight::FlightConfig design_member_config(const PreparedEnsemble& p, const SensitivityDesign& d,
                                          std::int64_t id, std::int64_t* date_index,
                                          std::vector<double>* sampled);

//! The outputs the indices are computed for.
inline constexpr const char* kSensitivityOutputs[] = {
    "float_altitude_m", "float_reached_s",   "float_duration_s",   "max_ascent_speed_mps",
    "final_altitude_m", "final_distance_km", "landing_distance_km"};

struct SensitivityResult {
  SensitivityDesign design;
  SamplingMethod method = SamplingMethod::Random;
  std::uint64_t seed = 0;
  std::size_t rows_with_unkept = 0;   //!< rows with a flight failed, rejected or discarded
  std::vector<std::string> outputs;   //!< those with at least 2 usable rows
  std::vector<SobolIndices> indices;  //!< per output
};

//! The indices from the design run (r.members in id order, N (k + 2) of them).
SensitivityResult compute_sensitivity(const PreparedEnsemble& p, const SensitivityDesign& d,
                                      const EnsembleRun& r);

//! /sensitivity/sobol (docs/output-ensemble.md).
void write_sensitivity(const io::H5Location& root, const SensitivityResult& s);
//! The "sensitivity" object of the summary JSON.
nlohmann::json sensitivity_json(const SensitivityResult& s);
//! The text table of the run summary.
std::string sensitivity_report(const SensitivityResult& s);

}  // namespace sabat::ensemble
