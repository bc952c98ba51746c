// Regression against stored outputs of the shipped cases: any change of the
// numbers beyond the tolerances below must be deliberate. After a deliberate
// physics change, regenerate with
//   SABAT_UPDATE_REGRESSION=1 build-ci/tests/flight/test_flight --gtest_filter='Regression.*'
// and commit tests/data/regression/*.json with the reason.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "sabat/flight/config.hpp"
#include "sabat/flight/flight.hpp"

using namespace sabat::flight;

namespace {

// Tolerances: the adaptive integrator's step sequence may differ in the last
// bits between compilers; with rtol 1e-6 that moves altitudes by centimetres
// and event times by milliseconds. 1 m, 1 s, 0.01 m/s, 0.01 K, 0.01 kg are
// far above that and far below any physical change worth noticing.
struct Tolerance {
  const char* key;
  double tol;
};
constexpr Tolerance kScalars[] = {{"float_reached_s", 1.0},       {"float_altitude_m", 1.0},
                                  {"float_duration_s", 1.0},      {"ceiling_m", 1.0},
                                  {"max_ascent_speed_mps", 0.01}, {"final_altitude_m", 1.0},
                                  {"vented_gas_kg", 0.01},        {"launch_gas_mass_kg", 0.01}};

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

void check_case(const std::string& flight_file, const std::string& name) {
  const FlightConfig cfg = load_flight_file(std::string(SABAT_SOURCE_DIR) + "/" + flight_file);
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
  EXPECT_EQ(now["status"], ref["status"]);
  for (const auto& [key, tol] : kScalars) {
    if (ref[key].is_null()) {
      EXPECT_TRUE(now[key].is_null()) << key;
      continue;
    }
    ASSERT_FALSE(now[key].is_null()) << key;
    EXPECT_NEAR(now[key].get<double>(), ref[key].get<double>(), tol) << name << ": " << key;
  }
  const std::pair<const char*, double> series[] = {{"altitude_m_every_600s", 1.0},
                                                   {"gas_temperature_K_every_600s", 0.01},
                                                   {"longitude_deg_every_600s", 1e-4}};
  for (const auto& [key, tol] : series) {
    ASSERT_EQ(now[key].size(), ref[key].size()) << key;
    for (std::size_t i = 0; i < ref[key].size(); ++i)
      EXPECT_NEAR(now[key][i].get<double>(), ref[key][i].get<double>(), tol)
          << name << ": " << key << "[" << i << "] (t = " << 600 * i << " s)";
  }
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
