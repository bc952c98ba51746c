#pragma once
// A gridded 4-D atmosphere: weather-model fields on isobaric levels over a
// regular latitude/longitude grid, several valid times and ensemble members.
//
// Purpose: fly through GRIB (GFS, GEFS, ECMWF IFS/ENS, ERA5; ecCodes) and
// NetCDF (Copernicus CDS ERA5 layout; netcdf-c) forecasts and reanalyses
// instead of one frozen sounding column. docs/gridded-weather.md describes
// the inputs, the scheme and its cost.
//
// Loading (GridDataset::load, once; the dataset is then read-only and shared
// by every flight and thread through std::shared_ptr<const GridDataset>;
// data larger than GridOptions::max_bytes are held in a sliding window over
// valid times instead, slabs of one member at one valid time loaded as the
// flights reach them, bitwise the same values: docs/gridded-weather.md, "Memory"):
//   - isobaric fields gh [gpm] (or z [m^2/s^2] / g0), t [K], u, v [m/s];
//     surface fields when present: orog [m] (or surface z), sp [Pa], skin
//     t or 2t [K], 10u/10v [m/s], ulwrf at nominalTop [W/m^2] (outgoing
//     longwave), uswrf and dswrf at the surface [W/m^2];
//   - geopotential heights become geometric heights with latitude-dependent
//     gravity and radius (geopotential.hpp);
//   - the grid is stored south-to-north and west-to-east from its first
//     longitude whatever the file's scanning order and longitude convention
//     (0..360 or -180..180); a bounding box keeps only the rows and columns
//     that cover it (regional subset, also across the antimeridian);
//   - each grid column is stored contiguously as slots (h, T, u, v) in float,
//     bottom to top: the surface (when sp and orog are present) and then the
//     isobaric levels above the ground (levels under the terrain, which
//     models fill by extrapolation, are skipped).
//
// Interpolation (GridAtmosphere::at, per call, no allocation; lookup() does
// at() and surface_at() from one horizontal stencil and starts each
// column's search from the flight's LookupHint, with bitwise the same
// result):
//   - in each of the 4 surrounding columns and 2 bracketing valid times,
//     T, ln p, u and v linear in geometric height between the slots that
//     bracket h (log-pressure interpolation: h is linear in ln p); a column
//     that ends below h (begins above it) gives its end slot's values and
//     height, AirState::extrapolated = true;
//   - the 8 column values and heights are blended bilinearly in
//     latitude/longitude and linearly in time; when a column was cut at its
//     end, the blend is the air at the blended height, continued to h by
//     one USSA-1976-shaped hydrostatic extension of SoundingProfile (winds
//     held): continuous in h and position, and for a uniform grid the
//     sounding's own extension. Longitudes wrap on a global grid (seamless across
//     the antimeridian and 0 deg); latitudes beyond the last row (a grid
//     that stops short of a pole, or a regional subset) hold the last row's
//     values and are flagged extrapolated; a grid row at a pole is used
//     as is.
//   - times before the first or after the last valid time hold that time's
//     fields (the flight's launch is checked against the data instead,
//     GridAtmosphere's constructor).
//
// Errors (InputError, naming the file and the message number or variable):
// unreadable file, not GRIB/NetCDF, a non-regular grid, grids that differ
// between fields, no isobaric level (a level type that is not isobaric), no
// u/v wind, no height, no temperature, a field missing at one time, level or
// member, a field given twice, a member that is not in the data.
//
// Thread safety: GridDataset and GridAtmosphere are immutable after
// construction (a windowed dataset's slabs are loaded under its lock, and
// read-only once loaded); load_grid_cached() is safe to call from many threads.

#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "sabat/atmosphere/above_top.hpp"
#include "sabat/atmosphere/atmosphere.hpp"

