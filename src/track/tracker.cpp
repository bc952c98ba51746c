#include "sabat/track/tracker.hpp"

#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <utility>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/ensemble/output.hpp"
#include "sabat/ensemble/parameters.hpp"
#include "sabat/ensemble/rng.hpp"
#include "sabat/io/hdf5.hpp"
#include "sabat/track/terminate.hpp"

namespace sabat::track {

namespace {

using ensemble::EnsembleRun;
using ensemble::MemberRng;
using ensemble::PreparedEnsemble;
using ensemble::Series;

constexpr double kEarthRadiusM = 6371008.8;  // IUGG mean radius (local distances only)
constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kZMax = 8.0;  // normal scores kept in [-8, 8] (u within 1e-15 of 0 and 1)
// The independent proposal's Gaussian: the particles' covariance inflated
// by this factor squared (heavier than the posterior it fits, as an
// independence sampler needs), fitted per weather draw held by at least
// kIndependentMin particles.
constexpr double kIndependentInflation = 1.2;
constexpr std::size_t kIndependentMin = 40;
constexpr double kIndependentUniform = 0.1;

std::uint64_t stage_stream(int stage, int move, int purpose) {
  return 2000000u + 1000u * static_cast<std::uint64_t>(stage) +
         10u * static_cast<std::uint64_t>(move) + static_cast<std::uint64_t>(purpose);
}

//! Local east/north distance [m] (equirectangular about the mean latitude).
double local_distance_m(double lat1, double lon1, double lat2, double lon2) {
  double dlon = lon2 - lon1;
  while (dlon > 180.0) dlon -= 360.0;
  while (dlon < -180.0) dlon += 360.0;
  const double x = dlon * kDeg * std::cos(0.5 * (lat1 + lat2) * kDeg);
  const double y = (lat2 - lat1) * kDeg;
  return kEarthRadiusM * std::sqrt(x * x + y * y);
}

//! Linear interpolation on a uniform grid t = k step; NaN outside or at a NaN.
double grid_interp(const std::vector<float>& y, double step, double t) {
  if (!(t >= 0.0) || y.empty()) return kNoValue;
  const double k = t / step;
  const auto i = static_cast<std::size_t>(k);
  if (i + 1 >= y.size()) return i + 1 == y.size() && k == static_cast<double>(i) ? y[i] : kNoValue;
  const double f = k - static_cast<double>(i);
  return static_cast<double>(y[i]) * (1.0 - f) + static_cast<double>(y[i + 1]) * f;
}

std::vector<double> uniform_grid(double end, double step) {
  std::vector<double> t;
  const auto n = static_cast<std::size_t>(std::ceil(end / step - 1e-9));
  for (std::size_t k = 0; k <= n; ++k) t.push_back(static_cast<double>(k) * step);
  return t;
}

//! The observations in time since launch.
struct Obs {
  double t_s, lat, lon, alt;
  double weight;                  // min(1, dt / decorrelation)
  double vz = kNoValue;           // mean vertical speed since the previous fix
  double vz_t0 = kNoValue;        // the previous fix's time
  double ascent_rate = kNoValue;  // the column, when given
  // [K] the gas and film temperature columns, when given
  double gas_T = kNoValue, film_T = kNoValue;
};

struct Groups {
  std::vector<std::vector<std::size_t>> members;  // parameter indices per group
  std::vector<int> of_param;                      // group of each parameter
  std::vector<int> stream_id;                     // RNG stream id per group (lowest id)
  std::vector<bool> free;                         // not all fixed
};

Groups make_groups(const ensemble::EnsembleConfig& c) {
  Groups g;
  g.of_param.assign(c.uncertain.size(), -1);
  for (std::size_t i = 0; i < c.uncertain.size(); ++i) {
    if (g.of_param[i] >= 0) continue;
    const int gi = static_cast<int>(g.members.size());
    g.members.push_back({i});
    g.of_param[i] = gi;
    int sid = c.uncertain[i].id;
    if (!c.uncertain[i].deviate.empty())
      for (std::size_t k = i + 1; k < c.uncertain.size(); ++k)
        if (c.uncertain[k].deviate == c.uncertain[i].deviate) {
          g.members.back().push_back(k);
          g.of_param[k] = gi;
          sid = std::min(sid, c.uncertain[k].id);
        }
    g.stream_id.push_back(sid);
    bool any = false;
    for (std::size_t k : g.members.back())
      any = any || c.uncertain[k].distribution.kind != ensemble::DistributionKind::Fixed;
    g.free.push_back(any);
  }
  return g;
}

std::vector<double> values_of(const ensemble::EnsembleConfig& c, const Groups& g,
                              const Particle& p) {
  std::vector<double> xs(c.uncertain.size());
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const double z = std::clamp(p.z[static_cast<std::size_t>(g.of_param[i])], -kZMax, kZMax);
    const double u = std::clamp(ensemble::normal_cdf(z), 1e-15, 1.0 - 1e-15);
    xs[i] = c.uncertain[i].distribution.sample(u);
  }
  return xs;
}

//! One fix's weighted chi^2 term, w_i [ ... ] (docs/tracking.md, "The
//! likelihood"), from the particle's altitude z_at(t), vertical speed
//! v_at(t) and position pos_at(t, &lat, &lon) at the fix. The full
//! likelihood and the early rejection both use it, so that their partial
//! and final sums are the same numbers.
template <class ZAt, class VAt, class PosAt>
double obs_chi2(const Obs& o, const NoiseModel& n, ZAt&& z_at, VAt&& v_at, PosAt&& pos_at) {
  const double zm = z_at(o.t_s);
  double s = (zm - o.alt) * (zm - o.alt) / (n.sigma_altitude_m * n.sigma_altitude_m);
  if (std::isfinite(o.vz)) {
    const double vm = (zm - z_at(o.vz_t0)) / (o.t_s - o.vz_t0);
    s += (vm - o.vz) * (vm - o.vz) / (n.sigma_vertical_speed_mps * n.sigma_vertical_speed_mps);
  }
  if (std::isfinite(o.ascent_rate)) {
    const double vm = v_at(o.t_s);
    s += (vm - o.ascent_rate) * (vm - o.ascent_rate) /
         (n.sigma_vertical_speed_mps * n.sigma_vertical_speed_mps);
  }
  double la = kNoValue, lo = kNoValue;
  pos_at(o.t_s, &la, &lo);
  // Longitudes interpolated across the antimeridian are not positions.
  const double d = local_distance_m(la, lo, o.lat, o.lon);
  s += d * d / (n.sigma_horizontal_m * n.sigma_horizontal_m);
  return o.weight * s;
}

//! The temperature terms of the likelihood (docs/tracking.md, "The
//! likelihood"): for each particle slot, the sum over the fixes with a gas
//! or film temperature of w_i (T_model(t_i) - T_i)^2 / sigma^2, the model's
//! temperature interpolated linearly in the flight's trajectory (the run's
//! series hold no temperatures), seen through the flight's callback as the
//! trajectory grows; a fix after the last record seen takes its last value.
//! Per slot, from that slot's thread only: the same for any thread count.
class ThermalTerms {
 public:
  ThermalTerms(const std::vector<Obs>& obs, const NoiseModel& n, std::size_t particles)
      : n_(n), state_(particles) {
    for (const Obs& o : obs)
      if (std::isfinite(o.gas_T) || std::isfinite(o.film_T)) obs_.push_back(o);
  }
  bool active() const { return !obs_.empty(); }
  void reset() {
    for (State& s : state_) s = State{};
  }
  void operator()(std::int64_t id, const flight::Trajectory& tr) {
    State& s = state_[static_cast<std::size_t>(id)];
    // (a kinematic trajectory has no temperatures: fly() asks for them)
    if (tr.t_s.empty() || tr.gas_temperature_K.size() != tr.t_s.size() ||
        tr.film_temperature_K.size() != tr.t_s.size())
      return;
    s.seen = true;
    s.gas_last = tr.gas_temperature_K.back();
    s.film_last = tr.film_temperature_K.back();
    while (s.next < obs_.size() && obs_[s.next].t_s <= tr.t_s.back()) {
      const double t = obs_[s.next].t_s;
      s.chi2 += term(obs_[s.next], ensemble::interp_linear(tr.t_s, tr.gas_temperature_K, t),
                     ensemble::interp_linear(tr.t_s, tr.film_temperature_K, t));
      ++s.next;
    }
  }
  //! The sum of slot j (infinite when its flight never reported a record).
  double chi2(std::size_t j) const {
    const State& s = state_[j];
    if (!active()) return 0.0;
    if (!s.seen) return std::numeric_limits<double>::infinity();
    double c = s.chi2;
    for (std::size_t i = s.next; i < obs_.size(); ++i) c += term(obs_[i], s.gas_last, s.film_last);
    return c;
  }

