#pragma once
// The atmosphere seen by a flight: the interface every model implements.
//
// Units: SI; heights are GEOMETRIC metres above mean sea level; times are
// UTC seconds since the Unix epoch (double); latitude and longitude in
// radians (WGS84 geodetic). Winds are the east and north components of the
// air velocity (m/s), never direction angles.
//
// Implementations are immutable after construction and safe to query from
// many threads at once (const methods, no caches that mutate). What a
// flight learns from one lookup to the next (the vertical bracket it is in)
// lives in a LookupHint the flight owns and passes in: it only says where a
// search starts, never what it finds, so a hinted lookup returns bitwise the
// values of the unhinted one whatever the hint holds.

#include <array>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace sabat::atmosphere {

//! Air at one point: what the balloon physics needs from the atmosphere.
struct AirState {
  double T = 0.0;       //!< [K] air temperature
  double p = 0.0;       //!< [Pa] air pressure
  double rho = 0.0;     //!< [kg/m^3] air density (ideal gas, R_air)
  double g = 0.0;       //!< [m/s^2] gravity at this altitude, g0 (R/(R+h))^2
  double wind_e = 0.0;  //!< [m/s] eastward wind component
  double wind_n = 0.0;  //!< [m/s] northward wind component
  //! How the air changes at this point (docs/physics.md §2, "fluid
  //! acceleration"): local time rates at fixed geometric height and
  //! position, and horizontal gradients at fixed height and time per radian
  //! of WGS84 geodetic latitude or longitude. Zero where the model does not
  //! vary (a sounding in space, US76 everywhere). A gridded atmosphere takes
  //! them from the derivatives of its own interpolation weights, a blend of
  //! soundings from its time weights: no extra lookup.
  double dwind_e_dt = 0.0;    //!< [m/s^2] local time rate of wind_e
  double dwind_n_dt = 0.0;    //!< [m/s^2] local time rate of wind_n
  double dwind_e_dlat = 0.0;  //!< [m/s/rad]
  double dwind_n_dlat = 0.0;  //!< [m/s/rad]
  double dwind_e_dlon = 0.0;  //!< [m/s/rad]
  double dwind_n_dlon = 0.0;  //!< [m/s/rad]
  double dp_dt = 0.0;         //!< [Pa/s] local time rate of p
  double dp_dlat = 0.0;       //!< [Pa/rad] at fixed geometric height
  double dp_dlon = 0.0;       //!< [Pa/rad] at fixed geometric height
  //! true when the point lies outside the measured profile (above its top
  //! or below its bottom) and the values come from the extension rule.
  bool extrapolated = false;
  //! true when the point lies outside a gridded atmosphere's grid (or its
  //! region): the values are the edge's, held (extrapolated is set too).
  bool outside_grid = false;
};

//! The ground under a point, for models that know it (gridded weather with
//! surface fields). NaN means "not known here": the flight then uses its
//! configured constants (ground elevation, ground temperature, albedo).
struct SurfaceState {
  double ground_m = std::numeric_limits<double>::quiet_NaN();  //!< [m] terrain height
  double T_ground = std::numeric_limits<double>::quiet_NaN();  //!< [K] surface temperature
  //! [W/m^2] outgoing longwave radiation at the top of the atmosphere
  double olr = std::numeric_limits<double>::quiet_NaN();
  double albedo = std::numeric_limits<double>::quiet_NaN();  //!< [-] surface shortwave albedo
};

//! A flight's cursor into an atmosphere's data: the brackets of its previous
//! lookup, from which the next search starts (walking up or down from it;
//! a value out of range, such as the default -1, means "search from
//! scratch"). Per flight, never shared between threads; its meaning is the
//! implementation's (SoundingProfile: the T/p and wind layers;
//! GridAtmosphere: the layer in each of the stencil's columns).
struct LookupHint {
  std::array<int, 8> slot = {-1, -1, -1, -1, -1, -1, -1, -1};
  //! A gridded dataset held in a sliding window over valid times (grid.hpp):
  //! the two slabs (member, valid time) this flight's lookups read, held
  //! (kept in memory) until the flight moves on to other valid times. The
  //! values never depend on them. Empty for every other atmosphere.
  std::array<std::shared_ptr<const void>, 2> pin;
  std::array<long long, 2> pin_key = {-1, -1};
  const void* pin_owner = nullptr;
};

class Atmosphere {
 public:
  virtual ~Atmosphere() = default;

  //! Air at geometric altitude h_m [m], position (lat_rad, lon_rad), time
  //! t_unix [s UTC]. Must be cheap: this is called in the flight's per-step
  //! right-hand side (no allocation, no I/O).
  virtual AirState at(double h_m, double lat_rad, double lon_rad, double t_unix) const = 0;

  //! [K] temperature of the ground (for Earth IR): the surface temperature of
  //! a sounding, 288.15 K for US76.
  virtual double surface_temperature() const = 0;

  //! [m] geometric altitude of the top of the measured data (infinity-like
  //! large value for a model defined everywhere it is used).
  virtual double top_m() const = 0;
  //! [m] geometric altitude of the bottom of the measured data (minus
  //! infinity for a model defined everywhere it is used).
  virtual double bottom_m() const { return -std::numeric_limits<double>::infinity(); }

  //! False when at() ignores the latitude and longitude (a single profile):
  //! the flight then skips computing them inside its integration stages.
  virtual bool varies_horizontally() const { return true; }
  //! true when surface_at() can return known values; a flight asks
  //! surface_at() only then (soundings and US76 pay nothing).
  virtual bool has_surface_fields() const { return false; }

  //! The ground under (lat_rad, lon_rad) at t_unix (same cost rules as at()).
  virtual SurfaceState surface_at(double /*lat_rad*/, double /*lon_rad*/, double /*t_unix*/) const {
    return {};
  }

  //! at(h_m, ...) and, when surface is not null, *surface = surface_at(lat_rad,
  //! lon_rad, t_unix), in one call that shares the horizontal work (the
  //! grid's stencil) and starts the vertical searches from hint (updated).
  //! Bitwise equal to the separate calls for any hint. Same cost rules.
  virtual AirState lookup(double h_m, double lat_rad, double lon_rad, double t_unix,
                          LookupHint& /*hint*/, SurfaceState* surface = nullptr) const {
    if (surface) *surface = surface_at(lat_rad, lon_rad, t_unix);
    return at(h_m, lat_rad, lon_rad, t_unix);
  }

  //! One line saying what this atmosphere is, for output files and logs
  //! ("US Standard Atmosphere 1976", "sounding 01004 2019-12-15T12:00Z from FILE").
  virtual std::string describe() const = 0;

  //! What was noticed and tolerated while building it (levels dropped,
  //! heights filled, ...), one message each, for the user to see. None by
  //! default.
  virtual const std::vector<std::string>& warnings() const {
    static const std::vector<std::string> kNone;
    return kNone;
  }
};

}  // namespace sabat::atmosphere
