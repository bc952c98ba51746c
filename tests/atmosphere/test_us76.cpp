// USSA-1976 against the standard's values (docs/physics.md §8) and the
// reference tables in tests/data/reference/.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "sabat/atmosphere/us76.hpp"

namespace sa = sabat::atmosphere;

namespace {

const std::string kRef = std::string(SABAT_TEST_DATA) + "/reference/";

//! The PDAS tables were computed with REARTH = 6369.0 km instead of the
//! standard's r0 (reference README): the geometric altitude whose USSA-1976
//! geopotential equals the one PDAS used for the table's altitude h.
double pdas_altitude(double h_m) {
  const double r_pdas = 6369.0e3;
  return sa::geometric_from_geopotential(r_pdas * h_m / (r_pdas + h_m));
}

//! One unit in the last printed digit of a number as written in a table.
double last_digit_unit(const std::string& text) {
  std::string mantissa = text;
  int exponent = 0;
  const auto e = text.find_first_of("eE");
  if (e != std::string::npos) {
    mantissa = text.substr(0, e);
    exponent = std::stoi(text.substr(e + 1));
  }
  const auto dot = mantissa.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(mantissa.size() - dot - 1);
  return std::pow(10.0, exponent - decimals);
}

struct Row {
  double h_km;
  std::vector<std::string> cols;
};

std::vector<Row> read_table(const std::string& path, int skip) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::vector<Row> rows;
  std::string line;
  for (int i = 0; i < skip && std::getline(in, line); ++i) {
  }
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::vector<std::string> cols;
    std::string c;
    while (ss >> c) cols.push_back(c);
    if (cols.empty()) continue;
    rows.push_back(Row{std::stod(cols[0]), cols});
  }
  return rows;
}

}  // namespace

TEST(Us76, ExactValuesOfPhysicsDoc) {
  struct Case {
    double h, T, p, rho;
  };
  // docs/physics.md §8 (geometric altitude); NaN rho = not given.
  const Case cases[] = {{11000, 216.774, 22700.0, NAN},
                        {20000, 216.650, 5529.31, 0.0889099},
                        {32000, 228.490, 889.064, 0.0135552},
                        {47000, 269.684, 115.851, NAN},
                        {86000, 186.946, 0.37338, NAN}};
  for (const Case& c : cases) {
    const sa::Us76Point a = sa::us76(c.h);
    EXPECT_NEAR(a.T, c.T, 0.0005) << c.h;
    // 6 significant digits: relative 5e-6 (+ rounding).
    EXPECT_NEAR(a.p, c.p, 6e-6 * c.p + (c.h == 11000 ? 0.05 : 0.0)) << c.h;
    if (!std::isnan(c.rho)) {
      EXPECT_NEAR(a.rho, c.rho, 6e-6 * c.rho) << c.h;
    }
  }
}

TEST(Us76, SeaLevelAndLayerBasesFromCoesaDefinition) {
  const sa::Us76Point a = sa::us76(0.0);
  EXPECT_DOUBLE_EQ(a.T, 288.15);
  EXPECT_DOUBLE_EQ(a.p, 101325.0);
  EXPECT_NEAR(a.rho, 1.225, 5e-4);
  EXPECT_DOUBLE_EQ(a.g, 9.80665);
  // pdas_atmos_coesa.txt: p/p0 at the bases 11 and 20 km' (13 digits printed).
  // Agreement to 1e-8 relative (the residue comes from the last digits of GMR).
  EXPECT_NEAR(sa::us76(sa::geometric_from_geopotential(11000.0)).p / 101325.0, 0.2233611050922,
              0.2233611050922 * 2.5e-8);
  EXPECT_NEAR(sa::us76(sa::geometric_from_geopotential(20000.0)).p / 101325.0, 0.0540329501078,
              0.0540329501078 * 2.5e-8);
  // NOAA-S/T 76-1562 (quoted in the reference README): H = 11000 m <-> Z = 11019 m,
  // T = 216.650 K, p = 2.26320e4 Pa, rho = 3.63918e-1 kg/m^3.
  EXPECT_NEAR(sa::geometric_from_geopotential(11000.0), 11019.0, 0.5);
  const sa::Us76Point b = sa::us76(sa::geometric_from_geopotential(11000.0));
  EXPECT_NEAR(b.T, 216.650, 1e-9);
  EXPECT_NEAR(b.p, 2.26320e4, 0.5);
  EXPECT_NEAR(b.rho, 3.63918e-1, 5e-7);
}

