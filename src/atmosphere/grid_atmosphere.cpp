// Gridded atmosphere: GridAtmosphere, the interpolation of one member of a
// GridDataset in space and time. See include/sabat/atmosphere/grid.hpp and
// docs/gridded-weather.md.
#include "sabat/atmosphere/grid.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "grid_builder.hpp"
#include "sabat/atmosphere/geopotential.hpp"
#include "sabat/atmosphere/us76.hpp"
#include "sabat/core/constants.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"

namespace sabat::atmosphere {

namespace c = sabat::constants;

// ---------------------------------------------------------------------------
// GridAtmosphere.

namespace {

//! USSA-1976-shaped hydrostatic continuation from an anchor (H0 [m'], T0, p0)
//! to H [m'] (the rule of SoundingProfile's extension, profile.hpp), no allocation.
void extend_us76(double H0, double T0, double p0, double H, double& T, double& p) {
  double Hc = H0, Tc = T0, pc = p0;
  if (H >= H0) {
    for (double nb : kUs76BaseH) {
      if (nb <= Hc) continue;
      if (nb >= H) break;
      const double L = us76_lapse_rate(Hc);
      pc = us76_layer_pressure(pc, Tc, L, nb - Hc);
      Tc += L * (nb - Hc);
      Hc = nb;
    }
    const double L = us76_lapse_rate(Hc);
    T = Tc + L * (H - Hc);
    p = us76_layer_pressure(pc, Tc, L, H - Hc);
  } else {
    for (auto it = kUs76BaseH.rbegin(); it != kUs76BaseH.rend(); ++it) {
      const double nb = *it;
      if (nb >= Hc) continue;
      if (nb <= H) break;
      const double L = us76_lapse_rate(Hc - 1e-6);
      pc = us76_layer_pressure(pc, Tc, L, nb - Hc);
      Tc += L * (nb - Hc);
      Hc = nb;
    }
    const double L = us76_lapse_rate(Hc - 1e-6);
    T = Tc + L * (H - Hc);
    p = us76_layer_pressure(pc, Tc, L, H - Hc);
  }
}

//! T, ln p, u, v of one column at geometric height h, clamped to the
//! column's data: above its top slot (below its bottom slot) the values of
//! that slot, hc its height and clamped = true (ex too when strictly
//! outside); inside, hc = h. hint: the layer of the previous lookup (the
//! search starts there; updated), or null.
// The surface fields' weighted sum over a stencil's corners, one corner at
// a time (air() and ground() add the same corners in the same order).
struct SurfaceSum {
  double z = 0.0, Tg = 0.0, olr = 0.0, alb = 0.0;
  void add(double w, const GridSurface& sf) {
    z += w * sf.orog;
    Tg += w * sf.T_ground;
    olr += w * sf.olr;
    alb += w * sf.albedo;
  }
  SurfaceState state() const {
    SurfaceState r;
    r.ground_m = z;
    r.T_ground = Tg;
    r.olr = olr;
    r.albedo = alb;
    return r;
  }
};

inline void eval_column(const float* col, const GridSurface& sf, const double* lnp_slot, int slots,
                        double h, double& T, double& lnp, double& u, double& v, double& hc,
                        bool& clamped, bool& ex, int* hint) {
  int lo = static_cast<int>(sf.start);
  const int bottom = lo;
  int hi = slots - 1;
  // The surface slot's ln p is the column's own (float); a level's is exact.
  const bool surface_slot = !std::isnan(sf.lnp0);
  auto lnp_of = [&](int s) {
    return s == bottom && surface_slot ? static_cast<double>(sf.lnp0) : lnp_slot[s];
  };
  if (h >= col[4 * hi] || h <= col[4 * lo]) {
    const int e = h >= col[4 * hi] ? hi : lo;
    const float* a = col + 4 * e;
    T = a[1];
    lnp = lnp_of(e);
    u = a[2];
    v = a[3];
    hc = a[0];
    if (h != hc) {
      clamped = true;
      ex = true;
    }
    return;
  }
  // Here col[lo] < h < col[hi]: the layer is the one k with col[k] <= h <
  // col[k + 1] (heights increase), found by a walk from the hint (which
  // stops inside [lo, hi - 1]) or by bisection: the same k either way.
  if (hint && *hint >= lo && *hint < hi) {
    int k = *hint;
    if (col[4 * k] <= h) {
      while (col[4 * (k + 1)] <= h) ++k;
    } else {
      while (col[4 * k] > h) --k;
    }
    lo = k;
    hi = k + 1;
  } else {
    while (hi - lo > 1) {
      const int mid = (lo + hi) / 2;
      if (col[4 * mid] <= h)
        lo = mid;
      else
        hi = mid;
    }
  }
  if (hint) *hint = lo;
  const float* a = col + 4 * lo;
  const float* b = col + 4 * hi;
  const double s = (h - a[0]) / (static_cast<double>(b[0]) - a[0]);
  T = a[1] + s * (static_cast<double>(b[1]) - a[1]);
  const double l0 = lnp_of(lo);
  lnp = l0 + s * (lnp_of(hi) - l0);
  u = a[2] + s * (static_cast<double>(b[2]) - a[2]);
  v = a[3] + s * (static_cast<double>(b[3]) - a[3]);
  hc = h;
}

}  // namespace

GridAtmosphere::GridAtmosphere(std::shared_ptr<const GridDataset> data, int member_number,
                               double ref_lat_deg, double ref_lon_deg, double t_launch_unix,
                               double max_time_offset_s, AboveTop above_top)
    : data_(std::move(data)),
      member_number_(member_number),
      ref_lat_(ref_lat_deg * c::kDegToRad),
      ref_lon_(ref_lon_deg * c::kDegToRad),
      ref_t_(t_launch_unix),
      above_top_(above_top) {
  const GridDataset& d = *data_;
  std::string src = d.files().empty() ? std::string() : d.files().front();
  if (d.files().size() > 1) src += fmt::format(" and {} more", d.files().size() - 1);
  m_ = d.member_index(member_number);
  if (m_ < 0) {
    std::string have;
    for (int x : d.members()) have += fmt::format("{}{}", have.empty() ? "" : ", ", x);
    throw InputError(
        fmt::format("{}: member {} is not in the data (members: {})", src, member_number, have));
  }
  const auto& ts = d.times_unix();
  // The valid times the flight interpolates between: the run of times around
  // the one nearest the launch whose consecutive gaps are at most a day
  // (kMaxTimeGap_s). A dataset of disjoint dates (15 December of several
  // years) is never blended across its gaps: each date is held alone.
  std::size_t kn = 0;
  for (std::size_t k = 1; k < ts.size(); ++k)
    if (std::abs(ts[k] - t_launch_unix) < std::abs(ts[kn] - t_launch_unix)) kn = k;
  {
    std::size_t lo = kn, hi = kn;
    while (lo > 0 && ts[lo] - ts[lo - 1] <= kMaxTimeGap_s) --lo;
    while (hi + 1 < ts.size() && ts[hi + 1] - ts[hi] <= kMaxTimeGap_s) ++hi;
    k_lo_ = static_cast<int>(lo);
    k_hi_ = static_cast<int>(hi);
  }
  if (t_launch_unix < ts[static_cast<std::size_t>(k_lo_)] - max_time_offset_s ||
      t_launch_unix > ts[static_cast<std::size_t>(k_hi_)] + max_time_offset_s) {
    const std::string span =
        ts.size() == 1 ? fmt::format("the only valid time {}", iso8601(ts.front()))
                       : fmt::format("{} valid times {} .. {}, the nearest {}", ts.size(),
                                     iso8601(ts.front()), iso8601(ts.back()), iso8601(ts[kn]));
    throw InputError(
        fmt::format("{}: launch time {} is outside the data: {} (max_time_offset_h = {:g})", src,
                    iso8601(t_launch_unix), span, max_time_offset_s / 3600.0));
  }
  const GridGeometry& g = d.geometry();
  const double lat_deg = ref_lat_deg;
  const double lat_n = g.lat0 + (g.nlat - 1) * g.dlat;
  if (!g.periodic || lat_deg < g.lat0 - 1e-9 || lat_deg > lat_n + 1e-9) {
    const Stencil s = stencil(ref_lat_, ref_lon_, ref_t_);
    if (s.outside)
      throw InputError(fmt::format(
          "{}: the launch site ({:g}, {:g}) is outside the grid (latitudes {:g} .. {:g}, "
          "longitudes {:g} .. {:g})",
          src, ref_lat_deg, ref_lon_deg, g.lat0, lat_n, g.lon0, g.lon0 + (g.nlon - 1) * g.dlon));
  }
  const SurfaceState s = surface_at(ref_lat_, ref_lon_, ref_t_);
  // Reference values: ground temperature (else the bottom slot's T) and top.
  const Stencil st = stencil(ref_lat_, ref_lon_, ref_t_);
  LookupHint pins;
  const Planes f = planes(st, pins);
  const std::size_t nlon = static_cast<std::size_t>(g.nlon);
  double T_bot = 0.0, h_top = 0.0;
  for (int kt = 0; kt < 2; ++kt)
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        const double w =
            (kt ? st.wt : 1.0 - st.wt) * (a ? st.wy : 1.0 - st.wy) * (b ? st.wx : 1.0 - st.wx);
        const std::size_t q =
            static_cast<std::size_t>(st.j[a]) * nlon + static_cast<std::size_t>(st.i[b]);
        const float* col = f.cols[kt] + 4 * static_cast<std::size_t>(d.slots()) * q;
        const GridSurface& sf = f.sfc[kt][q];
        T_bot += w * col[4 * static_cast<int>(sf.start) + 1];
        h_top += w * col[4 * (d.slots() - 1)];
      }
  T_ground_ref_ = std::isfinite(s.T_ground) ? s.T_ground : T_bot;
  top_ref_ = h_top;
}

