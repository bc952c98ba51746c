#pragma once
// The state of one flight while it is flown: the continuous state vector at
// the current time, the discrete modes and the run's
// bookkeeping (phases, running statistics, output and schedule cursors, the
// result being built). One plain struct, owned by the flight's loop
// (src/flight/flight.cpp); the pieces of the loop read and update it.
#include <array>
#include <cstddef>
#include <limits>

#include "sabat/flight/dynamics.hpp"
#include "sabat/flight/flight.hpp"

namespace sabat::flight {

struct FlightState {
  // --- Where the flight is: time, state, derivative and diagnostics at t.
  double t = 0.0;  //!< [s] since launch
  FlightVector y;  //!< the continuous state (dynamics.hpp)
  FlightVector f;  //!< dy/dt at (t, y): the next step's first stage
  Diagnostics d;   //!< diagnostics at (t, y)
  Modes modes;     //!< parachute, valve, active ballast rules

  // --- The launch site and the ground (constant during the flight).
  double lat0_deg = 0.0, lon0_deg = 0.0;  //!< [deg] launch site
  double ground_m = 0.0;                  //!< [m] ground elevation for landing detection
  //! false while a flight launched below the atmosphere's terrain (gridded
  //! weather) has not yet risen above it: until then it lands on ground_m,
  //! afterwards on the terrain under it (set between steps, never inside one).
  bool above_terrain = true;

  // --- Phases.
  bool full_reached = false;  //!< full inflation happened (float phase began)
  //! The balloon levelled off (its first ceiling turning point) before full
  //! inflation: a float phase began there (ends 1 km below it, like one begun
  //! by full inflation; a later full inflation begins the float anew).
  bool levelled = false;
  bool float_ended = false;        //!< 1 km below the full-inflation altitude, or cut-down
  double h_full = 0.0;             //!< [m] altitude at full inflation (or at the level-off)
  double float_integral = 0.0;     //!< [m s] integral of h dt over the float phase
  double float_time = 0.0;         //!< [s] duration integrated so far
  int valve_depth = 0;             //!< overlapping valve openings in progress
  std::size_t next_scheduled = 0;  //!< index of the next scheduled action
  //! [s] per ballast rule: a stopped sink-rate rule may start again from
  //! here (stop + ballast.min_interval_s; -inf: free)
  std::array<double, 16> ballast_unlock_s = [] {
    std::array<double, 16> a{};
    a.fill(-std::numeric_limits<double>::infinity());
    return a;
  }();

  // --- Running statistics.
  double max_ascent = -std::numeric_limits<double>::infinity();  //!< [m/s] before float
  double ceiling = -std::numeric_limits<double>::infinity();     //!< [m] highest altitude
  double ceiling_t = 0.0;                                        //!< [s] its time
  FlightVector ceiling_state;                                    //!< the state there

  // --- Output.
  double next_output = 0.0;  //!< [s] next trajectory sample, output_index * output_interval_s
  long output_index = 0;
  std::size_t abandon_checked = 0;  //!< trajectory samples seen by SimulationOptions::abandon
  bool ended = false;               //!< landing, time limit or failure: the loop stops
  FlightResult result;              //!< summary, trajectory and events being built
};

}  // namespace sabat::flight
