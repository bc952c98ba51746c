#pragma once
// What the air is above a sounding's top ([atmosphere] above_top,
// docs/physics.md §7; profile.hpp implements it).

namespace sabat::atmosphere {

enum class AboveTop {
  Extend,  //!< hydrostatic USSA-1976-shaped continuation (default)
  None,    //!< no air above the top (the SABAT paper's apparent treatment)
};

//! [m] thickness of the density taper below the top with AboveTop::None.
inline constexpr double kNoAirLayerM = 100.0;

}  // namespace sabat::atmosphere
