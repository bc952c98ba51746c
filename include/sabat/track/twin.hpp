#pragma once
// Twin experiments (docs/tracking.md, "Validation"): a hidden "truth"
// flight drawn from the ensemble's prior with a seed the tracker does not
// use (its parameters and weather draw are not the tracker's particles),
// and its telemetry with GPS noise, an irregular cadence and dropouts.

#include <cstdint>
#include <string>
#include <vector>

#include "sabat/ensemble/runner.hpp"

namespace sabat::track {

struct TwinNoise {
  double sigma_horizontal_m = 15.0;  //!< [m] GPS, 1 sigma per axis
  double sigma_vertical_m = 15.0;    //!< [m] GPS altitude, 1 sigma
  double cadence_min_s = 30.0;       //!< [s] the next fix follows after U(min, max)
  double cadence_max_s = 60.0;
  double drop_probability = 0.1;  //!< of each fix being lost
  double gap_s = 900.0;           //!< [s] one telemetry gap of this length at a random time
};

struct TwinTruth {
  std::int64_t twin = 0;
  std::size_t date_index = 0;
  std::vector<double> values;   //!< its sampled parameters
  flight::FlightResult result;  //!< full trajectory (every output_interval_s)
  double launch_time_unix = 0.0;
};

//! Member `twin` of the ensemble drawn with `truth_seed` (not the tracker's seed).
TwinTruth fly_truth(const ensemble::PreparedEnsemble& p, std::uint64_t truth_seed,
                    std::int64_t twin);

//! Its telemetry as CSV (time in Unix seconds) from launch to `until_s`
//! after launch: the launch fix, then fixes every U(cadence) s, each lost
//! with drop_probability, none inside the gap; noise from Philox keyed by
//! (noise_seed, twin).
std::string twin_telemetry_csv(const TwinTruth& truth, double until_s, const TwinNoise& noise,
                               std::uint64_t noise_seed);

}  // namespace sabat::track
