#pragma once
// Geometry of a partially inflated zero-pressure balloon as a function of its
// gas volume.
//
// Equations (physics.md §3; SABAT paper §2.2 after Farley 2005):
//   A_top = c_top V^(2/3),   c_top = 1.086       top projected area [m^2]
//   d     = sqrt(4 A_top / pi)                   reference diameter [m]
//   S     = c_surface V^(2/3), c_surface = 4.84  gas-bubble surface [m^2]
// The paper prints A_top = 1.086 V^(1/3), a length; its drag law is
// dimensionless only if A_top is an area, so V^(2/3) is used.
//
// Assumptions and limitations: the bubble keeps a self-similar shape while
// it inflates (areas scale as V^(2/3)); S is the surface of a sphere of the
// same volume (an assumption). For comparison the fully inflated natural
// shape has A_top = 1.50 V^(2/3). Validity: V > 0.

namespace sabat::physics {

struct GeometryParams {
  double c_top = 1.086;     //!< [-] A_top / V^(2/3)
  double c_surface = 4.84;  //!< [-] S / V^(2/3) (sphere: (36 pi)^(1/3) = 4.836)
};

struct Geometry {
  double V;      //!< [m^3] gas volume
  double A_top;  //!< [m^2] top projected area (drag and direct Sun)
  double d;      //!< [m] reference diameter sqrt(4 A_top / pi) (Rn, Fr, convection)
  double S;      //!< [m^2] surface of the gas bubble (heat exchange)
};

//! Geometry of the bubble holding V [m^3] of gas (V > 0, not checked).
Geometry balloon_geometry(double V, const GeometryParams& p = {});

}  // namespace sabat::physics
