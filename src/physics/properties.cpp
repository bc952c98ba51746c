#include "sabat/physics/properties.hpp"

#include <cmath>

namespace sabat::physics {

namespace {
constexpr double kLn10 = 2.302585092994045684;

// exp(x) for |x| <= 0.2 by its Taylor series through x^11 (remainder below
// 0.2^12/12! = 8.6e-18, relative); the caller checks the range. Evaluated
// in Estrin's scheme (pairs, then powers x^2, x^4, x^8): a dependency chain
// of 5 multiply-adds instead of Horner's 11, the same terms.
double exp_small(double x) {
  constexpr double c[] = {
      1.0,         1.0,          1.0 / 2.0,     1.0 / 6.0,      1.0 / 24.0,      1.0 / 120.0,
      1.0 / 720.0, 1.0 / 5040.0, 1.0 / 40320.0, 1.0 / 362880.0, 1.0 / 3628800.0, 1.0 / 39916800.0};
  const double x2 = x * x, x4 = x2 * x2, x8 = x4 * x4;
  const double q0 = (c[0] + c[1] * x) + x2 * (c[2] + c[3] * x);
  const double q1 = (c[4] + c[5] * x) + x2 * (c[6] + c[7] * x);
  const double q2 = (c[8] + c[9] * x) + x2 * (c[10] + c[11] * x);
  return (q0 + x4 * q1) + x8 * q2;
}

// 10^(-12/T) = exp(-12 ln 10 / T): the series for T >= 138.2 K (|x| <= 0.2).
double air_k_term(double T) {
  const double x = -12.0 * kLn10 / T;
  return x >= -0.2 ? exp_small(x) : std::exp(x);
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
  const double x = 0.01 * lnT;
  const double t001 = std::abs(x) <= 0.2 ? exp_small(x) : std::exp(x);
  return {3.674e-7 * t07, 2.682e-3 * (t07 * t001)};
}

}  // namespace sabat::physics
