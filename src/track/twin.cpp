#include "sabat/track/twin.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "sabat/ensemble/rng.hpp"

namespace sabat::track {

TwinTruth fly_truth(const ensemble::PreparedEnsemble& p, std::uint64_t truth_seed,
                    std::int64_t twin) {
  ensemble::PreparedEnsemble q = p;
  q.config.seed = truth_seed;
  TwinTruth t;
  t.twin = twin;
  std::int64_t di = 0;
  const flight::FlightConfig fc = ensemble::member_config(q, twin, &di, &t.values);
  t.date_index = static_cast<std::size_t>(di);
  t.launch_time_unix = fc.launch.time_unix;
  t.result = flight::simulate_flight(fc, *p.atmospheres[t.date_index]);
  return t;
}

std::string twin_telemetry_csv(const TwinTruth& truth, double until_s, const TwinNoise& n,
                               std::uint64_t noise_seed) {
  const flight::Trajectory& tr = truth.result.trajectory;
  const ensemble::MemberRng rng(noise_seed, static_cast<std::uint64_t>(truth.twin));
  const double end = std::min(until_s, tr.t_s.back());
  const double gap_start = rng.uniform(10) * std::max(0.0, end - n.gap_s);
  std::string s = "time,latitude_deg,longitude_deg,altitude_m\n";
  auto at = [&](const std::vector<double>& y, double t) {
    std::size_t i = 0;
    while (i + 2 < tr.t_s.size() && tr.t_s[i + 1] < t) ++i;
    const double f = (t - tr.t_s[i]) / (tr.t_s[i + 1] - tr.t_s[i]);
    return y[i] + (y[i + 1] - y[i]) * std::clamp(f, 0.0, 1.0);
  };
  double t = 0.0;
  std::uint64_t k = 0;
  constexpr double kR = 6371008.8, kDeg = 3.14159265358979323846 / 180.0;
  while (t <= end) {
    const bool lost = k > 0 && (rng.uniform(1, k) < n.drop_probability ||
                                (t >= gap_start && t < gap_start + n.gap_s));
    if (!lost) {
      const double lat = at(tr.lat_deg, t), lon = at(tr.lon_deg, t), alt = at(tr.altitude_m, t);
      const double de = n.sigma_horizontal_m * rng.normal(2, k);
      const double dn = n.sigma_horizontal_m * rng.normal(3, k);
      const double dz = n.sigma_vertical_m * rng.normal(4, k);
      s += fmt::format("{:.1f},{:.7f},{:.7f},{:.1f}\n", truth.launch_time_unix + t,
                       lat + dn / kR / kDeg, lon + de / (kR * std::cos(lat * kDeg)) / kDeg,
                       alt + dz);
    }
    ++k;
    t += n.cadence_min_s + (n.cadence_max_s - n.cadence_min_s) * rng.uniform(5, k);
  }
  return s;
}

}  // namespace sabat::track
