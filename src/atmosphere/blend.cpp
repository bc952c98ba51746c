#include "sabat/atmosphere/blend.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sabat/core/constants.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/numerics/exp_small.hpp"

namespace sabat::atmosphere {

BlendedAtmosphere::BlendedAtmosphere(std::vector<std::shared_ptr<const SoundingProfile>> profiles,
                                     double t_ref_unix, std::vector<std::string> notes)
    : profiles_(std::move(profiles)), t_ref_(t_ref_unix), notes_(std::move(notes)) {
  if (profiles_.empty()) throw std::invalid_argument("BlendedAtmosphere: no sounding");
  top_ = INFINITY;
  bottom_ = -INFINITY;
  for (const auto& p : profiles_) {
    if (!p) throw std::invalid_argument("BlendedAtmosphere: null sounding");
    const double t = p->time_unix();
    if (!std::isfinite(t))
      throw std::invalid_argument("BlendedAtmosphere: sounding without a nominal time: " +
                                  p->source());
    if (!t_.empty() && !(t > t_.back()))
      throw std::invalid_argument("BlendedAtmosphere: sounding times not strictly increasing");
    t_.push_back(t);
    top_ = std::min(top_, p->top_m());
    bottom_ = std::max(bottom_, p->bottom_m());
    warnings_.insert(warnings_.end(), p->warnings().begin(), p->warnings().end());
  }
  warnings_.insert(warnings_.end(), notes_.begin(), notes_.end());
}

template <class AtK>
AirState BlendedAtmosphere::blend(double t_unix, AtK&& at_k) const {
  const std::size_t n = t_.size();
  if (n == 1 || !(t_unix > t_.front())) return at_k(std::size_t{0});
  if (t_unix >= t_.back()) return at_k(n - 1);
  std::size_t k = 0;
  while (t_[k + 1] <= t_unix) ++k;  // t_[k] <= t < t_[k + 1]
  const double w = (t_unix - t_[k]) / (t_[k + 1] - t_[k]);
  const AirState a = at_k(k);
  if (w == 0.0) return a;
  const AirState b = at_k(k + 1);
  AirState r;
  r.T = a.T + w * (b.T - a.T);
  // ln p linear in time, written as p_a (p_b / p_a)^w: one logarithm, and
  // the same soundings give p_a exactly (the ratio 1, its logarithm 0).
  const double ln_ratio = std::log(b.p / a.p);
  r.p = a.p * numerics::exp_near_zero(w * ln_ratio);
  r.rho = r.p / (constants::kRAir * r.T);
  r.g = a.g;
  r.wind_e = a.wind_e + w * (b.wind_e - a.wind_e);
  r.wind_n = a.wind_n + w * (b.wind_n - a.wind_n);
  r.extrapolated = a.extrapolated || b.extrapolated;
  // The local time change of the blend (docs/physics.md §2): the slopes of
  // its time weights; a sounding is uniform in space.
  const double per_s = 1.0 / (t_[k + 1] - t_[k]);
  r.dwind_e_dt = (b.wind_e - a.wind_e) * per_s;
  r.dwind_n_dt = (b.wind_n - a.wind_n) * per_s;
  r.dp_dt = r.p * ln_ratio * per_s;
  return r;
}

AirState BlendedAtmosphere::at(double h_m, double lat_rad, double lon_rad, double t_unix) const {
  return blend(t_unix,
               [&](std::size_t k) { return profiles_[k]->at(h_m, lat_rad, lon_rad, t_unix); });
}

AirState BlendedAtmosphere::lookup(double h_m, double lat_rad, double lon_rad, double t_unix,
                                   LookupHint& hint, SurfaceState* surface) const {
  if (surface) *surface = SurfaceState{};
  // Sounding k searches from slots 2 (k mod 2) and 2 (k mod 2) + 1: the
  // two soundings blended at any time keep their own layers.
  return blend(t_unix, [&](std::size_t k) {
    const std::size_t o = 2 * (k % 2);
    LookupHint sub;
    sub.slot[0] = hint.slot[o];
    sub.slot[1] = hint.slot[o + 1];
    const AirState a = profiles_[k]->lookup(h_m, lat_rad, lon_rad, t_unix, sub);
    hint.slot[o] = sub.slot[0];
    hint.slot[o + 1] = sub.slot[1];
    return a;
  });
}

std::vector<double> BlendedAtmosphere::weights(double t_unix) const {
  std::vector<double> w(t_.size(), 0.0);
  const std::size_t n = t_.size();
  if (n == 1 || !(t_unix > t_.front())) {
    w.front() = 1.0;
  } else if (t_unix >= t_.back()) {
    w.back() = 1.0;
  } else {
    std::size_t k = 0;
    while (t_[k + 1] <= t_unix) ++k;
    const double x = (t_unix - t_[k]) / (t_[k + 1] - t_[k]);
    w[k] = 1.0 - x;
    w[k + 1] = x;
  }
  return w;
}

double BlendedAtmosphere::surface_temperature() const {
  const std::vector<double> w = weights(t_ref_);
  std::size_t k = 0;
  while (w[k] == 0.0) ++k;
  const double a = profiles_[k]->surface_temperature();
  if (w[k] == 1.0) return a;
  return a + w[k + 1] * (profiles_[k + 1]->surface_temperature() - a);
}

double BlendedAtmosphere::top_m() const {
  return top_;
}

double BlendedAtmosphere::bottom_m() const {
  return bottom_;
}

std::vector<SoundingUse> BlendedAtmosphere::soundings() const {
  std::vector<SoundingUse> s;
  for (std::size_t i = 0; i < profiles_.size(); ++i)
    s.push_back(SoundingUse{profiles_[i]->source(), t_[i]});
  return s;
}

std::string BlendedAtmosphere::describe() const {
  if (profiles_.size() == 1) {
    std::string d = profiles_.front()->describe() + " (blend_in_time: no sounding to blend with";
    for (const std::string& n : notes_) d += "; " + n;
    return d + ")";
  }
  std::string d = fmt::format("{} soundings blended linearly in time (T, ln p, wind components):",
                              profiles_.size());
  for (std::size_t i = 0; i < profiles_.size(); ++i)
    d += fmt::format("{} [{}] {}", i ? ";" : "", iso8601(t_[i]), profiles_[i]->describe());
  for (const std::string& n : notes_) d += "; " + n;
  return d;
}

BlendChoice extend_blend(const std::vector<double>& times, std::size_t first, double t_end,
                         double max_gap_s) {
  BlendChoice c;
  c.first = c.last = first;
  while (times[c.last] < t_end && c.last + 1 < times.size() &&
         times[c.last + 1] - times[c.last] <= max_gap_s)
    ++c.last;
  if (times[c.last] < t_end) {
    if (c.last + 1 < times.size())
      c.note = fmt::format(
          "the sounding after {} comes {:.1f} h later, more than blend_max_gap_h = {:g}: {} is "
          "held for the rest of the flight",
          iso8601(times[c.last]), (times[c.last + 1] - times[c.last]) / 3600.0, max_gap_s / 3600.0,
          iso8601(times[c.last]));
    else
      c.note = fmt::format("no sounding after {}: it is held for the rest of the flight",
                           iso8601(times[c.last]));
  }
  return c;
}

BlendChoice choose_blend(const std::vector<double>& times, double t_launch, double t_end,
                         double max_gap_s, const std::string& what) {
  if (times.empty()) throw InputError(what + ": no sounding with a nominal time");
  // Latest at or before the launch.
  const auto it = std::upper_bound(times.begin(), times.end(), t_launch);
  std::size_t first = times.size();
  if (it != times.begin() && t_launch - *(it - 1) <= max_gap_s)
    first = static_cast<std::size_t>(it - times.begin()) - 1;
  else if (it != times.end() && *it - t_launch <= max_gap_s)
    first = static_cast<std::size_t>(it - times.begin());
  if (first == times.size())
    throw InputError(fmt::format(
        "{}: no sounding within blend_max_gap_h = {:g} of the launch {} (the {} sounding(s) span "
        "{} to {})",
        what, max_gap_s / 3600.0, iso8601(t_launch), times.size(), iso8601(times.front()),
        iso8601(times.back())));
  return extend_blend(times, first, t_end, max_gap_s);
}

std::vector<SoundingUse> soundings_used(const Atmosphere& atm) {
  if (const auto* b = dynamic_cast<const BlendedAtmosphere*>(&atm)) return b->soundings();
  if (const auto* p = dynamic_cast<const SoundingProfile*>(&atm))
    return {SoundingUse{p->source(), p->time_unix()}};
  return {};
}

}  // namespace sabat::atmosphere
