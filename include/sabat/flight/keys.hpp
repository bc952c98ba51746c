#pragma once
// The key table of flight files: every numeric key once, with its member of
// FlightConfig, unit, physical bounds, description and whether an ensemble
// may sample it. The flight reader, FlightConfig::validate(), the echo into
// output files (to_toml), the ensemble's samplable parameters
// (ensemble/parameters.hpp) and the key tables of docs/flight-file.md are all
// derived from it.
//
// Adding a key: one row in kFlightKeys (src/flight/keys.cpp) and the member
// in config.hpp. To make it samplable give it the next unused sample id (its
// RNG stream, Stream::ParameterBase + id: never renumber, only append).
// Keys that are not numbers (launch.time, the models, the ballast rules) are
// read by hand in config.cpp; their enum <-> string tables are below.

#include <array>
#include <span>
#include <string>
#include <string_view>

#include "sabat/core/keys.hpp"
#include "sabat/flight/config.hpp"

namespace sabat::flight {

struct FlightKey {
  std::string_view name;  //!< the file key, "table.key" ("drag.cd", "thermal.sky_ir_q0_Wm2")
  std::string_view unit;  //!< "-" for dimensionless
  Bounds bounds;          //!< physical bounds (checked on reading, in validate() and on sampling)
  //! The member this key sets; nullptr for a key that exists only as a
  //! sampled parameter (launch.time_offset_s).
  double& (*ref)(FlightConfig&);
  std::string_view description;   //!< one line, for the docs
  std::string_view bound_reason;  //!< why the bound is what it is, when it is not obvious
  int sample_id = -1;             //!< >= 0: samplable, with this fixed RNG stream id
  bool optional = false;          //!< NaN (unset: "derive it" or "no such event") is allowed
  //! Applies a sampled value (nullptr: *ref = v). Used where setting a key
  //! changes another (gas.free_lift clears gas.mass_kg).
  void (*apply)(FlightConfig&, double) = nullptr;

  std::string_view table() const { return name.substr(0, name.find('.')); }
  std::string_view key() const { return name.substr(name.find('.') + 1); }
  bool in_file() const { return ref != nullptr; }
  bool samplable() const { return sample_id >= 0; }
  //! "" or the violated bound; NaN passes for optional keys.
  std::string violation(double v) const;
  //! Sets the key in c to v (sampling).
  void set(FlightConfig& c, double v) const;
};

//! Every numeric key, in file order (launch, atmosphere, balloon, payload,
//! gas, drag, thermal, ballast, valve, termination, integrator, run).
std::span<const FlightKey> flight_keys();
//! nullptr when unknown.
const FlightKey* find_flight_key(std::string_view name);

//! Sampling names of earlier versions that differ from the file key.
struct DeprecatedName {
  std::string_view old_name;
  std::string_view name;  //!< the file key it means
};
std::span<const DeprecatedName> deprecated_sampling_names();

//! The markdown table of the keys of one TOML table ("launch", "drag", ...):
//! key, unit, default (from FlightConfig{}), bounds, sampled, meaning. The
//! docs carry these tables between generated-block markers
//! (tests/flight/test_keys.cpp keeps them in step).
std::string keys_markdown(std::string_view table);

// Enum <-> string tables, written once.
inline constexpr std::array<EnumName<AtmosphereModel>, 3> kAtmosphereModels = {{
    {AtmosphereModel::US76, "us76", "US Standard Atmosphere 1976"},
    {AtmosphereModel::Sounding, "sounding", "a radiosonde sounding file"},
    {AtmosphereModel::Grid, "grid", "gridded GRIB/NetCDF weather"},
}};
inline constexpr std::array<EnumName<atmosphere::AboveTop>, 2> kAboveTopModes = {{
    {atmosphere::AboveTop::Extend, "extend", "hydrostatic continuation above the data top"},
    {atmosphere::AboveTop::None, "none", "no air above the data top"},
}};
inline constexpr std::array<EnumName<ThermalMode>, 3> kThermalModes = {{
    {ThermalMode::Farley, "farley", "full thermal model"},
    {ThermalMode::Adiabatic, "adiabatic", "no heat exchange"},
    {ThermalMode::Isothermal, "isothermal", "gas at air temperature"},
}};
inline constexpr std::array<EnumName<IntegratorMethod>, 2> kIntegratorMethods = {{
    {IntegratorMethod::DormandPrince54, "dopri5", "adaptive Dormand-Prince 5(4)"},
    {IntegratorMethod::RK4, "rk4", "fixed step"},
}};
inline constexpr std::array<EnumName<BallastRuleKind>, 2> kBallastRuleKinds = {{
    {BallastRuleKind::SinkRate, "sink-rate", ""},
    {BallastRuleKind::Floor, "floor", ""},
}};

}  // namespace sabat::flight