 private:
  double term(const Obs& o, double gas, double film) const {
    double c = 0.0;
    if (std::isfinite(o.gas_T))
      c += (gas - o.gas_T) * (gas - o.gas_T) /
           (n_.sigma_gas_temperature_K * n_.sigma_gas_temperature_K);
    if (std::isfinite(o.film_T))
      c += (film - o.film_T) * (film - o.film_T) /
           (n_.sigma_film_temperature_K * n_.sigma_film_temperature_K);
    return o.weight * c;
  }
  struct State {
    std::size_t next = 0;
    double chi2 = 0.0, gas_last = kNoValue, film_last = kNoValue;
    bool seen = false;
  };
  std::vector<Obs> obs_;
  const NoiseModel& n_;
  std::vector<State> state_;
};

//! -2 log L (the chi^2) of each particle of a run against the observations
//! (infinite for a failed flight and the slots listed in skip); the
//! temperature terms, when given, are added after the position terms (so
//! that the early rejection's partial sums stay lower bounds).
//! The data window of a tempering phase (docs/tracking.md, "The sampler"):
//! the fixes at t <= before count in full (their sum `done`), those in
//! (before, until] with the tempering exponent (their sum, the chi^2 the
//! stages temper), later ones not at all. The default: every fix tempered.
struct Window {
  double before = -std::numeric_limits<double>::infinity();
  double until = std::numeric_limits<double>::infinity();
};

std::vector<double> chi2_of(const EnsembleRun& r, const PreparedEnsemble& p,
                            const std::vector<Obs>& obs, const NoiseModel& n,
                            const std::vector<char>* skip = nullptr,
                            const ThermalTerms* thermal = nullptr, const Window& win = {},
                            std::vector<double>* done = nullptr) {
  const double gstep = p.grid_t_s.size() > 1 ? p.grid_t_s[1] : 60.0;
  const double tstep = p.track_t_s.size() > 1 ? p.track_t_s[1] : 60.0;
  std::vector<double> out(r.members.size(), std::numeric_limits<double>::infinity());
  if (done) done->assign(r.members.size(), std::numeric_limits<double>::infinity());
  std::vector<float> alt(r.n_grid), vup(r.n_grid), lat(r.n_track), lon(r.n_track);
  for (std::size_t j = 0; j < r.members.size(); ++j) {
    const ensemble::MemberRecord& m = r.members[j];
    if (m.failed || (skip && (*skip)[j])) continue;
    read_series(r, j, Series::Altitude, 0, r.n_grid, alt.data());
    read_series(r, j, Series::VUp, 0, r.n_grid, vup.data());
    read_series(r, j, Series::TrackLat, 0, r.n_track, lat.data());
    read_series(r, j, Series::TrackLon, 0, r.n_track, lon.data());
    const double end_alt =
        std::isfinite(m.summary.final_altitude_m) ? m.summary.final_altitude_m : 0.0;
    auto z_at = [&](double t) {
      const double z = grid_interp(alt, gstep, t);
      return std::isfinite(z) ? z : end_alt;
    };
    auto v_at = [&](double t) {
      const double v = grid_interp(vup, gstep, t);
      return std::isfinite(v) ? v : 0.0;
    };
    auto pos_at = [&](double t, double* la, double* lo) {
      *la = grid_interp(lat, tstep, t);
      *lo = grid_interp(lon, tstep, t);
      if (!std::isfinite(*la) || !std::isfinite(*lo)) {
        *la = m.summary.final_lat_deg;
        *lo = m.summary.final_lon_deg;
      }
    };
    double chi2 = 0.0, before = 0.0;
    for (const Obs& o : obs) {
      if (o.t_s > win.until) break;
      (o.t_s <= win.before ? before : chi2) += obs_chi2(o, n, z_at, v_at, pos_at);
    }
    if (thermal) chi2 += thermal->chi2(j);
    out[j] = std::isfinite(chi2) ? chi2 : std::numeric_limits<double>::infinity();
    if (done) (*done)[j] = std::isfinite(before) ? before : std::numeric_limits<double>::infinity();
  }
  return out;
}

//! Early rejection of a Metropolis-Hastings proposal (Solonen et al. 2012,
//! "Efficient MCMC for climate model parameter estimation: parallel adaptive
//! chains and early rejection", Bayesian Analysis 7(3)): the acceptance test
//! log u < log a(chi^2') is decided before the flight, u being drawn first;
//! log a falls as chi^2' grows, and chi^2' is a sum of non-negative terms
//! in fix order, so once the partial sum over the fixes flown so far makes
//! the test fail, the whole flight would too, and the rest is not flown.
//! The partial sum is computed from the same grid values (the runner's
//! interpolation of the trajectory, as floats) and the same obs_chi2 as
//! chi2_of, and floating-point addition of a non-negative term and the
//! rounding of log a are monotone: the decisions, and so the results, are
//! bitwise those of flying every proposal to the end.
class EarlyRejection {
 public:
  EarlyRejection(const PreparedEnsemble& p, const std::vector<Obs>& obs, const NoiseModel& n,
                 std::size_t particles)
      : grid_(p.grid_t_s), obs_(obs), n_(n), state_(particles) {
    gstep_ = grid_.size() > 1 ? grid_[1] : 60.0;
    // The series are those of chi2_of only if the track grid is the grid.
    usable_ = p.track_t_s == p.grid_t_s && !grid_.empty();
  }
  //! Before a move: the threshold of particle j, a function giving log a.
  //! The data window of the phase (chi2_of's).
  void set_window(const Window& w) { win_ = w; }
  //! Before a move: the threshold of particle j, a function giving log a
  //! from the two partial sums (the window's done and tempered ones).
  template <class LogA>
  void arm(std::size_t j, double log_u, LogA&& log_a) {
    State& s = state_[j];
    s.alt.assign(grid_.size(), std::numeric_limits<float>::quiet_NaN());
    s.vup = s.lat = s.lon = s.alt;
    s.ready = s.next_obs = 0;
    s.chi2 = s.done = 0.0;
    s.blocked = !usable_;
    s.rejected = false;
    s.log_u = log_u;
    s.log_a = std::forward<LogA>(log_a);
  }
  //! The flight's callback: true when the proposal is certainly rejected.
  bool operator()(std::int64_t id, const flight::Trajectory& tr) {
    State& s = state_[static_cast<std::size_t>(id)];
    if (s.blocked || s.rejected || tr.t_s.empty()) return s.rejected;
    const double t_last = tr.t_s.back();
    while (s.ready < grid_.size() && grid_[s.ready] <= t_last) {
      const double tq = grid_[s.ready];
      s.alt[s.ready] = static_cast<float>(ensemble::interp_linear(tr.t_s, tr.altitude_m, tq));
      s.vup[s.ready] = static_cast<float>(ensemble::interp_linear(tr.t_s, tr.v_up_mps, tq));
      s.lat[s.ready] = static_cast<float>(ensemble::interp_linear(tr.t_s, tr.lat_deg, tq));
      s.lon[s.ready] = static_cast<float>(ensemble::interp_linear(tr.t_s, tr.lon_deg, tq));
      ++s.ready;
    }
    bool finite = true;
    auto check = [&](double v) {
      finite = finite && std::isfinite(v);
      return v;
    };
    auto z_at = [&](double t) { return check(grid_interp(s.alt, gstep_, t)); };
    auto v_at = [&](double t) { return check(grid_interp(s.vup, gstep_, t)); };
    auto pos_at = [&](double t, double* la, double* lo) {
      *la = check(grid_interp(s.lat, gstep_, t));
      *lo = check(grid_interp(s.lon, gstep_, t));
    };
    while (s.next_obs < obs_.size() && obs_[s.next_obs].t_s <= win_.until) {
      const Obs& o = obs_[s.next_obs];
      // The fix needs the grid points around it (and the previous fix's).
      const auto last = std::min(static_cast<std::size_t>(o.t_s / gstep_) + 1, grid_.size() - 1);
      if (last >= s.ready) break;
      const double term = obs_chi2(o, n_, z_at, v_at, pos_at);
      if (!finite) {  // chi2_of would fall back on the summary there: no decision
        s.blocked = true;
        return false;
      }
      (o.t_s <= win_.before ? s.done : s.chi2) += term;
      ++s.next_obs;
      if (!(s.log_u < s.log_a(s.done, s.chi2))) {
        s.rejected = true;
        return true;
      }
    }
    return false;
  }
  bool rejected(std::size_t j) const { return state_[j].rejected; }

