// Thermal model (physics.md §5 and §8).
#include <gtest/gtest.h>

#include <cmath>

#include "sabat/physics/geometry.hpp"
#include "sabat/physics/properties.hpp"
#include "sabat/physics/thermal.hpp"

namespace sp = sabat::physics;

namespace {
// A balloon of 200 000 m^3 at ~32 km in daylight.
sp::ThermalInputs float_inputs() {
  const sp::Geometry geo = sp::balloon_geometry(200000.0);
  sp::ThermalInputs in{};
  in.T_film = 240.0;
  in.T_gas = 232.0;
  in.T_air = 228.49;
  in.p_air = 889.064;
  in.rho_air = 0.0135552;
  in.mu_air = sp::air_viscosity(in.T_air);
  in.k_air = sp::air_conductivity(in.T_air);
  in.g = 9.70;
  in.u_rel = 1.5;
  in.h = 32000.0;
  in.sin_el = 0.5;
  in.distance_factor = 1.0;
  in.A_top = geo.A_top;
  in.S = geo.S;
  in.d = geo.d;
  in.T_ground = 270.0;
  return in;
}
}  // namespace

// physics.md §8 reference numbers (given to 5 decimals -> tolerance 5e-6).
TEST(Thermal, ReferenceNumbers) {
  EXPECT_NEAR(sp::air_mass(1.0, 1.0), 1.0, 1e-12);  // sqrt(1229 + 614^2) - 614 = 1
  EXPECT_NEAR(sp::transmittance(1.0, 1.0), 0.71571, 5e-6);
  EXPECT_NEAR(sp::earth_ir_up(sp::ThermalParams{}, 1.0, 288.15),
              0.95 * 5.670374419e-8 * std::pow(288.15, 4), 1e-9);
  EXPECT_NEAR(sp::earth_view_factor(32000.0), 0.45007, 5e-6);
  EXPECT_NEAR(sp::earth_view_factor(0.0), 0.5, 1e-15);
}

// alpha_eff = 0.012 (1 + 0.90/0.912), eps_eff = 0.035 (1 + 0.85/0.885) with
// the reflectivities defaulting to 1 - alpha - tau.
TEST(Thermal, EffectiveFilmCoefficients) {
  sp::ThermalParams p;
  EXPECT_NEAR(sp::alpha_eff(p), 0.012 * (1 + 0.90 / 0.912), 1e-15);
  EXPECT_NEAR(sp::eps_eff(p), 0.035 * (1 + 0.85 / 0.885), 1e-15);
  p.refl_vis = 0.0;
  EXPECT_NEAR(sp::alpha_eff(p), 0.012 * 1.90, 1e-15);
}

// The film's balance at night with the film, gas and air at one temperature
// (no convection, no Sun): net = Earth IR + sky IR - emission, computed by
// hand (Python, double precision) from the physics.md §5 formulas with every
// parameter set here, so that the value does not depend on the defaults:
//   h = 32 km, p = 889.064 Pa: VF = 0.4500742098 (R = 6 371 km),
//   q_up = OLR + (0.95 sigma 270^4 - OLR) p/p0, OLR = 239 W/m^2, p/p0 = 0.0087744,
//   eps_eff = 0.1 (1 + 0.8 / (1 - 0.1)) = 0.1888888889, S = 1000 m^2,
//   q_ir_earth = eps_eff S VF q_up                         = 20353.61815 W,
//   q_ir_sky   = eps_eff S (1 - VF) max(1000 - 0.03 h, 10) = 4154.994859 W,
//   q_emit     = eps_eff S sigma 228.49^4                 = 29193.55201 W,
//   net        = -4684.938998 W (the film cools).
// Tolerance 1e-9 relative: the ten digits quoted.
TEST(Thermal, NightFilmBalanceAtAHandComputedPoint) {
  sp::ThermalParams p;
  p.eps = 0.1;
  p.tau_ir = 0.8;
  p.refl_ir = 0.1;
  p.eps_ground = 0.95;
  p.olr = 239.0;
  p.sky_ir_q0 = 1000.0;
  p.sky_ir_slope = 0.03;
  p.sky_ir_min = 10.0;
  sp::ThermalInputs in = float_inputs();
  in.sin_el = -1.0;  // the Sun at the nadir
  in.T_film = in.T_gas = in.T_air = 228.49;
  in.u_rel = 0.0;
  in.S = 1000.0;
  in.T_ground = 270.0;
  const sp::ThermalFluxes f = sp::thermal_fluxes(p, in);
  EXPECT_NEAR(f.q_ir_earth, 20353.61815, 1e-9 * 20353.6);
  EXPECT_NEAR(f.q_ir_sky, 4154.994859, 1e-9 * 4155.0);
  EXPECT_NEAR(f.q_emit, 29193.55201, 1e-9 * 29193.6);
  EXPECT_EQ(f.q_sun + f.q_albedo + f.q_diffuse, 0.0);
  EXPECT_EQ(f.q_ext_conv + f.q_int_conv, 0.0);
  EXPECT_NEAR(f.net_film(), -4684.938998, 1e-8 * 4684.9);
}

