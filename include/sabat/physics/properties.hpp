#pragma once
// Transport properties of air and helium for the convection correlations of
// the thermal model.
//
// Equations (physics.md §5, after Farley 2005, AIAA 2005-7412):
//   air:    mu = 1.458e-6 T^1.5 / (T + 110.4)                [Pa s]  (Sutherland)
//           k  = 2.64638e-3 T^1.5 / (T + 245.4 10^(-12/T))   [W/(m K)] (USSA-1976 form)
//   helium: mu = 3.674e-7 T^0.7                              [Pa s]
//           k  = 2.682e-3 T^0.71                             [W/(m K)]
//
// Assumptions and limitations: dilute gases, properties independent of
// pressure; humidity ignored. Validity: about 150-400 K (the range of the
// lower and middle atmosphere and of a balloon's lifting gas). The functions
// do not check their argument; T must be > 0.
//
// Cost: T^1.5 is computed as T*sqrt(T); the helium pair shares one log()
// and one exp() (T^0.71 = T^0.7 T^0.01, T^0.01 and the air's 10^(-12/T)
// by a Taylor series of exp, within 2 ulp of std::exp/std::pow).

namespace sabat::physics {

//! [Pa s] dynamic viscosity of air at T [K] (Sutherland).
double air_viscosity(double T);
//! [W/(m K)] thermal conductivity of air at T [K].
double air_conductivity(double T);
//! [Pa s] dynamic viscosity of helium at T [K].
double helium_viscosity(double T);
//! [W/(m K)] thermal conductivity of helium at T [K].
double helium_conductivity(double T);

//! Viscosity and conductivity of one gas at one temperature.
struct TransportProperties {
  double mu;  //!< [Pa s] dynamic viscosity
  double k;   //!< [W/(m K)] thermal conductivity
};
//! Both air properties at T [K], sharing T^1.5.
TransportProperties air_properties(double T);
//! Both helium properties at T [K], sharing log(T).
TransportProperties helium_properties(double T);

}  // namespace sabat::physics
