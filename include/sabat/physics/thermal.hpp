#pragma once
// Heat exchange of the balloon film and lifting gas (after Farley 2005,
// "BalloonAscent", AIAA 2005-7412; physics.md §5).
//
// Film balance (the caller integrates it):
//   m_f c_f dT_film/dt = q_sun + q_albedo + q_diffuse + q_ir_earth + q_ir_sky
//                        - q_emit - q_ext_conv - q_int_conv = net_film()
// with
//   q_sun      = alpha_eff A_sun tau I_sun0,  A_sun = A_top sqrt(sin^2 el + k^2 cos^2 el)
//                (the spheroid of geometry.hpp seen from the Sun; k^2 = aspect_sq)
//   q_albedo   = alpha_eff S VF a tau I_sun0 max(sin el, 0)
//   q_diffuse  = alpha_eff S (1-VF) q_diff
//   q_ir_earth = eps_eff S VF q_up,  q_up = OLR + (eps_g sigma T_g^4 - OLR) min(p/p0, 1)
//   q_ir_sky   = eps_eff S (1-VF) max(q0 - slope h, q_min min(p / p_min, 1))
//   OLR        = the weather's, else the configured one, else
//                A + B (T_g - 273.15 K), A = 204 W/m^2, B = 1.93 W/(m^2 K)
//                (Short, North, Bess & Smith 1984, J. Climate Appl. Meteor.
//                23:1222: the zonal-mean OLR of a year of Nimbus-6 against
//                the surface temperature, 90 % of the variance of the annual
//                mean and annual cycle; physics.md §5)
//   q_emit     = eps_eff S sigma T_film^4
//   q_ext_conv = h_ext S (T_film - T_air)
//   q_int_conv = h_int S (T_film - T_gas)      (film -> gas; the gas gains it)
// and
//   AM   = (p/p0) [sqrt(1229 + (614 sin el)^2) - 614 sin el]
//   tau  = 1/2 [exp(-0.65 AM) + exp(-0.095 AM)]
//   (the up-welling IR is the ground's emission at the ground and the
//   outgoing long-wave radiation OLR above most of the air; in between it is
//   weighted by p/p0, the fraction of the air's mass above the balloon: an
//   assumption of this implementation, physics.md §5 gives the sources)
//   VF   = 1/2 [1 - sqrt(1 - (R/(R+h))^2)],  R = 6371000 m (mean Earth radius)
//   alpha_eff = alpha [1 + tau_f / (1 - r)],  eps_eff = eps [1 + tau_IR,f / (1 - r_IR)]
//   (the effective coefficients include the self-absorbed internal glow; they
//   are used once, emission is not counted twice).
//   I_sun0 = I0 distance_factor (normalised to the solar constant, not to a
//   5550 K blackbody).
// Diffuse sky light (an assumption of this implementation, Farley gives no
// usable formula): the fraction of the top-of-atmosphere beam removed from
// the direct beam, times diffuse_fraction, reaches a horizontal surface as
// isotropic sky light:  q_diff = f_d I_sun0 max(sin el, 0) (1 - tau), f_d = 0.5.
// At float (tau ~ 0.99) it is a few W/m^2; at sea level it is ~190 W/m^2
// with the Sun overhead (clear-sky measurements: 60-150 W/m^2; f_d is an
// upper estimate because 1 - tau includes absorption).
// The Sun terms are zero while the Sun is below the horizon dip
// (sin el <= -sin(dip), with sin(dip) = sqrt(1 - (R/(R+h))^2) = 1 - 2 VF).
// Between the astronomical horizon and the dip (sin el < 0) the ray passes a
// tangent height h_t = (R+h) cos(el) - R below the balloon; its air mass is
// AM = 2 AM(p_t/p0, 0) - AM(p/p0, |sin el|), with p_t = p exp((h - h_t)/H),
// H = R_air T_air / g (an assumption of this implementation). It is
// continuous at el = 0 and gives tau < 1e-2 at the dip, so the direct Sun
// fades out at sunset instead of switching off (no step in the right-hand
// side). Albedo and diffuse light use max(sin el, 0).
//
// Convection, L = d:
//   external (air, properties at the ambient temperature, as given by the caller):
//     Gr = g |T_film - T_air| d^3 rho^2 / (T_air mu^2), Pr = mu c_p / k, Ra = Gr Pr,
//     Re = rho u d / mu;  Nu_n = max(2 + 0.6 Ra^(1/4), 0.1 Ra^0.34)
//     Nu_f = Pr^(1/3) max(2 + 0.47 Re^(1/2), 0.0262 Re^0.8 - 615);  Nu = max(Nu_n, Nu_f)
//     h_ext = Nu k / d
//   internal (helium at T_gas, rho_He = p / (R_He T_gas)):
//     Ra = g |T_film - T_gas| d^3 rho_He^2 Pr_He / (T_gas mu_He^2)
//     Nu = max(2.5 (2 + 0.6 Ra^(1/4)), 0.325 Ra^(1/3)),  h_int = Nu k_He / d
//   beta = 1/T of the ideal gas at its bulk temperature. Zero temperature
//   differences give Ra = 0 and the conduction limits Nu = 2 (resp. 5).
//
// Assumptions and limitations: uniform film and gas temperatures; lumped
// film optics; no clouds (albedo a sets the ground's reflectance: 0.6-0.8
// over snow and ice); properties at bulk temperatures (the film-temperature
// average would change h by a few % for |dT| < 20 K). Validity: the
// troposphere and stratosphere up to ~50 km, the correlations' ranges
// (Ra up to ~1e16, Re up to ~1e8).
//
// Cost per call: 4 exp (transmittances), 1 log + 2 exp (helium), a handful
// of pow/cbrt for the correlations, 1 sqrt for the sunlit spheroid; the Sun
// terms are skipped at night. The OLR and sky-IR defaults add no
// transcendental call (a product and a min/max each).

