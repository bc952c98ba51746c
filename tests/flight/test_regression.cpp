// Regression against stored outputs of the shipped cases, flown at the
// reference integration (flight/reference.hpp: DP5(4) at rtol 1e-10, 5 s
// maximum step). Any change of the numbers beyond the tolerances below is a
// change of the physics (or of the reference integration) and must be
// deliberate; after one, regenerate with
//   SABAT_UPDATE_REGRESSION=1 build-ci/tests/flight/test_flight --gtest_filter='Regression.*'
// and commit tests/data/regression/*.json with the reason.
//
// The rule behind the tolerances: each is at least 3x the largest change
// between the reference integration and the same flight at 10x its
// tolerances (rtol 1e-9) over the three cases, which bounds the reference's
// own integration error from above (the DP5(4) error falls with the
// tolerance: the difference is dominated by the looser run's error, ~10x
// the reference's), in both numerics builds (SABAT_FAST_NUMERICS ON and OFF:
// CI runs the suite both ways). Rounding-level changes of the code (an
// operation reordered, a faster routine of the same accuracy) move a flight
// by about its integration error, so at the reference they stay below the
// tolerances; at the default rtol 3e-4 the same changes moved the float's
// oscillation phase by up to 17 m, which is why the files are not compared
// at the default. Measured (2026-12, the test prints them), largest over
// the three cases, ON / OFF: 1.1 / 0.6 ms in event times; float altitude
// 0.008 / 0.043 m, ceiling 0.011 / 0.012 m, final altitude 0.022 / 0.153 m
// (isa-constant-cd ends descending under venting: its final altitude and
// vented gas are the most sensitive); vented gas 1.5e-4 / 1.0e-3 kg; 1.5e-4
// m/s; in the 600 s samples 0.32 / 0.17 m of altitude, 0.005 / 0.002 K of
// gas temperature, 2e-6 deg of longitude. Each test re-checks the rule (the
// 1e-9 flight within the tolerances) and that the tolerances see physics: a
// payload 0.01 % heavier (0.2 kg of 2 000) must move the flight beyond them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "sabat/flight/config.hpp"
#include "sabat/flight/flight.hpp"
#include "sabat/flight/reference.hpp"

using namespace sabat::flight;

namespace {

struct Tolerance {
  const char* key;
  double tol;
};
constexpr Tolerance kScalars[] = {{"float_reached_s", 0.01},      {"float_altitude_m", 0.2},
                                  {"float_duration_s", 0.01},     {"ceiling_m", 0.1},
                                  {"max_ascent_speed_mps", 1e-3}, {"final_altitude_m", 0.5},
                                  {"vented_gas_kg", 5e-3},        {"launch_gas_mass_kg", 1e-6}};
constexpr Tolerance kSeries[] = {{"altitude_m_every_600s", 1.0},
                                 {"gas_temperature_K_every_600s", 0.02},
                                 {"longitude_deg_every_600s", 1e-5}};

nlohmann::json snapshot(const FlightResult& r) {
  nlohmann::json j;
  const auto& s = r.summary;
  auto num = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  };
  j["status"] = std::string(to_string(s.status));
  j["float_reached_s"] = num(s.float_reached_s);
  j["float_altitude_m"] = num(s.float_altitude_m);
  j["float_duration_s"] = num(s.float_duration_s);
  j["ceiling_m"] = num(s.ceiling_m);
  j["max_ascent_speed_mps"] = num(s.max_ascent_speed_mps);
  j["final_altitude_m"] = num(s.final_altitude_m);
  j["vented_gas_kg"] = num(s.vented_gas_kg);
  j["launch_gas_mass_kg"] = num(s.launch_gas_mass_kg);
  // Every 600 s: altitude [m], gas temperature [K], longitude [deg].
  nlohmann::json alt = nlohmann::json::array(), tg = nlohmann::json::array(),
                 lon = nlohmann::json::array();
  const Trajectory& t = r.trajectory;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (std::fmod(t.t_s[i], 600.0) != 0.0) continue;
    alt.push_back(t.altitude_m[i]);
    tg.push_back(t.gas_temperature_K[i]);
    lon.push_back(t.lon_deg[i]);
  }
  j["altitude_m_every_600s"] = alt;
  j["gas_temperature_K_every_600s"] = tg;
  j["longitude_deg_every_600s"] = lon;
  return j;
}

