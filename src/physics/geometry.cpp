#include "sabat/physics/geometry.hpp"

#include <cmath>

#include "sabat/core/constants.hpp"
#include "sabat/physics/cbrt.hpp"

namespace sabat::physics {

Geometry balloon_geometry(double V, const GeometryParams& p) {
  const double c = cube_root(V);
  const double v23 = c * c;
  const double A_top = p.c_top * v23;
  return {V, A_top, std::sqrt(4.0 * A_top / constants::kPi), p.c_surface * v23};
}

}  // namespace sabat::physics