 private:
  struct State {
    std::vector<float> alt, vup, lat, lon;
    std::size_t ready = 0, next_obs = 0;
    double chi2 = 0.0, done = 0.0, log_u = 0.0;
    bool blocked = true, rejected = false;
    std::function<double(double, double)> log_a;
  };
  const std::vector<double>& grid_;
  const std::vector<Obs>& obs_;
  const NoiseModel& n_;
  double gstep_ = 60.0;
  bool usable_ = false;
  Window win_;
  std::vector<State> state_;
};

//! Flies every particle through the member machinery.
EnsembleRun fly(const PreparedEnsemble& p, const std::vector<Particle>& ps, const Groups& g,
                double max_time_s, int threads, double cutdown_s = kNoValue,
                EarlyRejection* early = nullptr, ThermalTerms* thermal = nullptr) {
  ensemble::RunOptions o;
  o.threads = threads;
  if (thermal && !thermal->active()) thermal = nullptr;
  if (thermal) thermal->reset();
  o.full_trajectory = thermal != nullptr;
  if (early || thermal)
    o.abandon = [early, thermal](std::int64_t id, const flight::Trajectory& tr) {
      if (thermal) (*thermal)(id, tr);
      return early ? (*early)(id, tr) : false;
    };
  o.member_config = [&](std::int64_t id, std::int64_t* date_index, std::vector<double>* sampled) {
    const Particle& q = ps[static_cast<std::size_t>(id)];
    *date_index = static_cast<std::int64_t>(q.date_index);
    *sampled = values_of(p.config, g, q);
    flight::FlightConfig fc = ensemble::draw_config(p, q.date_index, *sampled, id);
    fc.termination.max_flight_time_s = std::isfinite(cutdown_s)
                                           ? max_time_s
                                           : std::min(fc.termination.max_flight_time_s, max_time_s);
    if (std::isfinite(cutdown_s)) fc.termination.cutdown_time_s = cutdown_s;
    return fc;
  };
  return ensemble::run_ensemble(p, o);
}

double ess_of(const std::vector<double>& logw) {
  double mx = -std::numeric_limits<double>::infinity();
  for (double v : logw) mx = std::max(mx, v);
  if (!std::isfinite(mx)) return 0.0;
  double s = 0.0, s2 = 0.0;
  for (double v : logw) {
    const double w = std::exp(v - mx);
    s += w;
    s2 += w * w;
  }
  return s * s / s2;
}

std::vector<double> normalise(const std::vector<double>& logw) {
  double mx = -std::numeric_limits<double>::infinity();
  for (double v : logw) mx = std::max(mx, v);
  std::vector<double> w(logw.size(), 0.0);
  if (!std::isfinite(mx)) return w;
  double s = 0.0;
  for (std::size_t j = 0; j < w.size(); ++j) s += (w[j] = std::exp(logw[j] - mx));
  for (double& v : w) v /= s;
  return w;
}

}  // namespace

void position_summary(const std::vector<double>& lat, const std::vector<double>& lon,
                      const std::vector<double>& w, PositionForecast& f) {
  double sw = 0.0, sl = 0.0, so = 0.0, ref = kNoValue;
  for (std::size_t j = 0; j < lat.size(); ++j) {
    if (!(w[j] > 0.0) || !std::isfinite(lat[j]) || !std::isfinite(lon[j])) continue;
    if (!std::isfinite(ref)) ref = lon[j];
    double lo = lon[j];
    while (lo - ref > 180.0) lo -= 360.0;
    while (lo - ref < -180.0) lo += 360.0;
    sw += w[j];
    sl += w[j] * lat[j];
    so += w[j] * lo;
  }
  if (!(sw > 0.0)) return;
  f.lat_deg = sl / sw;
  f.lon_deg = so / sw;
  if (f.lon_deg > 180.0) f.lon_deg -= 360.0;
  if (f.lon_deg < -180.0) f.lon_deg += 360.0;
  std::vector<double> d(lat.size(), kNoValue);
  for (std::size_t j = 0; j < lat.size(); ++j)
    if (std::isfinite(lat[j]) && std::isfinite(lon[j]))
      d[j] = local_distance_m(f.lat_deg, f.lon_deg, lat[j], lon[j]) / 1000.0;
  std::vector<std::size_t> idx;
  for (std::size_t j = 0; j < d.size(); ++j)
    if (std::isfinite(d[j]) && w[j] > 0.0) idx.push_back(j);
  std::stable_sort(idx.begin(), idx.end(),
                   [&](std::size_t a, std::size_t b) { return d[a] < d[b]; });
  double c = 0.0;
  for (std::size_t j : idx) {
    c += w[j] / sw;
    if (!std::isfinite(f.r50_km) && c >= 0.5) f.r50_km = d[j];
    if (!std::isfinite(f.r90_km) && c >= 0.9) f.r90_km = d[j];
  }
  if (!idx.empty() && !std::isfinite(f.r90_km)) f.r90_km = d[idx.back()];
  if (!idx.empty() && !std::isfinite(f.r50_km)) f.r50_km = d[idx.back()];
}

