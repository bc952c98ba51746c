#include "sabat/physics/drag.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace sabat::physics {

DragModel parse_drag_model(std::string_view s) {
  if (const auto m = parse_enum(kDragModels, s)) return *m;
  throw std::invalid_argument("drag model '" + std::string(s) + "': " + enum_expected(kDragModels));
}

std::string_view to_string(DragModel m) {
  return enum_name(kDragModels, m);
}

namespace {

// Eq. 3 rewritten so that the per-call work is one division per speed:
//   C_d = 0.2 K_CD sqrt(g d) / u (k1 mu / (rho u d) + k2 rho u d / mu) A_top / A_top0^1.5
//       = P / u^2 + Q,  P = pre k1 mu^2 i,  Q = pre k2 (rho d)^2 i,
// pre = 0.2 K_CD sqrt(g d) A_top / A_top0^1.5, i = 1 / (rho d mu) (rho d / mu
// is the Reynolds number per unit speed): one division for both. The same
// terms as Eq. 3, rounded differently (a few ulp); the per-axis model's
// three speeds share P and Q.
struct Eq3 {
  double P, Q, u_floor;
  double operator()(double u) const {
    const double ue = std::max(u, u_floor);
    return P * (1.0 / (ue * ue)) + Q;
  }
};

Eq3 make_eq3(const DragParams& p, double rho_air, double mu_air, double g, double A_top,
             double A_top0, double d) {
  const double pre = 0.2 * p.K_CD * std::sqrt(g * d) * A_top / (A_top0 * std::sqrt(A_top0));
  const double rd = rho_air * d;
  const double i = 1.0 / (rd * mu_air);
  return {pre * p.k1 * (mu_air * mu_air) * i, pre * p.k2 * (rd * rd) * i, p.u_floor};
}

}  // namespace

double variable_cd(const DragParams& p, double u, double rho_air, double mu_air, double g,
                   double A_top, double A_top0, double d) {
  return make_eq3(p, rho_air, mu_air, g, A_top, A_top0, d)(u);
}

double model_cd(const DragParams& p, double u, double rho_air, double mu_air, double g,
                double A_top, double A_top0, double d) {
  if (p.model == DragModel::Constant) return p.cd_constant;
  const double cd = variable_cd(p, u, rho_air, mu_air, g, A_top, A_top0, d);
  return p.model == DragModel::Variable ? cd : std::min(cd, p.cd_max);
}

DragResult drag_force(const DragParams& p, const Eigen::Vector3d& v_rel_enu, double rho_air,
                      double mu_air, double g, double A_top, double A_top0, double d) {
  // No air, no drag (the "none" atmosphere above a sounding's top); Eq. 3
  // would otherwise give 0 * infinity.
  if (!(rho_air > 0.0)) return {Eigen::Vector3d::Zero(), 0.0};
  const double half_rho_a = 0.5 * rho_air * A_top;
  if (p.model == DragModel::PerAxis) {
    const Eq3 eq3 = make_eq3(p, rho_air, mu_air, g, A_top, A_top0, d);
    DragResult r{Eigen::Vector3d::Zero(), 0.0};
    for (int i = 0; i < 3; ++i) {
      const double vi = v_rel_enu[i];
      const double cd = std::min(eq3(std::abs(vi)), p.cd_max);
      r.force_enu[i] = -half_rho_a * cd * std::abs(vi) * vi;
      if (i == 2) r.cd = cd;
    }
    return r;
  }
  const double u = v_rel_enu.norm();
  double cd = p.cd_constant;
  if (p.model != DragModel::Constant) {
    cd = make_eq3(p, rho_air, mu_air, g, A_top, A_top0, d)(u);
    if (p.model == DragModel::VariableSaturating) cd = std::min(cd, p.cd_max);
  }
  // |D| = 1/2 rho u^2 A C_d along -v_rel/u, i.e. -1/2 rho A C_d u v_rel.
  const Eigen::Vector3d f = (-half_rho_a * cd * u) * v_rel_enu;
  return {f, cd};
}

LaunchDrag launch_drag(const DragParams& p, double lift_N, double rho_air, double mu_air, double g,
                       double A_top, double d) {
  auto drag = [&](double u) {
    return 0.5 * rho_air * u * u * A_top * model_cd(p, u, rho_air, mu_air, g, A_top, A_top, d);
  };
  double lo = 0.0, hi = 1000.0;
  if (drag(hi) < lift_N) return {hi, model_cd(p, hi, rho_air, mu_air, g, A_top, A_top, d)};
  for (int k = 0; k < 200 && hi - lo > 1e-9 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    (drag(mid) < lift_N ? lo : hi) = mid;
  }
  const double u = 0.5 * (lo + hi);
  return {u, model_cd(p, u, rho_air, mu_air, g, A_top, A_top, d)};
}

}  // namespace sabat::physics