#include <algorithm>
#include <cmath>
#include <limits>

#include "sabat/core/constants.hpp"

namespace sabat::physics {

//! Quiet NaN: "derive this value" (see the members that use it).
inline constexpr double kDerived = std::numeric_limits<double>::quiet_NaN();

struct ThermalParams {
  double I0 = 1358.0;              //!< [W/m^2] solar constant (Farley 2005)
  double eccentricity = 0.016708;  //!< [-] Earth's orbital eccentricity
  //! [-] albedo a of the ground and clouds under the balloon; NaN: by place
  //! and season from the surface temperature, albedo_from() (Budyko 1969,
  //! physics.md §5)
  double albedo = kDerived;
  double albedo_ice = 0.62;       //!< [-] over snow and ice (Budyko 1969)
  double albedo_ice_free = 0.32;  //!< [-] over ice-free ground and sea (Budyko 1969)
  double albedo_ice_T = 263.15;   //!< [K] surface temperature of the ice edge (Budyko 1969: -10 C)
  double albedo_ramp_K = 2.0;     //!< [K] half-width of the linear ramp between the two
  double alpha = 0.012;           //!< [-] film absorptivity, visible (thin LDPE, physics.md §5)
  double tau_vis = 0.90;          //!< [-] film transmissivity, visible (thin LDPE, physics.md §5)
  double refl_vis = kDerived;     //!< [-] film reflectivity, visible; NaN: 1 - alpha - tau_vis
  double eps = 0.035;             //!< [-] film emissivity = IR absorptivity (physics.md §5)
  double tau_ir = 0.85;           //!< [-] film transmissivity, IR (physics.md §5)
  double refl_ir = kDerived;      //!< [-] film reflectivity, IR; NaN: 1 - eps - tau_ir
  double c_film = 1900.0;         //!< [J/(kg K)] film specific heat
  double eps_ground = 0.95;       //!< [-] ground IR emissivity
  //! [K] ground temperature; NaN: the atmosphere's surface temperature (the
  //! caller substitutes it into ThermalInputs::T_ground).
  double ground_temperature = kDerived;
  //! [W/m^2] outgoing long-wave radiation at the top of the atmosphere; NaN:
  //! olr_a + olr_b (T_ground - 273.15 K), by place and season from the
  //! surface temperature (Short et al. 1984, physics.md §5)
  double olr = kDerived;
  double olr_a = 204.0;        //!< [W/m^2] OLR at a 0 C surface (Short et al. 1984)
  double olr_b = 1.93;         //!< [W/(m^2 K)] OLR per K of surface temperature (Short et al. 1984)
  double sky_ir_q0 = 300.0;    //!< [W/m^2] sky IR at h = 0
  double sky_ir_slope = 0.03;  //!< [W/m^3] decrease of sky IR with altitude
  double sky_ir_min = 20.0;    //!< [W/m^2] floor of sky IR (stratosphere, physics.md §5)
  //! [Pa] pressure above which the floor holds; above its level the sky IR
  //! falls with the pressure, sky_ir_min p / sky_ir_p_min (physics.md §5;
  //! 1197 Pa: 30 km in the US Standard Atmosphere)
  double sky_ir_p_min = 1197.0;
  double diffuse_fraction = 0.5;  //!< [-] f_d of the diffuse model (see above)
  bool enabled = true;            //!< heat exchange on/off (off: all fluxes zero, adiabatic gas)
};

struct ThermalInputs {
  double T_film;           //!< [K] film temperature
  double T_gas;            //!< [K] lifting-gas temperature
  double T_air;            //!< [K] air temperature at the balloon
  double p_air;            //!< [Pa] air pressure (= gas pressure)
  double rho_air;          //!< [kg/m^3] air density
  double mu_air;           //!< [Pa s] air viscosity at T_air
  double k_air;            //!< [W/(m K)] air conductivity at T_air
  double g;                //!< [m/s^2] gravity
  double u_rel;            //!< [m/s] |v - v_wind|
  double h;                //!< [m] geometric altitude
  double sin_el;           //!< [-] sine of the solar elevation (may be negative)
  double distance_factor;  //!< [-] I_sun0 / I0
  double A_top;            //!< [m^2] top projected area (the Sun at the zenith)
  //! [-] k^2 of the sunlit spheroid (geometry.hpp sun_shape); 1: a sphere,
  //! A_top from every direction
  double aspect_sq = 1.0;
  double S;         //!< [m^2] bubble surface
  double d;         //!< [m] reference diameter
  double T_ground;  //!< [K] ground temperature
  //! [W/m^2] outgoing longwave radiation at the top of the atmosphere under
  //! the balloon (gridded weather). NaN: ThermalParams::olr.
  double olr = kDerived;
  //! [-] ground albedo under the balloon (gridded weather); NaN: ThermalParams::albedo.
  double albedo = kDerived;
  //! [-] sin_horizon_dip(h) when the caller has it already; NaN: computed here.
  double sin_dip = kDerived;
};

struct ThermalFluxes {
  double q_sun = 0;       //!< [W] direct Sun absorbed by the film
  double q_albedo = 0;    //!< [W] albedo absorbed
  double q_diffuse = 0;   //!< [W] diffuse sky light absorbed
  double q_ir_earth = 0;  //!< [W] Earth IR absorbed
  double q_ir_sky = 0;    //!< [W] sky IR absorbed
  double q_emit = 0;      //!< [W] emitted by the film (a loss, >= 0)
  double q_ext_conv = 0;  //!< [W] film -> air, > 0 when the film is warmer (a loss)
  //! [W] film -> gas, > 0 when the film is warmer (a loss for the film, a gain for the gas)
  double q_int_conv = 0;
  double h_ext = 0;  //!< [W/(m^2 K)] external convection coefficient
  double h_int = 0;  //!< [W/(m^2 K)] internal convection coefficient
  //! [W] q_sun + q_albedo + q_diffuse + q_ir_earth + q_ir_sky - q_emit - q_ext_conv - q_int_conv
  double net_film() const {
    return q_sun + q_albedo + q_diffuse + q_ir_earth + q_ir_sky - q_emit - q_ext_conv - q_int_conv;
  }
};

//! [-] sine of the horizon dip from altitude h_m [m] (h < 0 taken as 0):
//! sqrt(1 - (R/(R+h))^2), R = 6371000 m (mean Earth radius). thermal_fluxes
//! sets the Sun terms to zero, and reads neither sin_el's value nor
//! distance_factor, when sin_el <= -sin_horizon_dip(h): a caller may skip
//! computing them there (it gets the same fluxes).
inline double sin_horizon_dip(double h_m) {
  const double x = constants::kEarthRadiusMean / (constants::kEarthRadiusMean + std::max(h_m, 0.0));
  return std::sqrt(1.0 - x * x);
}

//! All film and gas heat flows. No allocation. With p.enabled == false all
//! fields are zero.
ThermalFluxes thermal_fluxes(const ThermalParams& p, const ThermalInputs& in);

// Helpers (also used by the tests).
//! [-] air mass at pressure ratio p/p0 and sine of elevation (Farley 2005).
double air_mass(double p_ratio, double sin_el);
//! [-] direct-beam transmittance of the air above pressure ratio p/p0.
double transmittance(double p_ratio, double sin_el);
//! [W/m^2] the OLR in use without weather: p.olr, or when it is NaN
//! p.olr_a + p.olr_b (T_ground - 273.15).
double olr_from(const ThermalParams& p, double T_ground);
//! [-] the albedo in use without weather: p.albedo, or when it is NaN
//! Budyko's ice-albedo rule, albedo_ice below albedo_ice_T - albedo_ramp_K,
//! albedo_ice_free above albedo_ice_T + albedo_ramp_K, linear between.
double albedo_from(const ThermalParams& p, double T_ground);
//! [W/m^2] sky IR at altitude h [m] and pressure ratio p/p0:
//! max(q0 - slope h, q_min min(p / p_min, 1)).
double sky_ir(const ThermalParams& p, double h_m, double p_air);
//! [W/m^2] up-welling IR at pressure ratio p/p0 over a ground at T_ground:
//! OLR + (eps_g sigma T_g^4 - OLR) min(p/p0, 1), OLR = olr_from(p, T_ground).
double earth_ir_up(const ThermalParams& p, double p_ratio, double T_ground);
//! [-] view factor of the Earth from altitude h [m].
double earth_view_factor(double h_m);
//! [-] effective visible absorptivity alpha [1 + tau / (1 - r)].
double alpha_eff(const ThermalParams& p);
//! [-] effective IR emissivity eps [1 + tau_IR / (1 - r_IR)].
double eps_eff(const ThermalParams& p);
//! [-] external free-convection Nusselt number max(2 + 0.6 Ra^(1/4), 0.1 Ra^0.34).
double nusselt_external_free(double Ra);
//! [-] external forced-convection Nusselt number Pr^(1/3) max(2 + 0.47 Re^(1/2), 0.0262 Re^0.8 -
//! 615).
double nusselt_external_forced(double Re, double Pr);
//! [-] internal (helium) Nusselt number max(2.5 (2 + 0.6 Ra^(1/4)), 0.325 Ra^(1/3)).
double nusselt_internal(double Ra);

}  // namespace sabat::physics