TEST(Us76, GeopotentialNotGeometricLayers) {
  // At 32 km geometric, H = 31 839.8 m': the 32 km' layer base is ~160 m higher.
  EXPECT_NEAR(32000.0 - sa::geopotential_from_geometric(32000.0), 160.2, 0.1);
  // Feeding h as if it were H gives the temperature 0.16 K too warm and the
  // pressure 2.4 % too low: the reference values tell them apart.
  EXPECT_NEAR(sa::us76(32000.0).T, 228.490, 0.0005);
  EXPECT_NEAR(sa::us76_temperature_geopotential(32000.0), 228.650, 1e-9);
  EXPECT_NEAR(sa::us76(32000.0).p, 889.064, 0.005);
  const double p_wrong = sa::us76(sa::geometric_from_geopotential(32000.0)).p;
  EXPECT_NEAR(p_wrong / 889.064 - 1.0, -0.0237, 0.0005);
  // Round trip.
  for (double h : {-5000.0, 0.0, 1234.5, 32000.0, 86000.0}) {
    EXPECT_NEAR(sa::geometric_from_geopotential(sa::geopotential_from_geometric(h)), h, 1e-8);
  }
  EXPECT_NEAR(sa::gravity(32000.0), 9.80665 * std::pow(6356766.0 / 6388766.0, 2), 1e-12);
}

TEST(Us76, LapseRatesPerGeopotentialLayer) {
  EXPECT_DOUBLE_EQ(sa::us76_lapse_rate(-1000.0), -0.0065);
  EXPECT_DOUBLE_EQ(sa::us76_lapse_rate(5000.0), -0.0065);
  EXPECT_DOUBLE_EQ(sa::us76_lapse_rate(15000.0), 0.0);
  EXPECT_DOUBLE_EQ(sa::us76_lapse_rate(25000.0), 0.0010);
  EXPECT_DOUBLE_EQ(sa::us76_lapse_rate(40000.0), 0.0028);
  EXPECT_DOUBLE_EQ(sa::us76_lapse_rate(49000.0), 0.0);
  EXPECT_DOUBLE_EQ(sa::us76_lapse_rate(60000.0), -0.0028);
  EXPECT_DOUBLE_EQ(sa::us76_lapse_rate(80000.0), -0.0020);
  EXPECT_DOUBLE_EQ(sa::us76_lapse_rate(90000.0), 0.0);
}

TEST(Us76, Pdas_si1_Table_GeometricMinus2To86km) {
  const auto rows = read_table(kRef + "pdas_atmos_si1.prt", 2);
  ASSERT_EQ(rows.size(), 45u);  // -2 .. 86 km every 2 km
  for (const Row& r : rows) {
    const sa::Us76Point a = sa::us76(pdas_altitude(r.h_km * 1000.0));
    // Below 20 km the REARTH difference is below the printed precision.
    if (r.h_km <= 20.0) {
      EXPECT_NEAR(sa::us76(r.h_km * 1000.0).p, std::stod(r.cols[5]), last_digit_unit(r.cols[5]));
    }
    // columns: alt sigma delta theta temp press dens ...
    EXPECT_NEAR(a.T, std::stod(r.cols[4]), last_digit_unit(r.cols[4])) << r.h_km;
    EXPECT_NEAR(a.p, std::stod(r.cols[5]), last_digit_unit(r.cols[5])) << r.h_km;
    EXPECT_NEAR(a.rho, std::stod(r.cols[6]), last_digit_unit(r.cols[6])) << r.h_km;
  }
}

TEST(Us76, Pdas_si2_Table_GeometricMinusHalfTo20km) {
  const auto rows = read_table(kRef + "pdas_atmos_si2.prt", 2);
  ASSERT_EQ(rows.size(), 42u);  // -0.5 .. 20 km every 0.5 km
  for (const Row& r : rows) {
    const sa::Us76Point a = sa::us76(pdas_altitude(r.h_km * 1000.0));
    EXPECT_NEAR(a.T, std::stod(r.cols[4]), last_digit_unit(r.cols[4])) << r.h_km;
    // Integer pascals, truncated rather than rounded (reference README): 1.5 Pa.
    EXPECT_NEAR(a.p, std::stod(r.cols[5]), 1.5) << r.h_km;
    EXPECT_NEAR(a.rho, std::stod(r.cols[6]), last_digit_unit(r.cols[6])) << r.h_km;
  }
}