// The quantities of `now` that differ from `ref` beyond their tolerances
// ("" when none), "key: now vs ref" each.
std::string beyond_tolerance(const nlohmann::json& now, const nlohmann::json& ref) {
  std::string out;
  if (now["status"] != ref["status"]) out += "status; ";
  for (const auto& [key, tol] : kScalars) {
    if (ref[key].is_null() || now[key].is_null()) {
      if (ref[key].is_null() != now[key].is_null()) out += std::string(key) + ": null; ";
      continue;
    }
    const double a = now[key].get<double>(), b = ref[key].get<double>();
    if (!(std::fabs(a - b) <= tol))
      out += std::string(key) + ": " + std::to_string(a) + " vs " + std::to_string(b) + "; ";
  }
  for (const auto& [key, tol] : kSeries) {
    if (now[key].size() != ref[key].size()) {
      out += std::string(key) + ": length; ";
      continue;
    }
    for (std::size_t i = 0; i < ref[key].size(); ++i) {
      const double a = now[key][i].get<double>(), b = ref[key][i].get<double>();
      if (!(std::fabs(a - b) <= tol))
        out += std::string(key) + "[" + std::to_string(i) + "] (t = " + std::to_string(600 * i) +
               " s): " + std::to_string(a) + " vs " + std::to_string(b) + "; ";
    }
  }
  return out;
}

// Prints the largest |now - ref| of each quantity (what the tolerances'
// rule is measured from, in each build: docs/performance.md, "Numerics").
void print_deviations(const std::string& name, const nlohmann::json& now,
                      const nlohmann::json& ref) {
  std::string out;
  for (const auto& [key, tol] : kScalars) {
    if (ref[key].is_null() || now[key].is_null()) continue;
    const double d = std::fabs(now[key].get<double>() - ref[key].get<double>());
    out += std::string(key) + " " + std::to_string(d) + " (tol " + std::to_string(tol) + "); ";
  }
  for (const auto& [key, tol] : kSeries) {
    double d = 0;
    for (std::size_t i = 0; i < std::min(now[key].size(), ref[key].size()); ++i)
      d = std::max(d, std::fabs(now[key][i].get<double>() - ref[key][i].get<double>()));
    out += std::string(key) + " " + std::to_string(d) + " (tol " + std::to_string(tol) + "); ";
  }
  std::printf("%s, |ref - ref at 10x its tolerances|: %s\n", name.c_str(), out.c_str());
}

void check_case(const std::string& flight_file, const std::string& name) {
  FlightConfig cfg = load_flight_file(std::string(SABAT_SOURCE_DIR) + "/" + flight_file);
  use_reference_integrator(cfg.integrator);
  const auto atm = make_atmosphere(cfg);
  const nlohmann::json now = snapshot(simulate_flight(cfg, *atm));
  const std::string path = std::string(SABAT_TEST_DATA) + "/regression/" + name + ".json";
  const char* update = std::getenv("SABAT_UPDATE_REGRESSION");
  if (update && std::string(update) == "1") {
    std::ofstream(path) << now.dump(1) << "\n";
    GTEST_SKIP() << "updated " << path;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in) << "missing " << path << " (run with SABAT_UPDATE_REGRESSION=1 to create it)";
  const nlohmann::json ref = nlohmann::json::parse(in);
  EXPECT_EQ(beyond_tolerance(now, ref), "") << name;

  // The rule: the flight at 10x the reference tolerances stays within them.
  FlightConfig looser = cfg;
  looser.integrator.rtol *= 10.0;
  looser.integrator.atol_scale *= 10.0;
  const nlohmann::json loose = snapshot(simulate_flight(looser, *atm));
  print_deviations(name, loose, now);
  EXPECT_EQ(beyond_tolerance(loose, now), "")
      << name << ": the reference's integration error approaches the tolerances";
  // And they see physics: 0.01 % more payload moves the flight beyond them.
  FlightConfig heavier = cfg;
  heavier.payload_mass_kg *= 1.0001;
  EXPECT_NE(beyond_tolerance(snapshot(simulate_flight(heavier, *atm)), now), "")
      << name << ": a 0.01 % heavier payload is within the tolerances";
}

}  // namespace

TEST(Regression, PaperCasePerAxis) {
  check_case("ensembles/isa-per-axis.toml", "isa-per-axis");
}
TEST(Regression, PaperCaseConstantCd) {
  check_case("ensembles/isa-constant-cd.toml", "isa-constant-cd");
}
TEST(Regression, DecemberSounding) {
  check_case("tests/data/regression/ny-alesund-2019-12-15.toml", "ny-alesund-2019-12-15");
}
