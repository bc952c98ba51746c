// Gridded atmosphere: the dataset's assembly from the fields the readers
// decode (GridDataset::Builder, src/atmosphere/grid_builder.hpp). See
// include/sabat/atmosphere/grid.hpp and docs/gridded-weather.md.
#include "grid_builder.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include <fmt/format.h>

#include "sabat/atmosphere/geopotential.hpp"
#include "sabat/atmosphere/us76.hpp"
#include "sabat/core/constants.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"

namespace sabat::atmosphere {

namespace c = sabat::constants;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kGeoTol = 1e-5;  // [deg] two grids are the same within this

double wrap_lon(double x) {  // into [-180, 360): keep the file's convention
  while (x >= 360.0) x -= 360.0;
  while (x < -180.0) x += 360.0;
  return x;
}

std::string level_text(double p_Pa) {
  return p_Pa >= 100.0 ? fmt::format("{:g} hPa", p_Pa / 100.0) : fmt::format("{:g} Pa", p_Pa);
}

bool isobaric(GridVar v) {
  return static_cast<int>(v) <= static_cast<int>(GridVar::V);
}

//! [m'] The US Standard Atmosphere 1976 geopotential height of pressure p.
double us76_height_of(double p_Pa) {
  double lo = -5000.0, hi = 84000.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (us76(geometric_from_geopotential(mid)).p > p_Pa ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

//! The physical range of a field (docs/gridded-weather.md, "Checks"):
//! values outside it are an input error naming the field, level and point.
//! The temperature, height and wind bounds are the sounding readers' own
//! (readers.cpp); the surface ones span the Earth's records with margin.
struct Range {
  double lo, hi;
  const char* unit;
};
Range range_of(GridVar v) {
  switch (v) {
    case GridVar::Gh:
      return {-1000.0, 100000.0, "gpm"};
    case GridVar::T:
      return {100.0, 400.0, "K"};
    case GridVar::U:
    case GridVar::V:
      return {-250.0, 250.0, "m/s"};
    case GridVar::Orog:
      return {-1000.0, 9000.0, "m"};
    case GridVar::Sp:
      return {25000.0, 115000.0, "Pa"};
    case GridVar::Tskin:
    case GridVar::T2:
      return {150.0, 380.0, "K"};
    case GridVar::U10:
    case GridVar::V10:
      return {-150.0, 150.0, "m/s"};
    case GridVar::Olr:
      return {40.0, 450.0, "W/m^2"};
    case GridVar::SwUp:
    case GridVar::SwDn:
      return {-1.0, 1500.0, "W/m^2"};
    case GridVar::Count:
      break;
  }
  return {-INFINITY, INFINITY, ""};
}

//! [gpm] How far a level's geopotential height may be from the standard
//! atmosphere's at its pressure: 2 km + 15 % (the Earth's range: 1000 hPa
//! at -700 .. +600 m against 111 m, 10 hPa at 28-33 km against 31 km).
double gh_tolerance(double H_std) {
  return 2000.0 + 0.15 * std::fabs(H_std);
}

//! Normalised geometry of a raw grid (the whole grid).
GridGeometry normalise(const RawGrid& g) {
  GridGeometry n;
  n.nlat = g.nj;
  n.nlon = g.ni;
  n.lat0 = std::min(g.lat_first, g.lat_last);
  n.dlat = g.nj > 1 ? std::fabs(g.lat_last - g.lat_first) / (g.nj - 1) : 0.0;
  const double west = g.i_negative ? g.lon_last : g.lon_first;
  const double east = g.i_negative ? g.lon_first : g.lon_last;
  double span = wrap360(east - west);
  if (span < kGeoTol && g.ni > 1) span = 360.0;  // e.g. 0 .. 360 written as 0 .. 0
  n.dlon = g.ni > 1 ? span / (g.ni - 1) : 0.0;
  n.lon0 = wrap_lon(west);
  n.periodic = g.ni > 1 && std::fabs(n.dlon * g.ni - 360.0) < 1e-3;
  if (g.ni > 2 && std::fabs(n.dlon * (g.ni - 1) - 360.0) < 1e-3) {
    // 0 .. 360 (or -180 .. 180) with the first column repeated at the end:
    // a periodic grid of ni - 1 columns (the repeated one is not read).
    n.nlon = g.ni - 1;
    n.periodic = true;
  }
  return n;
}

std::string describe_grid(const RawGrid& g) {
  return fmt::format("{} x {} points, latitudes {:g} .. {:g}, longitudes {:g} .. {:g}", g.ni, g.nj,
                     g.lat_first, g.lat_last, g.lon_first, g.lon_last);
}

bool same_grid(const GridGeometry& a, const GridGeometry& b) {
  return a.nlat == b.nlat && a.nlon == b.nlon && std::fabs(a.lat0 - b.lat0) < kGeoTol &&
         std::fabs(a.dlat - b.dlat) < kGeoTol && std::fabs(a.dlon - b.dlon) < kGeoTol &&
         std::fabs(wrap360(a.lon0 - b.lon0 + 180.0) - 180.0) < kGeoTol;
}

}  // namespace

const char* grid_var_name(GridVar v) {
  switch (v) {
    case GridVar::Gh:
      return "gh";
    case GridVar::T:
      return "t";
    case GridVar::U:
      return "u";
    case GridVar::V:
      return "v";
    case GridVar::Orog:
      return "orog";
    case GridVar::Sp:
      return "sp";
    case GridVar::Tskin:
      return "t (surface)";
    case GridVar::T2:
      return "2t";
    case GridVar::U10:
      return "10u";
    case GridVar::V10:
      return "10v";
    case GridVar::Olr:
      return "ulwrf (nominalTop)";
    case GridVar::SwUp:
      return "uswrf (surface)";
    case GridVar::SwDn:
      return "dswrf (surface)";
    case GridVar::Count:
      break;
  }
  return "?";
}

// ---------------------------------------------------------------------------
// Builder.

GridDataset::Builder::Builder(const GridOptions& options) : opt_(options) {}

void GridDataset::Builder::note_other_level(const std::string& where, const std::string& var,
                                            const std::string& level_type) {
  if (other_levels_.size() < 4)
    other_levels_.push_back(fmt::format("{} on level type '{}' ({})", var, level_type, where));
}

// Long function: one field's checks (time, level, regional subset, clamped columns) before it is
// stored; to be split with the builder
void GridDataset::Builder::add(const std::string& where, const RawGrid& grid, int member,
                               double t_unix, GridVar var, double p_Pa, const double* values,
                               bool has_missing, double missing, double cycle_unix) {
  if (std::isfinite(cycle_unix)) cycles_seen_.insert(cycle_unix);
  if (std::isfinite(opt_.cycle_unix) && !(cycle_unix == opt_.cycle_unix)) return;
  if (std::isfinite(cycle_unix)) cycles_kept_.insert(cycle_unix);
  if (slab.active) {
    if (!wants(member, t_unix, var)) return;
  } else if (!opt_.members.empty() &&
             std::find(opt_.members.begin(), opt_.members.end(), member) == opt_.members.end()) {
    return;
  }
  if (grid.ni < 2 || grid.nj < 2)
    throw InputError(fmt::format("{}: {}: a grid of {} x {} points is too small (at least 2 x 2)",
                                 where, grid_var_name(var), grid.ni, grid.nj));
  if (grid.ni > 100000 || grid.nj > 100000)
    throw InputError(
        fmt::format("{}: {}: a grid of {} x {} points is larger than any model's "
                    "(at most 100 000 points a side)",
                    where, grid_var_name(var), grid.ni, grid.nj));
  for (const auto& [x, lim, what] : {std::tuple{grid.lat_first, 90.0, "first latitude"},
                                     std::tuple{grid.lat_last, 90.0, "last latitude"},
                                     std::tuple{grid.lon_first, 720.0, "first longitude"},
                                     std::tuple{grid.lon_last, 720.0, "last longitude"}})
    if (!(std::fabs(x) <= lim + 1e-6))
      throw InputError(fmt::format("{}: {}: {} {:g} deg is not a coordinate (expected |x| <= {:g})",
                                   where, grid_var_name(var), what, x, lim));
  if (grid.lat_first == grid.lat_last)
    throw InputError(
        fmt::format("{}: {}: the first and last latitudes are the same ({:g} deg) "
                    "for {} rows",
                    where, grid_var_name(var), grid.lat_first, grid.nj));
  // Valid times between 1800 and 2200: anything else is a corrupt time
  // coordinate (and a NaN would break the ordering of the fields).
  if (!(t_unix >= -5364662400.0 && t_unix <= 7258118400.0))
    throw InputError(
        fmt::format("{}: {}: valid time {:g} s since 1970 is not a date between "
                    "1800 and 2200 (a corrupt time coordinate?)",
                    where, grid_var_name(var), t_unix));
  if (isobaric(var) && !(p_Pa >= 1.0 && p_Pa <= 110000.0))
    throw InputError(
        fmt::format("{}: {}: level {:g} Pa is not a pressure level of the atmosphere "
                    "(expected 1 .. 110000 Pa: levels in hPa labelled Pa, or "
                    "the reverse?)",
                    where, grid_var_name(var), p_Pa));
  const GridGeometry g = normalise(grid);
  if (!have_grid_) {
    have_grid_ = true;
    first_ = grid;
    first_where_ = where;
    full_ = g;
    // Regional subset.
    geo_ = full_;
    j0_ = 0;
    i0_ = 0;
    if (std::isfinite(opt_.lat_min) && std::isfinite(opt_.lat_max)) {
      const int ja = std::max(0, static_cast<int>(std::floor((opt_.lat_min - g.lat0) / g.dlat)));
      const int jb =
          std::min(g.nlat - 1, static_cast<int>(std::ceil((opt_.lat_max - g.lat0) / g.dlat)));
      if (jb - ja < 1)
        throw InputError(fmt::format(
            "{}: the region's latitudes {:g} .. {:g} are outside the grid ({:g} .. {:g})", where,
            opt_.lat_min, opt_.lat_max, g.lat0, g.lat0 + (g.nlat - 1) * g.dlat));
      j0_ = ja;
      geo_.nlat = jb - ja + 1;
      geo_.lat0 = g.lat0 + ja * g.dlat;
    }
    if (std::isfinite(opt_.lon_min) && std::isfinite(opt_.lon_max)) {
      const double xw = wrap360(opt_.lon_min - g.lon0) / g.dlon;
      double span = wrap360(opt_.lon_max - opt_.lon_min);
      if (span == 0.0) span = 360.0;
      int ia = static_cast<int>(std::floor(xw));
      int n = static_cast<int>(std::ceil(xw - ia + span / g.dlon)) + 1;
      if (!g.periodic) {
        // A regional file: clamp to its columns.
        ia = std::clamp(ia, 0, g.nlon - 1);
        const int ib = std::clamp(ia + n - 1, ia, g.nlon - 1);
        n = ib - ia + 1;
      }
      if (g.periodic && n >= g.nlon) {
        ia = 0;
        n = g.nlon;
      } else {
        geo_.periodic = false;
      }
      if (n < 2)
        throw InputError(
            fmt::format("{}: the region's longitudes {:g} .. {:g} cover fewer than 2 "
                        "grid columns",
                        where, opt_.lon_min, opt_.lon_max));
      i0_ = ia;
      geo_.nlon = n;
      geo_.lon0 = wrap_lon(g.lon0 + ia * g.dlon);
    }
  } else if (!same_grid(g, full_)) {
    throw InputError(fmt::format(
        "{}: {}: mixed grids: this field's grid ({}) differs from the "
        "grid of {} ({})",
        where, grid_var_name(var), describe_grid(grid), first_where_, describe_grid(first_)));
  }
  const bool lat_up = grid.lat_last > grid.lat_first;
  const Range rg = range_of(var);
  const double H_std = var == GridVar::Gh ? us76_height_of(p_Pa) : 0.0;
  const double gh_tol = gh_tolerance(H_std);
  auto out_of_range = [&](double x, double lat, double lon) {
    const std::string at = isobaric(var) ? " at " + level_text(p_Pa) : std::string();
    std::string hint;
    if (var == GridVar::Gh) {
      hint = fmt::format(" (the standard atmosphere has {:.0f} gpm there, within {:.0f})", H_std,
                         gh_tol);
      if (std::fabs(x / c::kG0 - H_std) <= gh_tol)
        hint += ": the values are geopotential (m^2/s^2) labelled as geopotential height (gpm)";
      else if (std::fabs(x * c::kG0 - H_std) <= gh_tol)
        hint += ": the values are geopotential height (gpm) labelled as geopotential (m^2/s^2)";
      else
        hint += ": are the levels in the unit they say (Pa or hPa)?";
    } else if ((var == GridVar::T || var == GridVar::T2 || var == GridVar::Tskin) &&
               x + 273.15 >= rg.lo && x + 273.15 <= rg.hi) {
      hint = ": in degrees Celsius, not kelvin?";
    }
    throw InputError(
        fmt::format("{}: {}{} is {:g} {} at latitude {:g}, longitude {:g} (member {}, "
                    "{}): outside the physical range {:g} .. {:g} {}{}",
                    where, grid_var_name(var), at, x, rg.unit, lat, lon, member, iso8601(t_unix),
                    rg.lo, rg.hi, rg.unit, hint));
  };
  Field f;
  f.where = where;
  f.file = current_file;
  if (values) f.v.resize(static_cast<std::size_t>(geo_.nlat) * static_cast<std::size_t>(geo_.nlon));
  // Index mode (values == nullptr): the values are checked when the slab loads.
  for (int j = 0; values && j < geo_.nlat; ++j) {
    const int jf = j0_ + j;                         // normalised full-grid row
    const int rj = lat_up ? jf : grid.nj - 1 - jf;  // row in the file
    for (int i = 0; i < geo_.nlon; ++i) {
      const int ifull = (i0_ + i) % full_.nlon;
      const int ri = grid.i_negative ? grid.ni - 1 - ifull : ifull;
      const std::size_t idx = grid.j_consecutive ? static_cast<std::size_t>(ri) * grid.nj + rj
                                                 : static_cast<std::size_t>(rj) * grid.ni + ri;
      double x = values[idx];
      if ((has_missing && x == missing) || !std::isfinite(x)) {
        if (isobaric(var))
          throw InputError(fmt::format(
              "{}: {} at {} has missing values (at latitude {:g}, longitude {:g}): the isobaric "
              "fields must be complete over the region",
              where, grid_var_name(var), level_text(p_Pa), geo_.lat0 + j * geo_.dlat,
              wrap_lon(geo_.lon0 + i * geo_.dlon)));
        x = kNaN;
      } else if (!(x >= rg.lo && x <= rg.hi) ||
                 (var == GridVar::Gh && !(std::fabs(x - H_std) <= gh_tol))) {
        out_of_range(x, geo_.lat0 + j * geo_.dlat, wrap_lon(geo_.lon0 + i * geo_.dlon));
      }
      f.v[static_cast<std::size_t>(j) * geo_.nlon + i] = static_cast<float>(x);
    }
  }
  const Key key{member, t_unix, static_cast<int>(var), isobaric(var) ? p_Pa : 0.0};
  auto [it, fresh] = fields_.emplace(key, std::move(f));
  if (!fresh)
    throw InputError(fmt::format("{}: {} at {} for {} member {} is given twice (also in {})", where,
                                 grid_var_name(var),
                                 isobaric(var) ? level_text(p_Pa) : std::string("the surface"),
                                 iso8601(t_unix), member, it->second.where));
}

// Long function: the levels, the surface slot and the columns of every member and valid time
// assembled and checked in one pass over the fields; to be split with the builder
std::shared_ptr<GridDataset> GridDataset::Builder::finish(const std::string& format,
                                                          const std::vector<std::string>& files) {
  std::string list = files.empty() ? std::string("(no file)") : files.front();
  if (files.size() > 1) list += fmt::format(" and {} more", files.size() - 1);
  if (std::isfinite(opt_.cycle_unix) && cycles_kept_.empty()) {
    std::string have;
    for (double x : cycles_seen_) have += fmt::format("{}{}", have.empty() ? "" : ", ", iso8601(x));
    throw InputError(fmt::format("{}: no field of the forecast cycle {} (cycles in the data: {})",
                                 list, iso8601(opt_.cycle_unix),
                                 have.empty() ? "none (NetCDF carries no cycle)" : have));
  }
  auto ds = std::make_shared<GridDataset>();
  ds->files_ = files;
  ds->cycles_.assign(cycles_kept_.begin(), cycles_kept_.end());
  ds->format_ = format;
  // Which variables exist on isobaric levels.
  std::set<int> members;
  std::set<double> times;
  std::map<int, std::set<double>> levels_of;  // var -> levels (first member/time)
  std::set<int> vars;
  for (const auto& [k, f] : fields_) {
    vars.insert(std::get<2>(k));
    if (isobaric(static_cast<GridVar>(std::get<2>(k)))) {
      members.insert(std::get<0>(k));
      times.insert(std::get<1>(k));
    }
  }
  auto has = [&](GridVar v) { return vars.count(static_cast<int>(v)) > 0; };
  auto found = [&]() {
    std::string s;
    for (int v : vars)
      s += fmt::format("{}{}", s.empty() ? "" : ", ", grid_var_name(static_cast<GridVar>(v)));
    return s.empty() ? std::string("none") : s;
  };
  if (!has(GridVar::Gh) && !has(GridVar::T) && !has(GridVar::U) && !has(GridVar::V)) {
    if (!other_levels_.empty())
      throw InputError(fmt::format(
          "{}: no field on isobaric levels: found {}: only isobaric levels (isobaricInhPa, "
          "isobaricInPa, pressure_level) are supported",
          list, other_levels_.front()));
    throw InputError(
        fmt::format("{}: no gh/z, t, u or v on isobaric levels (fields found: {})", list, found()));
  }
  if (!opt_.members.empty())
    for (int m : opt_.members)
      if (!members.count(m)) {
        std::string have;
        for (int x : members) have += fmt::format("{}{}", have.empty() ? "" : ", ", x);
        throw InputError(fmt::format("{}: member {} is not in the data (members: {})", list, m,
                                     have.empty() ? "none" : have));
      }
  if (!has(GridVar::U) || !has(GridVar::V))
    throw InputError(
        fmt::format("no u/v wind in {} (fields found: {}): a flight needs u and v "
                    "on isobaric levels",
                    list, found()));
  if (!has(GridVar::Gh))
    throw InputError(
        fmt::format("no geopotential height (gh in gpm or z in m^2/s^2) on isobaric "
                    "levels in {} (fields found: {})",
                    list, found()));
  if (!has(GridVar::T))
    throw InputError(
        fmt::format("no temperature t on isobaric levels in {} (fields found: {})", list, found()));
  // The levels: every level any isobaric field is given on. Each of gh/z,
  // t, u and v must then be given on every one of them at every member and
  // valid time: a gap anywhere is an error naming it (never a level
  // silently dropped for all).
  std::set<double> common;
  for (const auto& [k, f] : fields_)
    if (isobaric(static_cast<GridVar>(std::get<2>(k)))) common.insert(std::get<3>(k));
  const char* const iso_names = "gh/z, t, u and v";
  for (int m : members)
    for (double t : times) {
      std::string present, absent;
      std::vector<GridVar> partial;
      for (GridVar v : {GridVar::Gh, GridVar::T, GridVar::U, GridVar::V}) {
        std::size_t n = 0;
        for (double p : common) n += fields_.count(Key{m, t, static_cast<int>(v), p});
        std::string& names = n == 0 ? absent : present;
        names += fmt::format("{}{}", names.empty() ? "" : ", ", grid_var_name(v));
        if (n > 0 && n < common.size()) partial.push_back(v);
      }
      if (!absent.empty()) {
        std::string all;
        for (double x : times) all += fmt::format("{}{}", all.empty() ? "" : ", ", iso8601(x));
        throw InputError(fmt::format(
            "{}: at {} member {} only {} are given, {} at no level: every valid time and member "
            "needs all of {} (is a field given at another valid time than the rest? valid times "
            "in the data: {})",
            list, iso8601(t), m, present, absent, iso_names, all));
      }
      for (GridVar v : partial)
        for (double p : common)
          if (!fields_.count(Key{m, t, static_cast<int>(v), p})) {
            std::string where_given;
            for (GridVar w : {GridVar::Gh, GridVar::T, GridVar::U, GridVar::V})
              if (auto it = fields_.find(Key{m, t, static_cast<int>(w), p}); it != fields_.end()) {
                where_given =
                    fmt::format(" ({} at that level is in {})", grid_var_name(w), it->second.where);
                break;
              }
            throw InputError(fmt::format(
                "{}: {} at {} is missing for {} member {}{}: every level must carry all of {} at "
                "every valid time and member",
                list, grid_var_name(v), level_text(p), iso8601(t), m, where_given, iso_names));
          }
    }
  if (common.size() < 2)
    throw InputError(
        fmt::format("{}: fewer than 2 isobaric levels carry all of gh/z, t, u and v", list));
  ds->geo_ = geo_;
  ds->members_.assign(members.begin(), members.end());
  ds->times_.assign(times.begin(), times.end());
  ds->p_.assign(common.rbegin(), common.rend());  // bottom (high p) to top
  const int L = static_cast<int>(ds->p_.size());
  ds->slots_ = L + 1;
  ds->lnp_.assign(static_cast<std::size_t>(ds->slots_), kNaN);
  for (int s = 1; s <= L; ++s)
    ds->lnp_[static_cast<std::size_t>(s)] = std::log(ds->p_[static_cast<std::size_t>(s - 1)]);

  auto get = [&](int m, double t, GridVar v, double p) -> const std::vector<float>* {
    auto it = fields_.find(Key{m, t, static_cast<int>(v), isobaric(v) ? p : 0.0});
    return it == fields_.end() ? nullptr : &it->second.v;
  };
  // A time-invariant surface field (orog) may come once: use the first one.
  auto any_time = [&](int m, double t, GridVar v) -> const std::vector<float>* {
    if (auto* f = get(m, t, v, 0.0)) return f;
    for (const auto& [k, f] : fields_)
      if (std::get<2>(k) == static_cast<int>(v)) return &f.v;
    return nullptr;
  };
  if (header_only) {
    // The flags from which fields are given (the same tests as the assembly
    // below makes per member and time), and the files of each slab.
    bool surface_all = true, terrain_any = false, radiation_any = false;
    for (const int m : ds->members_)
      for (const double t : ds->times_) {
        const auto* orog = any_time(m, t, GridVar::Orog);
        const auto* t2 = get(m, t, GridVar::T2, 0);
        const auto* tsk = get(m, t, GridVar::Tskin, 0);
        const auto* t_air = t2 ? t2 : tsk;
        const auto* t_gnd = tsk ? tsk : t2;
        surface_all = surface_all && orog && get(m, t, GridVar::Sp, 0) && t_air;
        terrain_any = terrain_any || orog;
        radiation_any = radiation_any || get(m, t, GridVar::Olr, 0) ||
                        (get(m, t, GridVar::SwUp, 0) && get(m, t, GridVar::SwDn, 0)) || t_gnd;
      }
    ds->has_surface_ = surface_all;
    ds->has_terrain_ = terrain_any;
    ds->has_radiation_ = radiation_any;
    const std::size_t nt = ds->times_.size();
    index_files.assign(ds->members_.size() * nt, {});
    bool orog_found = false;
    for (const auto& [k, f] : fields_) {
      if (!orog_found && std::get<2>(k) == static_cast<int>(GridVar::Orog)) {
        orog_found = true;
        index_orog_member = std::get<0>(k);
        index_orog_t_unix = std::get<1>(k);
        index_orog_file = f.file;
      }
      const auto mi = std::lower_bound(ds->members_.begin(), ds->members_.end(), std::get<0>(k));
      const auto ki = std::lower_bound(ds->times_.begin(), ds->times_.end(), std::get<1>(k));
      if (mi == ds->members_.end() || *mi != std::get<0>(k) || ki == ds->times_.end() ||
          *ki != std::get<1>(k))
        continue;
      auto& in = index_files[static_cast<std::size_t>(mi - ds->members_.begin()) * nt +
                             static_cast<std::size_t>(ki - ds->times_.begin())];
      if (std::find(in.begin(), in.end(), f.file) == in.end()) in.push_back(f.file);
    }
    for (auto& fl : index_files) std::sort(fl.begin(), fl.end());
    fields_.clear();
    return ds;
  }
  const std::size_t npt = static_cast<std::size_t>(geo_.nlat) * geo_.nlon;
  const std::size_t nmt = ds->members_.size() * ds->times_.size();
  ds->cols_.assign(nmt * npt * static_cast<std::size_t>(ds->slots_) * 4, 0.0f);
  ds->sfc_.assign(nmt * npt, GridSurface{1.0f, 0.0f, NAN, NAN, NAN, NAN});
  bool surface_all = true, terrain_any = false, radiation_any = false;
  for (std::size_t mi = 0; mi < ds->members_.size(); ++mi) {
    const int m = ds->members_[mi];
    for (std::size_t ki = 0; ki < ds->times_.size(); ++ki) {
      const double t = ds->times_[ki];
      std::array<std::array<const std::vector<float>*, 4>, 64> lev{};
      if (L > 64) throw InputError(fmt::format("{}: more than 64 isobaric levels", list));
      for (int l = 0; l < L; ++l) {
        int vi = 0;
        for (GridVar v : {GridVar::Gh, GridVar::T, GridVar::U, GridVar::V}) {
          const auto* f = get(m, t, v, ds->p_[static_cast<std::size_t>(l)]);
          if (!f)  // checked above; kept as a guard
            throw InputError(
                fmt::format("{}: {} at {} is missing for {} member {}", list, grid_var_name(v),
                            level_text(ds->p_[static_cast<std::size_t>(l)]), iso8601(t), m));
          lev[static_cast<std::size_t>(l)][static_cast<std::size_t>(vi++)] = f;
        }
      }
      const auto* orog = any_time(m, t, GridVar::Orog);
      const auto* sp = get(m, t, GridVar::Sp, 0);
      const auto* t2 = get(m, t, GridVar::T2, 0);
      const auto* tsk = get(m, t, GridVar::Tskin, 0);
      const auto* u10 = get(m, t, GridVar::U10, 0);
      const auto* v10 = get(m, t, GridVar::V10, 0);
      const auto* olr = get(m, t, GridVar::Olr, 0);
      const auto* swu = get(m, t, GridVar::SwUp, 0);
      const auto* swd = get(m, t, GridVar::SwDn, 0);
      const auto* t_air = t2 ? t2 : tsk;
      const auto* t_gnd = tsk ? tsk : t2;
      const bool surface = orog && sp && t_air;
      surface_all = surface_all && surface;
      terrain_any = terrain_any || orog;
      radiation_any = radiation_any || olr || (swu && swd) || t_gnd;
      const std::size_t mt = mi * ds->times_.size() + ki;
      for (int j = 0; j < geo_.nlat; ++j) {
        const double lat = (geo_.lat0 + j * geo_.dlat) * c::kDegToRad;
        for (int i = 0; i < geo_.nlon; ++i) {
          const std::size_t q = static_cast<std::size_t>(j) * geo_.nlon + i;
          float* col =
              ds->cols_.data() + ((mt * npt) + q) * static_cast<std::size_t>(ds->slots_) * 4;
          GridSurface& sf = ds->sfc_[mt * npt + q];
          double h_prev = -1e30;
          for (int l = 0; l < L; ++l) {
            const auto& f = lev[static_cast<std::size_t>(l)];
            const double h = geometric_height((*f[0])[q], lat);
            if (!(h > h_prev))
              throw InputError(fmt::format(
                  "{}: geopotential height does not increase upward at latitude {:g}, longitude "
                  "{:g} ({} at {}, member {}: {} m)",
                  list, geo_.lat0 + j * geo_.dlat, wrap_lon(geo_.lon0 + i * geo_.dlon),
                  level_text(ds->p_[static_cast<std::size_t>(l)]), iso8601(t), m, h));
            h_prev = h;
            float* s = col + 4 * (l + 1);
            s[0] = static_cast<float>(h);
            s[1] = (*f[1])[q];
            s[2] = (*f[2])[q];
            s[3] = (*f[3])[q];
          }
          sf.start = 1.0f;
          sf.lnp0 = NAN;  // no surface slot
          if (orog) sf.orog = (*orog)[q];
          if (t_gnd) sf.T_ground = (*t_gnd)[q];
          if (olr) sf.olr = (*olr)[q];
          if (swu && swd && (*swd)[q] > 1.0f)
            sf.albedo = std::clamp((*swu)[q] / (*swd)[q], 0.0f, 1.0f);
          if (surface && std::isfinite((*sp)[q]) && std::isfinite((*orog)[q]) &&
              std::isfinite((*t_air)[q])) {
            const double hs = (*orog)[q], ps = (*sp)[q];
            // First level above the ground: the surface goes in the slot below it.
            int s = 1;
            while (s <= L &&
                   (col[4 * s] <= hs + 1.0 || ds->p_[static_cast<std::size_t>(s - 1)] >= ps))
              ++s;
            if (s <= L) {
              float* slot = col + 4 * (s - 1);
              slot[0] = static_cast<float>(hs);
              slot[1] = (*t_air)[q];
              slot[2] = u10 ? (*u10)[q] : col[4 * s + 2];
              slot[3] = v10 ? (*v10)[q] : col[4 * s + 3];
              sf.start = static_cast<float>(s - 1);
              sf.lnp0 = static_cast<float>(std::log(ps));
            }
          }
        }
      }
    }
  }
  ds->has_surface_ = surface_all;
  ds->has_terrain_ = terrain_any;
  ds->has_radiation_ = radiation_any;
  fields_.clear();
  return ds;
}

}  // namespace sabat::atmosphere
