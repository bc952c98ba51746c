#pragma once
// The flight parameters an ensemble may sample: the rows of the flight key
// table (flight/keys.hpp) that have a sample id. The name is exactly the key
// of the flight file ("drag.K_CD", "thermal.sky_ir_q0_Wm2"); the id is fixed
// (its RNG stream is Stream::ParameterBase + id: never renumber, only
// append); the bounds are those of the key, and a sampled value outside them
// makes its member an input_failure.
//
// "launch.time_offset_s" is not a flight-file key: it is added to the launch
// time (the sounding's nominal time) [s].
//
// Earlier versions sampled some keys under other names (drag.cd_constant,
// thermal.sky_ir_q0): find_parameter() still accepts them and says which
// name replaces them.

#include <span>
#include <string>
#include <string_view>

#include "sabat/flight/keys.hpp"

namespace sabat::ensemble {

struct ParameterInfo {
  int id;                        //!< fixed, stream = Stream::ParameterBase + id
  std::string_view name;         //!< flight-file key
  std::string_view unit;         //!< unit of the value ("-" for dimensionless)
  const flight::FlightKey* key;  //!< its row of the key table (bounds, setter)

  //! Sets the value in a member's configuration.
  void apply(flight::FlightConfig& c, double v) const { key->set(c, v); }
  //! "" or the bound the value violates.
  std::string violation(double v) const { return key->violation(v); }
};

//! Every parameter that can be sampled, in id order.
std::span<const ParameterInfo> parameter_table();
//! nullptr when unknown. A deprecated name is found too; then *deprecated
//! (when given) is set to true and the result carries the current name.
const ParameterInfo* find_parameter(std::string_view name, bool* deprecated = nullptr);
//! "drag.K_CD, drag.k1, ..." for messages.
std::string parameter_names();

}  // namespace sabat::ensemble
