// SoundingProfile: interpolation, extension, winds, cleaning, errors.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "sabat/atmosphere/geopotential.hpp"
#include "sabat/atmosphere/profile.hpp"
#include "sabat/atmosphere/readers.hpp"
#include "sabat/atmosphere/us76.hpp"
#include "sabat/core/error.hpp"

namespace sa = sabat::atmosphere;

namespace {

const std::string kSnd = std::string(SABAT_SOURCE_DIR) + "/soundings/";
constexpr double kKt = 0.514444;

sa::SoundingLevel lvl(double p_hPa, double z, double T_C, double dir = NAN, double kt = NAN,
                      int line = 0) {
  sa::SoundingLevel l;
  l.p_Pa = p_hPa * 100.0;
  l.z_gpm = z;
  l.T_K = T_C + 273.15;
  l.wind_dir_deg = dir;
  l.wind_speed_mps = kt * kKt;
  l.line = line;
  return l;
}

//! A synthetic sounding: US76 values at a few geopotential heights.
sa::Sounding synthetic() {
  sa::Sounding s;
  s.source = "synthetic.txt";
  s.station_id = "00000";
  s.time_unix = 0.0;
  int line = 1;
  for (double H : {0.0, 2000.0, 5000.0, 11000.0, 16000.0, 20000.0, 25000.0}) {
    const sa::Us76Point a = sa::us76(sa::geometric_from_geopotential(H));
    s.levels.push_back(lvl(a.p / 100.0, H, a.T - 273.15, 270.0, H < 10000 ? 10.0 : 20.0, ++line));
  }
  return s;
}

std::string error_of(const sa::Sounding& s) {
  try {
    sa::SoundingProfile p(s);
  } catch (const sabat::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Profile, InterpolationLogPressureAndLinearT) {
  const sa::SoundingProfile p(synthetic());
  // Exact at the levels.
  for (double H : {2000.0, 11000.0, 20000.0}) {
    const double h = sa::geometric_from_geopotential(H);
    const auto a = p.at(h, 0, 0, 0);
    const auto r = sa::us76(h);
    EXPECT_NEAR(a.T, r.T, 1e-9);
    EXPECT_NEAR(a.p / r.p, 1.0, 1e-12);
    EXPECT_FALSE(a.extrapolated);
  }
  // Midway between 11 and 16 km': T linear (isothermal layer), ln p linear in h.
  const double h1 = sa::geometric_from_geopotential(11000.0);
  const double h2 = sa::geometric_from_geopotential(16000.0);
  const double hm = 0.5 * (h1 + h2);
  const auto a = p.at(hm, 0, 0, 0);
  EXPECT_NEAR(a.T, 216.65, 1e-9);
  EXPECT_NEAR(a.p, std::sqrt(sa::us76(h1).p * sa::us76(h2).p), 1e-9 * a.p);
  EXPECT_NEAR(a.rho, a.p / (287.053 * a.T), 1e-12);
  EXPECT_NEAR(a.g, sa::gravity(hm), 1e-12);
  // In a layer with a lapse rate, log-p interpolation stays close to the
  // hydrostatic US76 value (3 km layer 2-5 km': within 0.3 %).
  const double h5 =
      0.5 * (sa::geometric_from_geopotential(0) + sa::geometric_from_geopotential(5000));
  EXPECT_NEAR(p.at(h5, 0, 0, 0).p / sa::us76(h5).p, 1.0, 3e-3);
}

TEST(Profile, WindFromTheWestBlowsEast) {
  const sa::SoundingProfile p(synthetic());
  const auto a = p.at(1000.0, 0, 0, 0);  // 270 deg, 10 kt
  EXPECT_NEAR(a.wind_e, 5.14444, 1e-5);
  EXPECT_NEAR(a.wind_n, 0.0, 1e-12);
  // Components are interpolated, never the angle: between a north wind
  // (0 deg, blowing south) and an east wind (90 deg, blowing west) the
  // midpoint has both components at half strength.
  sa::Sounding s = synthetic();
  s.levels[0].wind_dir_deg = 0.0;
  s.levels[1].wind_dir_deg = 90.0;
  s.levels[0].wind_speed_mps = s.levels[1].wind_speed_mps = 10.0;
  const sa::SoundingProfile q(s);
  const double hm = 0.5 * sa::geometric_from_geopotential(2000.0);
  const auto b = q.at(hm, 0, 0, 0);
  EXPECT_NEAR(b.wind_n, -5.0, 1e-9);
  EXPECT_NEAR(b.wind_e, -5.0, 1e-9);
  // 0 deg with 0 speed is calm.
  s.levels[0].wind_speed_mps = 0.0;
  const sa::SoundingProfile c(s);
  EXPECT_EQ(c.at(0.0, 0, 0, 0).wind_e, 0.0);
  EXPECT_EQ(c.at(0.0, 0, 0, 0).wind_n, 0.0);
}

TEST(Profile, ExtensionAboveTopContinuousAndHydrostatic) {
  const sa::SoundingProfile p(
      sa::read_sounding_at(kSnd + "ny-alesund/ID_01004_201912151200.txt", 1576411200.0));
  const double top = p.top_m();
  EXPECT_NEAR(top, sa::geometric_from_geopotential(28944.0), 1e-6);
  const auto below = p.at(top - 1e-6, 0, 0, 0);
  const auto above = p.at(top + 1e-6, 0, 0, 0);
  EXPECT_FALSE(below.extrapolated);
  EXPECT_TRUE(above.extrapolated);
  EXPECT_NEAR(above.T, below.T, 1e-6);
  EXPECT_NEAR(above.p / below.p, 1.0, 1e-9);
  EXPECT_NEAR(below.T, 273.15 - 82.9, 1e-6);
  EXPECT_NEAR(below.p, 930.0, 1e-3);
  // Hydrostatic: dp/dh = -rho g, across the US76 layer boundaries at 32 and 47 km'.
  for (double h : {top + 500.0, 31000.0, 32200.0, 40000.0, 47500.0, 60000.0, 90000.0}) {
    const double dh = 0.5;
    const double dpdh = (p.at(h + dh, 0, 0, 0).p - p.at(h - dh, 0, 0, 0).p) / (2 * dh);
    const auto a = p.at(h, 0, 0, 0);
    EXPECT_NEAR(dpdh / (-a.rho * a.g), 1.0, 1e-6) << h;
  }
  // Temperature follows the US76 lapse rates from the top's temperature.
  const double Htop = sa::geopotential_from_geometric(top);
  const double h40 = sa::geometric_from_geopotential(40000.0);
  EXPECT_NEAR(p.at(h40, 0, 0, 0).T,
              below.T + sa::us76_temperature_geopotential(40000.0) -
                  sa::us76_temperature_geopotential(Htop),
              1e-9);
  // Winds held at the top value (9.0 hPa: 315 deg, 56 kt).
  const auto w = p.at(40000.0, 0, 0, 0);
  const double s = 56 * kKt, d = 315.0 * M_PI / 180.0;
  EXPECT_NEAR(w.wind_e, -s * std::sin(d), 1e-9);
  EXPECT_NEAR(w.wind_n, -s * std::cos(d), 1e-9);
  EXPECT_GT(p.wind_top_m(), p.top_m());  // the wind-only top level
}

TEST(Profile, ExtensionBelowBottom) {
  const sa::SoundingProfile p(synthetic());
  const double b = p.bottom_m();
  EXPECT_NEAR(b, 0.0, 1e-9);
  const auto a = p.at(-300.0, 0, 0, 0);
  EXPECT_TRUE(a.extrapolated);
  // The synthetic bottom is US76 sea level: the extension is US76 itself.
  EXPECT_NEAR(a.T, sa::us76(-300.0).T, 1e-9);
  EXPECT_NEAR(a.p / sa::us76(-300.0).p, 1.0, 1e-12);
  EXPECT_NEAR(p.at(b - 1e-7, 0, 0, 0).p / p.at(b + 1e-7, 0, 0, 0).p, 1.0, 1e-9);
  EXPECT_NEAR(a.wind_e, 10 * kKt, 1e-9);  // bottom wind held
}

TEST(Profile, BoiCleaningBelowGroundAndDuplicates) {
  const sa::SoundingProfile p(
      sa::read_sounding_file(kSnd + "wyoming_text_list/72681_BOI_2010-12-09_12Z.html").front());
  // 1000 and 925 hPa (185, 822 m) are below the 874 m station: dropped.
  // Heights converted at Boise's latitude (43.57 N, from the page).
  const double lat = p.latitude_deg();
  EXPECT_NEAR(lat, 43.57, 0.01);
  EXPECT_NEAR(p.bottom_m(), sa::geometric_height(874.0, lat * M_PI / 180.0), 1e-9);
  EXPECT_DOUBLE_EQ(p.surface_elevation_m(), 874.0);
  EXPECT_NEAR(p.surface_temperature(), 273.05, 1e-9);
  // 134 levels - 2 below ground - 2 repeated pressures.
  EXPECT_EQ(p.thermo_levels(), 130u);
  bool dup = false, ground = false;
  for (const auto& w : p.warnings()) {
    dup |=
        w.find("repeated pressure") != std::string::npos && w.find("81, 127") != std::string::npos;
    ground |= w.find("below the station elevation") != std::string::npos;
  }
  EXPECT_TRUE(dup);
  EXPECT_TRUE(ground);
  // At 115 hPa the first (15240 m) level is the one kept.
  const auto a = p.at(sa::geometric_height(15240.0, lat * M_PI / 180.0), 0, 0, 0);
  EXPECT_NEAR(a.p, 11500.0, 1e-6);
  EXPECT_NEAR(p.top_m(), sa::geometric_height(32485.0, lat * M_PI / 180.0), 1e-9);
  // Pressure strictly decreasing with height everywhere.
  double prev = 2e5;
  for (double h = 0; h < 40000; h += 37.0) {
    const double q = p.at(h, 0, 0, 0).p;
    EXPECT_LT(q, prev) << h;
    prev = q;
  }
  EXPECT_NE(p.describe().find("72681"), std::string::npos);
  EXPECT_NE(p.describe().find("2010-12-09T12:00:00Z"), std::string::npos);
}

TEST(Profile, HeightsFromPressureForIgraLevels) {
  // Vienna: the surface and the significant levels have no GPH.
  const auto v = sa::read_sounding_file(kSnd + "igra2/AUM00011035-data.txt.gz");
  const sa::SoundingProfile p(v.front());
  // Surface 992 hPa, 3.8 degC, below 925 hPa at 763 m: hypsometric ~ 199 m
  // (Wien Hohe Warte is at about 200 m).
  EXPECT_NEAR(p.bottom_m(), 199.0, 5.0);
  EXPECT_NEAR(p.surface_temperature(), 276.95, 1e-9);
  EXPECT_GT(p.thermo_levels(), 30u);
  EXPECT_GT(p.top_m(), 30000.0);
  // Every Vienna sounding builds a profile.
  int ok = 0;
  for (const auto& s : v) {
    const sa::SoundingProfile q(s);
    ok += q.top_m() > 5000.0;
  }
  EXPECT_EQ(ok, 321);
}

TEST(Profile, SantaremFirstLevelWithoutHeight) {
  const sa::SoundingProfile p(
      sa::read_sounding_file(
          kSnd + "wyoming_text_list/82244_Santarem_2012-01-01_00Z_no-station-coords.html")
          .front());
  // 1002 hPa, 29.0 degC, 2 hPa below 1000 hPa at 74 m: 74 - (R T/g) ln(1002/1000) = 56 m.
  EXPECT_NEAR(p.bottom_m(), 56.3, 0.2);
  EXPECT_NEAR(p.surface_elevation_m(), p.bottom_m(), 1e-12);  // elevation unknown
  // 0 deg, 4 kt at the surface: a north wind, blowing south.
  const auto a = p.at(p.bottom_m(), 0, 0, 0);
  EXPECT_NEAR(a.wind_n, -4 * kKt, 1e-9);
  EXPECT_NEAR(a.wind_e, 0.0, 1e-9);
}

TEST(Profile, EveryShippedSoundingBuilds) {
  for (const char* f :
       {"wyoming_text_list/72357_OUN_2023-05-22_12Z.html", "wyoming_text_list/94975.2013070200.txt",
        "wyoming_text_list/94975.2013070900.txt", "wyoming_csv_new/72681_BOI_2010-12-09_12Z.csv",
        "igra2/USM00070026-data.txt", "igra2/soundingData_2021021600-OUN.txt",
        "igra2/soundingData_2023013012-OUN.txt", "igra2/soundingData_2020102700-OUN.txt",
        "wyoming_derived_csv/ID_48698_201912151200.txt"}) {
    for (const auto& s : sa::read_sounding_file(kSnd + f)) {
      const sa::SoundingProfile p(s);
      EXPECT_GT(p.top_m(), 5000.0) << f;
      EXPECT_GE(p.wind_levels(), 2u) << f;
      for (double h = p.bottom_m() - 500; h < 60000; h += 250) {
        const auto a = p.at(h, 0, 0, 0);
        ASSERT_TRUE(std::isfinite(a.p) && a.p > 0 && a.T > 100 && std::isfinite(a.wind_e))
            << f << h;
      }
    }
  }
  // Hobart 2013-07-02: winds only to 100 hPa; above them the wind is held and flagged.
  const sa::SoundingProfile h(
      sa::read_sounding_file(kSnd + "wyoming_text_list/94975.2013070200.txt").front());
  EXPECT_LT(h.wind_top_m(), 17000.0);
  EXPECT_TRUE(h.at(18000.0, 0, 0, 0).extrapolated);
  EXPECT_FALSE(h.at(10000.0, 0, 0, 0).extrapolated);
}

TEST(Profile, UnusableSoundingsAreErrors) {
  sa::Sounding s = synthetic();
  // Too short: top below 5 km (a US76 level, hydrostatically consistent
  // with the two below it).
  s.levels.resize(2);
  const sa::Us76Point top = sa::us76(sa::geometric_from_geopotential(4000.0));
  s.levels.push_back(lvl(top.p / 100.0, 4000.0, top.T - 273.15, NAN, NAN, 42));
  std::string m = error_of(s);
  EXPECT_NE(m.find("synthetic.txt:42"), std::string::npos) << m;
  EXPECT_NE(m.find("too short"), std::string::npos) << m;
  // Too few levels with p, z and T.
  s = synthetic();
  for (std::size_t k = 2; k < s.levels.size(); ++k) s.levels[k].T_K = NAN;
  m = error_of(s);
  EXPECT_NE(m.find("synthetic.txt:2"), std::string::npos) << m;
  EXPECT_NE(m.find("only 2 usable"), std::string::npos) << m;
  // No usable level at all (winds only, like the 1948 Bourke file).
  s = synthetic();
  for (auto& l : s.levels) l.T_K = NAN;
  m = error_of(s);
  EXPECT_NE(m.find("no usable level"), std::string::npos) << m;
  // Non-monotonic: heights scrambled.
  s = synthetic();
  for (int k = 0; k < 10; ++k)
    s.levels.push_back(lvl(900.0 - k, 500.0 - k, 0.0, NAN, NAN, 100 + k));
  m = error_of(s);
  EXPECT_NE(m.find("synthetic.txt:100"), std::string::npos) << m;
  EXPECT_NE(m.find("not monotonic"), std::string::npos) << m;
}

// The lookup returns the sounding's own values at its levels. Each level is
// found by its pressure (bisection on the profile's monotonic p(h)), so the
// check does not depend on how heights are converted: where p(h) = p_i the
// profile must give the level's temperature and wind. Tolerances: the
// bisection brackets h to 1e-7 m; T and the wind change by less than 0.1 K/m
// and 0.1 (m/s)/m in this sounding, so 1e-6 K and 1e-6 m/s are far above the
// bracket's effect and far below any interpolation slip (a level shifted by
// one row moves T by > 0.1 K).
TEST(Profile, LookupReturnsTheSoundingsLevels) {
  const sa::Sounding snd =
      sa::read_sounding_file(kSnd + "wyoming_text_list/72357_OUN_2023-05-22_12Z.html").front();
  const sa::SoundingProfile p(snd);
  const double p_bottom = p.at(p.bottom_m(), 0, 0, 0).p, p_top = p.at(p.top_m(), 0, 0, 0).p;
  std::size_t checked = 0, with_wind = 0;
  for (const sa::SoundingLevel& l : snd.levels) {
    if (std::isnan(l.p_Pa) || std::isnan(l.z_gpm) || std::isnan(l.T_K)) continue;
    // (exp(ln p) at the ends may differ from p_i in the last bit)
    if (l.p_Pa > p_bottom * (1 + 1e-12) || l.p_Pa < p_top * (1 - 1e-12)) continue;
    double lo = p.bottom_m(), hi = p.top_m();
    while (hi - lo > 1e-7) {
      const double mid = 0.5 * (lo + hi);
      (p.at(mid, 0, 0, 0).p > l.p_Pa ? lo : hi) = mid;
    }
    const sa::AirState a = p.at(0.5 * (lo + hi), 0, 0, 0);
    EXPECT_NEAR(a.T, l.T_K, 1e-6) << "line " << l.line;
    EXPECT_NEAR(a.rho, a.p / (287.053 * a.T), 1e-12 * a.rho) << "line " << l.line;
    ++checked;
    if (!std::isnan(l.wind_dir_deg) && !std::isnan(l.wind_speed_mps)) {
      // (the bracket's midpoint may sit 1e-8 m above the top wind level)
      const sa::AirState w = p.at(std::min(0.5 * (lo + hi), p.wind_top_m()), 0, 0, 0);
      EXPECT_FALSE(w.extrapolated) << "line " << l.line;
      const double dir = l.wind_dir_deg * 3.14159265358979323846 / 180.0;
      EXPECT_NEAR(w.wind_e, -l.wind_speed_mps * std::sin(dir), 1e-6) << "line " << l.line;
      EXPECT_NEAR(w.wind_n, -l.wind_speed_mps * std::cos(dir), 1e-6) << "line " << l.line;
      ++with_wind;
    }
  }
  // Every level of the thermodynamic grid was found and checked.
  EXPECT_EQ(checked, p.thermo_levels());
  EXPECT_GT(with_wind, p.thermo_levels() / 2);
}

// The one geopotential -> geometric conversion (geopotential.hpp), used by
// soundings and grids, against an independent reference: WGS84 normal
// gravity (Somigliana, NIMA TR8350.2 2000 Eq. 4-1) with its height expansion
// (Eq. 4-3), g(h) = g_s [1 - 2/a (1 + f + m - 2 f sin^2 phi) h + 3 h^2 / a^2],
// integrated in closed form: Z g0 = g_s [h - (1 + f + m - 2 f sin^2 phi) h^2 / a
// + h^3 / a^2], solved for h by Newton. At 79 N, Z = 30 km: 30 069.5 m, 72.8 m
// below the 45-degree (USSA-1976 mean-radius) formula. List's gravity formula
// differs from WGS84 by ~1e-5 relative (0.3 m at 30 km) and the h^3 term of
// the expansion is ~1e-7 relative: tolerance 0.5 m.
TEST(Geopotential, SoundingConversionAgainstWgs84NormalGravity) {
  auto wgs84_h = [](double Z, double lat_deg) {
    const double a = 6378137.0, f = 1.0 / 298.257223563, m = 0.00344978650684;
    const double s2 = std::pow(std::sin(lat_deg * M_PI / 180.0), 2);
    const double gs =
        9.7803253359 * (1.0 + 0.00193185265241 * s2) / std::sqrt(1.0 - 0.00669437999013 * s2);
    const double c = 1.0 + f + m - 2.0 * f * s2;
    double h = Z;
    for (int i = 0; i < 20; ++i) {
      const double F = gs * (h - c * h * h / a + h * h * h / (a * a)) - 9.80665 * Z;
      const double dF = gs * (1.0 - 2.0 * c * h / a + 3.0 * h * h / (a * a));
      h -= F / dF;
    }
    return h;
  };
  const double lat = 79.0 * M_PI / 180.0;
  const double h = sa::geometric_height(30000.0, lat);
  EXPECT_NEAR(h, wgs84_h(30000.0, 79.0), 0.5);
  EXPECT_NEAR(h, 30069.5, 0.5);
  EXPECT_NEAR(sa::geometric_from_geopotential(30000.0) - h, 72.8, 0.5);
  EXPECT_NEAR(sa::geometric_height(30000.0, 45.0 * M_PI / 180.0), wgs84_h(30000.0, 45.0), 0.5);
  // The inverse and the gravity of the same conversion.
  EXPECT_NEAR(sa::geopotential_height(h, lat), 30000.0, 1e-6);
  const sa::GeopotentialConversion conv(lat);
  // g dh = g0 dZ: a centred difference of Z(h) over +-1 m (error ~1e-13 relative).
  EXPECT_NEAR(conv.gravity(h),
              9.80665 * (conv.geopotential(h + 1.0) - conv.geopotential(h - 1.0)) / 2.0, 1e-9);
  // A sounding with a station latitude converts with it: the 30 km' level
  // sits at 30 069.5 m, and its gravity is the conversion's.
  sa::Sounding s = synthetic();
  s.lat_deg = 79.0;
  const sa::Us76Point top = sa::us76(sa::geometric_from_geopotential(30000.0));
  s.levels.push_back(lvl(top.p / 100.0, 30000.0, top.T - 273.15, 270.0, 20.0, 99));
  const sa::SoundingProfile p(s);
  EXPECT_NEAR(p.top_m(), h, 1e-6);
  EXPECT_NEAR(p.at(h, 0, 0, 0).g, conv.gravity(h), 1e-12);
}

// The 6 December 2019 Ny-Alesund sounding: +18.8 C at 8 m under -6.1 C at
// 16 m and -5.1 C at 48 m. The 8 m level is dropped with a warning and the
// surface temperature is the 16 m level's.
TEST(Profile, WarmLowestLevelIsRejectedWithAWarning) {
  const sa::Sounding s =
      sa::read_sounding_file(kSnd + "ny-alesund/ID_01004_201912061200.txt").front();
  const sa::SoundingProfile p(s);
  EXPECT_NEAR(p.surface_temperature(), -6.1 + 273.15, 1e-9);
  bool warned = false;
  for (const std::string& w : p.warnings())
    warned = warned || w.find("dropped the lowest level") != std::string::npos;
  EXPECT_TRUE(warned);
  // A strong but real surface inversion is kept: 4 K over 8 m, and 12 K over 200 m.
  for (const auto& [dT, dz] : {std::pair{4.0, 8.0}, std::pair{-12.0, 200.0}}) {
    sa::Sounding q = synthetic();
    q.levels[1].z_gpm = dz;
    q.levels[1].p_Pa = q.levels[0].p_Pa * std::exp(-9.80665 * dz / (287.053 * 288.0));
    q.levels[1].T_K = q.levels[0].T_K - dT;
    const sa::SoundingProfile r(q);
    EXPECT_NEAR(r.surface_temperature(), q.levels[0].T_K, 1e-9) << dT << " K in " << dz << " m";
  }
}
