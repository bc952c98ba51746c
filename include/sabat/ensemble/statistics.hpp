#pragma once
// Ensemble statistics. Pure functions over values given in member order:
// the result depends only on the values and their order, never on threads.
//
// Conventions:
//   * NaN values are "no value" and are skipped (each result says n).
//   * std is the sample standard deviation (divisor n - 1); NaN for n < 2.
//   * Percentiles interpolate linearly between order statistics
//     (Hyndman & Fan 1996 definition 7, numpy's default): the p-th percentile
//     of sorted x_0..x_{n-1} is x_j + g (x_{j+1} - x_j), j + g = (n - 1) p / 100.
//   * Spearman's rho: Pearson correlation of the ranks, ties get their mean
//     rank; over the pairs where both values exist; NaN for n < 3 or a
//     constant variable.
//   * Landing zone: geodesics on the WGS84 ellipsoid (GeographicLib). The
//     mean landing point is the point where the mean of the azimuthal
//     equidistant coordinates of the landings is zero (fixed-point
//     iteration from the normalised mean of the ECEF unit vectors,
//     converged to 1 mm). East/north coordinates in km are azimuthal
//     equidistant about the mean point (distances and azimuths from it are
//     exact geodesics). The k-sigma ellipse is the contour of Mahalanobis
//     distance k of the sample covariance (it contains 39.3 %, 86.5 %,
//     98.9 % of a 2-D normal for k = 1, 2, 3). CEP50/CEP90 are the empirical
//     50th/90th percentiles of the geodesic distances from the mean point.

#include <cstddef>
#include <string>
#include <vector>

namespace sabat::ensemble {

//! The default percentiles [%].
inline const std::vector<double> kDefaultPercentiles = {5.0, 16.0, 50.0, 84.0, 95.0};

//! Percentile p [%] of ascending data (no NaN). NaN when empty.
double percentile_sorted(const std::vector<double>& sorted, double p);

struct ScalarStats {
  std::size_t n = 0;
  double mean = 0.0, std = 0.0, min = 0.0, max = 0.0;
  std::vector<double> percentiles;  //!< at the requested percentiles
};
//! Statistics of the finite values (NaN skipped); NaN fields when n = 0.
ScalarStats describe(const std::vector<double>& values,
                     const std::vector<double>& percentiles = kDefaultPercentiles);

//! Ranks 1..n with ties averaged.
std::vector<double> ranks(const std::vector<double>& x);
//! Spearman rank correlation over the pairs where both are finite.
double spearman(const std::vector<double>& x, const std::vector<double>& y,
                std::size_t* n_used = nullptr);

//! Statistics on a time grid: values row-major [member][grid point], NaN when
//! the member has no value there (landed, failed).
struct GridStats {
  std::vector<double> mean, std;
  std::vector<double> min, max;                  //!< of the members with a value
  std::vector<std::vector<double>> percentiles;  //!< [percentile][grid point]
  //! Monte Carlo standard error of each percentile [percentile][grid point]:
  //! the order-statistic 95 % interval / (2 x 1.96) (statistics_mcse.hpp),
  //! NaN when the interval runs past the members with a value.
  std::vector<std::vector<double>> percentiles_mcse;
  std::vector<std::int64_t> n;  //!< members with a value
};
GridStats grid_stats(const std::vector<float>& values, std::size_t n_members, std::size_t n_grid,
                     const std::vector<double>& percentiles = kDefaultPercentiles);
//! Grid statistics of n_grid points, every one without a value (n = 0, NaN).
GridStats empty_grid_stats(std::size_t n_grid, std::size_t n_percentiles);
//! Grid points [first, first + n_cols) of `g` (sized by empty_grid_stats)
//! from one block of values [member][col] (row stride n_cols): what
//! grid_stats computes for those points, bit for bit, on `threads` OpenMP
//! threads (the points shared among them; the same result for any count).
void grid_stats_block(const float* values, std::size_t n_members, std::size_t n_cols,
                      std::size_t first, GridStats& g, const std::vector<double>& percentiles,
                      int threads = 1);

struct Ellipse {
  double sigma = 1.0;          //!< k
  double semi_major_km = 0.0;  //!< [km]
  double semi_minor_km = 0.0;  //!< [km]
  double azimuth_deg = 0.0;    //!< [deg] of the major axis, clockwise from north, in [0, 180)
};

struct LandingZone {
  std::size_t n = 0;
  double mean_lat_deg = 0.0, mean_lon_deg = 0.0;                //!< [deg] NaN when n = 0
  double cov_ee_km2 = 0.0, cov_en_km2 = 0.0, cov_nn_km2 = 0.0;  //!< [km^2]
  std::vector<Ellipse> ellipses;                                //!< 1, 2, 3 sigma
  double cep50_km = 0.0, cep90_km = 0.0;
  std::vector<double> east_km, north_km;  //!< each landing in the local frame
  std::vector<double> distance_km;        //!< geodesic distance of each landing from the mean
  // Probability grid: cells of cell_km centred on the mean point, covering all landings.
  double cell_km = 0.0;
  std::vector<double> east_edges_km, north_edges_km;  //!< [n_east + 1], [n_north + 1]
  std::vector<double> probability;                    //!< [n_north][n_east] row-major, sums to 1
};
//! Landing zone of the points (lat/lon [deg], finite). cell_km > 0.
LandingZone landing_zone(const std::vector<double>& lat_deg, const std::vector<double>& lon_deg,
                         double cell_km);

//! [km] geodesic distance on WGS84.
double geodesic_distance_km(double lat1_deg, double lon1_deg, double lat2_deg, double lon2_deg);

}  // namespace sabat::ensemble
