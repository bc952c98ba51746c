#include "sabat/ensemble/parameters.hpp"

#include <array>

namespace sabat::ensemble {

namespace {
using flight::FlightConfig;
// Setting gas.free_lift clears gas.mass_kg and vice versa (exactly one is given).
const std::array<ParameterInfo, 26> kTable = {{
    {0, "drag.K_CD", "m", [](FlightConfig& c, double v) { c.drag.K_CD = v; }},
    {1, "drag.k1", "-", [](FlightConfig& c, double v) { c.drag.k1 = v; }},
    {2, "drag.k2", "-", [](FlightConfig& c, double v) { c.drag.k2 = v; }},
    {3, "drag.cd_constant", "-", [](FlightConfig& c, double v) { c.drag.cd_constant = v; }},
    {4, "drag.cd_max", "-", [](FlightConfig& c, double v) { c.drag.cd_max = v; }},
    {5, "ballast.mass_kg", "kg", [](FlightConfig& c, double v) { c.ballast.mass_kg = v; }},
    {6, "gas.free_lift", "-",
     [](FlightConfig& c, double v) {
       c.gas.free_lift = v;
       c.gas.mass_kg = flight::kUnset;
     }},
    {7, "gas.mass_kg", "kg",
     [](FlightConfig& c, double v) {
       c.gas.mass_kg = v;
       c.gas.free_lift = flight::kUnset;
     }},
    {8, "gas.temperature_offset_K", "K",
     [](FlightConfig& c, double v) { c.gas.temperature_offset_K = v; }},
    {9, "payload.mass_kg", "kg", [](FlightConfig& c, double v) { c.payload_mass_kg = v; }},
    {10, "balloon.c_add", "-", [](FlightConfig& c, double v) { c.balloon.c_add = v; }},
    {11, "balloon.film_mass_kg", "kg",
     [](FlightConfig& c, double v) { c.balloon.film_mass_kg = v; }},
    {12, "balloon.volume_m3", "m^3", [](FlightConfig& c, double v) { c.balloon.volume_m3 = v; }},
    {13, "thermal.alpha", "-", [](FlightConfig& c, double v) { c.thermal.alpha = v; }},
    {14, "thermal.tau_vis", "-", [](FlightConfig& c, double v) { c.thermal.tau_vis = v; }},
    {15, "thermal.eps", "-", [](FlightConfig& c, double v) { c.thermal.eps = v; }},
    {16, "thermal.tau_ir", "-", [](FlightConfig& c, double v) { c.thermal.tau_ir = v; }},
    {17, "thermal.albedo", "-", [](FlightConfig& c, double v) { c.thermal.albedo = v; }},
    {18, "thermal.eps_ground", "-", [](FlightConfig& c, double v) { c.thermal.eps_ground = v; }},
    {19, "thermal.sky_ir_q0", "W/m^2", [](FlightConfig& c, double v) { c.thermal.sky_ir_q0 = v; }},
    {20, "launch.time_offset_s", "s", [](FlightConfig& c, double v) { c.launch.time_unix += v; }},
    {21, "launch.latitude_deg", "deg",
     [](FlightConfig& c, double v) { c.launch.latitude_deg = v; }},
    {22, "launch.longitude_deg", "deg",
     [](FlightConfig& c, double v) { c.launch.longitude_deg = v; }},
    {23, "termination.cutdown_time_s", "s",
     [](FlightConfig& c, double v) { c.termination.cutdown_time_s = v; }},
    {24, "termination.parachute_cd_area_m2", "m^2",
     [](FlightConfig& c, double v) { c.termination.parachute_cd_area_m2 = v; }},
    {25, "gas.film_temperature_offset_K", "K",
     [](FlightConfig& c, double v) { c.gas.film_temperature_offset_K = v; }},
}};
}  // namespace

std::span<const ParameterInfo> parameter_table() {
  return kTable;
}

const ParameterInfo* find_parameter(std::string_view name) {
  for (const ParameterInfo& p : kTable)
    if (p.name == name) return &p;
  return nullptr;
}

std::string parameter_names() {
  std::string s;
  for (const ParameterInfo& p : kTable) {
    if (!s.empty()) s += ", ";
    s += p.name;
  }
  return s;
}

}  // namespace sabat::ensemble