Summary weighted_summary(const std::vector<double>& x, const std::vector<double>& w) {
  Summary s;
  std::vector<std::size_t> idx;
  double sw = 0.0, sx = 0.0;
  for (std::size_t j = 0; j < x.size(); ++j)
    if (std::isfinite(x[j]) && w[j] > 0.0) {
      idx.push_back(j);
      sw += w[j];
      sx += w[j] * x[j];
    }
  if (!(sw > 0.0)) return s;
  s.mean = sx / sw;
  double v = 0.0;
  for (std::size_t j : idx) v += w[j] * (x[j] - s.mean) * (x[j] - s.mean);
  s.std = std::sqrt(v / sw);
  std::stable_sort(idx.begin(), idx.end(),
                   [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  double c = 0.0;
  for (std::size_t j : idx) {
    c += w[j] / sw;
    if (!std::isfinite(s.p05) && c >= 0.05) s.p05 = x[j];
    if (!std::isfinite(s.p50) && c >= 0.5) s.p50 = x[j];
    if (!std::isfinite(s.p95) && c >= 0.95) s.p95 = x[j];
  }
  if (!std::isfinite(s.p95)) s.p95 = x[idx.back()];
  if (!std::isfinite(s.p50)) s.p50 = x[idx.back()];
  return s;
}

void NoiseModel::validate() const {
  auto positive = [](const char* name, double v) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw InputError(fmt::format("{} = {}: must be a number > 0", name, v));
  };
  positive("sigma_altitude_m", sigma_altitude_m);
  positive("sigma_vertical_speed_mps", sigma_vertical_speed_mps);
  positive("sigma_horizontal_m", sigma_horizontal_m);
  positive("sigma_gas_temperature_K", sigma_gas_temperature_K);
  positive("sigma_film_temperature_K", sigma_film_temperature_K);
  positive("decorrelation_s", decorrelation_s);
  positive("max_speed_interval_s", max_speed_interval_s);
}

void TrackOptions::validate() const {
  noise.validate();
  if (!(ess_fraction > 0.0 && ess_fraction <= 1.0))
    throw InputError(fmt::format("ess_fraction = {}: must be in (0, 1]", ess_fraction));
  if (max_stages < 1) throw InputError(fmt::format("max_stages = {}: must be >= 1", max_stages));
  if (data_phases < 1 || data_phases > 10)
    throw InputError(fmt::format("data_phases = {}: must be in [1, 10]", data_phases));
  if (moves_per_stage < 1)
    throw InputError(fmt::format("moves_per_stage = {}: must be >= 1", moves_per_stage));
  if (max_moves_per_stage < moves_per_stage)
    throw InputError(fmt::format("max_moves_per_stage = {}: must be >= moves_per_stage = {}",
                                 max_moves_per_stage, moves_per_stage));
  if (!(moves_per_particle >= 0.0))
    throw InputError(fmt::format("moves_per_particle = {}: must be >= 0", moves_per_particle));
  if (!(weather_move_probability >= 0.0 && weather_move_probability <= 1.0))
    throw InputError(
        fmt::format("weather_move_probability = {}: must be in [0, 1]", weather_move_probability));
  if (!(independent_move_probability >= 0.0 &&
        weather_move_probability + independent_move_probability <= 1.0))
    throw InputError(
        fmt::format("independent_move_probability = {}: must be >= 0 and at most 1 - "
                    "weather_move_probability = {}",
                    independent_move_probability, 1.0 - weather_move_probability));
  if (!(consistency_sigmas > 0.0))
    throw InputError(fmt::format("consistency_sigmas = {}: must be > 0", consistency_sigmas));
  for (double h : forecast_hours)
    if (!(h > 0.0)) throw InputError(fmt::format("forecast hour {}: must be > 0", h));
}

namespace {

// The observations: fixes from launch to now (res.launch_time_unix to
// res.now_unix), each weighted by its decorrelation from the one before and
// with the vertical speed between them; sets res.fixes_used.
std::vector<Obs> observations(const Telemetry& tel, const TrackOptions& opt,
                              const ensemble::EnsembleConfig& c, TrackResult& res) {
  std::vector<Obs> obs;
  for (const Fix& f : tel.fixes) {
    const double t = f.time_unix - res.launch_time_unix;
    if (t < 0.0 || f.time_unix > res.now_unix) continue;
    Obs o{t, f.lat_deg, f.lon_deg, f.altitude_m, 1.0};
    o.ascent_rate = f.ascent_rate_mps;
    o.gas_T = f.gas_temperature_K;
    o.film_T = f.film_temperature_K;
    if (!obs.empty()) {
      const Obs& p = obs.back();
      const double dt = t - p.t_s;
      o.weight = std::min(1.0, dt / opt.noise.decorrelation_s);
      if (dt <= opt.noise.max_speed_interval_s) {
        o.vz = (f.altitude_m - p.alt) / dt;
        o.vz_t0 = p.t_s;
      }
    }
    obs.push_back(o);
  }
  if (obs.empty())
    throw InputError(fmt::format("{}: no fix between the launch ({}) and now ({})", tel.source,
                                 iso8601(res.launch_time_unix), iso8601(res.now_unix)));
  res.fixes_used = obs.size();
  const double t_now = obs.back().t_s;
  if (t_now >= c.duration_s)
    throw InputError(
        fmt::format("{}: the telemetry reaches {:.0f} s after launch, beyond the "
                    "ensemble's duration_s = {}",
                    tel.source, t_now, c.duration_s));
  return obs;
}

// Expected chi^2 under the noise model: sum of weight x components, and its
// standard deviation.
void expected_chi2(const std::vector<Obs>& obs, TrackResult& res) {
  double e = 0.0, v = 0.0;
  for (const Obs& o : obs) {
    const double k = 2.0 /*horizontal*/ + 1.0 + (std::isfinite(o.vz) ? 1.0 : 0.0) +
                     (std::isfinite(o.ascent_rate) ? 1.0 : 0.0) +
                     (std::isfinite(o.gas_T) ? 1.0 : 0.0) + (std::isfinite(o.film_T) ? 1.0 : 0.0);
    e += o.weight * k;
    v += 2.0 * o.weight * o.weight * k;
  }
  res.chi2_expected = e;
  res.chi2_sd = std::sqrt(v);
}

// Consistency: the best particle against the noise model's chi^2.
void check_consistency(const std::vector<double>& chi2, const TrackOptions& opt, TrackResult& res) {
  res.chi2_best = *std::min_element(chi2.begin(), chi2.end());
  const double limit = res.chi2_expected + opt.consistency_sigmas * res.chi2_sd;
  res.consistent = res.chi2_best <= limit;
  res.consistency = fmt::format(
      "best particle chi^2 = {:.1f}, expected {:.1f} +- {:.1f} under the noise model (sigma "
      "altitude {} m, vertical speed {} m/s, horizontal {} m): {}",
      res.chi2_best, res.chi2_expected, res.chi2_sd, opt.noise.sigma_altitude_m,
      opt.noise.sigma_vertical_speed_mps, opt.noise.sigma_horizontal_m,
      res.consistent ? "consistent"
                     : fmt::format("INCONSISTENT: the track is more than {} sigma from every "
                                   "particle; the forecast below is not to be trusted",
                                   opt.consistency_sigmas));
}

// Posterior of the parameters (the prior: the stage-0 members, equal
// weights) and of the weather draws.
void parameter_posteriors(const ensemble::EnsembleConfig& c,
                          const std::vector<double>& prior_values,
                          const std::vector<Particle>& parts, std::size_t n_dates,
                          TrackResult& res) {
  const std::size_t n = parts.size();
  const std::vector<double> flat(n, 1.0);
  for (std::size_t i = 0; i < c.uncertain.size(); ++i) {
    ParameterPosterior pp;
    pp.name = c.uncertain[i].name;
    pp.unit = c.uncertain[i].unit;
    std::vector<double> pr(n), po(n);
    for (std::size_t j = 0; j < n; ++j) {
      pr[j] = prior_values[j * c.uncertain.size() + i];
      po[j] = res.run.members[j].sampled.size() > i ? res.run.members[j].sampled[i] : kNoValue;
    }
    pp.prior = weighted_summary(pr, flat);
    pp.posterior = weighted_summary(po, res.weight);
    res.parameters.push_back(pp);
  }
  res.weather_probability.assign(n_dates, 0.0);
  for (std::size_t j = 0; j < n; ++j) res.weather_probability[parts[j].date_index] += res.weight[j];
}

// Forecasts from now: the weighted position at each of opt.forecast_hours
// (a member that ended before it where it ended).
void forecasts(const TrackOptions& opt, const ensemble::EnsembleConfig& c, double t_now,
               double tstep, TrackResult& res) {
  const std::size_t n = res.weight.size();
  std::vector<float> la(res.run.n_track), lo(res.run.n_track), al(res.run.n_track);
  std::vector<std::vector<float>> tla(n), tlo(n), tal(n);
  for (std::size_t j = 0; j < n; ++j) {
    read_series(res.run, j, Series::TrackLat, 0, res.run.n_track, la.data());
    read_series(res.run, j, Series::TrackLon, 0, res.run.n_track, lo.data());
    read_series(res.run, j, Series::TrackAlt, 0, res.run.n_track, al.data());
    tla[j] = la;
    tlo[j] = lo;
    tal[j] = al;
  }
  for (double h : opt.forecast_hours) {
    PositionForecast f;
    f.t_since_launch_s = t_now + 3600.0 * h;
    f.t_unix = res.launch_time_unix + f.t_since_launch_s;
    if (f.t_since_launch_s > c.duration_s) continue;
    std::vector<double> lat(n), lon(n), alt(n), aloft(n);
    for (std::size_t j = 0; j < n; ++j) {
      const ensemble::MemberRecord& m = res.run.members[j];
      lat[j] = grid_interp(tla[j], tstep, f.t_since_launch_s);
      lon[j] = grid_interp(tlo[j], tstep, f.t_since_launch_s);
      alt[j] = grid_interp(tal[j], tstep, f.t_since_launch_s);
      aloft[j] = std::isfinite(alt[j]) ? 1.0 : 0.0;
      if (!std::isfinite(lat[j]) && !m.failed) {  // ended before: where it ended
        lat[j] = m.summary.final_lat_deg;
        lon[j] = m.summary.final_lon_deg;
        alt[j] = m.summary.final_altitude_m;
      }
    }
    position_summary(lat, lon, res.weight, f);
    f.altitude_m = weighted_summary(alt, res.weight);
    double pa = 0.0;
    for (std::size_t j = 0; j < n; ++j) pa += res.weight[j] * aloft[j];
    f.p_aloft = pa;
    res.forecast.push_back(f);
  }
}

// The weighted final position (at duration_s), landing point and float
// duration.
void final_position(const ensemble::EnsembleConfig& c, TrackResult& res) {
  const std::size_t n = res.weight.size();
  std::vector<double> lat(n), lon(n), llat(n), llon(n), fd(n), fa(n);
  double pl = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    const flight::FlightSummary& s = res.run.members[j].summary;
    lat[j] = s.final_lat_deg;
    lon[j] = s.final_lon_deg;
    fa[j] = s.final_altitude_m;
    llat[j] = s.landing_lat_deg;
    llon[j] = s.landing_lon_deg;
    fd[j] = s.float_duration_s;
    if (std::isfinite(llat[j])) pl += res.weight[j];
  }
  res.final_position.t_since_launch_s = c.duration_s;
  res.final_position.t_unix = res.launch_time_unix + c.duration_s;
  position_summary(lat, lon, res.weight, res.final_position);
  res.final_position.altitude_m = weighted_summary(fa, res.weight);
  res.final_position.p_aloft = 1.0 - pl;
  position_summary(llat, llon, res.weight, res.landing);
  res.landing.p_aloft = 1.0 - pl;
  res.float_duration_s = weighted_summary(fd, res.weight);
}

// The data-tempering phases (docs/tracking.md, "The sampler"): horizons
// t_now 2^(m - M), m = 1 .. M - 1, each with fixes after the one before,
// then all the fixes; a single phase when temperatures are in the
// likelihood (their terms are of the whole flight).
std::vector<double> phase_horizons(const std::vector<Obs>& obs, double t_now, int phases) {
  std::vector<double> horizons;
  for (int m = 1; m < phases; ++m) {
    const double h = t_now * std::ldexp(1.0, m - phases);
    const double prev =
        horizons.empty() ? -std::numeric_limits<double>::infinity() : horizons.back();
    if (std::any_of(obs.begin(), obs.end(),
                    [&](const Obs& o) { return o.t_s > prev && o.t_s <= h; }))
      horizons.push_back(h);
  }
  horizons.push_back(std::numeric_limits<double>::infinity());
  return horizons;
}

//! The stage flights: to now (and a grid step), positions every grid step.
PreparedEnsemble stage_ensemble(const PreparedEnsemble& prepared, double t_now) {
  PreparedEnsemble ps = prepared;
  const double gstep = prepared.config.statistics.grid_step_s;
  ps.grid_t_s = uniform_grid(t_now + gstep, gstep);
  ps.track_t_s = ps.grid_t_s;
  return ps;
}

//! A Gaussian fitted to particles' free scores.
struct Fit {
  Eigen::VectorXd mean;
  Eigen::MatrixXd chol;  // lower, of the (inflated) covariance
};

//! The Gaussian of the free scores fidx of the particles that `use` selects:
//! variances clamped to [0.02^2, 1], correlations to +-corr_limit, the
//! covariance then scaled by inflation^2; the diagonal's square root when
//! it is not positive definite.
template <class Use>
Fit fit_gaussian(const std::vector<Particle>& parts, const std::vector<std::size_t>& fidx,
                 Use&& use, double corr_limit, double inflation) {
  const auto nf = static_cast<Eigen::Index>(fidx.size());
  Fit f;
  f.mean = Eigen::VectorXd::Zero(nf);
  double cnt = 0.0;
  for (const Particle& p : parts)
    if (use(p)) {
      cnt += 1.0;
      for (Eigen::Index a = 0; a < nf; ++a) f.mean[a] += p.z[fidx[static_cast<std::size_t>(a)]];
    }
  f.mean /= cnt;
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(nf, nf);
  for (const Particle& p : parts)
    if (use(p))
      for (Eigen::Index a = 0; a < nf; ++a)
        for (Eigen::Index b = 0; b < nf; ++b)
          cov(a, b) += (p.z[fidx[static_cast<std::size_t>(a)]] - f.mean[a]) *
                       (p.z[fidx[static_cast<std::size_t>(b)]] - f.mean[b]);
  cov /= cnt;
  for (Eigen::Index a = 0; a < nf; ++a) cov(a, a) = std::clamp(cov(a, a), 0.0004, 1.0);
  for (Eigen::Index a = 0; a < nf; ++a)
    for (Eigen::Index b = 0; b < nf; ++b)
      if (a != b)
        cov(a, b) = std::clamp(cov(a, b), -corr_limit * std::sqrt(cov(a, a) * cov(b, b)),
                               corr_limit * std::sqrt(cov(a, a) * cov(b, b)));
  if (inflation != 1.0) cov *= inflation * inflation;
  Eigen::LLT<Eigen::MatrixXd> llt(cov);
  if (llt.info() != Eigen::Success) {  // not positive definite: the diagonal
    f.chol = Eigen::MatrixXd::Zero(nf, nf);
    for (Eigen::Index a = 0; a < nf; ++a) f.chol(a, a) = std::sqrt(cov(a, a));
  } else {
    f.chol = llt.matrixL();
  }
  return f;
}

//! log q(z) of fit f on the free scores fidx (its normal density, up to
//! (2 pi)^(-d/2)).
double log_q(const Fit& f, const std::vector<std::size_t>& fidx, const std::vector<double>& z) {
  const auto nf = static_cast<Eigen::Index>(fidx.size());
  Eigen::VectorXd r(nf);
  for (Eigen::Index a = 0; a < nf; ++a) r[a] = z[fidx[static_cast<std::size_t>(a)]] - f.mean[a];
  const Eigen::VectorXd y = f.chol.triangularView<Eigen::Lower>().solve(r);
  double log_det = 0.0;
  for (Eigen::Index a = 0; a < nf; ++a) log_det += std::log(f.chol(a, a));
  return -0.5 * y.squaredNorm() - log_det;
}

//! The move kernels of one Metropolis-Hastings move, fitted to the
//! population before it (and fixed during it).
struct Kernels {
  std::vector<double> sd;         // the random walk's step per free score
  double scale = 1.0;             // the random walk's overall step
  std::vector<std::size_t> fidx;  // the free scores
  Eigen::MatrixXd chol;           // the particles' covariance (covariance_proposal)
  bool independent = false;       // the independent proposal is on
  std::vector<Fit> fits;          // per weather draw, then one of all particles
  std::vector<int> fit_of;        // the fit of each weather draw
  std::vector<double> q_date;     // the independent proposal's weather-draw probabilities
};

//! The proposals of one move.
struct Proposals {
  std::vector<Particle> prop;
  std::vector<double> log_q_ratio;  // log q(x) - log q(x') of independent moves
  std::vector<char> random_walk;    // the proposals that are random-walk steps
};

//! The tempered sampler (docs/tracking.md, "The sampler"): the particle
//! arrays and the state of the phases and stages, one member per step.
class Sampler {
 public:
  Sampler(const PreparedEnsemble& prepared, const std::vector<Obs>& obs, const TrackOptions& opt,
          TrackResult& res);
  Sampler(const Sampler&) = delete;
  Sampler& operator=(const Sampler&) = delete;
  void draw_initial();
  void fly_all();
  void run_stages();
  void assemble_result();

 private:
  Window window_of(std::size_t ph) const;
  double end_of(std::size_t ph) const { return std::min(horizons_[ph], t_now_) + gstep_; }
  void count_work(const EnsembleRun& r);
  void next_phase();
  bool last_phase() const { return phase_ + 1 == horizons_.size(); }
  StageInfo reweight();
  void resample(double ess);
  double move_stage();
  double move(int mv, std::size_t& accepted, std::size_t& proposed);
  Kernels fit_kernels() const;
  void fit_covariance(Kernels& k) const;
  void fit_independent(Kernels& k) const;
  Proposals propose(int mv, const Kernels& k) const;
  void propose_independent(std::size_t j, int mv, const Kernels& k, Proposals& pr) const;
  void propose_random_walk(std::size_t j, int mv, const Kernels& k, Proposals& pr) const;
  double log_accept(const Proposals& pr, std::size_t j, double pd, double pc) const;

  const PreparedEnsemble& prepared_;
  const ensemble::EnsembleConfig& c_;
  const std::vector<Obs>& obs_;
  const TrackOptions& opt_;
  TrackResult& res_;
  std::size_t n_;
  double t_now_;
  double gstep_;
  PreparedEnsemble ps_;  // stage_ensemble's
  Groups g_;
  std::size_t ng_;
  std::uint64_t nd_;
  EarlyRejection early_;
  ThermalTerms thermal_;
  std::vector<double> horizons_;
  std::size_t phase_ = 0;
  Window win_;
  double stage_end_;
  std::vector<Particle> parts_;
  std::vector<double> prior_values_;  // [particle][parameter]
  // chi2: the tempered sum of each particle (the window's), done: the sum
  // of the fixes before the window (counted in full).
  std::vector<double> chi2_, done_;
  std::vector<double> logw_;
  double phi_ = 0.0;
  double target_;
  int stage_ = 0;
  double step_factor_ = 1.0;
};

Sampler::Sampler(const PreparedEnsemble& prepared, const std::vector<Obs>& obs,
                 const TrackOptions& opt, TrackResult& res)
    : prepared_(prepared),
      c_(prepared.config),
      obs_(obs),
      opt_(opt),
      res_(res),
      n_(static_cast<std::size_t>(prepared.config.members)),
      t_now_(obs.back().t_s),
      gstep_(prepared.config.statistics.grid_step_s),
      ps_(stage_ensemble(prepared, obs.back().t_s)),
      g_(make_groups(prepared.config)),
      ng_(g_.members.size()),
      nd_(prepared.dates.size()),
      early_(ps_, obs, opt.noise, n_),
      thermal_(obs, opt.noise, n_),
      horizons_(phase_horizons(obs, t_now_, thermal_.active() ? 1 : opt.data_phases)),
      win_(window_of(0)),
      stage_end_(end_of(0)),
      logw_(n_, 0.0),
      target_(opt.ess_fraction * static_cast<double>(n_)) {
  res_.groups = g_.members;
  early_.set_window(win_);
}

Window Sampler::window_of(std::size_t ph) const {
  Window w;
  if (ph > 0) w.before = horizons_[ph - 1];
  w.until = horizons_[ph];
  return w;
}

// Stage 0: the ensemble's own members (their dates and uniforms).
void Sampler::draw_initial() {
  parts_.resize(n_);
  const auto nd = static_cast<std::uint64_t>(nd_);
  for (std::size_t j = 0; j < n_; ++j) {
    const MemberRng rng(c_.seed, j);
    // The member's own weather draw (member_config decides it first; a
    // sampled value out of bounds throws after it, and then fails the
    // particle's flight with the same message).
    std::int64_t di = -1;
    try {
      ensemble::member_config(prepared_, static_cast<std::int64_t>(j), &di, nullptr);
    } catch (const InputError&) {
    }
    parts_[j].date_index = di >= 0 ? static_cast<std::size_t>(di) : j % nd;
    parts_[j].z.resize(ng_);
    for (std::size_t k = 0; k < ng_; ++k)
      parts_[j].z[k] = std::clamp(ensemble::normal_quantile(rng.uniform(
                                      static_cast<std::uint64_t>(ensemble::Stream::ParameterBase) +
                                      static_cast<std::uint64_t>(g_.stream_id[k]))),
                                  -kZMax, kZMax);
  }
  for (const Particle& p : parts_) {
    const auto xs = values_of(c_, g_, p);
    prior_values_.insert(prior_values_.end(), xs.begin(), xs.end());
  }
}

void Sampler::count_work(const EnsembleRun& r) {
  res_.flights += static_cast<int>(r.members.size());
  long long w = 0;
  for (const ensemble::MemberRecord& m : r.members) w += m.summary.rhs_evaluations;
  res_.rhs_evaluations += w;
}

// Flies the particles to stage_end: each distinct particle once (the
// copies of a resampling fly the same flight; the slot does not enter it).
void Sampler::fly_all() {
  std::vector<std::size_t> of(n_);
  std::vector<Particle> uniq;
  {
    std::map<std::pair<std::size_t, std::vector<double>>, std::size_t> seen;
    for (std::size_t j = 0; j < n_; ++j) {
      const auto [it, fresh] =
          seen.emplace(std::make_pair(parts_[j].date_index, parts_[j].z), uniq.size());
      if (fresh) uniq.push_back(parts_[j]);
      of[j] = it->second;
    }
  }
  if (thermal_.active() || uniq.size() == n_) {
    const EnsembleRun r0 =
        fly(ps_, parts_, g_, stage_end_, opt_.threads, kNoValue, nullptr, &thermal_);
    count_work(r0);
    chi2_ = chi2_of(r0, ps_, obs_, opt_.noise, nullptr, &thermal_, win_, &done_);
  } else {
    PreparedEnsemble pu = ps_;
    pu.config.members = static_cast<std::int64_t>(uniq.size());
    const EnsembleRun r0 = fly(pu, uniq, g_, stage_end_, opt_.threads);
    count_work(r0);
    std::vector<double> ud;
    const std::vector<double> uc = chi2_of(r0, pu, obs_, opt_.noise, nullptr, nullptr, win_, &ud);
    chi2_.resize(n_);
    done_.resize(n_);
    for (std::size_t j = 0; j < n_; ++j) {
      chi2_[j] = uc[of[j]];
      done_[j] = ud[of[j]];
    }
  }
  for (std::size_t j = 0; j < n_; ++j)
    if (!std::isfinite(chi2_[j]) || !std::isfinite(done_[j]))
      logw_[j] = -std::numeric_limits<double>::infinity();
}

// The next phase: its window, every particle flown to its horizon (the
// weights carry over: the target is the same, phi = 0 on the new fixes).
void Sampler::next_phase() {
  ++phase_;
  win_ = window_of(phase_);
  stage_end_ = end_of(phase_);
  early_.set_window(win_);
  fly_all();
  phi_ = 0.0;
}

// The stages of every phase: reweighting to the next temperature, then
// (below the target ESS) resampling and moves.
void Sampler::run_stages() {
  for (;;) {
    StageInfo si = reweight();
    if (phi_ >= 1.0 && si.ess >= target_) {
      res_.stages.push_back(si);
      if (last_phase()) break;
      next_phase();
      continue;
    }
    if (stage_ > opt_.max_stages) {
      res_.stages.push_back(si);
      res_.warnings.push_back(fmt::format(
          "the tempering stopped at phi = {:.3g} after {} stages (max_stages): the weights "
          "are those of the tempered likelihood L^phi, wider than the posterior{}",
          phi_, opt_.max_stages,
          last_phase() ? std::string()
                       : fmt::format(", and of the fixes up to {:.0f} s after launch only",
                                     horizons_[phase_])));
      break;
    }
    resample(si.ess);
    si.acceptance = move_stage();
    res_.stages.push_back(si);
    if (phi_ >= 1.0) {  // moved at phi = 1 (its ESS was below the target)
      if (last_phase()) break;
      next_phase();
    }
  }
}

// A stage's next temperature: the largest phi keeping the ESS at the
// target (bisection), its weights, and the stage counted.
StageInfo Sampler::reweight() {
  auto ess_at = [&](double ph) {
    std::vector<double> lw(n_);
    for (std::size_t j = 0; j < n_; ++j) lw[j] = logw_[j] - 0.5 * (ph - phi_) * chi2_[j];
    return ess_of(lw);
  };
  double next = 1.0;
  if (ess_at(1.0) < target_) {
    double lo = phi_, hi = 1.0;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (ess_at(mid) >= target_ ? lo : hi) = mid;
    }
    next = std::max(lo, phi_ + 1e-12);
  }
  for (std::size_t j = 0; j < n_; ++j) logw_[j] -= 0.5 * (next - phi_) * chi2_[j];
  phi_ = std::min(1.0, next);
  StageInfo si;
  si.phi = phi_;
  si.ess = ess_of(logw_);
  si.acceptance = kNoValue;
  si.horizon_s = std::min(horizons_[phase_], t_now_);
  ++stage_;
  return si;
}

