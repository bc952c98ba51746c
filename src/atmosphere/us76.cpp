#include "sabat/atmosphere/us76.hpp"

#include <array>
#include <cmath>

#include <fmt/format.h>

#include "sabat/core/constants.hpp"

namespace sabat::atmosphere {
namespace {

using constants::kEarthRadiusUS76;
using constants::kG0;
using constants::kRAir;

struct Layer {
  double H_b;  //!< [m'] base geopotential altitude
  double T_b;  //!< [K] base temperature
  double L_b;  //!< [K/m'] lapse rate
  double p_b;  //!< [Pa] base pressure
};

constexpr int kLayers = 8;  // 7 USSA-1976 layers + the isothermal continuation above 84.852 km'

constexpr const std::array<double, kLayers>& kBaseH = kUs76BaseH;
constexpr const std::array<double, kLayers>& kLapse = kUs76Lapse;

// Base temperatures and pressures follow from T0, p0 and the lapse rates;
// they are computed once (thread-safe static initialisation).
std::array<Layer, kLayers> make_layers() {
  std::array<Layer, kLayers> layers{};
  double T = constants::kT0;
  double p = constants::kP0;
  for (int i = 0; i < kLayers; ++i) {
    if (i > 0) {
      const double dH = kBaseH[i] - kBaseH[i - 1];
      p = us76_layer_pressure(p, T, kLapse[i - 1], dH);
      T = T + kLapse[i - 1] * dH;
    }
    layers[i] = Layer{kBaseH[i], T, kLapse[i], p};
  }
  return layers;
}

const std::array<Layer, kLayers>& layers() {
  static const std::array<Layer, kLayers> table = make_layers();
  return table;
}

int layer_index(double H) {
  int i = 0;
  while (i + 1 < kLayers && H >= kBaseH[i + 1]) ++i;
  return i;
}

}  // namespace

double us76_layer_pressure(double p_b, double T_b, double L_b, double dH) {
  if (L_b == 0.0) return p_b * std::exp(-kUs76Gmr * dH / T_b);
  return p_b * std::pow(T_b / (T_b + L_b * dH), kUs76Gmr / L_b);
}

double geopotential_from_geometric(double h_m) {
  return kEarthRadiusUS76 * h_m / (kEarthRadiusUS76 + h_m);
}

double geometric_from_geopotential(double H_m) {
  return kEarthRadiusUS76 * H_m / (kEarthRadiusUS76 - H_m);
}

double gravity(double h_m) {
  const double ratio = kEarthRadiusUS76 / (kEarthRadiusUS76 + h_m);
  return kG0 * ratio * ratio;
}

double us76_lapse_rate(double H_m) {
  return kLapse[layer_index(H_m)];
}

double us76_temperature_geopotential(double H_m) {
  const Layer& l = layers()[layer_index(H_m)];
  return l.T_b + l.L_b * (H_m - l.H_b);
}

Us76Point us76(double h_geometric_m) {
  const double H = geopotential_from_geometric(h_geometric_m);
  const Layer& l = layers()[layer_index(H)];
  const double dH = H - l.H_b;
  const double T = l.T_b + l.L_b * dH;
  const double p = us76_layer_pressure(l.p_b, l.T_b, l.L_b, dH);
  return Us76Point{T, p, p / (kRAir * T), gravity(h_geometric_m)};
}

StandardAtmosphere::StandardAtmosphere() = default;

StandardAtmosphere::StandardAtmosphere(double wind_e_mps, double wind_n_mps)
    : wind_e_(wind_e_mps), wind_n_(wind_n_mps) {}

AirState StandardAtmosphere::at(double h_m, double /*lat_rad*/, double /*lon_rad*/,
                                double /*t_unix*/) const {
  const Us76Point a = us76(h_m);
  AirState s;
  s.T = a.T;
  s.p = a.p;
  s.rho = a.rho;
  s.g = a.g;
  s.wind_e = wind_e_;
  s.wind_n = wind_n_;
  s.extrapolated = h_m > kUs76TopGeometric || h_m < -5000.0;
  return s;
}

double StandardAtmosphere::surface_temperature() const {
  return constants::kT0;
}

double StandardAtmosphere::top_m() const {
  return kUs76TopGeometric;
}

std::string StandardAtmosphere::describe() const {
  if (wind_e_ == 0.0 && wind_n_ == 0.0) return "US Standard Atmosphere 1976";
  return fmt::format("US Standard Atmosphere 1976 with uniform wind ({:g} E, {:g} N) m/s", wind_e_,
                     wind_n_);
}

}  // namespace sabat::atmosphere
