#include "sabat/atmosphere/profile.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "sabat/atmosphere/us76.hpp"
#include "sabat/core/constants.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/numerics/exp_small.hpp"

namespace sabat::atmosphere {
namespace {

using constants::kDegToRad;
using constants::kG0;
using constants::kRAir;

constexpr double kMinTopGeometric = 5000.0;  //!< [m] a sounding ending lower is unusable
constexpr int kMinThermoLevels = 3;
constexpr double kBelowGroundTolerance = 1.0;  //!< [m] below the station elevation = below ground
// Lowest-level temperature check: a jump larger than max(kSurfaceJumpK,
// kSurfaceLapseKpm dz) to the next level. 5 K covers the strongest surface
// inversions between levels a few metres apart; 0.1 K/m is ten times the
// dry adiabatic lapse rate and three times the steepest Arctic surface
// inversions (~0.03 K/m over the lowest 100 m).
constexpr double kSurfaceJumpK = 5.0;
constexpr double kSurfaceLapseKpm = 0.1;

struct Work {
  double p, z, T, dir, spd;
  int line;
  bool z_filled = false;  //!< height computed from the pressure, not reported
};

bool temperatures_agree(const Work& a, const Work& b) {
  return std::abs(a.T - b.T) <= std::max(kSurfaceJumpK, kSurfaceLapseKpm * std::abs(b.z - a.z));
}

std::string lines_list(const std::vector<int>& lines) {
  std::string s;
  for (std::size_t k = 0; k < lines.size() && k < 8; ++k)
    s += (k ? ", " : "") + std::to_string(lines[k]);
  if (lines.size() > 8) s += ", ...";
  return s;
}

//! Index i with x[i] <= v < x[i+1], clamped to [0, n-2] (n >= 2).
std::size_t segment(const std::vector<double>& x, double v) {
  const auto it = std::upper_bound(x.begin(), x.end(), v);
  std::size_t i = it == x.begin() ? 0 : static_cast<std::size_t>(it - x.begin()) - 1;
  if (i + 2 > x.size()) i = x.size() - 2;
  return i;
}

//! segment(x, v) found by a walk from hint (updated) when it holds a layer
//! of x, else by segment(): the same index either way (x strictly increasing).
std::size_t segment(const std::vector<double>& x, double v, int& hint) {
  const std::size_t n = x.size();
  if (hint >= 0 && static_cast<std::size_t>(hint) + 2 <= n) {
    std::size_t i = static_cast<std::size_t>(hint);
    if (x[i] <= v) {
      while (i + 2 < n && x[i + 1] <= v) ++i;
    } else {
      while (i > 0 && x[i] > v) --i;
    }
    hint = static_cast<int>(i);
    return i;
  }
  const std::size_t i = segment(x, v);
  hint = static_cast<int>(i);
  return i;
}

//! USSA-1976-shaped extension from (H, T, p), upward or downward.
SoundingProfile::Extension make_extension(double H0, double T0, double p0, bool upward) {
  SoundingProfile::Extension e;
  e.upward = upward;
  std::vector<double> bounds;  // layer boundaries beyond the anchor, in the direction of travel
  if (upward) {
    for (double b : kUs76BaseH) {
      if (b > H0) bounds.push_back(b);
    }
  } else {
    for (auto it = kUs76BaseH.rbegin(); it != kUs76BaseH.rend(); ++it) {
      if (*it < H0) bounds.push_back(*it);
    }
  }
  double H = H0, T = T0, p = p0;
  for (std::size_t k = 0; k <= bounds.size(); ++k) {
    // Lapse rate of the segment leaving this node: the layer just beyond it.
    const double L = us76_lapse_rate(upward ? H : H - 1.0e-6);
    e.nodes[static_cast<std::size_t>(e.count++)] = {H, T, p, L};
    if (k == bounds.size()) break;
    const double dH = bounds[k] - H;
    p = us76_layer_pressure(p, T, L, dH);
    T = T + L * dH;
    H = bounds[k];
  }
  return e;
}

//! The hypsometric thickness residual of the layer a -> b: reported minus
//! computed height difference [m'], and the tolerance [m'] it must meet.
//! Computed: (R_air Tm / g0) ln(pa / pb), Tm the mean of the two levels (dry
//! air). Tolerance: 20 m (heights rounded to 1 m, the linear-T mean, and the
//! surface level, whose station barometer and height disagree with the
//! sonde's first levels by up to 13 m in the shipped Ny-Alesund and Norman
//! soundings) + 3 % of the thickness (heights in the archives are computed
//! with the virtual temperature, up to 1.5 % above T in tropical surface
//! air) + the effect of the 0.05 hPa rounding of both pressures,
//! (R_air Tm / g0) (dp / pa + dp / pb), which dominates near 5 hPa. A
//! mistyped or shifted height or pressure is off by far more.
struct Residual {
  double r, tol;
};
Residual hydrostatic_residual(const Work& a, const Work& b) {
  constexpr double kPressureRounding = 5.0;  // [Pa] half of 0.1 hPa
  const double H = kRAir * 0.5 * (a.T + b.T) / kG0;
  const double dz = H * std::log(a.p / b.p);
  const double tol =
      20.0 + 0.03 * std::abs(dz) + H * (kPressureRounding / a.p + kPressureRounding / b.p);
  return {(b.z - a.z) - dz, tol};
}

bool consistent(const Work& a, const Work& b) {
  const Residual r = hydrostatic_residual(a, b);
  return std::abs(r.r) <= r.tol;
}

//! Removes from `levels` (ordered, p decreasing, z increasing) each level
//! with a reported height that is inconsistent with both its neighbours of
//! reported height while those agree with each other (at the ends:
//! inconsistent with its neighbour, which agrees with the next). Heights
//! filled from the pressure are consistent by construction and are not
//! judged. Returns the lines of the removed levels.
std::vector<int> drop_hydrostatic_outliers(std::vector<const Work*>& levels) {
  std::vector<const Work*> rep;
  for (const Work* l : levels)
    if (!l->z_filled) rep.push_back(l);
  std::vector<int> dropped;
  const std::size_t n = rep.size();
  if (n < 3) return dropped;
  std::vector<const Work*> bad;
  for (std::size_t i = 0; i < n; ++i) {
    const Work& l = *rep[i];
    bool b;
    if (i == 0) {
      b = !consistent(l, *rep[1]) && consistent(*rep[1], *rep[2]);
    } else if (i + 1 == n) {
      b = !consistent(*rep[i - 1], l) && consistent(*rep[i - 2], *rep[i - 1]);
    } else {
      b = !consistent(*rep[i - 1], l) && !consistent(l, *rep[i + 1]) &&
          consistent(*rep[i - 1], *rep[i + 1]);
    }
    if (b) bad.push_back(&l);
  }
  if (bad.empty()) return dropped;
  std::vector<const Work*> kept;
  for (const Work* l : levels) {
    if (std::find(bad.begin(), bad.end(), l) != bad.end()) {
      dropped.push_back(l->line);
    } else {
      kept.push_back(l);
    }
  }
  levels.swap(kept);
  return dropped;
}

//! Drops the lowest levels whose temperature contradicts the air above
//! them (while the two above agree), with a warning for each.
void drop_inconsistent_lowest(std::vector<const Work*>& thermo, const std::string& file,
                              std::vector<std::string>& warnings) {
  while (thermo.size() > static_cast<std::size_t>(kMinThermoLevels) &&
         !temperatures_agree(*thermo[0], *thermo[1]) &&
         temperatures_agree(*thermo[1], *thermo[2])) {
    const Work& a = *thermo[0];
    const Work& b = *thermo[1];
    warnings.push_back(fmt::format(
        "{}: dropped the lowest level (line {}: {:.1f} C at {:.0f} m): inconsistent with the "
        "level above it ({:.1f} C at {:.0f} m, a jump of {:.1f} K in {:.0f} m, more than max({:g} "
        "K, {:g} K/m dz)); the surface temperature is {:.1f} C from line {}",
        file, a.line, a.T - 273.15, a.z, b.T - 273.15, b.z, std::abs(a.T - b.T), b.z - a.z,
        kSurfaceJumpK, kSurfaceLapseKpm, b.T - 273.15, b.line));
    thermo.erase(thermo.begin());
  }
}

//! The levels as the constructor's steps work on them.
std::vector<Work> work_levels(const Sounding& s) {
  std::vector<Work> w;
  w.reserve(s.levels.size());
  for (const SoundingLevel& l : s.levels) {
    w.push_back({l.p_Pa, l.z_gpm, l.T_K, l.wind_dir_deg, l.wind_speed_mps, l.line, false});
  }
  return w;
}

//! The constructor's step 1: a height from the pressure for each level
//! with a pressure and no height (log-pressure interpolation between the
//! reported heights, the hypsometric equation beyond them). Returns the
//! number of levels filled.
int fill_heights(std::vector<Work>& w) {
  std::vector<const Work*> known;  // p and z, p strictly decreasing, z strictly increasing
  for (const Work& l : w) {
    if (std::isnan(l.p) || std::isnan(l.z)) continue;
    if (!known.empty() && !(l.p < known.back()->p && l.z > known.back()->z)) continue;
    known.push_back(&l);
  }
  if (known.empty()) return 0;
  std::vector<double> filled_z(w.size(), kMissing);
  int filled = 0;
  for (std::size_t k = 0; k < w.size(); ++k) {
    const Work& l = w[k];
    if (!std::isnan(l.z) || std::isnan(l.p)) continue;
    const double lnp = std::log(l.p);
    // known is ordered by decreasing p: find the first with p <= l.p.
    const auto it = std::lower_bound(known.begin(), known.end(), l.p,
                                     [](const Work* a, double p) { return a->p > p; });
    double z;
    if (it != known.end() && it != known.begin() && (*it)->p != l.p) {
      const Work* a = *(it - 1);
      const Work* b = *it;
      const double la = std::log(a->p), lb = std::log(b->p);
      z = a->z + (b->z - a->z) * (lnp - la) / (lb - la);
    } else if (it != known.end() && (*it)->p == l.p) {
      z = (*it)->z;
    } else {
      const Work* ref = it == known.end() ? known.back() : known.front();
      double Tm = std::isnan(l.T) ? ref->T : l.T;
      if (!std::isnan(l.T) && !std::isnan(ref->T)) Tm = 0.5 * (l.T + ref->T);
      if (std::isnan(Tm)) Tm = 250.0;
      z = ref->z + kRAir * Tm / kG0 * std::log(ref->p / l.p);
    }
    filled_z[k] = z;
    ++filled;
  }
  for (std::size_t k = 0; k < w.size(); ++k) {
    if (!std::isnan(filled_z[k])) {
      w[k].z = filled_z[k];
      w[k].z_filled = true;
    }
  }
  return filled;
}

//! Step 2: removes the levels more than kBelowGroundTolerance below the
//! station; returns their lines.
std::vector<int> drop_below_ground(std::vector<Work>& w, double elevation_m) {
  std::vector<int> dropped;
  std::vector<Work> kept;
  for (const Work& l : w) {
    if (!std::isnan(l.z) && l.z < elevation_m - kBelowGroundTolerance) {
      dropped.push_back(l.line);
    } else {
      kept.push_back(l);
    }
  }
  w.swap(kept);
  return dropped;
}

//! Step 3: the levels of the thermodynamic grid (pressure, height and
//! temperature; height increasing and pressure decreasing; hydrostatically
//! consistent; the lowest levels' temperature agreeing with the air above).
//! Throws when too few are left or too many are out of order; warns for
//! the ones dropped, and adds the lines of those out of order or
//! inconsistent to left_out (the wind grid leaves them out too).
std::vector<const Work*> usable_thermo_levels(const std::vector<Work>& w, const std::string& file,
                                              int first_line, std::vector<int>& left_out,
                                              std::vector<std::string>& warnings) {
  std::vector<const Work*> thermo;
  std::vector<int>& out_of_order = left_out;
  int candidates = 0;
  for (const Work& l : w) {
    if (std::isnan(l.p) || std::isnan(l.z) || std::isnan(l.T)) continue;
    ++candidates;
    if (!thermo.empty() && !(l.z > thermo.back()->z && l.p < thermo.back()->p)) {
      out_of_order.push_back(l.line);
      continue;
    }
    thermo.push_back(&l);
  }
  if (candidates == 0) {
    throw InputError(where(file, first_line) +
                     ": no usable level (expected levels with pressure, height and temperature)");
  }
  const int max_out_of_order = std::max(3, candidates / 10);
  if (static_cast<int>(out_of_order.size()) > max_out_of_order) {
    throw InputError(fmt::format(
        "{}: heights/pressures are not monotonic: {} of {} levels out of order (lines {}; "
        "expected height increasing and pressure decreasing)",
        where(file, out_of_order.front()), out_of_order.size(), candidates,
        lines_list(out_of_order)));
  }
  if (!out_of_order.empty()) {
    warnings.push_back(fmt::format(
        "{}: dropped {} level(s) whose height does not increase or pressure does not decrease "
        "(repeated pressure; lines {})",
        file, out_of_order.size(), lines_list(out_of_order)));
  }
  // Hydrostatic consistency: a level whose height contradicts the
  // hypsometric equation with both neighbours while the neighbours agree
  // with each other is a bad level (a typo, a shifted column), dropped.
  const std::vector<int> inconsistent = drop_hydrostatic_outliers(thermo);
  if (!inconsistent.empty()) {
    if (static_cast<int>(inconsistent.size()) > max_out_of_order) {
      throw InputError(fmt::format(
          "{}: {} of {} levels contradict the hydrostatic equation with their neighbours "
          "(lines {}; expected heights consistent with pressure and temperature)",
          where(file, inconsistent.front()), inconsistent.size(), candidates,
          lines_list(inconsistent)));
    }
    warnings.push_back(fmt::format(
        "{}: dropped {} level(s) whose height contradicts the hydrostatic equation with both "
        "neighbours by more than the rounding and humidity tolerance (lines {})",
        file, inconsistent.size(), lines_list(inconsistent)));
    out_of_order.insert(out_of_order.end(), inconsistent.begin(), inconsistent.end());
  }
  drop_inconsistent_lowest(thermo, file, warnings);
  if (static_cast<int>(thermo.size()) < kMinThermoLevels) {
    throw InputError(fmt::format(
        "{}: only {} usable level(s) with pressure, height and temperature (expected at least {})",
        where(file, first_line), thermo.size(), kMinThermoLevels));
  }
  return thermo;
}

//! The per-layer slopes (y[i+1] - y[i]) / (x[i+1] - x[i]).
std::vector<double> slopes(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<double> s;
  for (std::size_t i = 0; i + 1 < x.size(); ++i) {
    const double dh = x[i + 1] - x[i];
    s.push_back((y[i + 1] - y[i]) / dh);
  }
  return s;
}

struct WindLevel {
  double h, u, v;
  int line;
};

//! Step 4: the wind levels (height, direction and speed), but those of
//! left_out, at their geometric height h_of(z) and sorted by it (IGRA2
//! lists height-only wind levels after the pressure levels; the sort is
//! stable).
template <class HeightOf>
std::vector<WindLevel> sorted_wind_levels(const std::vector<Work>& w,
                                          const std::vector<int>& left_out, const HeightOf& h_of) {
  std::vector<WindLevel> wl;
  for (const Work& l : w) {
    if (std::isnan(l.z) || std::isnan(l.dir) || std::isnan(l.spd)) continue;
    if (std::find(left_out.begin(), left_out.end(), l.line) != left_out.end()) continue;
    const double d = l.dir * kDegToRad;
    wl.push_back({h_of(l.z), -l.spd * std::sin(d), -l.spd * std::cos(d), l.line});
  }
  std::stable_sort(wl.begin(), wl.end(),
                   [](const WindLevel& a, const WindLevel& b) { return a.h < b.h; });
  return wl;
}

//! The wind grid's columns from the sorted levels: of equal heights the
//! first in the file is kept; one level is doubled 1 m above it (a layer of
//! constant wind). Returns the lines of the levels left out.
std::vector<int> wind_columns(const std::vector<WindLevel>& wl, std::vector<double>& hw,
                              std::vector<double>& u, std::vector<double>& v) {
  std::vector<int> dropped;
  for (const WindLevel& l : wl) {
    if (!hw.empty() && !(l.h > hw.back())) {
      dropped.push_back(l.line);
      continue;
    }
    hw.push_back(l.h);
    u.push_back(l.u);
    v.push_back(l.v);
  }
  if (hw.size() == 1) {
    hw.push_back(hw.front() + 1.0);
    u.push_back(u.front());
    v.push_back(v.front());
  }
  return dropped;
}

}  // namespace

// Geopotential <-> geometric at the station latitude: atmosphere/geopotential.hpp.
double SoundingProfile::H_of(double h_m) const {
  if (std::isnan(lat_deg_)) return geopotential_from_geometric(h_m);
  return geo_.geopotential(h_m);
}

double SoundingProfile::h_of(double H_m) const {
  if (std::isnan(lat_deg_)) return geometric_from_geopotential(H_m);
  return geo_.geometric(H_m);
}

double SoundingProfile::g_of(double h_m) const {
  if (std::isnan(lat_deg_)) return gravity(h_m);
  return geo_.gravity(h_m);
}

SoundingProfile::SoundingProfile(const Sounding& s, AboveTop above_top)
    : source_(s.source),
      station_id_(s.station_id),
      time_unix_(s.time_unix),
      elevation_m_(s.elevation_m),
      lat_deg_(s.lat_deg),
      above_top_(above_top),
      geo_(std::isnan(s.lat_deg) ? 0.0 : s.lat_deg * kDegToRad),
      warnings_(s.warnings) {
  const std::string& file = source_;
  if (std::isnan(lat_deg_)) {
    warnings_.push_back(
        fmt::format("{}: station latitude unknown: geopotential heights converted with the US76 "
                    "mean-radius formula (at 79 N that places 30 km 73 m too high)",
                    file));
  }
  const int first_line = s.levels.empty() ? s.first_line : s.levels.front().line;
  std::vector<Work> w = work_levels(s);

  // 1. Heights from pressure where the height is missing.
  if (const int filled = fill_heights(w); filled > 0) {
    warnings_.push_back(
        fmt::format("{}: {} level(s) without a reported height got one from their pressure "
                    "(log-pressure interpolation between reported heights)",
                    file, filled));
  }
  // 2. Below ground.
  if (!std::isnan(elevation_m_)) {
    const std::vector<int> dropped = drop_below_ground(w, elevation_m_);
    if (!dropped.empty()) {
      warnings_.push_back(
          fmt::format("{}: dropped {} level(s) below the station elevation {:g} m (lines {})", file,
                      dropped.size(), elevation_m_, lines_list(dropped)));
    }
  }
  // 3. Thermodynamic grid.
  std::vector<int> left_out;  // lines of the levels out of order or inconsistent
  const std::vector<const Work*> thermo =
      usable_thermo_levels(w, file, first_line, left_out, warnings_);
  for (const Work* l : thermo) {
    h_.push_back(h_of(l->z));
    T_.push_back(l->T);
    lnp_.push_back(std::log(l->p));
  }
  if (h_.back() < kMinTopGeometric) {
    throw InputError(fmt::format(
        "{}: sounding ends at {:.0f} m ({:g} hPa), below {:.0f} m: too short to fly (expected "
        "data to the stratosphere)",
        where(file, thermo.back()->line), h_.back(), thermo.back()->p / 100.0, kMinTopGeometric));
  }
  dT_ = slopes(h_, T_);
  dlnp_ = slopes(h_, lnp_);
  for (double l : lnp_) p_.push_back(std::exp(l));

  // 4. Wind grid.
  const std::vector<int> wind_dropped = wind_columns(
      sorted_wind_levels(w, left_out, [this](double z) { return h_of(z); }), hw_, u_, v_);
  if (!wind_dropped.empty()) {
    warnings_.push_back(
        fmt::format("{}: dropped {} wind level(s) at a height already given (lines {})", file,
                    wind_dropped.size(), lines_list(wind_dropped)));
  }
  if (hw_.empty()) {
    // Zero wind is not a forecast: the trajectory would be a vertical line.
    throw InputError(fmt::format(
        "{}: sounding {} has no wind (no level with height, direction and speed): unusable for "
        "a trajectory (expected wind levels; use [atmosphere] model = \"us76\" with "
        "wind_east_mps / wind_north_mps for an idealised calm case)",
        where(file, first_line),
        std::isnan(time_unix_) ? std::string("(time unknown)") : iso8601(time_unix_)));
  }
  du_ = slopes(hw_, u_);
  dv_ = slopes(hw_, v_);

  // 5. Extensions.
  above_ = make_extension(H_of(h_.back()), T_.back(), p_.back(), true);
  below_ = make_extension(H_of(h_.front()), T_.front(), p_.front(), false);
}

void SoundingProfile::extend(const Extension& e, double H, double& T, double& p) const {
  // Last node not beyond H in the direction of travel.
  int k = 0;
  if (e.upward) {
    while (k + 1 < e.count && H >= e.nodes[static_cast<std::size_t>(k + 1)].H) ++k;
  } else {
    while (k + 1 < e.count && H <= e.nodes[static_cast<std::size_t>(k + 1)].H) ++k;
  }
  const Extension::Node& n = e.nodes[static_cast<std::size_t>(k)];
  const double dH = H - n.H;
  T = n.T + n.L * dH;
  p = us76_layer_pressure(n.p, n.T, n.L, dH);
}

AirState SoundingProfile::at(double h_m, double /*lat_rad*/, double /*lon_rad*/,
                             double /*t_unix*/) const {
  int thermo = -1, wind = -1;
  return air(h_m, thermo, wind);
}

AirState SoundingProfile::lookup(double h_m, double /*lat_rad*/, double /*lon_rad*/,
                                 double /*t_unix*/, LookupHint& hint, SurfaceState* surface) const {
  if (surface) *surface = SurfaceState{};
  return air(h_m, hint.slot[0], hint.slot[1]);
}

AirState SoundingProfile::air(double h_m, int& thermo_hint, int& wind_hint) const {
  AirState a;
  double T, p;
  double rho_factor = 1.0;
  if (h_m > h_.back() && above_top_ == AboveTop::None) {
    T = T_.back();
    p = p_.back();
    rho_factor = 0.0;
    a.extrapolated = true;
  } else if (h_m > h_.back()) {
    extend(above_, H_of(h_m), T, p);
    a.extrapolated = true;
  } else if (h_m < h_.front()) {
    extend(below_, H_of(h_m), T, p);
    a.extrapolated = true;
  } else {
    const std::size_t i = segment(h_, h_m, thermo_hint);
    const double dh = h_m - h_[i];
    T = T_[i] + dT_[i] * dh;
    // p_i exp(dlnp dh): inside a layer the exponent is small (|ln(p_i+1 /
    // p_i)| <= 0.2 for layers up to ~1.3 km), where the series replaces the
    // library's exp, and the rounding of ln p_i + dlnp dh (~8 ulp of p at
    // ln p ~ 11) is gone.
    p = p_[i] * numerics::exp_near_zero(dlnp_[i] * dh);
  }
  if (h_m >= hw_.back()) {
    a.wind_e = u_.back();
    a.wind_n = v_.back();
    if (h_m > hw_.back()) a.extrapolated = true;
  } else if (h_m <= hw_.front()) {
    a.wind_e = u_.front();
    a.wind_n = v_.front();
    if (h_m < hw_.front()) a.extrapolated = true;
  } else {
    const std::size_t i = segment(hw_, h_m, wind_hint);
    const double dh = h_m - hw_[i];
    a.wind_e = u_[i] + du_[i] * dh;
    a.wind_n = v_[i] + dv_[i] * dh;
  }
  if (above_top_ == AboveTop::None && h_m > h_.back() - kNoAirLayerM && h_m <= h_.back()) {
    const double x = (h_m - (h_.back() - kNoAirLayerM)) / kNoAirLayerM;
    rho_factor = 1.0 - x * x * (3.0 - 2.0 * x);
  }
  a.T = T;
  a.p = p;
  a.rho = rho_factor * p / (kRAir * T);
  a.g = g_of(h_m);
  return a;
}

double SoundingProfile::surface_temperature() const {
  return T_.front();
}
double SoundingProfile::top_m() const {
  return h_.back();
}
double SoundingProfile::bottom_m() const {
  return h_.front();
}
double SoundingProfile::wind_top_m() const {
  return hw_.back();
}
double SoundingProfile::wind_bottom_m() const {
  return hw_.front();
}
double SoundingProfile::surface_elevation_m() const {
  return std::isnan(elevation_m_) ? h_.front() : elevation_m_;
}
double SoundingProfile::time_unix() const {
  return time_unix_;
}
const std::string& SoundingProfile::source() const {
  return source_;
}
const std::string& SoundingProfile::station_id() const {
  return station_id_;
}
const std::vector<std::string>& SoundingProfile::warnings() const {
  return warnings_;
}

std::string SoundingProfile::describe() const {
  return fmt::format("sounding {} {} from {} ({} levels, T/p to {:.0f} m, wind to {:.0f} m)",
                     station_id_.empty() ? "(station unknown)" : station_id_,
                     std::isnan(time_unix_) ? std::string("(time unknown)") : iso8601(time_unix_),
                     source_, h_.size(), h_.back(), hw_.back());
}

}  // namespace sabat::atmosphere