TEST(Thermal, IsothermalConvectionVanishesAndUsesConductionLimits) {
  sp::ThermalInputs in = float_inputs();
  in.T_film = in.T_gas = in.T_air;
  in.u_rel = 0.0;
  const sp::ThermalFluxes f = sp::thermal_fluxes({}, in);
  EXPECT_EQ(f.q_ext_conv, 0.0);
  EXPECT_EQ(f.q_int_conv, 0.0);
  // Ra = 0, Re = 0: Nu_ext = max(2, 2 Pr^(1/3)) = 2, Nu_int = 2.5 * 2 = 5.
  EXPECT_NEAR(f.h_ext, 2.0 * in.k_air / in.d, 1e-15);
  EXPECT_NEAR(f.h_int, 5.0 * sp::helium_conductivity(in.T_gas) / in.d, 1e-15);
}

TEST(Thermal, ConvectionIsAntisymmetricInTheTemperatureDifference) {
  sp::ThermalInputs a = float_inputs();
  sp::ThermalInputs b = a;
  a.T_film = a.T_air + 7.0;
  b.T_film = b.T_air - 7.0;
  b.T_gas = a.T_gas = a.T_air;  // internal: film - gas = +-7 K too
  const sp::ThermalFluxes fa = sp::thermal_fluxes({}, a);
  const sp::ThermalFluxes fb = sp::thermal_fluxes({}, b);
  EXPECT_DOUBLE_EQ(fa.q_ext_conv, -fb.q_ext_conv);
  EXPECT_DOUBLE_EQ(fa.q_int_conv, -fb.q_int_conv);
  EXPECT_GT(fa.q_int_conv, 0.0);
}

TEST(Thermal, NightHasNoSunTerms) {
  sp::ThermalInputs in = float_inputs();
  in.sin_el = -0.2;  // the dip at 32 km is 5.73 deg: sin = 0.0998
  const sp::ThermalFluxes f = sp::thermal_fluxes({}, in);
  EXPECT_EQ(f.q_sun, 0.0);
  EXPECT_EQ(f.q_albedo, 0.0);
  EXPECT_EQ(f.q_diffuse, 0.0);
  EXPECT_GT(f.q_ir_earth, 0.0);
  EXPECT_GT(f.q_ir_sky, 0.0);
}

// Sunset: continuous at the astronomical horizon; nearly zero at the dip.
TEST(Thermal, DirectSunFadesContinuouslyBelowTheHorizon) {
  sp::ThermalInputs in = float_inputs();
  in.sin_el = 1e-9;
  const double above = sp::thermal_fluxes({}, in).q_sun;
  in.sin_el = -1e-9;
  const double below = sp::thermal_fluxes({}, in).q_sun;
  EXPECT_NEAR(below, above, 1e-6 * above);
  const double sin_dip = 1.0 - 2.0 * sp::earth_view_factor(in.h);
  in.sin_el = -sin_dip + 1e-9;
  EXPECT_LT(sp::thermal_fluxes({}, in).q_sun, 1e-2 * above);
}

