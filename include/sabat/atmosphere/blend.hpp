#pragma once
// Soundings blended in time: an Atmosphere made of consecutive soundings of
// one station, interpolated linearly in time between their nominal times.
//
// Purpose: a 10-hour flight launched at 12 UT meets the air of the next
// sounding (00 UT, or the next day's 12 UT at a once-a-day station) before it
// lands; `[atmosphere] blend_in_time = true` lets it fly through both
// (docs/physics.md §1, "Soundings blended in time").
//
// Scheme (per call of at(), no allocation):
//   - the two soundings whose nominal times t_k <= t < t_{k+1} bracket the
//     query time get the weights 1 - w and w, w = (t - t_k) / (t_{k+1} - t_k);
//   - each is evaluated at the same GEOMETRIC height h by its own
//     SoundingProfile (data inside its levels, USSA-1976-shaped extension
//     outside), and T, ln p and the wind components are blended with those
//     weights; rho = p / (R_air T) from the blended p and T, g(h) is common.
//     Blending ln p at fixed h keeps p(h) positive and log-linear like each
//     profile; it is hydrostatic to second order in the temperature change
//     (|d ln p/dh - (-g/(R_air T))| relative = w(1-w)(dT/T)^2, 6e-4 for a
//     10 K change at 200 K), which is far below the soundings' own error;
//   - before the first sounding the first is held, after the last the last is
//     held (w = 0 or 1 exactly: the result is that profile's, bit for bit);
//   - extrapolated is true when any sounding with a non-zero weight is
//     outside its data there; top_m() is the lowest of the soundings' tops
//     (the data top of the blend: above it at least one of them is extended),
//     bottom_m() the highest of their bottoms (likewise below it).
//
// Choice of the soundings (choose_blend): from the station's soundings
// sorted by time, the first is the latest one at or before the launch (or,
// when there is none within max_gap_s, the first one after the launch within
// max_gap_s); then each next sounding is added while the last one added is
// before the end of the flight and the next follows it within max_gap_s.
// A larger gap (a missing sounding) ends the blend there: the last sounding
// is held for the rest of the flight and a note says so.
//
// Thread safety: immutable after construction; at() throws nothing;
// lookup() keeps its search positions in the caller's LookupHint.

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "sabat/atmosphere/atmosphere.hpp"
#include "sabat/atmosphere/profile.hpp"

namespace sabat::atmosphere {

//! [s] default largest gap between two soundings that are blended: 24 h.
//! Radiosonde stations launch at the synoptic hours 00 and 12 UT (WMO Manual
//! on the Global Observing System, WMO-No. 544, upper-air observations), and
//! many high-latitude stations (Ny-Alesund among them) only at 12 UT: 24 h is
//! the longest regular interval, a longer gap is a missing sounding.
inline constexpr double kDefaultBlendMaxGapS = 24.0 * 3600.0;

//! One sounding a flight used: file and nominal time.
struct SoundingUse {
  std::string file;
  double time_unix = 0.0;  //!< [s] nominal time UTC
};

class BlendedAtmosphere final : public Atmosphere {
 public:
  //! profiles: at least one, nominal times finite and strictly increasing.
  //! t_ref_unix [s]: the time at which surface_temperature() is blended (the
  //! launch). notes: what the choice of the soundings noticed (kept for
  //! describe() and warnings()). std::invalid_argument on a bad list.
  BlendedAtmosphere(std::vector<std::shared_ptr<const SoundingProfile>> profiles, double t_ref_unix,
                    std::vector<std::string> notes = {});

  AirState at(double h_m, double lat_rad, double lon_rad, double t_unix) const override;
  //! at() with each sounding's searches started from the flight's hint
  //! (sounding k: slots 2 (k mod 2) and 2 (k mod 2) + 1): bitwise the same.
  AirState lookup(double h_m, double lat_rad, double lon_rad, double t_unix, LookupHint& hint,
                  SurfaceState* surface = nullptr) const override;
  //! [K] the soundings' surface temperatures blended at t_ref.
  double surface_temperature() const override;
  double top_m() const override;     //!< [m] lowest top of the soundings' T/p data
  double bottom_m() const override;  //!< [m] highest bottom of the soundings' T/p data
  std::string describe() const override;

  std::size_t size() const { return profiles_.size(); }
  const SoundingProfile& profile(std::size_t i) const { return *profiles_[i]; }
  //! Weight of each sounding at time t [s] (sums to 1; at most two non-zero).
  std::vector<double> weights(double t_unix) const;
  std::vector<SoundingUse> soundings() const;
  const std::vector<std::string>& notes() const { return notes_; }
  //! Every sounding's warnings (in time order), then the notes.
  const std::vector<std::string>& warnings() const override { return warnings_; }

 private:
  template <class AtK>
  AirState blend(double t_unix, AtK&& at_k) const;  //!< at_k(k): the air of sounding k

  std::vector<std::shared_ptr<const SoundingProfile>> profiles_;
  std::vector<double> t_;  //!< [s] nominal times
  double t_ref_ = 0.0;
  double top_ = 0.0;
  double bottom_ = 0.0;
  std::vector<std::string> notes_;
  std::vector<std::string> warnings_;
};

//! Which soundings of a station a flight blends: indices [first, last] into
//! times_unix (ascending), for a flight over [t_launch, t_end]. InputError
//! naming `what` when no sounding lies within max_gap_s of the launch. A gap
//! that ends the blend early is reported in *note (empty otherwise).
struct BlendChoice {
  std::size_t first = 0, last = 0;
  std::string note;
};
BlendChoice choose_blend(const std::vector<double>& times_unix, double t_launch, double t_end,
                         double max_gap_s, const std::string& what);
//! The same with the first sounding given (index first).
BlendChoice extend_blend(const std::vector<double>& times_unix, std::size_t first, double t_end,
                         double max_gap_s);

//! The soundings an atmosphere was built from: one for a SoundingProfile, all
//! of a BlendedAtmosphere, none for a model (US76).
std::vector<SoundingUse> soundings_used(const Atmosphere& atm);

}  // namespace sabat::atmosphere