// Systematic resampling.
void Sampler::resample(double ess) {
  const std::vector<double> w = normalise(logw_);
  if (!(ess > 0.0))
    throw RunError("every particle failed or has zero likelihood: nothing to resample");
  const double u0 = MemberRng(c_.seed, 0).uniform(3000000u + static_cast<std::uint64_t>(stage_));
  std::vector<Particle> np(n_);
  std::vector<double> nchi2(n_), ndone(n_);
  {
    double cum = w[0];
    std::size_t i = 0;
    for (std::size_t j = 0; j < n_; ++j) {
      const double u = (static_cast<double>(j) + u0) / static_cast<double>(n_);
      while (u > cum && i + 1 < n_) cum += w[++i];
      np[j] = parts_[i];
      nchi2[j] = chi2_[i];
      ndone[j] = done_[i];
    }
  }
  parts_ = std::move(np);
  chi2_ = std::move(nchi2);
  done_ = std::move(ndone);
  std::fill(logw_.begin(), logw_.end(), 0.0);
}

// Metropolis-Hastings moves at phi: at least moves_per_stage, and until
// moves_per_particle moves per particle (at most max_moves_per_stage);
// the acceptance rate of them all.
double Sampler::move_stage() {
  std::size_t accepted = 0, proposed = 0;
  double moved = 0.0;  // sum of the moves' acceptance rates: moves per particle
  for (int mv = 0; mv < opt_.max_moves_per_stage &&
                   (mv < opt_.moves_per_stage || moved < opt_.moves_per_particle);
       ++mv)
    moved += move(mv, accepted, proposed);
  return static_cast<double>(accepted) / static_cast<double>(proposed);
}