GridAtmosphere::Stencil GridAtmosphere::stencil(double lat_rad, double lon_rad,
                                                double t_unix) const {
  const GridDataset& d = *data_;
  const GridGeometry& g = d.geometry();
  // A NaN or infinite position or time has no grid cell: every index below
  // would be a cast of NaN. The flight ends as a numerical failure.
  if (!(std::isfinite(lat_rad) && std::isfinite(lon_rad) && std::isfinite(t_unix)))
    throw NumericalError(fmt::format(
        "non-finite state handed to the gridded atmosphere (latitude {} rad, longitude {} rad, "
        "time {} s)",
        lat_rad, lon_rad, t_unix));
  Stencil s{};
  s.outside = false;
  double y = (lat_rad * c::kRadToDeg - g.lat0) / g.dlat;
  const double ymax = g.nlat - 1;
  if (y < 0.0) {
    s.outside = y < -1e-9;
    y = 0.0;
  } else if (y > ymax) {
    s.outside = y > ymax + 1e-9;
    y = ymax;
  }
  const int j = std::min(static_cast<int>(y), g.nlat - 2);
  s.j[0] = j;
  s.j[1] = j + 1;
  s.wy = y - j;
  double x = wrap360(lon_rad * c::kRadToDeg - g.lon0) / g.dlon;
  if (g.periodic) {
    double fl = std::floor(x);
    int i = static_cast<int>(fl);
    if (i >= g.nlon) i -= g.nlon;
    s.i[0] = i;
    s.i[1] = (i + 1) % g.nlon;
    s.wx = x - fl;
  } else {
    const double xmax = g.nlon - 1;
    if (x > xmax) {
      const double east = x - xmax, west = 360.0 / g.dlon - x;
      x = west < east ? 0.0 : xmax;
      s.outside = std::min(east, west) > 1e-9;
    }
    const int i = std::min(static_cast<int>(x), g.nlon - 2);
    s.i[0] = i;
    s.i[1] = i + 1;
    s.wx = x - i;
  }
  const auto& ts = d.times_unix();
  if (k_lo_ == k_hi_ || t_unix <= ts[static_cast<std::size_t>(k_lo_)]) {
    s.k[0] = s.k[1] = k_lo_;
    s.wt = 0.0;
  } else if (t_unix >= ts[static_cast<std::size_t>(k_hi_)]) {
    s.k[0] = s.k[1] = k_hi_;
    s.wt = 0.0;
  } else {
    const int k =
        static_cast<int>(std::upper_bound(ts.begin() + k_lo_, ts.begin() + k_hi_ + 1, t_unix) -
                         ts.begin()) -
        1;
    s.k[0] = k;
    s.k[1] = k + 1;
    s.wt = (t_unix - ts[static_cast<std::size_t>(k)]) /
           (ts[static_cast<std::size_t>(k + 1)] - ts[static_cast<std::size_t>(k)]);
  }
  return s;
}

