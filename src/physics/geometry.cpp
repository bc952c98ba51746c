#include "sabat/physics/geometry.hpp"

#include <algorithm>
#include <cmath>

#include "sabat/core/constants.hpp"
#include "sabat/numerics/cbrt.hpp"

namespace sabat::physics {

Geometry balloon_geometry(double V, const GeometryParams& p) {
  const double c = numerics::cbrt(V);
  const double v23 = c * c;
  const double A_top = p.c_top * v23;
  return {V, A_top, std::sqrt(4.0 * A_top / constants::kPi), p.c_surface * v23};
}

SunShape sun_shape(double v23, double fill, const GeometryParams& p) {
  const double f = std::clamp(fill, 0.0, 1.0);
  const double c = p.c_top + (p.c_top_full - p.c_top) * f;
  // V = 4/3 pi a^2 (k a) and pi a^2 = c V^(2/3) give k = 3/(4 pi) (pi/c)^(3/2).
  const double r = constants::kPi / c;
  constexpr double kK = 9.0 / (16.0 * constants::kPi * constants::kPi);
  return {c * v23, kK * r * r * r};
}

double projected_area(const SunShape& s, double sin_el) {
  const double s2 = sin_el * sin_el;
  return s.A_top * std::sqrt(s2 + s.aspect_sq * (1.0 - s2));
}

}  // namespace sabat::physics