namespace sabat::atmosphere {

//! What to read.
struct GridOptions {
  //! GRIB or NetCDF files (any mix of valid times and members, one grid).
  std::vector<std::filesystem::path> files;
  //! [deg] region to read (south, north, west, east); NaN = the whole grid.
  //! West > east means a box across the antimeridian.
  double lat_min = std::numeric_limits<double>::quiet_NaN();
  double lat_max = std::numeric_limits<double>::quiet_NaN();
  double lon_min = std::numeric_limits<double>::quiet_NaN();
  double lon_max = std::numeric_limits<double>::quiet_NaN();
  //! Ensemble members to keep (number / perturbationNumber); empty = all.
  std::vector<int> members;
  //! [s] forecast cycle to keep: the reference (analysis) time, GRIB
  //! dataDate/dataTime; NaN = every field (two cycles valid at one time are
  //! then a field given twice). NetCDF fields carry no cycle: with a cycle
  //! set they are not read.
  double cycle_unix = std::numeric_limits<double>::quiet_NaN();
  //! GRIB: decode with ecCodes in a child process (fork), so that a crash
  //! inside ecCodes on a corrupt message is an InputError naming the file,
  //! not the end of sabat (docs/gridded-weather.md, "Corrupt GRIB files").
  //! false decodes in this process (the grib fuzz target, which must see
  //! ecCodes' crashes to find what the structural check misses).
  bool grib_decoder_process = true;
  //! [bytes] A dataset whose fields take more than this is held in a sliding
  //! window over valid times: only the slabs (one member at one valid time)
  //! the flights need are loaded, at most window_slabs at once
  //! (docs/gridded-weather.md, "Memory"). 0: always. File key
  //! atmosphere.max_grid_mb. Files of less than kWindowScanFileBytes in all
  //! are loaded whole without looking (unless 0).
  double max_bytes = 4000e6;
  //! Slabs the window keeps resident (>= 2: a flight between two valid times
  //! reads two). More are held only while more are in use at once (two per
  //! flight in progress). File key atmosphere.window_slabs.
  int window_slabs = 8;
};

//! [bytes] Weather files smaller than this in all are loaded whole (the fields
//! of 64 MB of GRIB packed at 8 bits or more take at most 1 GB).
inline constexpr double kWindowScanFileBytes = 64e6;

//! The one validation of GridOptions' window keys: an InputError naming the
//! key (atmosphere.max_grid_mb, atmosphere.window_slabs), its value and what
//! is expected.
void check_window_options(const GridOptions& o);

//! The grid after normalisation: south to north, west to east.
struct GridGeometry {
  int nlat = 0, nlon = 0;
  double lat0 = 0.0, dlat = 0.0;  //!< [deg] first (southernmost) latitude, step > 0
  double lon0 = 0.0, dlon = 0.0;  //!< [deg] first longitude in [-180, 360), step > 0
  bool periodic = false;          //!< nlon dlon = 360 deg: longitudes wrap
};

//! Surface record of one column at one (member, time).
struct GridSurface {
  float start;     //!< index of the column's bottom slot
  float lnp0;      //!< [ln Pa] ln p of the surface slot; NaN when the bottom slot is a level
  float orog;      //!< [m] terrain height (NaN when the data has none)
  float T_ground;  //!< [K] skin (else 2 m) temperature (NaN when none)
  float olr;       //!< [W/m^2] outgoing longwave at the top of the atmosphere (NaN)
  float albedo;    //!< [-] uswrf / dswrf at the surface (NaN when none or dark)
};

//! The fields of one member at one valid time: the unit of the sliding window.
struct GridSlab {
  std::vector<float> cols;       //!< nlat * nlon columns of slots (h, T, u, v)
  std::vector<GridSurface> sfc;  //!< nlat * nlon surface records
};

//! The sliding window's counters (GridDataset::window_stats).
struct GridWindowStats {
  std::size_t resident = 0;       //!< slabs in memory now
  std::size_t peak_resident = 0;  //!< the most at once
  std::size_t loads = 0;          //!< slabs read from the files (reloads counted)
  std::size_t slab_bytes = 0;     //!< memory of one slab
  int limit = 0;                  //!< window_slabs
};

class GridWindow;

class GridDataset {
 public:
  //! Reads the files (GRIB by ecCodes, NetCDF by netcdf-c; by content).
  static std::shared_ptr<const GridDataset> load(const GridOptions& options);