GridAtmosphere::Planes GridAtmosphere::planes(const Stencil& s, LookupHint& pins) const {
  const GridDataset& d = *data_;
  Planes f{};
  if (!d.windowed()) {
    for (int kt = 0; kt < 2; ++kt) {
      f.cols[kt] = d.columns_of(m_, s.k[kt]);
      f.sfc[kt] = d.surfaces_of(m_, s.k[kt]);
    }
    return f;
  }
  // The sliding window: the flight holds the slabs of its two valid times
  // and acquires (a lock, and a load when not resident) only when it moves
  // on to another one.
  if (pins.pin_owner != &d) {
    pins.pin = {};
    pins.pin_key = {-1, -1};
    pins.pin_owner = &d;
  }
  const long long nt = static_cast<long long>(d.times_unix().size());
  const long long want[2] = {m_ * nt + s.k[0], m_ * nt + s.k[1]};
  const int n = s.k[1] == s.k[0] ? 1 : 2;
  const GridSlab* slab[2] = {nullptr, nullptr};
  for (int kt = 0; kt < n; ++kt) {
    for (int q = 0; q < 2; ++q)
      if (pins.pin_key[static_cast<std::size_t>(q)] == want[kt])
        slab[kt] = static_cast<const GridSlab*>(pins.pin[static_cast<std::size_t>(q)].get());
    if (slab[kt]) continue;
    // Replace the pin the other valid time does not use.
    const std::size_t q = pins.pin_key[0] == want[1 - kt] && n == 2 ? 1 : 0;
    pins.pin[q].reset();  // first let go of it, so that the window may drop it
    pins.pin_key[q] = -1;
    auto sp = d.slab(m_, s.k[kt]);
    slab[kt] = sp.get();
    pins.pin[q] = std::move(sp);
    pins.pin_key[q] = want[kt];
  }
  if (n == 1) slab[1] = slab[0];
  for (int kt = 0; kt < 2; ++kt) {
    f.cols[kt] = slab[kt]->cols.data();
    f.sfc[kt] = slab[kt]->sfc.data();
  }
  return f;
}