TEST(Us76, Lhmet_Table_Geometric0To86km) {
  // Two column groups side by side: alt g p[hPa] T rho | alt g p T rho.
  std::ifstream in(kRef + "lhmet_us-standard-atmosphere.txt");
  ASSERT_TRUE(in.good());
  std::string line;
  for (int i = 0; i < 3; ++i) std::getline(in, line);
  int checked = 0;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::vector<std::string> c;
    std::string tok;
    while (ss >> tok) c.push_back(tok);
    // Densities above 50 km are written "5.7 × 10−4": check only T and p there.
    for (std::size_t g = 0; g + 4 < c.size(); g += 5) {
      if (c[g] == "-999") break;
      const double h_km = std::stod(c[g]);
      if (h_km > 86.0) break;
      const sa::Us76Point a = sa::us76(h_km * 1000.0);
      // The table is good to 3-5 significant digits (reference README), not
      // always to its last printed digit (1001.20 hPa at 0.1 km for 1001.29):
      // tolerance max(one unit in the last digit, 1e-4 relative).
      auto tol = [](const std::string& t) {
        return std::max(last_digit_unit(t), 1e-4 * std::abs(std::stod(t)));
      };
      EXPECT_NEAR(a.p / 100.0, std::stod(c[g + 2]), tol(c[g + 2])) << h_km;
      EXPECT_NEAR(a.T, std::stod(c[g + 3]), tol(c[g + 3])) << h_km;
      const bool times_ten = c.size() > g + 5 && c[g + 5].find("\u00d7") != std::string::npos;
      if (!times_ten) {
        EXPECT_NEAR(a.rho, std::stod(c[g + 4]), tol(c[g + 4])) << h_km;
      }
      ++checked;
      if (times_ten) break;
    }
  }
  EXPECT_GE(checked, 76);  // rows 0 .. 85 km
}

TEST(Us76, AboveTopIsothermalNeverNaN) {
  const sa::Us76Point top = sa::us76(86000.0);
  for (double h : {90000.0, 120000.0, 500000.0, 1.0e7}) {
    const sa::Us76Point a = sa::us76(h);
    EXPECT_DOUBLE_EQ(a.T, top.T);
    EXPECT_TRUE(a.p > 0.0 && a.p < top.p) << h;
    EXPECT_TRUE(std::isfinite(a.rho)) << h;
  }
  // Hydrostatic above 86 km: dp/dh = -rho g.
  const double h = 95000.0, dh = 1.0;
  const double dpdh = (sa::us76(h + dh).p - sa::us76(h - dh).p) / (2 * dh);
  const sa::Us76Point a = sa::us76(h);
  EXPECT_NEAR(dpdh / (-a.rho * a.g), 1.0, 1e-4);
}

TEST(Us76, StandardAtmosphereInterface) {
  const sa::StandardAtmosphere calm;
  const sa::StandardAtmosphere windy(3.0, -4.0);
  const auto a = calm.at(32000.0, 0.1, 0.2, 0.0);
  EXPECT_NEAR(a.T, 228.490, 0.0005);
  EXPECT_NEAR(a.p, 889.064, 0.005);
  EXPECT_NEAR(a.rho, 0.0135552, 1e-7);
  EXPECT_EQ(a.wind_e, 0.0);
  EXPECT_FALSE(a.extrapolated);
  const auto b = windy.at(10000.0, 0.0, 0.0, 0.0);
  EXPECT_EQ(b.wind_e, 3.0);
  EXPECT_EQ(b.wind_n, -4.0);
  EXPECT_TRUE(windy.at(90000.0, 0, 0, 0).extrapolated);
  EXPECT_EQ(calm.surface_temperature(), 288.15);
  EXPECT_EQ(calm.top_m(), 86000.0);
  EXPECT_NE(calm.describe().find("1976"), std::string::npos);
  // Hydrostatic inside: dp/dh = -rho g.
  for (double h : {1000.0, 15000.0, 25000.0, 40000.0, 60000.0}) {
    const double dpdh = (calm.at(h + 0.5, 0, 0, 0).p - calm.at(h - 0.5, 0, 0, 0).p);
    const auto s = calm.at(h, 0, 0, 0);
    EXPECT_NEAR(dpdh / (-s.rho * s.g), 1.0, 1e-5) << h;
  }
}
