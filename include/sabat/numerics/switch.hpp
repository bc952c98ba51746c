#pragma once
// The build's choice between the hand-written routines of this folder and
// the libraries they stand in for (CMake option SABAT_FAST_NUMERICS, ON by
// default; OFF defines SABAT_FAST_NUMERICS=0). Each routine's header has two
// names: the kernel (cube_root, atan2_fast, exp_small, bowring_geodetic),
// always the hand-written one, which the accuracy tests measure
// (tests/numerics/), and the name the physics calls (cbrt, atan2,
// exp_near_zero, GeoConverter in flight/dynamics.hpp), which is the kernel
// with its domain guard when kFastNumerics and the library call otherwise.
// The contracts and what each routine buys: docs/performance.md, "Numerics".
#include <string_view>

#ifndef SABAT_FAST_NUMERICS
#define SABAT_FAST_NUMERICS 1
#endif

namespace sabat::numerics {

//! True in the default build: the physics uses this folder's routines.
inline constexpr bool kFastNumerics = SABAT_FAST_NUMERICS != 0;

//! What the library was built with, for `sabat --version` and the outputs'
//! provenance: "fast" (this folder's routines) or "library" (libm and
//! GeographicLib). Compiled into the library (src/numerics/), so it tells the
//! library's choice even to a caller compiled with another setting.
std::string_view build_mode();

}  // namespace sabat::numerics