  const GridGeometry& geometry() const { return geo_; }
  const std::vector<double>& pressures_Pa() const { return p_; }  //!< levels, bottom to top
  const std::vector<double>& times_unix() const { return times_; }
  const std::vector<int>& members() const { return members_; }
  //! [s] the forecast cycles (reference times) of the fields kept, when known.
  const std::vector<double>& cycles_unix() const { return cycles_; }
  const std::vector<std::string>& files() const { return files_; }
  bool has_surface() const { return has_surface_; }  //!< sp and orog: a surface slot
  bool has_terrain() const { return has_terrain_; }
  bool has_radiation() const { return has_radiation_; }  //!< any of olr, albedo, T_ground
  int slots() const { return slots_; }                   //!< slots per column (levels + 1)
  std::size_t bytes() const;                             //!< memory held by the fields
  std::string describe() const;  //!< one line: source, grid, levels, times, members
  //! Index of member number n in members(), -1 when absent.
  int member_index(int n) const;

  //! The fields are held in a sliding window over valid times (max_bytes):
  //! column() and surface() are then not available; slab() gives them.
  bool windowed() const { return window_ != nullptr; }
  //! Windowed: the slab of (member index m, time index k), loaded when not
  //! resident (under a lock; one load at a time); held while the pointer
  //! lives. An InputError (naming the file) when its fields are bad.
  std::shared_ptr<const GridSlab> slab(int m, int k) const;
  GridWindowStats window_stats() const;  //!< zeros when not windowed
  //! Not windowed: the first column and surface record of (member index m, time index k).
  const float* columns_of(int m, int k) const {
    return cols_.data() + 4 * static_cast<std::size_t>(slots_) * point(m, k, 0, 0);
  }
  const GridSurface* surfaces_of(int m, int k) const { return sfc_.data() + point(m, k, 0, 0); }

  //! Column slots (h, T, u, v) of point (j, i) at (member index m, time index k)
  //! (not windowed).
  const float* column(int m, int k, int j, int i) const {
    return cols_.data() + 4 * static_cast<std::size_t>(slots_) * point(m, k, j, i);
  }
  const GridSurface& surface(int m, int k, int j, int i) const { return sfc_[point(m, k, j, i)]; }
  const double* level_lnp() const {
    return lnp_.data();
  }  //!< ln p of slot s at [s] (slot 0 unused)

  //! Assembly (the readers use this; public for them, not for flights).
  struct Builder;

 private:
  std::size_t point(int m, int k, int j, int i) const {
    const std::size_t mt =
        static_cast<std::size_t>(m) * times_.size() + static_cast<std::size_t>(k);
    return (mt * static_cast<std::size_t>(geo_.nlat) + static_cast<std::size_t>(j)) *
               static_cast<std::size_t>(geo_.nlon) +
           static_cast<std::size_t>(i);
  }

