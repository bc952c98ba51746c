#include "sabat/physics/thermal.hpp"

#include <algorithm>
#include <cmath>

#include "sabat/core/constants.hpp"
#include "sabat/numerics/cbrt.hpp"
#include "sabat/physics/properties.hpp"

namespace sabat::physics {

namespace {

using constants::kEarthRadiusMean;
using constants::kStefanBoltzmann;

// nusselt_internal's turbulent term 0.325 Ra^(1/3), and the Rayleigh number
// above which it is the larger.
constexpr double kNusseltInternalTurbulent = 0.325;
constexpr double kNusseltInternalTurbulentOnly = 1e9;

// Farley's air mass of the path from pressure ratio p/p0 out to space at
// elevation sin_el (valid for sin_el >= 0; sqrt(1229) = 35.1 at the horizon).
double half_path_air_mass(double p_ratio, double sin_el) {
  const double x = 614.0 * sin_el;
  return p_ratio * (std::sqrt(1229.0 + x * x) - x);
}

double t4(double T) {
  const double t2 = T * T;
  return t2 * t2;
}

}  // namespace

double air_mass(double p_ratio, double sin_el) {
  return half_path_air_mass(p_ratio, sin_el);
}

double transmittance(double p_ratio, double sin_el) {
  const double am = half_path_air_mass(p_ratio, sin_el);
  return 0.5 * (std::exp(-0.65 * am) + std::exp(-0.095 * am));
}

namespace {
double earth_ir_up_with(const ThermalParams& p, double olr, double p_ratio, double T_ground) {
  const double ground = p.eps_ground * kStefanBoltzmann * t4(T_ground);
  const double w = std::clamp(p_ratio, 0.0, 1.0);
  return olr + (ground - olr) * w;
}
}  // namespace

double olr_from(const ThermalParams& p, double T_ground) {
  return std::isnan(p.olr) ? p.olr_a + p.olr_b * (T_ground - constants::kCelsiusToKelvin) : p.olr;
}

double albedo_from(const ThermalParams& p, double T_ground) {
  if (!std::isnan(p.albedo)) return p.albedo;
  const double w =
      p.albedo_ramp_K > 0.0
          ? std::clamp((p.albedo_ice_T + p.albedo_ramp_K - T_ground) / (2.0 * p.albedo_ramp_K), 0.0,
                       1.0)
          : (T_ground <= p.albedo_ice_T ? 1.0 : 0.0);
  return p.albedo_ice_free + (p.albedo_ice - p.albedo_ice_free) * w;
}

double sky_ir(const ThermalParams& p, double h_m, double p_air) {
  const double floor = p.sky_ir_min * std::min(p_air / p.sky_ir_p_min, 1.0);
  return std::max(p.sky_ir_q0 - p.sky_ir_slope * std::max(h_m, 0.0), floor);
}

double earth_ir_up(const ThermalParams& p, double p_ratio, double T_ground) {
  return earth_ir_up_with(p, olr_from(p, T_ground), p_ratio, T_ground);
}

double earth_view_factor(double h_m) {
  const double x = kEarthRadiusMean / (kEarthRadiusMean + std::max(h_m, 0.0));
  return 0.5 * (1.0 - std::sqrt(1.0 - x * x));
}

double alpha_eff(const ThermalParams& p) {
  const double r = std::isnan(p.refl_vis) ? 1.0 - p.alpha - p.tau_vis : p.refl_vis;
  return p.alpha * (1.0 + p.tau_vis / (1.0 - r));
}

double eps_eff(const ThermalParams& p) {
  const double r = std::isnan(p.refl_ir) ? 1.0 - p.eps - p.tau_ir : p.refl_ir;
  return p.eps * (1.0 + p.tau_ir / (1.0 - r));
}

double nusselt_external_free(double Ra) {
  if (!(Ra > 0.0)) return 2.0;
  // Which term is the larger is known away from their crossing (Ra = 5.6e8):
  // below 1e8 the first (62 against 52.5 at 1e8), above 1e10 the second
  // (251 against 191.7), each growing apart from there; the other is not
  // computed (the same result).
  const auto laminar = [Ra] { return 2.0 + 0.6 * std::sqrt(std::sqrt(Ra)); };
  const auto turbulent = [Ra] { return 0.1 * std::exp(0.34 * std::log(Ra)); };
  if (Ra < 1e8) return laminar();
  if (Ra > 1e10) return turbulent();
  return std::max(laminar(), turbulent());
}

double nusselt_external_forced(double Re, double Pr) {
  double nu = 2.0 + 0.47 * std::sqrt(std::max(Re, 0.0));
  // 0.0262 Re^0.8 - 615 < 0 for Re < 2.94e5: skip the pow there.
  if (Re > 2.5e5) nu = std::max(nu, 0.0262 * std::exp(0.8 * std::log(Re)) - 615.0);
  return numerics::cbrt(Pr) * nu;
}

double nusselt_internal(double Ra) {
  if (!(Ra > 0.0)) return 5.0;
  // Above Ra = 1e9 the second term is the larger (they cross at 1.3e8; 325
  // against 271.7 at 1e9, and Ra^(1/3) grows faster than Ra^(1/4)), so the
  // first, two square roots on the float's every evaluation, is not
  // computed there (the same result).
  const double turbulent = kNusseltInternalTurbulent * numerics::cbrt(Ra);
  if (Ra > kNusseltInternalTurbulentOnly) return turbulent;
  return std::max(2.5 * (2.0 + 0.6 * std::sqrt(std::sqrt(Ra))), turbulent);
}

// Long function: the heat balance's terms (physics.md §5) in one body on the hot path.
ThermalFluxes thermal_fluxes(const ThermalParams& p, const ThermalInputs& in) {
  ThermalFluxes f;
  if (!p.enabled) return f;

  const double a_eff = alpha_eff(p);
  const double e_eff = eps_eff(p);
  const double p_ratio = in.p_air / constants::kP0;
  const double h = std::max(in.h, 0.0);
  const double sin_dip = std::isnan(in.sin_dip) ? sin_horizon_dip(in.h) : in.sin_dip;
  const double vf = 0.5 * (1.0 - sin_dip);

  // Sun, albedo and diffuse light, while the Sun is above the horizon dip.
  if (in.sin_el > -sin_dip) {
    const double i_sun0 = p.I0 * in.distance_factor;
    double am;
    if (in.sin_el >= 0.0) {
      am = half_path_air_mass(p_ratio, in.sin_el);
    } else {
      // Below the astronomical horizon the ray dips to a tangent height h_t
      // and climbs out again: AM = 2 AM(h_t, 0) - AM(h, |sin el|), with the
      // pressure at h_t from the local scale height R_air T / g. Continuous at
      // sin el = 0; at the dip (h_t = 0) tau < 1e-2, so the Sun fades out
      // instead of switching off.
      const double cos_el = std::sqrt(1.0 - in.sin_el * in.sin_el);
      const double drop = (kEarthRadiusMean + h) * (1.0 - cos_el);  // h - h_t [m]
      const double scale_height = constants::kRAir * in.T_air / in.g;
      const double p_t_ratio = p_ratio * std::exp(drop / scale_height);
      am = 2.0 * half_path_air_mass(p_t_ratio, 0.0) - half_path_air_mass(p_ratio, -in.sin_el);
    }
    const double tau = 0.5 * (std::exp(-0.65 * am) + std::exp(-0.095 * am));
    const double beam = tau * i_sun0;
    const double s_pos = std::max(in.sin_el, 0.0);
    const double albedo = std::isnan(in.albedo) ? albedo_from(p, in.T_ground) : in.albedo;
    const double q_alb = albedo * beam * s_pos;
    const double q_diff = p.diffuse_fraction * i_sun0 * s_pos * (1.0 - tau);
    // The spheroid seen from the Sun (geometry.hpp): one square root.
    const double s2 = in.sin_el * in.sin_el;
    const double a_sun = in.A_top * std::sqrt(s2 + in.aspect_sq * (1.0 - s2));
    f.q_sun = a_eff * a_sun * beam;
    f.q_albedo = a_eff * in.S * vf * q_alb;
    f.q_diffuse = a_eff * in.S * (1.0 - vf) * q_diff;
  }

  // Infrared.
  // The OLR under the balloon where the weather gives one (gridded weather),
  // else the configured one, else from the surface temperature.
  const double olr = std::isnan(in.olr) ? olr_from(p, in.T_ground) : in.olr;
  const double q_ire = earth_ir_up_with(p, olr, p_ratio, in.T_ground);
  const double q_irs = sky_ir(p, h, in.p_air);
  f.q_ir_earth = e_eff * in.S * vf * q_ire;
  f.q_ir_sky = e_eff * in.S * (1.0 - vf) * q_irs;
  f.q_emit = e_eff * in.S * kStefanBoltzmann * t4(in.T_film);

  // The Rayleigh numbers are written as (g |dT| Pr / (T nu^2)) d^3 (why:
  // docs/performance.md, "Numerics"). 1/d once for both coefficients.
  const double d3 = in.d * in.d * in.d;
  const double inv_d = 1.0 / in.d;

  // External convection (air at T_air).
  {
    const double dT = in.T_film - in.T_air;
    const double nu_kin = in.mu_air / in.rho_air;
    const double pr = in.mu_air * constants::kCpAir / in.k_air;
    const double ra = in.g * std::abs(dT) * pr / (in.T_air * (nu_kin * nu_kin)) * d3;
    const double re = in.u_rel * in.d / nu_kin;
    const double nu = std::max(nusselt_external_free(ra), nusselt_external_forced(re, pr));
    f.h_ext = nu * in.k_air * inv_d;
    f.q_ext_conv = f.h_ext * in.S * dT;
  }

  // Internal convection (helium at T_gas, p_gas = p_air).
  {
    const double dT = in.T_film - in.T_gas;
    const TransportProperties he = helium_properties(in.T_gas);
    const double rho_he = in.p_air / (constants::kRHelium * in.T_gas);
    const double nu_kin = he.mu / rho_he;
    const double pr = he.mu * constants::kCpHelium / he.k;
    const double ra_per_d3 = in.g * std::abs(dT) * pr / (in.T_gas * (nu_kin * nu_kin));
    const double ra = ra_per_d3 * d3;
    // Where the turbulent term alone holds (nusselt_internal), Nu k / d =
    // 0.325 (ra_per_d3 d^3)^(1/3) k / d = 0.325 ra_per_d3^(1/3) k: the size
    // cancels.
    f.h_int = ra > kNusseltInternalTurbulentOnly
                  ? kNusseltInternalTurbulent * numerics::cbrt(ra_per_d3) * he.k
                  : nusselt_internal(ra) * he.k * inv_d;
    f.q_int_conv = f.h_int * in.S * dT;
  }
  return f;
}

}  // namespace sabat::physics