// One move: the kernels fitted, each particle's proposal flown (abandoned
// early when certainly rejected) and accepted or not, the random walk's
// step adapted; the move's acceptance rate.
double Sampler::move(int mv, std::size_t& accepted, std::size_t& proposed) {
  const Kernels k = fit_kernels();
  const Proposals pr = propose(mv, k);
  std::vector<double> log_u(n_);
  for (std::size_t j = 0; j < n_; ++j) {
    log_u[j] = std::log(MemberRng(c_.seed, j).uniform(stage_stream(stage_, mv, 2)));
    if (opt_.early_rejection)
      early_.arm(j, log_u[j],
                 [this, &pr, j](double pd, double pc) { return log_accept(pr, j, pd, pc); });
  }
  const EnsembleRun prun = fly(ps_, pr.prop, g_, stage_end_, opt_.threads, kNoValue,
                               opt_.early_rejection ? &early_ : nullptr, &thermal_);
  std::vector<char> abandoned(n_, 0);
  for (std::size_t j = 0; j < n_; ++j)
    abandoned[j] = opt_.early_rejection && early_.rejected(j) ? 1 : 0;
  std::vector<double> pdone;
  const std::vector<double> pchi2 =
      chi2_of(prun, ps_, obs_, opt_.noise, &abandoned, &thermal_, win_, &pdone);
  count_work(prun);
  for (std::size_t j = 0; j < n_; ++j) res_.flights_rejected_early += abandoned[j];
  std::size_t acc_move = 0, rw_proposed = 0, rw_accepted = 0;
  for (std::size_t j = 0; j < n_; ++j) {
    double log_a = log_accept(pr, j, pdone[j], pchi2[j]);
    if (!std::isfinite(pchi2[j]) || !std::isfinite(pdone[j]))
      log_a = -std::numeric_limits<double>::infinity();
    ++proposed;
    rw_proposed += pr.random_walk[j] ? 1u : 0u;
    if (log_u[j] < log_a) {
      parts_[j] = pr.prop[j];
      chi2_[j] = pchi2[j];
      done_[j] = pdone[j];
      ++accepted;
      ++acc_move;
      rw_accepted += pr.random_walk[j] ? 1u : 0u;
    }
  }
  // The step follows the acceptance (Roberts & Rosenthal 2001: ~0.23 is
  // efficient for a random walk in several dimensions): with independent
  // moves, the random walk's own.
  const double a = static_cast<double>(acc_move) / static_cast<double>(n_);
  const double a_rw = !k.independent ? a
                      : rw_proposed > 0
                          ? static_cast<double>(rw_accepted) / static_cast<double>(rw_proposed)
                          : 0.25;
  if (a_rw < 0.15) step_factor_ = std::max(0.05, step_factor_ * 0.6);
  if (a_rw > 0.4) step_factor_ = std::min(2.0, step_factor_ * 1.5);
  return a;
}

// The kernels of a move: the random walk's steps per score, the
// covariance factor, the independent proposal's fits.
Kernels Sampler::fit_kernels() const {
  Kernels k;
  k.sd.assign(ng_, 0.0);
  std::size_t n_free = 0;
  for (std::size_t i = 0; i < ng_; ++i) {
    if (!g_.free[i]) continue;
    ++n_free;
    double m1 = 0.0, m2 = 0.0;
    for (const Particle& p : parts_) m1 += p.z[i];
    m1 /= static_cast<double>(n_);
    for (const Particle& p : parts_) m2 += (p.z[i] - m1) * (p.z[i] - m1);
    k.sd[i] = std::clamp(std::sqrt(m2 / static_cast<double>(n_)), 0.02, 1.0);
  }
  k.scale = step_factor_ * 2.38 / std::sqrt(static_cast<double>(std::max<std::size_t>(n_free, 1)));
  for (std::size_t i = 0; i < ng_; ++i)
    if (g_.free[i]) k.fidx.push_back(i);
  fit_covariance(k);
  fit_independent(k);
  return k;
}

// The particles' covariance of the free scores (Cholesky factor L): the
// random walk z' = z + scale L e follows the posterior's correlations (free
// lift against drag, mass against volume), which a step per score does not
// (Chopin 2002; South, Pettitt & Drovandi 2019). The variances are floored
// at 0.02^2 as the steps per score.
void Sampler::fit_covariance(Kernels& k) const {
  if (!opt_.covariance_proposal || k.fidx.empty()) return;
  k.chol = fit_gaussian(
               parts_, k.fidx, [](const Particle&) { return true; }, 0.999, 1.0)
               .chol;
}