  GridGeometry geo_;
  std::vector<double> p_, lnp_, times_, cycles_;
  std::vector<int> members_;
  std::vector<std::string> files_;
  std::string format_;
  bool has_surface_ = false, has_terrain_ = false, has_radiation_ = false;
  int slots_ = 0;
  std::vector<float> cols_;
  std::vector<GridSurface> sfc_;
  std::shared_ptr<GridWindow> window_;  //!< the sliding window, or null (all in cols_, sfc_)
  friend class GridWindow;
  friend std::shared_ptr<const GridDataset> load_windowed(const GridOptions&,
                                                          const std::vector<std::string>&,
                                                          const std::vector<bool>&,
                                                          const std::string&);
};

//! GridDataset::load through a process-wide cache: the same options give the
//! same shared dataset while any holder keeps it alive.
std::shared_ptr<const GridDataset> load_grid_cached(const GridOptions& options);

//! The files matching a shell glob (POSIX glob(3): *, ?, [...], in any path
//! component), sorted by name; empty when nothing matches.
std::vector<std::filesystem::path> expand_glob(const std::string& pattern);

//! [s] Valid times further apart than this are not interpolated between: a
//! flight holds the fields of the run of times (consecutive gaps <= 1 day)
//! around the valid time nearest its launch. Model output comes hourly to
//! 12-hourly; a longer gap means disjoint dates (one per year, say), whose
//! blend would be no weather at all.
inline constexpr double kMaxTimeGap_s = 86400.0;

//! One member of a gridded dataset as an Atmosphere.
class GridAtmosphere final : public Atmosphere {
 public:
  //! member_number: the number / perturbationNumber to fly through. The
  //! reference point (launch site and time) gives surface_temperature() and
  //! top_m(); t_first_s..t_last_s [s UTC] is the span the flight needs
  //! (launch to launch + duration): it must overlap the data, and a
  //! dataset of one valid time serves flights launched within
  //! max_time_offset_s of it (held constant). Throws InputError otherwise.
  //! above_top: the air above the top slot, as for a sounding
  //! (AboveTop::None: the density tapers to zero over the last
  //! kNoAirLayerM below the top interpolated at the balloon's position, T and
  //! p are held at the top's values above it).
  GridAtmosphere(std::shared_ptr<const GridDataset> data, int member_number, double ref_lat_deg,
                 double ref_lon_deg, double t_launch_unix, double max_time_offset_s,
                 AboveTop above_top = AboveTop::Extend);

  AirState at(double h_m, double lat_rad, double lon_rad, double t_unix) const override;
  double surface_temperature() const override;  //!< [K] ground temperature at the reference point
  double top_m() const override;                //!< [m] top slot height at the reference point
  std::string describe() const override;
  bool has_surface_fields() const override {
    return data_->has_terrain() || data_->has_radiation();
  }
  SurfaceState surface_at(double lat_rad, double lon_rad, double t_unix) const override;
  //! at() and surface_at() from one stencil; each column's search starts
  //! from its layer in hint (slot 4 kt + 2 a + b: time kt, row a, column b
  //! of the stencil). Bitwise equal to at() and surface_at().
  AirState lookup(double h_m, double lat_rad, double lon_rad, double t_unix, LookupHint& hint,
                  SurfaceState* surface = nullptr) const override;

  const GridDataset& data() const { return *data_; }
  int member_number() const { return member_number_; }

 private:
  struct Stencil {
    int j[2], i[2], k[2];
    double wy, wx, wt;
    bool outside;
  };
  //! The fields of the stencil's two valid times: the first column and surface
  //! record of each (cols[1] == cols[0] for one time).
  struct Planes {
    const float* cols[2];
    const GridSurface* sfc[2];
  };
  Stencil stencil(double lat_rad, double lon_rad, double t_unix) const;
  //! Windowed data: the slabs are held in pins (the flight's, or a call's own).
  Planes planes(const Stencil& s, LookupHint& pins) const;
  //! hint: 8 slots or null; surface: also the surface fields (as ground()), or null
  AirState air(const Stencil& s, const Planes& f, double h_m, int* hint,
               SurfaceState* surface) const;
  SurfaceState ground(const Stencil& s, const Planes& f) const;

  std::shared_ptr<const GridDataset> data_;
  int member_number_ = 0;
  int m_ = 0;
  double ref_lat_ = 0.0, ref_lon_ = 0.0, ref_t_ = 0.0;
  double T_ground_ref_ = 288.15, top_ref_ = 0.0;
  int k_lo_ = 0, k_hi_ = 0;  //!< the valid times flown through (see kMaxTimeGap_s)
  AboveTop above_top_ = AboveTop::Extend;
};

}  // namespace sabat::atmosphere