TEST(Thermal, DisabledGivesZeroFluxes) {
  sp::ThermalParams p;
  p.enabled = false;
  const sp::ThermalFluxes f = sp::thermal_fluxes(p, float_inputs());
  EXPECT_EQ(f.net_film(), 0.0);
  EXPECT_EQ(f.q_int_conv, 0.0);
  EXPECT_EQ(f.h_ext, 0.0);
}

// Correlations at hand-computed points:
//   free:   Ra = 1e12: max(2 + 0.6e3, 0.1e12^0.34) = 1202.2644
//   forced: Re = 1e7, Pr = 0.71: 0.71^(1/3) (0.0262 1e7^0.8 - 615) = 8756.4445
//   internal: Ra = 1e12: max(2.5 * 602, 0.325e4) = 3250
TEST(Thermal, NusseltCorrelations) {
  EXPECT_NEAR(sp::nusselt_external_free(1e12), 1202.2644346, 1e-6);
  EXPECT_NEAR(sp::nusselt_external_free(1e4), 2.0 + 0.6 * 10.0, 1e-12);
  EXPECT_NEAR(sp::nusselt_external_forced(1e7, 0.71), 8756.4445229, 1e-6);
  EXPECT_NEAR(sp::nusselt_external_forced(1e4, 1.0), 2.0 + 47.0, 1e-12);
  EXPECT_NEAR(sp::nusselt_internal(1e12), 3250.0, 1e-9);
  EXPECT_NEAR(sp::nusselt_internal(1e4), 2.5 * 8.0, 1e-12);
}

// The whole chain at one point, computed independently in double precision:
// air at 250 K (mu 1.599126e-5, k 0.0222700, Pr 0.721293), rho 0.5, u 3 m/s,
// d 40 m, g 9.7, T_film 260 K: Ra = 1.75105e13, Re = 3.75205e6,
// Nu_n = 3182.155, Nu_f = 3718.380, h_ext = 2.0702112 W/(m^2 K).
// Helium at 245 K, 20 kPa: Ra = 1.323537e11, Nu = 1656.2606, h_int = 5.5186821.
TEST(Thermal, CoefficientsAtAHandComputedPoint) {
  sp::ThermalInputs in = float_inputs();
  in.T_air = 250.0;
  in.T_film = 260.0;
  in.T_gas = 245.0;
  in.p_air = 20000.0;
  in.rho_air = 0.5;
  in.mu_air = sp::air_viscosity(250.0);
  in.k_air = sp::air_conductivity(250.0);
  in.u_rel = 3.0;
  in.d = 40.0;
  in.g = 9.7;
  const sp::ThermalFluxes f = sp::thermal_fluxes({}, in);
  EXPECT_NEAR(f.h_ext, 2.070211241812664, 1e-9);
  EXPECT_NEAR(f.h_int, 5.518682055038659, 1e-9);
  EXPECT_NEAR(f.q_ext_conv, f.h_ext * in.S * 10.0, 1e-9 * f.q_ext_conv);
  EXPECT_NEAR(f.q_int_conv, f.h_int * in.S * 15.0, 1e-9 * f.q_int_conv);
}