// The independent proposal (South, Pettitt & Drovandi 2019): z' drawn from
// a Gaussian fitted to the particles of the same weather draw (mean m_d,
// covariance C_d inflated by kIndependentInflation^2; all particles' when
// fewer than kIndependentMin share it), whatever z is; its density q enters
// the acceptance, q(z) / q(z'). The fit depends on the population only,
// fixed during the move, and the weather draw is unchanged: the kernel
// leaves the tempered posterior invariant.
void Sampler::fit_independent(Kernels& k) const {
  k.fit_of.assign(nd_, -1);
  // (fewer particles than kIndependentMin, or 4 per free score, fit no
  // proposal worth the name: the random walk alone)
  const std::size_t fit_min = std::max<std::size_t>(kIndependentMin, 4 * k.fidx.size());
  k.independent = opt_.independent_move_probability > 0.0 && !k.fidx.empty() && n_ >= fit_min;
  if (k.independent) {
    std::vector<std::size_t> count(nd_, 0);
    for (const Particle& p : parts_) ++count[p.date_index];
    for (std::size_t d = 0; d < nd_; ++d)
      if (count[d] >= fit_min) {
        k.fit_of[d] = static_cast<int>(k.fits.size());
        k.fits.push_back(fit_gaussian(
            parts_, k.fidx, [d](const Particle& p) { return p.date_index == d; }, 0.99,
            kIndependentInflation));
      }
    const int all = static_cast<int>(k.fits.size());
    k.fits.push_back(fit_gaussian(
        parts_, k.fidx, [](const Particle&) { return true; }, 0.99, kIndependentInflation));
    for (int& f : k.fit_of)
      if (f < 0) f = all;
  }
  // The weather draw of an independent proposal: from the particles'
  // frequencies of the draws, mixed with kIndependentUniform of uniform
  // (so that every draw can come back).
  k.q_date.assign(nd_, 1.0 / static_cast<double>(nd_));
  if (k.independent) {
    for (double& q : k.q_date) q *= kIndependentUniform;
    for (const Particle& p : parts_)
      k.q_date[p.date_index] += (1.0 - kIndependentUniform) / static_cast<double>(n_);
  }
}

// Each particle's proposal: a weather move (another draw, the same
// scores), an independent proposal or a random-walk step.
Proposals Sampler::propose(int mv, const Kernels& k) const {
  Proposals pr;
  pr.prop = parts_;
  pr.log_q_ratio.assign(n_, 0.0);
  pr.random_walk.assign(n_, 0);
  for (std::size_t j = 0; j < n_; ++j) {
    const MemberRng rng(c_.seed, j);
    const double kind = rng.uniform(stage_stream(stage_, mv, 0));
    const bool weather = nd_ > 1 && kind < opt_.weather_move_probability;
    if (weather) {
      pr.prop[j].date_index =
          static_cast<std::size_t>(rng.index(stage_stream(stage_, mv, 1), nd_, ng_));
    } else if (k.independent &&
               kind < opt_.weather_move_probability + opt_.independent_move_probability) {
      propose_independent(j, mv, k, pr);
    } else {
      pr.random_walk[j] = 1;
      propose_random_walk(j, mv, k, pr);
    }
  }
  return pr;
}

// The independent proposal of particle j: a weather draw from q_date, the
// scores from that draw's fit.
void Sampler::propose_independent(std::size_t j, int mv, const Kernels& k, Proposals& pr) const {
  const MemberRng rng(c_.seed, j);
  const double ud = rng.uniform(stage_stream(stage_, mv, 3));
  std::size_t d = 0;
  for (double cum = k.q_date[0]; d + 1 < nd_ && ud >= cum; cum += k.q_date[++d]) {
  }
  pr.prop[j].date_index = d;
  const std::size_t d0 = parts_[j].date_index;
  const Fit& f0 = k.fits[static_cast<std::size_t>(k.fit_of[d0])];
  const Fit& f = k.fits[static_cast<std::size_t>(k.fit_of[d])];
  const auto nf = static_cast<Eigen::Index>(k.fidx.size());
  Eigen::VectorXd eps(nf);
  for (Eigen::Index a = 0; a < nf; ++a)
    eps[a] = rng.normal(stage_stream(stage_, mv, 1), k.fidx[static_cast<std::size_t>(a)]);
  const Eigen::VectorXd zn = f.mean + f.chol * eps;
  for (Eigen::Index a = 0; a < nf; ++a)
    pr.prop[j].z[k.fidx[static_cast<std::size_t>(a)]] = std::clamp(zn[a], -kZMax, kZMax);
  pr.log_q_ratio[j] = std::log(k.q_date[d0]) + log_q(f0, k.fidx, parts_[j].z) -
                      std::log(k.q_date[d]) - log_q(f, k.fidx, pr.prop[j].z);
}

// The random-walk step of particle j: along the covariance factor when
// there is one, else a step per free score.
void Sampler::propose_random_walk(std::size_t j, int mv, const Kernels& k, Proposals& pr) const {
  const MemberRng rng(c_.seed, j);
  if (k.chol.size() > 0) {
    const auto nf = static_cast<Eigen::Index>(k.fidx.size());
    Eigen::VectorXd eps(nf);
    for (Eigen::Index a = 0; a < nf; ++a)
      eps[a] = rng.normal(stage_stream(stage_, mv, 1), k.fidx[static_cast<std::size_t>(a)]);
    for (Eigen::Index a = 0; a < nf; ++a) {
      double dz = 0.0;
      for (Eigen::Index b = 0; b <= a; ++b) dz += k.chol(a, b) * eps[b];
      const std::size_t i = k.fidx[static_cast<std::size_t>(a)];
      pr.prop[j].z[i] = std::clamp(parts_[j].z[i] + k.scale * dz, -kZMax, kZMax);
    }
  } else {
    for (std::size_t i = 0; i < ng_; ++i)
      if (g_.free[i])
        pr.prop[j].z[i] = std::clamp(
            parts_[j].z[i] + k.scale * k.sd[i] * rng.normal(stage_stream(stage_, mv, 1), i), -kZMax,
            kZMax);
  }
}

// log a(chi^2') of the proposal of particle j: min(1, (L'/L)^phi N(z')/N(z)).
double Sampler::log_accept(const Proposals& pr, std::size_t j, double pd, double pc) const {
  double log_a = -0.5 * phi_ * (pc - chi2_[j]) - 0.5 * (pd - done_[j]) + pr.log_q_ratio[j];
  for (std::size_t i = 0; i < ng_; ++i)
    log_a -= 0.5 * (pr.prop[j].z[i] * pr.prop[j].z[i] - parts_[j].z[i] * parts_[j].z[i]);
  return log_a;
}

// The result: the weights and likelihoods of the particles, the
// consistency, the final flights (to the end, tracks every track step, at
// most 300 s) and what is computed from them.
void Sampler::assemble_result() {
  for (std::size_t j = 0; j < n_; ++j) chi2_[j] += done_[j];  // the whole likelihood
  res_.weight = normalise(logw_);
  res_.ess = ess_of(logw_);
  res_.particles = parts_;
  res_.log_likelihood.resize(n_);
  for (std::size_t j = 0; j < n_; ++j) res_.log_likelihood[j] = -0.5 * chi2_[j];

  check_consistency(chi2_, opt_, res_);

  res_.prepared = prepared_;
  const double tstep = c_.statistics.tracks ? c_.statistics.track_step_s
                                            : std::min(300.0, c_.statistics.track_step_s);
  res_.prepared.config.statistics.tracks = true;
  res_.prepared.config.statistics.track_step_s = tstep;
  res_.prepared.track_t_s = uniform_grid(c_.duration_s, tstep);
  res_.run = fly(res_.prepared, parts_, g_, c_.duration_s, opt_.threads);
  count_work(res_.run);
  res_.statistics = ensemble::compute_statistics(res_.prepared, res_.run);

  parameter_posteriors(c_, prior_values_, parts_, prepared_.dates.size(), res_);

  forecasts(opt_, c_, t_now_, tstep, res_);
  final_position(c_, res_);
}

}  // namespace

