#pragma once
// Internal: assembles a GridDataset from the fields the readers decode
// (grid_grib.cpp, grid_netcdf.cpp). Checks that every field shares one
// grid, normalises the grid (south to north, west to east), cuts the
// regional subset and builds the column slots (grid.hpp).

#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "sabat/atmosphere/grid.hpp"

namespace sabat::atmosphere {

//! The fields sabat reads. Isobaric: Gh (geopotential height, gpm), T, U, V.
//! Surface: Orog (m), Sp (Pa), Tskin, T2 (K), U10, V10 (m/s), Olr, SwUp, SwDn (W/m^2).
enum class GridVar { Gh, T, U, V, Orog, Sp, Tskin, T2, U10, V10, Olr, SwUp, SwDn, Count };

const char* grid_var_name(GridVar v);

//! [deg] x wrapped into [0, 360) (the builder's grid origin, the
//! atmosphere's longitudes).
inline double wrap360(double x) {
  // fmod(x, 360) is x itself for |x| < 360 (fmod is exact): only larger
  // arguments pay for the call. Bitwise the plain fmod version.
  double r = x;
  if (!(r > -360.0 && r < 360.0)) r = std::fmod(r, 360.0);
  if (r < 0.0) r += 360.0;
  return r;
}

//! A field's grid as the file states it (before normalisation).
struct RawGrid {
  int ni = 0, nj = 0;                      //!< points along a row (longitude), rows (latitude)
  double lat_first = 0.0, lat_last = 0.0;  //!< [deg] first and last row
  double lon_first = 0.0, lon_last = 0.0;  //!< [deg] first and last column
  bool i_negative = false;                 //!< columns run westward
  bool j_consecutive = false;              //!< values are stored column by column
};

struct GridDataset::Builder {
  explicit Builder(const GridOptions& options);

  //! Adds one horizontal field. where: "FILE message N" or "FILE variable u";
  //! values: ni*nj values in the file's order; a value equal to missing is
  //! an error for the isobaric fields and NaN for the surface ones.
  //! p_Pa: the level of an isobaric field (ignored for surface fields).
  //! cycle_unix: the field's reference time (NaN when the format has none).
  void add(const std::string& where, const RawGrid& grid, int member, double t_unix, GridVar var,
           double p_Pa, const double* values, bool has_missing, double missing, double cycle_unix);

  //! Records a wanted variable found on a level type that is not isobaric
  //! (for the "level type not isobaric" error when no isobaric field exists).
  void note_other_level(const std::string& where, const std::string& var,
                        const std::string& level_type);

  //! Builds the dataset; format: "GRIB" or "NetCDF"; files: what was read.
  std::shared_ptr<GridDataset> finish(const std::string& format,
                                      const std::vector<std::string>& files);

  // The sliding window over valid times (docs/gridded-weather.md, "Memory").
  //! Index mode: the readers pass no values (add() with values == nullptr)
  //! and finish() makes every structural check and records the files of
  //! each (member, valid time) in index_files, building no fields.
  bool header_only = false;
  //! Slab mode: only the fields of one member at one valid time are kept,
  //! and the orography the whole dataset would use there (the first given,
  //! when this member and time have none): finish() builds that slab.
  struct SlabFilter {
    bool active = false;
    int member = 0;
    double t_unix = 0.0;
    int orog_member = 0;  //!< the dataset's first orography (member, time)
    double orog_t_unix = std::numeric_limits<double>::quiet_NaN();
  } slab;
  //! The index of the file being read (in the files given to load), for index_files.
  int current_file = -1;
  //! Whether a field is kept at all: false lets a reader skip decoding it.
  //! Only slab mode rejects here (the member and cycle filters stay in add()).
  bool wants(int member, double t_unix, GridVar var) const {
    if (!slab.active) return true;
    return (member == slab.member && t_unix == slab.t_unix) ||
           (var == GridVar::Orog && member == slab.orog_member && t_unix == slab.orog_t_unix);
  }
  //! After finish() in index mode: per (member index, time index), m * n_times + k,
  //! the sorted indices of the files holding its fields; and the (member, time)
  //! of the first orography (NaN time when the data has none).
  std::vector<std::vector<int>> index_files;
  int index_orog_member = 0;
  double index_orog_t_unix = std::numeric_limits<double>::quiet_NaN();
  int index_orog_file = -1;

 private:
  struct Field {
    std::vector<float> v;  //!< normalised, subset (empty in index mode)
    std::string where;
    int file = -1;  //!< current_file when it was added
  };
  using Key = std::tuple<int, double, int, double>;  // member, time, var, p

  GridOptions opt_;
  bool have_grid_ = false;
  RawGrid first_;
  std::string first_where_;
  // Normalised full grid and the subset.
  GridGeometry full_, geo_;
  int j0_ = 0, i0_ = 0;  // subset origin in the normalised full grid
  std::map<Key, Field> fields_;
  std::vector<std::string> other_levels_;
  std::set<double> cycles_seen_, cycles_kept_;
};

}  // namespace sabat::atmosphere