// The forced correlation is continuous at Re = 5e4 (where the usual piecewise
// form jumps) and where the two branches of the max() cross.
TEST(Thermal, ForcedConvectionIsContinuous) {
  for (double Re : {5e4, 2.5e5}) {
    const double lo = sp::nusselt_external_forced(Re * (1 - 1e-9), 0.72);
    const double hi = sp::nusselt_external_forced(Re * (1 + 1e-9), 0.72);
    EXPECT_NEAR(lo, hi, 1e-6 * hi) << Re;
  }
  double prev = sp::nusselt_external_forced(1e3, 0.72);
  for (double Re = 1e3; Re < 1e8; Re *= 1.001) {
    const double nu = sp::nusselt_external_forced(Re, 0.72);
    EXPECT_GE(nu, prev);
    EXPECT_LT(nu - prev, 4e-3 * nu);  // local slope d ln Nu / d ln Re < 4
    prev = nu;
  }
  // Through thermal_fluxes: h_ext at Re = 5e4 from both sides.
  sp::ThermalInputs in = float_inputs();
  in.T_film = in.T_air;
  const double nu_kin = in.mu_air / in.rho_air;
  in.u_rel = 5e4 * nu_kin / in.d * (1 - 1e-9);
  const double h_lo = sp::thermal_fluxes({}, in).h_ext;
  in.u_rel = 5e4 * nu_kin / in.d * (1 + 1e-9);
  const double h_hi = sp::thermal_fluxes({}, in).h_ext;
  EXPECT_NEAR(h_lo, h_hi, 1e-6 * h_hi);
}

// Solar flux normalised to I_sun0 = I0 * distance factor: at 32 km with the
// Sun overhead tau = 0.99646 and q_sun = alpha_eff A_top tau I0.
TEST(Thermal, DirectSunNormalisedToSolarConstant) {
  sp::ThermalInputs in = float_inputs();
  in.sin_el = 1.0;
  const sp::ThermalParams p;
  const double tau = sp::transmittance(in.p_air / 101325.0, 1.0);
  EXPECT_GT(tau, 0.99);
  const sp::ThermalFluxes f = sp::thermal_fluxes(p, in);
  EXPECT_NEAR(f.q_sun, sp::alpha_eff(p) * in.A_top * tau * 1358.0, 1e-9 * f.q_sun);
  in.distance_factor = 1.03;
  EXPECT_NEAR(sp::thermal_fluxes(p, in).q_sun, 1.03 * f.q_sun, 1e-9 * f.q_sun);
}

// OLR by place and season (physics.md §5): without a configured or gridded
// OLR it is A + B (T_ground - 273.15 K), A = 204 W/m^2, B = 1.93 W/(m^2 K)
// (Short, North, Bess & Smith 1984): 232.95 W/m^2 over a 288.15 K ground,
// 175.05 W/m^2 over a 258.15 K one (an Arctic winter). A configured OLR wins,
// and the weather's wins over both.
TEST(Thermal, OlrFromTheSurfaceTemperature) {
  sp::ThermalParams p;
  ASSERT_TRUE(std::isnan(p.olr));
  EXPECT_NEAR(sp::olr_from(p, 288.15), 232.95, 1e-12);
  EXPECT_NEAR(sp::olr_from(p, 258.15), 175.05, 1e-12);
  // At the top of the air (p = 0) the up-welling IR is the OLR.
  EXPECT_NEAR(sp::earth_ir_up(p, 0.0, 258.15), 175.05, 1e-12);
  p.olr = 185.0;
  EXPECT_EQ(sp::olr_from(p, 258.15), 185.0);
  // The weather's OLR (ThermalInputs::olr) replaces both in the fluxes.
  sp::ThermalInputs in = float_inputs();
  in.sin_el = -1.0;
  in.T_ground = 258.15;
  sp::ThermalParams q;
  in.olr = 175.05;
  const double given = sp::thermal_fluxes(q, in).q_ir_earth;
  in.olr = sp::kDerived;
  EXPECT_NEAR(sp::thermal_fluxes(q, in).q_ir_earth, given, 1e-9 * given);
}

