#include "sabat/physics/properties.hpp"

#include <cmath>

namespace sabat::physics {

namespace {
constexpr double kLn10 = 2.302585092994045684;
}

double air_viscosity(double T) {
  return 1.458e-6 * T * std::sqrt(T) / (T + 110.4);
}

double air_conductivity(double T) {
  return 2.64638e-3 * T * std::sqrt(T) / (T + 245.4 * std::exp(-12.0 * kLn10 / T));
}

double helium_viscosity(double T) {
  return 3.674e-7 * std::pow(T, 0.7);
}

double helium_conductivity(double T) {
  return 2.682e-3 * std::pow(T, 0.71);
}

TransportProperties air_properties(double T) {
  const double t15 = T * std::sqrt(T);
  return {1.458e-6 * t15 / (T + 110.4),
          2.64638e-3 * t15 / (T + 245.4 * std::exp(-12.0 * kLn10 / T))};
}

TransportProperties helium_properties(double T) {
  const double lnT = std::log(T);
  return {3.674e-7 * std::exp(0.7 * lnT), 2.682e-3 * std::exp(0.71 * lnT)};
}

}  // namespace sabat::physics