AirState GridAtmosphere::at(double h_m, double lat_rad, double lon_rad, double t_unix) const {
  const Stencil s = stencil(lat_rad, lon_rad, t_unix);
  LookupHint pins;
  return air(s, planes(s, pins), h_m, nullptr, nullptr);
}

SurfaceState GridAtmosphere::surface_at(double lat_rad, double lon_rad, double t_unix) const {
  const Stencil s = stencil(lat_rad, lon_rad, t_unix);
  LookupHint pins;
  return ground(s, planes(s, pins));
}

AirState GridAtmosphere::lookup(double h_m, double lat_rad, double lon_rad, double t_unix,
                                LookupHint& hint, SurfaceState* surface) const {
  const Stencil s = stencil(lat_rad, lon_rad, t_unix);
  return air(s, planes(s, hint), h_m, hint.slot.data(), surface);
}

// Long function: the interpolation, the surface fields and the gradients over the same corners and
// weights in one loop (bitwise equal sums to ground())
AirState GridAtmosphere::air(const Stencil& s, const Planes& f, double h_m, int* hint,
                             SurfaceState* surface) const {
  const GridDataset& d = *data_;
  const std::size_t nlon = static_cast<std::size_t>(d.geometry().nlon);
  const std::size_t slot4 = 4 * static_cast<std::size_t>(d.slots());
  auto cell = [&](int a, int b) {
    return static_cast<std::size_t>(s.j[a]) * nlon + static_cast<std::size_t>(s.i[b]);
  };
  bool ex = s.outside, clamped = false;
  double T = 0.0, lnp = 0.0, u = 0.0, v = 0.0, h_anchor = 0.0;
  const int nt = s.wt > 0.0 ? 2 : 1;
  // Without air above the top: the top interpolated here, T and p held at
  // it above, the density tapered to zero below it (as SoundingProfile).
  double h_eval = h_m, rho_factor = 1.0;
  if (above_top_ == AboveTop::None) {
    double h_top = 0.0;
    for (int kt = 0; kt < nt; ++kt) {
      const double wk = nt == 1 ? 1.0 : (kt ? s.wt : 1.0 - s.wt);
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b)
          h_top += wk * (a ? s.wy : 1.0 - s.wy) * (b ? s.wx : 1.0 - s.wx) *
                   (f.cols[kt] + slot4 * cell(a, b))[4 * (d.slots() - 1)];
    }
    if (h_m > h_top) {
      h_eval = h_top;
      rho_factor = 0.0;
    } else if (h_m > h_top - kNoAirLayerM) {
      const double x = (h_m - (h_top - kNoAirLayerM)) / kNoAirLayerM;
      rho_factor = 1.0 - x * x * (3.0 - 2.0 * x);
    }
  }
  // The surface fields, when asked for, over the same corners with the same
  // weights in the same order as ground() (the same sums, bit for bit).
  SurfaceSum sfc;
  // The gradients of u, v and ln p from the derivatives of the same weights
  // (d/dt of the time weights, d/dy and d/dx of the bilinear ones, per grid
  // step), over the same corners: no further column is evaluated. A corner
  // whose weight is exactly zero (a point on a grid line or valid time) is
  // skipped as before, and its one-sided share of the gradient with it.
  const double dk_dt = nt == 1 ? 0.0
                               : 1.0 / (d.times_unix()[static_cast<std::size_t>(s.k[1])] -
                                        d.times_unix()[static_cast<std::size_t>(s.k[0])]);
  double u_t = 0.0, v_t = 0.0, l_t = 0.0, u_y = 0.0, v_y = 0.0, l_y = 0.0, u_x = 0.0, v_x = 0.0,
         l_x = 0.0;
  for (int kt = 0; kt < nt; ++kt) {
    const double wk = nt == 1 ? 1.0 : (kt ? s.wt : 1.0 - s.wt);
    const double dk = kt ? dk_dt : -dk_dt;
    for (int a = 0; a < 2; ++a) {
      const double wya = a ? s.wy : 1.0 - s.wy;
      const double wa = wk * wya;
      if (wa == 0.0) continue;
      const double sa = a ? wk : -wk;
      for (int b = 0; b < 2; ++b) {
        const double wxb = b ? s.wx : 1.0 - s.wx;
        const double w = wa * wxb;
        if (w == 0.0) continue;
        const GridSurface& sf = f.sfc[kt][cell(a, b)];
        double Tc, lc, uc, vc, hc;
        eval_column(f.cols[kt] + slot4 * cell(a, b), sf, d.level_lnp(), d.slots(), h_eval, Tc, lc,
                    uc, vc, hc, clamped, ex, hint ? hint + (4 * kt + 2 * a + b) : nullptr);
        T += w * Tc;
        lnp += w * lc;
        u += w * uc;
        v += w * vc;
        h_anchor += w * hc;
        if (surface) sfc.add(w, sf);
        const double w_t = dk * wya * wxb, w_y = sa * wxb, w_x = b ? wa : -wa;
        u_t += w_t * uc;
        v_t += w_t * vc;
        l_t += w_t * lc;
        u_y += w_y * uc;
        v_y += w_y * vc;
        l_y += w_y * lc;
        u_x += w_x * uc;
        v_x += w_x * vc;
        l_x += w_x * lc;
      }
    }
  }
  if (surface) *surface = sfc.state();
  AirState r;
  if (clamped) {
    // Some column ended below h (or began above it): the blend is the air
    // at h_anchor, from which one USSA-1976-shaped extension reaches h.
    extend_us76(geopotential_from_geometric(h_anchor), T, std::exp(lnp),
                geopotential_from_geometric(h_eval), r.T, r.p);
  } else {
    r.T = T;
    r.p = std::exp(lnp);
  }
  r.rho = rho_factor * r.p / (c::kRAir * r.T);
  r.g = gravity(h_m);
  r.wind_e = u;
  r.wind_n = v;
  // Per grid step -> per radian (d ln p -> dp with the pressure returned;
  // where a column was cut, the gradient of the blend at its anchor). Outside
  // the grid the edge's fields are held: no horizontal change there.
  r.dwind_e_dt = u_t;
  r.dwind_n_dt = v_t;
  r.dp_dt = r.p * l_t;
  if (!s.outside) {
    const GridGeometry& gg = d.geometry();
    const double per_lat = 1.0 / (gg.dlat * c::kDegToRad), per_lon = 1.0 / (gg.dlon * c::kDegToRad);
    r.dwind_e_dlat = u_y * per_lat;
    r.dwind_n_dlat = v_y * per_lat;
    r.dp_dlat = r.p * l_y * per_lat;
    r.dwind_e_dlon = u_x * per_lon;
    r.dwind_n_dlon = v_x * per_lon;
    r.dp_dlon = r.p * l_x * per_lon;
  }
  r.extrapolated = ex || h_m > h_eval;
  r.outside_grid = s.outside;
  return r;
}

SurfaceState GridAtmosphere::ground(const Stencil& s, const Planes& f) const {
  const std::size_t nlon = static_cast<std::size_t>(data_->geometry().nlon);
  SurfaceSum sum;
  const int nt = s.wt > 0.0 ? 2 : 1;
  for (int kt = 0; kt < nt; ++kt) {
    const double wk = nt == 1 ? 1.0 : (kt ? s.wt : 1.0 - s.wt);
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        const double w = wk * (a ? s.wy : 1.0 - s.wy) * (b ? s.wx : 1.0 - s.wx);
        const GridSurface& sf =
            f.sfc[kt][static_cast<std::size_t>(s.j[a]) * nlon + static_cast<std::size_t>(s.i[b])];
        // 0 * NaN is NaN: a missing corner makes the value unknown (fallback).
        if (w == 0.0) continue;
        sum.add(w, sf);
      }
  }
  return sum.state();
}

double GridAtmosphere::surface_temperature() const {
  return T_ground_ref_;
}

double GridAtmosphere::top_m() const {
  return top_ref_;
}

std::string GridAtmosphere::describe() const {
  return fmt::format("member {} of the {}", member_number_, data_->describe());
}

}  // namespace sabat::atmosphere