// Albedo by place and season (physics.md §5): without a configured or
// gridded albedo, Budyko's (1969) planetary albedos, 0.62 over snow and ice
// and 0.32 over ice-free surfaces, switched at a -10 C surface (his ice
// edge), with a linear ramp of +-2 K: 0.62 over a 250 K Arctic-winter ground,
// 0.32 over a 288 K one, 0.47 at the edge itself and 0.545 one kelvin colder
// (0.32 + 0.30 * 3/4). A configured albedo wins, and the weather's wins over
// both; the albedo flux is proportional to it.
TEST(Thermal, AlbedoFromTheSurfaceTemperature) {
  sp::ThermalParams p;
  ASSERT_TRUE(std::isnan(p.albedo));
  EXPECT_DOUBLE_EQ(sp::albedo_from(p, 250.0), 0.62);
  EXPECT_DOUBLE_EQ(sp::albedo_from(p, 288.15), 0.32);
  EXPECT_NEAR(sp::albedo_from(p, 263.15), 0.47, 1e-12);
  EXPECT_NEAR(sp::albedo_from(p, 262.15), 0.545, 1e-12);
  EXPECT_DOUBLE_EQ(sp::albedo_from(p, 261.15), 0.62);
  EXPECT_DOUBLE_EQ(sp::albedo_from(p, 265.15), 0.32);
  sp::ThermalParams step = p;
  step.albedo_ramp_K = 0.0;  // Budyko's step
  EXPECT_DOUBLE_EQ(sp::albedo_from(step, 263.15), 0.62);
  EXPECT_DOUBLE_EQ(sp::albedo_from(step, 263.16), 0.32);
  p.albedo = 0.8;
  EXPECT_EQ(sp::albedo_from(p, 250.0), 0.8);
  sp::ThermalInputs in = float_inputs();
  ASSERT_GT(in.sin_el, 0.0);
  const sp::ThermalParams q;
  in.T_ground = 250.0;
  const double snow = sp::thermal_fluxes(q, in).q_albedo;
  in.T_ground = 288.15;
  const double free = sp::thermal_fluxes(q, in).q_albedo;
  EXPECT_NEAR(snow / free, 0.62 / 0.32, 1e-12);
  in.albedo = 0.62;  // the weather's albedo over the warm ground
  EXPECT_NEAR(sp::thermal_fluxes(q, in).q_albedo, snow, 1e-12 * snow);
}

// Sky IR with altitude (physics.md §5): the tropospheric fit down to the
// floor, the floor down to sky_ir_p_min (1197 Pa, 30 km), then the floor
// times p / p_min: 20 W/m^2 at 20 and 30 km, 20 * 287.14 / 1197 = 4.798
// W/m^2 at 40 km (US76 287.14 Pa), 20 * 79.78 / 1197 = 1.333 W/m^2 at 50 km.
TEST(Thermal, SkyIrFallsWithPressureAboveThirtyKilometres) {
  const sp::ThermalParams p;
  EXPECT_NEAR(sp::sky_ir(p, 0.0, 101325.0), 300.0, 1e-12);
  EXPECT_NEAR(sp::sky_ir(p, 5000.0, 54048.0), 150.0, 1e-12);
  EXPECT_NEAR(sp::sky_ir(p, 20000.0, 5474.9), 20.0, 1e-12);
  EXPECT_NEAR(sp::sky_ir(p, 30000.0, 1197.0), 20.0, 1e-12);
  EXPECT_NEAR(sp::sky_ir(p, 40000.0, 287.14), 20.0 * 287.14 / 1197.0, 1e-12);
  EXPECT_NEAR(sp::sky_ir(p, 50000.0, 79.779), 20.0 * 79.779 / 1197.0, 1e-12);
}

// The direct Sun on the spheroid (geometry.hpp): q_sun scales with
// sqrt(sin^2 el + k^2 cos^2 el); aspect 1 (the default) is the old A_top
// at every elevation.
TEST(Thermal, DirectSunSeesTheSpheroidsProjection) {
  sp::ThermalInputs in = float_inputs();
  in.sin_el = 0.25;
  const double sphere = sp::thermal_fluxes({}, in).q_sun;
  in.aspect_sq = 0.7222 * 0.7222;
  const double flat = sp::thermal_fluxes({}, in).q_sun;
  EXPECT_NEAR(flat / sphere, std::sqrt(0.0625 + in.aspect_sq * 0.9375), 1e-12);
  in.sin_el = 1.0;
  const double top = sp::thermal_fluxes({}, in).q_sun;
  in.aspect_sq = 1.0;
  EXPECT_NEAR(sp::thermal_fluxes({}, in).q_sun, top, 1e-12 * top);
}
