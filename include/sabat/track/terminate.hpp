#pragma once
// The termination planner (docs/tracking.md, "Termination"): for cut-down
// times from now to a horizon, every particle of a track run flown again
// from launch with that cut-down (parachute descent through its weather to
// the ground), and the weighted risks of its landing: at sea (GSHHG level
// 0), outside every recovery zone, inside a forbidden zone (GeoJSON areas as
// in `sabat window`), not on the ground by then; the distance to the nearest
// recovery point and the 90 % landing ellipse.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "sabat/track/tracker.hpp"

namespace sabat::io {
class H5Location;  // sabat/io/hdf5.hpp (HDF5 stays out of the public headers)
}

namespace sabat::track {

struct TerminateOptions {
  double every_s = 900.0;         //!< [s] between candidate cut-down times
  double horizon_s = 4 * 3600.0;  //!< [s] after now (clipped to the ensemble's duration)
  std::vector<std::filesystem::path> recovery, forbidden;  //!< GeoJSON areas
  std::filesystem::path shoreline;  //!< GSHHG binned file; empty: land/sea not judged
  std::vector<std::pair<double, double>> recovery_points;  //!< (lat, lon) [deg]
  double max_risk = 0.1;  //!< the last candidate whose risk stays at or below this is reported
  int threads = 0;
  void validate() const;  //!< InputError naming the violated constraint
};

struct CutCandidate {
  double t_unix = kNoValue, t_s = kNoValue;  //!< cut-down time, and since launch
  double p_landed = kNoValue;                //!< weight on the ground at the end
  double p_sea = kNoValue, p_outside_recovery = kNoValue, p_forbidden = kNoValue;
  double risk = kNoValue;  //!< weight of the particles failing any of them (or not landed)
  //! 95 % Wilson interval of the risk with the effective sample size
  //! n_eff = 1 / sum w^2 of the weights (Kish 1965) in place of n
  double risk_lo = kNoValue, risk_hi = kNoValue;
  PositionForecast landing;
  double distance_km = kNoValue;  //!< weighted mean distance to the nearest recovery point
  //! 90 % ellipse of the landing points (weighted covariance, Gaussian
  //! scale sqrt(chi2_2(0.9)) = 2.146): semi-axes and the major axis azimuth
  double major_km = kNoValue, minor_km = kNoValue, azimuth_deg = kNoValue;
};

struct TerminatePlan {
  std::vector<CutCandidate> candidates;  //!< in time order
  std::vector<std::size_t> ranked;       //!< by risk, then distance, then time
  std::ptrdiff_t last_safe = -1;         //!< last candidate with risk <= max_risk (-1: none)
  double max_risk = 0.1;
  double ess = kNoValue;  //!< n_eff of the weights the risks are taken over
  int flights = 0;
};

TerminatePlan plan_termination(const TrackResult& track, const TerminateOptions& options);
//! The ranked table (text).
std::string terminate_table(const TerminatePlan& plan);
//! The plan as the group `terminate` under `parent` (docs/tracking.md).
void write_terminate_group(const io::H5Location& parent, const TerminatePlan& plan);
//! GeoJSON FeatureCollection: one 90 % landing ellipse (Polygon) per candidate.
std::string terminate_geojson(const TerminatePlan& plan);

}  // namespace sabat::track
