#include "sabat/physics/properties.hpp"

#include <cmath>

#include "sabat/numerics/exp_small.hpp"

namespace sabat::physics {

namespace {
constexpr double kLn10 = 2.302585092994045684;

// 10^(-12/T) = exp(-12 ln 10 / T): the series for T >= 138.2 K (|x| <= 0.2).
double air_k_term(double T) {
  return numerics::exp_near_zero(-12.0 * kLn10 / T);
}
}  // namespace

double air_viscosity(double T) {
  return 1.458e-6 * T * std::sqrt(T) / (T + 110.4);
}

double air_conductivity(double T) {
  return 2.64638e-3 * T * std::sqrt(T) / (T + 245.4 * air_k_term(T));
}

double helium_viscosity(double T) {
  return 3.674e-7 * std::pow(T, 0.7);
}

double helium_conductivity(double T) {
  return 2.682e-3 * std::pow(T, 0.71);
}

TransportProperties air_properties(double T) {
  const double t15 = T * std::sqrt(T);
  return {1.458e-6 * t15 / (T + 110.4), 2.64638e-3 * t15 / (T + 245.4 * air_k_term(T))};
}

TransportProperties helium_properties(double T) {
  const double lnT = std::log(T);
  const double t07 = std::exp(0.7 * lnT);
  // T^0.71 = T^0.7 T^0.01, T^0.01 = exp(0.01 ln T) by the series for
  // 2e-9 K < T < 4.8e8 K (|0.01 ln T| <= 0.2).
  const double t001 = numerics::exp_near_zero(0.01 * lnT);
  return {3.674e-7 * t07, 2.682e-3 * (t07 * t001)};
}

}  // namespace sabat::physics
