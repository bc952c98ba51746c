#pragma once
// An Atmosphere built from one radiosonde sounding.
//
// Purpose: turn the levels of a Sounding (readers.hpp) into a continuous,
// cheap-to-query profile of T, p, rho, g and wind versus GEOMETRIC altitude.
//
// Construction (once):
//   1. Heights. Levels with a pressure but no height (IGRA2 significant
//      temperature and wind levels, Wyoming's first level) get a
//      geopotential height from the neighbouring reported heights, linear in
//      ln p (the hypsometric equation with the layer's mean temperature held
//      constant); outside the reported range the hypsometric equation
//      z = z_ref + (R_air T / g0) ln(p_ref / p) with the level's (or the
//      reference level's) temperature. A warning counts them.
//      Geopotential z -> geometric h at the station's latitude phi with the
//      one conversion of the code (geopotential.hpp, List's normal gravity
//      and effective radius): h = R_phi z / (g_phi R_phi / g0 - z),
//      g(h) = g_phi (R_phi / (R_phi + h))^2,
//      73 m lower at 30 km and 79 N than the US76 mean-radius formula
//      h = r0 z / (r0 - z). Without a station latitude (the Ny-Alesund CSV
//      layout has none) the flight's launch latitude is used; with neither,
//      the US76 formula, with a warning.
//   2. Cleaning. Levels below the station elevation (when known) are
//      dropped. The lowest level is dropped with a warning when its
//      temperature contradicts the level above it (|dT| > max(5 K,
//      0.1 K/m dz): a sonde still in the warm launch shelter, e.g. +18.8 C
//      at 8 m under -6.1 C at 16 m at Ny-Alesund on 6 December 2019) while
//      that level agrees with the next; repeated while it holds, so the
//      surface temperature (Earth IR near the ground, the launch air) comes
//      from the first level consistent with the air above it. The thermodynamic grid takes the
//      levels with p, z and T, in file order, keeping a strictly increasing height and strictly
//      decreasing pressure sequence: a repeated pressure with a lower height
//      (Wyoming) is dropped with a warning. The wind grid takes the levels
//      with z, direction and speed, strictly increasing in height. Wind
//      direction is where the wind comes FROM: wind_e = -s sin(dir),
//      wind_n = -s cos(dir) (0 deg with speed > 0 is a north wind blowing
//      south; 0/0 is calm).
//   3. Interpolation inside the data: T and ln p linear in geometric h,
//      wind_e and wind_n linear in h (direction angles are never
//      interpolated). Slopes are precomputed per layer.
//   4. Extension outside the data (AirState::extrapolated = true): from the
//      top (bottom) level's p and T, T follows the USSA-1976 lapse rates of
//      the geopotential layers above (below) and p the hydrostatic equation
//      dp/dH = -p g0 / (R_air T) layer by layer (closed form, us76.hpp); this
//      is continuous in T and p at the data's end and satisfies
//      dp/dh = -rho g(h) exactly. Winds are held at their top (bottom) value.
//
//      With AboveTop::None ([atmosphere] above_top = "none") there is no air
//      above the top instead: rho = 0 there (no buoyancy, no drag), T and p
//      held at the top's values (the gas neither expands nor vents further),
//      and over the last kNoAirLayerM below the top the density is tapered
//      to zero with a smoothstep, w = 1 - s^2 (3 - 2 s), s = (h - top +
//      layer) / layer. The taper is numerical: a step in density at the top
//      would make the balloon bounce on it and the adaptive step collapse; with
//      it the balloon settles inside the layer and never reaches the top.
//
//   Hydrostatic check: a level whose reported height contradicts the
//      hypsometric equation with both neighbours (20 m + 3 % of the layer +
//      the effect of 0.05 hPa pressure rounding) while the neighbours agree
//      is dropped with a warning (at the ends: against the one neighbour).
//
// Errors (InputError naming the file and line): no level with p, z and T;
// fewer than 3 such levels; more than max(3, 10 %) of them out of order
// (non-monotonic heights) or hydrostatically inconsistent; a top below
// 5000 m geometric (too short to fly); no wind level at all (a trajectory
// needs wind: use US76 with a uniform wind for an idealised calm case).
//
// Assumptions and limitations: the sounding is taken as vertical and
// instantaneous (no balloon drift, one valid time); humidity is ignored
// (dry air, R_air); the extension above the top is a model, not data, and
// is flagged.
//
// Validity: any altitude; inside [bottom_m, top_m] the data, outside the
// USSA-1976-shaped extension (T stays positive for any real sounding).
//
// Thread safety: immutable after construction; at() does no allocation, no
// I/O, throws nothing, and costs two binary searches; lookup() starts them
// from the flight's LookupHint (a step or two from the last layer), with
// bitwise the same result.

