#pragma once
// The flight parameters an ensemble may sample. Each has a fixed id (its RNG
// stream is Stream::ParameterBase + id: never renumber, only append), the
// name is the key of the flight file ("drag.K_CD", "ballast.mass_kg"), and a
// setter applies a sampled value to a member's copy of the base FlightConfig.
//
// "launch.time_offset_s" is not a flight-file key: it is added to the launch
// time (the sounding's nominal time) [s].

#include <span>
#include <string>
#include <string_view>

#include "sabat/flight/config.hpp"

namespace sabat::ensemble {

struct ParameterInfo {
  int id;                 //!< fixed, stream = Stream::ParameterBase + id
  std::string_view name;  //!< flight-file key
  std::string_view unit;  //!< unit of the value ("-" for dimensionless)
  void (*apply)(flight::FlightConfig&, double);
};

//! Every parameter that can be sampled, in id order.
std::span<const ParameterInfo> parameter_table();
//! nullptr when unknown.
const ParameterInfo* find_parameter(std::string_view name);
//! "drag.K_CD, drag.k1, ..." for messages.
std::string parameter_names();

}  // namespace sabat::ensemble