TrackResult run_track(const PreparedEnsemble& prepared, const Telemetry& tel,
                      const TrackOptions& opt) {
  opt.validate();
  const auto t0 = std::chrono::steady_clock::now();
  TrackResult res;
  if (tel.fixes.empty())
    throw InputError(
        fmt::format("{}: no usable fix ({} rows rejected)", tel.source, tel.rejected.size()));
  res.launch_time_unix =
      std::isfinite(opt.launch_time_unix) ? opt.launch_time_unix : tel.fixes.front().time_unix;
  res.now_unix = std::isfinite(opt.now_unix) ? opt.now_unix : tel.fixes.back().time_unix;
  const std::vector<Obs> obs = observations(tel, opt, prepared.config, res);
  expected_chi2(obs, res);

  Sampler sampler(prepared, obs, opt, res);
  sampler.draw_initial();
  sampler.fly_all();
  sampler.run_stages();
  sampler.assemble_result();
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

ensemble::EnsembleRun fly_particles(const TrackResult& r, double max_time_s, double cutdown_s,
                                    int threads) {
  ensemble::PreparedEnsemble p = r.prepared;
  p.config.members = static_cast<std::int64_t>(r.particles.size());
  p.grid_t_s = uniform_grid(max_time_s, std::max(60.0, max_time_s / 100.0));
  p.track_t_s.clear();
  return fly(p, r.particles, make_groups(p.config), max_time_s, threads, cutdown_s);
}

namespace {
void write_summary(const io::H5Location& g, const std::string& name, const Summary& s,
                   const std::string& units) {
  io::H5Group h = g.group(name);
  h.write_scalar("mean", s.mean, units, "weighted mean");
  h.write_scalar("std", s.std, units, "weighted standard deviation");
  h.write_scalar("p05", s.p05, units, "weighted 5th percentile");
  h.write_scalar("p50", s.p50, units, "weighted median");
  h.write_scalar("p95", s.p95, units, "weighted 95th percentile");
}
void write_position(const io::H5Location& g, const std::string& name, const PositionForecast& f) {
  io::H5Group h = g.group(name);
  h.write_scalar("lat_deg", f.lat_deg, "degrees_north", "weighted mean latitude");
  h.write_scalar("lon_deg", f.lon_deg, "degrees_east", "weighted mean longitude");
  h.write_scalar("r50_km", f.r50_km, "km", "radius about the mean holding 50 % of the weight");
  h.write_scalar("r90_km", f.r90_km, "km", "radius about the mean holding 90 % of the weight");
  h.write_scalar("p_aloft", f.p_aloft, "1", "weight of the particles still flying");
  write_summary(h, "altitude_m", f.altitude_m, "m");
}
}  // namespace

// Long function: a table: the track file's datasets in the order of docs/tracking.md.
void write_track_hdf5(const std::filesystem::path& path, const TrackResult& r, const Telemetry& tel,
                      const TrackOptions& o, const TerminatePlan* plan) {
  ensemble::EnsembleOutputExtras x;
  x.members = [&](const io::H5Location& m) {
    m.write("weight", r.weight, "1", "normalised importance weight of each particle (sum 1)",
            {"member"});
    m.write("log_likelihood", r.log_likelihood, "1",
            "log-likelihood of the telemetry (up to a constant: -chi^2/2)", {"member"});
  };
  x.root = [&](const io::H5Location& file) {
    file.attribute("file_type_detail", std::string("sabat-track"));
    io::H5Group t = file.group("track");
    t.attribute("telemetry_file", tel.source);
    t.attribute("telemetry_format", to_string(tel.format));
    t.attribute("rng_scheme", std::string(kTrackRngScheme));
    t.attribute("launch_time", iso8601(r.launch_time_unix));
    t.attribute("now", iso8601(r.now_unix));
    t.attribute("consistent", static_cast<std::int64_t>(r.consistent ? 1 : 0));
    t.attribute("consistency", r.consistency);
    t.attribute("warnings", r.warnings);
    t.attribute("rejected_rows", tel.rejection_messages());
    t.write_scalar("launch_time_unix", r.launch_time_unix, "s", "launch (time of the first fix)");
    t.write_scalar("now_unix", r.now_unix, "s", "time of the last fix used");
    t.write_scalar("fixes_used", static_cast<double>(r.fixes_used), "1", "fixes in the likelihood");
    t.write_scalar("fixes_rejected", static_cast<double>(tel.rejected.size()), "1",
                   "rows left out (track/rejected_rows)");
    t.write_scalar("ess", r.ess, "1", "effective sample size of the final weights");
    t.write_scalar("chi2_best", r.chi2_best, "1", "chi^2 of the best particle");
    t.write_scalar("chi2_expected", r.chi2_expected, "1", "expected chi^2 under the noise model");
    t.write_scalar("chi2_sd", r.chi2_sd, "1", "its standard deviation");
    t.write_scalar("sigma_altitude_m", o.noise.sigma_altitude_m, "m", "noise model");
    t.write_scalar("sigma_vertical_speed_mps", o.noise.sigma_vertical_speed_mps, "m/s",
                   "noise model");
    t.write_scalar("sigma_horizontal_m", o.noise.sigma_horizontal_m, "m", "noise model");
    t.write_scalar("sigma_gas_temperature_K", o.noise.sigma_gas_temperature_K, "K", "noise model");
    t.write_scalar("sigma_film_temperature_K", o.noise.sigma_film_temperature_K, "K",
                   "noise model");
    t.write_scalar("decorrelation_s", o.noise.decorrelation_s, "s", "noise model");
    {
      io::H5Group s = t.group("stages");
      std::vector<double> phi, ess, acc, hor;
      for (const StageInfo& si : r.stages) {
        phi.push_back(si.phi);
        ess.push_back(si.ess);
        acc.push_back(si.acceptance);
        hor.push_back(si.horizon_s);
      }
      s.write("phi", phi, "1", "tempering exponent reached by each stage", {"stage"});
      s.write("ess", ess, "1", "effective sample size at phi, before resampling", {"stage"});
      s.write("acceptance", acc, "1", "Metropolis-Hastings acceptance of the moves", {"stage"});
      s.write("horizon_s", hor, "s",
              "time since launch up to which the fixes are in the stage's target", {"stage"});
    }
    {
      io::H5Group s = t.group("posterior");
      for (const ParameterPosterior& p : r.parameters) {
        io::H5Group h = s.group(p.name);
        write_summary(h, "prior", p.prior, p.unit);
        write_summary(h, "posterior", p.posterior, p.unit);
      }
      s.write("weather_probability", r.weather_probability, "1",
              "posterior weight of each weather draw (index = soundings/ dates)", {"date"});
    }
    {
      io::H5Group s = t.group("forecast");
      std::vector<double> tu, ts, lat, lon, r50, r90, pa, a50;
      for (const PositionForecast& f : r.forecast) {
        tu.push_back(f.t_unix);
        ts.push_back(f.t_since_launch_s);
        lat.push_back(f.lat_deg);
        lon.push_back(f.lon_deg);
        r50.push_back(f.r50_km);
        r90.push_back(f.r90_km);
        pa.push_back(f.p_aloft);
        a50.push_back(f.altitude_m.p50);
      }
      s.write("t_unix", tu, "s", "forecast time", {"lead"});
      s.write("t_s", ts, "s", "forecast time since launch", {"lead"});
      s.write("lat_deg", lat, "degrees_north", "weighted mean latitude", {"lead"});
      s.write("lon_deg", lon, "degrees_east", "weighted mean longitude", {"lead"});
      s.write("r50_km", r50, "km", "50 % radius", {"lead"});
      s.write("r90_km", r90, "km", "90 % radius", {"lead"});
      s.write("p_aloft", pa, "1", "probability still flying", {"lead"});
      s.write("altitude_p50_m", a50, "m", "weighted median altitude", {"lead"});
      write_position(s, "final", r.final_position);
      write_position(s, "landing", r.landing);
      write_summary(s, "float_duration_s", r.float_duration_s, "s");
    }
    if (plan) write_terminate_group(t, *plan);
  };
  ensemble::write_ensemble_hdf5(path, r.prepared, r.run, r.statistics, x);
}

std::string track_report(const TrackResult& r) {
  std::string s = fmt::format(
      "{} fixes from {} to {}; {} particles, {} stages, {} flights ({} proposals stopped at "
      "their rejection; {:.3g} right-hand-side evaluations), ESS {:.0f}, {:.2f} s\n",
      r.fixes_used, iso8601(r.launch_time_unix), iso8601(r.now_unix), r.weight.size(),
      r.stages.size(), r.flights, r.flights_rejected_early, static_cast<double>(r.rhs_evaluations),
      r.ess, r.wall_s);
  s += r.consistency + "\n";
  s += "stages (phi, ESS, MH acceptance[, fixes up to h after launch]):";
  for (const StageInfo& si : r.stages)
    s += !r.stages.empty() && si.horizon_s < r.stages.back().horizon_s
             ? fmt::format(" ({:.3g}, {:.0f}, {:.2f}, {:.2f} h)", si.phi, si.ess, si.acceptance,
                           si.horizon_s / 3600.0)
             : fmt::format(" ({:.3g}, {:.0f}, {:.2f})", si.phi, si.ess, si.acceptance);
  s += "\n";
  s += fmt::format("{:<28} {:>12} {:>12} {:>12} {:>12}\n", "parameter", "prior mean", "prior sd",
                   "post. mean", "post. sd");
  for (const ParameterPosterior& p : r.parameters)
    s += fmt::format("{:<28} {:>12.5g} {:>12.5g} {:>12.5g} {:>12.5g}\n", p.name, p.prior.mean,
                     p.prior.std, p.posterior.mean, p.posterior.std);
  s += fmt::format("{:<22} {:>9} {:>10} {:>8} {:>8} {:>9} {:>7}\n", "forecast", "lat", "lon",
                   "r50 km", "r90 km", "alt p50", "aloft");
  for (const PositionForecast& f : r.forecast)
    s += fmt::format("{:<22} {:>9.4f} {:>10.4f} {:>8.1f} {:>8.1f} {:>9.0f} {:>7.2f}\n",
                     iso8601(f.t_unix), f.lat_deg, f.lon_deg, f.r50_km, f.r90_km, f.altitude_m.p50,
                     f.p_aloft);
  const PositionForecast& f = r.final_position;
  s += fmt::format("{:<22} {:>9.4f} {:>10.4f} {:>8.1f} {:>8.1f} {:>9.0f} {:>7.2f}\n",
                   "end of flight", f.lat_deg, f.lon_deg, f.r50_km, f.r90_km, f.altitude_m.p50,
                   f.p_aloft);
  if (std::isfinite(r.landing.lat_deg))
    s +=
        fmt::format("landing zone: {:.4f} {:.4f}, r50 {:.1f} km, r90 {:.1f} km (P landed {:.2f})\n",
                    r.landing.lat_deg, r.landing.lon_deg, r.landing.r50_km, r.landing.r90_km,
                    1.0 - r.landing.p_aloft);
  s += fmt::format("float duration: median {:.0f} s (5-95 %: {:.0f}-{:.0f} s)\n",
                   r.float_duration_s.p50, r.float_duration_s.p05, r.float_duration_s.p95);
  for (const std::string& w : r.warnings) s += "warning: " + w + "\n";
  return s;
}

}  // namespace sabat::track