#include <array>
#include <string>
#include <vector>

#include "sabat/atmosphere/above_top.hpp"
#include "sabat/atmosphere/atmosphere.hpp"
#include "sabat/atmosphere/geopotential.hpp"
#include "sabat/atmosphere/sounding.hpp"

namespace sabat::atmosphere {

class SoundingProfile final : public Atmosphere {
 public:
  explicit SoundingProfile(const Sounding& s, AboveTop above_top = AboveTop::Extend);

  //! extrapolated is true outside [bottom_m, top_m] or outside the wind data.
  AirState at(double h_m, double lat_rad, double lon_rad, double t_unix) const override;
  //! at() with the layer searches started from hint.slot[0] (T/p) and
  //! hint.slot[1] (wind), which it updates: bitwise the same values.
  AirState lookup(double h_m, double lat_rad, double lon_rad, double t_unix, LookupHint& hint,
                  SurfaceState* surface = nullptr) const override;
  double surface_temperature() const override;  //!< [K] T of the lowest valid level
  double top_m() const override;                //!< [m] geometric top of the T/p data
  AboveTop above_top() const { return above_top_; }
  double bottom_m() const override;  //!< [m] geometric bottom of the T/p data
  double wind_top_m() const;         //!< [m] geometric top of the wind data
  double wind_bottom_m() const;      //!< [m] geometric bottom of the wind data
  //! [m] station elevation if known, else the lowest level's height.
  double surface_elevation_m() const;
  double time_unix() const;  //!< [s] nominal time of the sounding (NaN when unknown)
  //! [deg] latitude of the height conversion (NaN: the US76 mean-radius formula).
  double latitude_deg() const { return lat_deg_; }
  const std::string& source() const;
  const std::string& station_id() const;
  std::string describe() const override;
  bool varies_horizontally() const override { return false; }
  //! The reader's warnings followed by the cleaning's.
  const std::vector<std::string>& warnings() const override;
  //! Appends a warning (checks made by the user of the profile, before it is shared).
  void add_warning(std::string w) { warnings_.push_back(std::move(w)); }
  std::size_t thermo_levels() const { return h_.size(); }  //!< levels in the T/p grid
  std::size_t wind_levels() const { return hw_.size(); }   //!< levels in the wind grid

  //! Closed-form USSA-1976-shaped extension from an anchor (public for tests).
  struct Extension {
    struct Node {
      double H;  //!< [m'] geopotential altitude of the node
      double T;  //!< [K]
      double p;  //!< [Pa]
      double L;  //!< [K/m'] lapse rate of the segment leaving the node (away from the anchor)
    };
    std::array<Node, 10> nodes{};  //!< nodes[0] is the anchor
    int count = 0;
    bool upward = true;
  };

 private:
  void extend(const Extension& e, double H, double& T, double& p) const;
  AirState air(double h_m, int& thermo_hint, int& wind_hint) const;

  std::string source_, station_id_;
  double time_unix_;
  double elevation_m_;
  double lat_deg_;  //!< [deg] of the height conversion; NaN: US76 formula
  AboveTop above_top_;
  //! the conversion at the station latitude (unused when the latitude is unknown)
  GeopotentialConversion geo_{0.0};
  double H_of(double h_m) const;  //!< [m'] geopotential of geometric h at lat_deg_
  double h_of(double H_m) const;  //!< [m] geometric of geopotential H at lat_deg_
  double g_of(double h_m) const;  //!< [m/s^2] gravity at geometric h
  std::vector<std::string> warnings_;
  // Thermodynamic grid (strictly increasing geometric height).
  std::vector<double> h_;     //!< [m] geometric height
  std::vector<double> T_;     //!< [K]
  std::vector<double> lnp_;   //!< [ln Pa]
  std::vector<double> p_;     //!< [Pa] exp(lnp_)
  std::vector<double> dT_;    //!< [K/m] slope of layer i (h_[i]..h_[i+1])
  std::vector<double> dlnp_;  //!< [1/m]
  // Wind grid.
  std::vector<double> hw_;  //!< [m] geometric height
  std::vector<double> u_;   //!< [m/s] eastward
  std::vector<double> v_;   //!< [m/s] northward
  std::vector<double> du_;  //!< [1/s]
  std::vector<double> dv_;  //!< [1/s]
  Extension above_, below_;
};

}  // namespace sabat::atmosphere
