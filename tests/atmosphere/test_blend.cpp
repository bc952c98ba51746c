// Soundings blended in time (atmosphere/blend.hpp): exact at the soundings'
// times, exact linear blend of T, ln p and wind components between them, the
// data-top flag, the choice of the soundings and its gaps, and flights
// through a blend.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <string>

#include "sabat/atmosphere/blend.hpp"
#include "sabat/atmosphere/profile.hpp"
#include "sabat/atmosphere/readers.hpp"
#include "sabat/core/constants.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/flight/flight.hpp"
#include "sabat/io/hdf5.hpp"
#include "sabat/outputs/flight_output.hpp"

namespace sa = sabat::atmosphere;
namespace sf = sabat::flight;

namespace {

const std::string kNy = std::string(SABAT_SOURCE_DIR) + "/soundings/ny-alesund/";
const std::string kDec2 = kNy + "ID_01004_201912021200.txt";
const std::string kDec3 = kNy + "ID_01004_201912031200.txt";
const std::string kDec4 = kNy + "ID_01004_201912041200.txt";
const std::string kDec6 = kNy + "ID_01004_201912061200.txt";

sa::SoundingLevel lvl(double p_Pa, double z, double T_K, double dir, double speed) {
  sa::SoundingLevel l;
  l.p_Pa = p_Pa;
  l.z_gpm = z;
  l.T_K = T_K;
  l.wind_dir_deg = dir;
  l.wind_speed_mps = speed;
  return l;
}

// A synthetic sounding on fixed geopotential heights: isothermal layers of
// temperature T0 + dT, pressure scaled by pscale, one wind (dir, speed).
sa::Sounding synthetic(double t_unix, double dT, double pscale, double dir, double speed,
                       int n_levels = 7) {
  sa::Sounding s;
  s.source = "synthetic-" + std::to_string(static_cast<long long>(t_unix)) + ".txt";
  s.station_id = "00000";
  s.time_unix = t_unix;
  const double H[] = {0.0, 2000.0, 5000.0, 11000.0, 16000.0, 20000.0, 25000.0};
  const double T[] = {270.0, 258.0, 240.0, 215.0, 212.0, 210.0, 213.0};
  double p = 101325.0 * pscale;
  for (int i = 0; i < n_levels; ++i) {
    if (i > 0)  // hypsometric step with the layer mean temperature (any decreasing p will do)
      p *= std::exp(-sabat::constants::kG0 * (H[i] - H[i - 1]) /
                    (sabat::constants::kRAir * 0.5 * (T[i] + T[i - 1] + 2.0 * dT)));
    s.levels.push_back(lvl(p, H[i], T[i] + dT, dir, speed));
  }
  return s;
}

std::shared_ptr<const sa::SoundingProfile> profile(const sa::Sounding& s) {
  return std::make_shared<const sa::SoundingProfile>(s);
}

void expect_same(const sa::AirState& a, const sa::AirState& b) {
  EXPECT_EQ(a.T, b.T);
  EXPECT_EQ(a.p, b.p);
  EXPECT_EQ(a.rho, b.rho);
  EXPECT_EQ(a.g, b.g);
  EXPECT_EQ(a.wind_e, b.wind_e);
  EXPECT_EQ(a.wind_n, b.wind_n);
  EXPECT_EQ(a.extrapolated, b.extrapolated);
}

std::string write_flight(const std::string& name, const std::string& atmosphere,
                         const std::string& launch) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << "[launch]\ntime = \"" << launch
                      << "\"\n[gas]\nfree_lift = 0.22\n"
                         "[termination]\nmax_flight_time_s = 36000.0\n"
                         "[atmosphere]\nmodel = \"sounding\"\n"
                      << atmosphere;
  return path;
}

}  // namespace

TEST(Blend, ExactAtTheSoundingTimesAndHeldOutside) {
  const double t0 = 1.5e9, t1 = t0 + 12 * 3600.0;
  const auto a = profile(synthetic(t0, 0.0, 1.0, 270.0, 10.0));
  const auto b = profile(synthetic(t1, 8.0, 1.02, 180.0, 20.0));
  const sa::BlendedAtmosphere m({a, b}, t0);
  for (double h : {0.0, 3000.0, 15000.0, 24000.0, 40000.0}) {
    expect_same(m.at(h, 1.0, 0.2, t0), a->at(h, 1.0, 0.2, t0));
    expect_same(m.at(h, 1.0, 0.2, t0 - 3600.0), a->at(h, 1.0, 0.2, t0));
    expect_same(m.at(h, 1.0, 0.2, t1), b->at(h, 1.0, 0.2, t1));
    expect_same(m.at(h, 1.0, 0.2, t1 + 86400.0), b->at(h, 1.0, 0.2, t1));
  }
  EXPECT_EQ(m.surface_temperature(), a->surface_temperature());
  const sa::BlendedAtmosphere late({a, b}, t1);
  EXPECT_EQ(late.surface_temperature(), b->surface_temperature());
}

TEST(Blend, MidpointInterpolatesTLogPAndWindComponentsExactly) {
  const double t0 = 1.5e9, t1 = t0 + 24 * 3600.0, tm = 0.5 * (t0 + t1);
  const sa::Sounding sa0 = synthetic(t0, 0.0, 1.0, 270.0, 10.0);   // west wind: u = +10
  const sa::Sounding sb0 = synthetic(t1, 8.0, 1.02, 180.0, 20.0);  // south wind: v = +20
  const auto a = profile(sa0);
  const auto b = profile(sb0);
  const sa::BlendedAtmosphere m({a, b}, tm);
  // At the top and bottom levels (the same geopotential heights, so the same
  // geometric heights) the profiles return the level values: the blend is the
  // arithmetic mean of T and the geometric mean of p. Tolerances: a few ulps
  // of the exp/log round trip (1e-12 relative) and of the wind arithmetic.
  for (std::size_t i : {std::size_t{0}, sa0.levels.size() - 1}) {
    const double h = i == 0 ? a->bottom_m() : a->top_m();
    ASSERT_EQ(h, i == 0 ? b->bottom_m() : b->top_m());
    const sa::AirState x = m.at(h, 0.0, 0.0, tm);
    EXPECT_NEAR(x.T, 0.5 * (sa0.levels[i].T_K + sb0.levels[i].T_K), 1e-12 * x.T);
    EXPECT_NEAR(x.p, std::sqrt(sa0.levels[i].p_Pa * sb0.levels[i].p_Pa), 1e-12 * x.p);
    EXPECT_NEAR(x.rho, x.p / (sabat::constants::kRAir * x.T), 1e-12 * x.rho);
    EXPECT_NEAR(x.wind_e, 5.0, 1e-12);  // (10 + 0) / 2, never a blend of directions
    EXPECT_NEAR(x.wind_n, 10.0, 1e-12);
    EXPECT_FALSE(x.extrapolated);
  }
  // Between levels and at a quarter of the interval: weights 3/4 and 1/4 of
  // each profile's own value at the same geometric height.
  const double tq = t0 + 0.25 * (t1 - t0);
  for (double h : {1234.0, 9000.0, 18000.0}) {
    const sa::AirState x = m.at(h, 0.0, 0.0, tq), pa = a->at(h, 0.0, 0.0, tq),
                       pb = b->at(h, 0.0, 0.0, tq);
    EXPECT_NEAR(x.T, 0.75 * pa.T + 0.25 * pb.T, 1e-12 * x.T);
    EXPECT_NEAR(std::log(x.p), 0.75 * std::log(pa.p) + 0.25 * std::log(pb.p), 1e-12);
    EXPECT_NEAR(x.wind_e, 7.5, 1e-12);
    EXPECT_NEAR(x.wind_n, 5.0, 1e-12);
  }
  const std::vector<double> w = m.weights(tq);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_DOUBLE_EQ(w[0], 0.75);
  EXPECT_DOUBLE_EQ(w[1], 0.25);
}

TEST(Blend, TopIsTheLowerTopAndFlagsTheExtension) {
  const double t0 = 1.5e9, t1 = t0 + 12 * 3600.0, tm = 0.5 * (t0 + t1);
  const auto a = profile(synthetic(t0, 0.0, 1.0, 270.0, 10.0, 7));  // to 25 km'
  const auto b = profile(synthetic(t1, 0.0, 1.0, 270.0, 10.0, 6));  // to 20 km'
  const sa::BlendedAtmosphere m({a, b}, t0);
  EXPECT_EQ(m.top_m(), b->top_m());
  EXPECT_LT(m.top_m(), a->top_m());
  const double h = 0.5 * (a->top_m() + b->top_m());  // inside a, above b's top
  EXPECT_TRUE(m.at(h, 0.0, 0.0, tm).extrapolated);
  EXPECT_FALSE(m.at(h, 0.0, 0.0, t0).extrapolated);  // weight of b is 0 there
  EXPECT_FALSE(m.at(b->top_m() - 100.0, 0.0, 0.0, tm).extrapolated);
}

TEST(Blend, ChoiceFollowsConsecutiveSoundingsAndStopsAtAGap) {
  const double h = 3600.0;
  const std::vector<double> t = {0.0, 12 * h, 24 * h, 72 * h, 84 * h};
  // Launch at 6 h, 10 h flight: the 0 h and 12 h soundings.
  sa::BlendChoice c = sa::choose_blend(t, 6 * h, 16 * h, 24 * h, "x");
  EXPECT_EQ(c.first, 0u);
  EXPECT_EQ(c.last, 2u);  // 12 h < 16 h: the 24 h sounding bounds the end
  EXPECT_TRUE(c.note.empty());
  c = sa::choose_blend(t, 12 * h, 22 * h, 24 * h, "x");
  EXPECT_EQ(c.first, 1u);
  EXPECT_EQ(c.last, 2u);
  // A launch at 30 h: the 24 h sounding, then a 48 h gap: held, with a note.
  c = sa::choose_blend(t, 30 * h, 40 * h, 24 * h, "x");
  EXPECT_EQ(c.first, 2u);
  EXPECT_EQ(c.last, 2u);
  EXPECT_NE(c.note.find("48.0 h later"), std::string::npos) << c.note;
  // With a 48 h limit the gap is bridged.
  c = sa::choose_blend(t, 30 * h, 40 * h, 48 * h, "x");
  EXPECT_EQ(c.last, 3u);
  // Before the first sounding, within the gap: starts with it.
  c = sa::choose_blend(t, -6 * h, 4 * h, 24 * h, "x");
  EXPECT_EQ(c.first, 0u);
  EXPECT_EQ(c.last, 1u);
  // No sounding within the limit of the launch: an error naming the limit.
  try {
    sa::choose_blend(t, 200 * h, 210 * h, 24 * h, "[atmosphere] blend_in_time (f)");
    FAIL() << "no error";
  } catch (const sabat::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("blend_max_gap_h = 24"), std::string::npos) << e.what();
  }
}

// A flight launched at the later sounding's time flies through that sounding
// alone (the blend holds it), bit for bit; one launched at the earlier time
// blends and differs.
TEST(Blend, FlightAtASoundingTimeEqualsTheFlightThroughIt) {
  const auto d2 =
      profile(sa::read_sounding_at(kDec2, sabat::parse_iso8601("2019-12-02T12:00Z"), 1));
  const auto d3 =
      profile(sa::read_sounding_at(kDec3, sabat::parse_iso8601("2019-12-03T12:00Z"), 1));
  const sf::FlightConfig cfg = sf::load_flight_file(
      write_flight("blend-at-t1.toml", "file = \"" + kDec3 + "\"\n", "2019-12-03T12:00:00Z"));
  const sa::BlendedAtmosphere m({d2, d3}, cfg.launch.time_unix);
  const sf::FlightResult alone = sf::simulate_flight(cfg, *d3);
  const sf::FlightResult blended = sf::simulate_flight(cfg, m);
  ASSERT_EQ(alone.trajectory.t_s.size(), blended.trajectory.t_s.size());
  EXPECT_EQ(alone.trajectory.lat_deg, blended.trajectory.lat_deg);
  EXPECT_EQ(alone.trajectory.lon_deg, blended.trajectory.lon_deg);
  EXPECT_EQ(alone.trajectory.altitude_m, blended.trajectory.altitude_m);
  EXPECT_EQ(alone.summary.final_lat_deg, blended.summary.final_lat_deg);
}

// Blending a sounding with itself one day later is time-constant weather:
// the blend gives the sounding's values exactly (T and the winds a + w 0,
// the pressure p_a (p_a / p_a)^w = p_a), so the flight is the flight through
// the sounding alone, bit for bit.
TEST(Blend, TimeConstantWeatherLeavesTheFlightUnchanged) {
  const sa::Sounding s = sa::read_sounding_at(kDec2, sabat::parse_iso8601("2019-12-02T12:00Z"), 1);
  sa::Sounding later = s;
  later.time_unix += 86400.0;
  const auto a = profile(s);
  const auto b = profile(later);
  const sf::FlightConfig cfg = sf::load_flight_file(
      write_flight("blend-const.toml", "file = \"" + kDec2 + "\"\n", "2019-12-02T12:00:00Z"));
  const sa::BlendedAtmosphere m({a, b}, cfg.launch.time_unix);
  const sf::FlightResult alone = sf::simulate_flight(cfg, *a);
  const sf::FlightResult blended = sf::simulate_flight(cfg, m);
  EXPECT_EQ(alone.summary.status, blended.summary.status);
  EXPECT_EQ(alone.trajectory.lat_deg, blended.trajectory.lat_deg);
  EXPECT_EQ(alone.trajectory.lon_deg, blended.trajectory.lon_deg);
  EXPECT_EQ(alone.trajectory.altitude_m, blended.trajectory.altitude_m);
  EXPECT_EQ(alone.summary.final_lat_deg, blended.summary.final_lat_deg);
  EXPECT_EQ(alone.summary.float_altitude_m, blended.summary.float_altitude_m);
}

TEST(Blend, FlightFileChoosesAndRecordsTheSoundings) {
  // Launch 2 December 12 UT, 10 h: the 2nd and the 3rd (24 h later) blend.
  const sf::FlightConfig cfg = sf::load_flight_file(
      write_flight("blend-2-3.toml",
                   "file = \"" + kDec2 + "\"\nblend_in_time = true\nblend_files = [\"" + kNy +
                       "ID_01004_2019120[34]1200.txt\"]\n",
                   "2019-12-02T12:00:00Z"));
  ASSERT_TRUE(cfg.atmosphere.blend_in_time);
  ASSERT_EQ(cfg.atmosphere.blend_files.size(), 2u);  // the glob found the 3rd and the 4th
  const auto atm = sf::make_atmosphere(cfg);
  const std::vector<sa::SoundingUse> used = sa::soundings_used(*atm);
  ASSERT_EQ(used.size(), 2u);
  EXPECT_EQ(used[0].file, kDec2);
  EXPECT_EQ(used[0].time_unix, sabat::parse_iso8601("2019-12-02T12:00Z"));
  EXPECT_EQ(used[1].file, kDec3);
  EXPECT_EQ(used[1].time_unix, sabat::parse_iso8601("2019-12-03T12:00Z"));
  EXPECT_NE(atm->describe().find("blended linearly in time"), std::string::npos);
  // The blend moves the flight: its winds change along the flight.
  const auto alone = sf::make_atmosphere(sf::load_flight_file(
      write_flight("blend-2-alone.toml", "file = \"" + kDec2 + "\"\n", "2019-12-02T12:00:00Z")));
  const sf::FlightResult r1 = sf::simulate_flight(cfg, *atm);
  const sf::FlightResult r0 = sf::simulate_flight(cfg, *alone);
  EXPECT_GT(std::abs(r1.summary.final_lon_deg - r0.summary.final_lon_deg) +
                std::abs(r1.summary.final_lat_deg - r0.summary.final_lat_deg),
            1e-3);
  // The flight file records both soundings, with their weights at launch.
  const std::string h5 = ::testing::TempDir() + "blend-2-3.h5";
  sabat::io::write_flight_h5(h5, cfg, r1, atm->describe(), "test", used);
  const sabat::io::H5InputFile in(h5);
  EXPECT_EQ(in.strings("soundings/file"), (std::vector<std::string>{kDec2, kDec3}));
  EXPECT_EQ(in.doubles("soundings/time_unix"),
            (std::vector<double>{used[0].time_unix, used[1].time_unix}));
  EXPECT_EQ(in.doubles("soundings/weight_at_launch"), (std::vector<double>{1.0, 0.0}));
  // The echoed configuration keeps the blend.
  const std::string echo = sf::to_toml(cfg);
  EXPECT_NE(echo.find("blend_in_time = true"), std::string::npos) << echo;
}

TEST(Blend, AMissingSoundingHoldsTheLastOneAndSaysSo) {
  // 4 December 12 UT: the next sounding of the archive is the 6th (48 h).
  const sf::FlightConfig cfg = sf::load_flight_file(write_flight(
      "blend-gap.toml",
      "file = \"" + kDec4 + "\"\nblend_in_time = true\nblend_files = [\"" + kDec6 + "\"]\n",
      "2019-12-04T12:00:00Z"));
  const auto atm = sf::make_atmosphere(cfg);
  ASSERT_EQ(sa::soundings_used(*atm).size(), 1u);
  EXPECT_NE(atm->describe().find("48.0 h later"), std::string::npos) << atm->describe();
  // ... and then the flight is the flight through the 4th alone.
  const auto alone = sf::make_atmosphere(sf::load_flight_file(
      write_flight("blend-4-alone.toml", "file = \"" + kDec4 + "\"\n", "2019-12-04T12:00:00Z")));
  EXPECT_EQ(sf::simulate_flight(cfg, *atm).summary.final_lat_deg,
            sf::simulate_flight(cfg, *alone).summary.final_lat_deg);
  // A 48 h limit bridges it.
  const sf::FlightConfig wide = sf::load_flight_file(write_flight(
      "blend-gap48.toml",
      "file = \"" + kDec4 + "\"\nblend_in_time = true\nblend_max_gap_h = 48\nblend_files = [\"" +
          kDec6 + "\"]\n",
      "2019-12-04T12:00:00Z"));
  EXPECT_EQ(sa::soundings_used(*sf::make_atmosphere(wide)).size(), 2u);
  // A launch far from every sounding is an input error.
  const sf::FlightConfig far = sf::load_flight_file(
      write_flight("blend-far.toml", "file = \"" + kDec4 + "\"\nblend_in_time = true\n",
                   "2019-12-09T12:00:00Z"));
  EXPECT_THROW(sf::make_atmosphere(far), sabat::InputError);
}

TEST(Blend, BadKeysAreInputErrors) {
  auto error_of = [](const std::string& name, const std::string& atm) {
    try {
      sf::load_flight_file(write_flight(name, atm, "2019-12-02T12:00:00Z"));
    } catch (const sabat::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string f = "file = \"" + kDec2 + "\"\n";
  EXPECT_NE(error_of("b1.toml", f + "blend_files = [\"" + kDec3 + "\"]\n").find("blend_in_time"),
            std::string::npos);
  EXPECT_NE(error_of("b2.toml", f + "blend_in_time = true\nblend_files = [\"nowhere*.txt\"]\n")
                .find("blend_files"),
            std::string::npos);
  EXPECT_NE(error_of("b3.toml", f + "blend_in_time = true\nblend_max_gap_h = 0.0\n")
                .find("blend_max_gap_h"),
            std::string::npos);
  EXPECT_NE(error_of("b4.toml", f + "blend_in_time = 1\n").find("blend_in_time"),
            std::string::npos);
}

// The blend's local time change (docs/physics.md §2, §5: the fluid force's
// du/dt and the gas's Dp/Dt): the slope of its time weights, equal to a
// central difference of at() in time between the soundings (u linear, ln p
// linear in time: 1e-9 relative for u, 1e-7 for p), zero where one
// sounding is held.
TEST(Blend, TimeChangeIsTheSlopeOfTheTimeWeights) {
  const auto d2 =
      profile(sa::read_sounding_at(kDec2, sabat::parse_iso8601("2019-12-02T12:00Z"), 1));
  const auto d3 =
      profile(sa::read_sounding_at(kDec3, sabat::parse_iso8601("2019-12-03T12:00Z"), 1));
  const double t2 = sabat::parse_iso8601("2019-12-02T12:00Z");
  const sa::BlendedAtmosphere m({d2, d3}, t2);
  const double t = t2 + 30000.0, dt = 100.0;
  for (const double h : {5000.0, 15000.0, 25000.0}) {
    const sa::AirState x = m.at(h, 0.0, 0.0, t);
    const sa::AirState a = m.at(h, 0.0, 0.0, t - dt), b = m.at(h, 0.0, 0.0, t + dt);
    EXPECT_NEAR(x.dwind_e_dt, (b.wind_e - a.wind_e) / (2 * dt),
                1e-9 * std::fabs(x.dwind_e_dt) + 1e-12);
    EXPECT_NEAR(x.dwind_n_dt, (b.wind_n - a.wind_n) / (2 * dt),
                1e-9 * std::fabs(x.dwind_n_dt) + 1e-12);
    EXPECT_NEAR(x.dp_dt, (b.p - a.p) / (2 * dt), 1e-7 * std::fabs(x.dp_dt) + 1e-12);
    EXPECT_NE(x.dp_dt, 0.0);
    EXPECT_EQ(x.dwind_e_dlat, 0.0);  // a sounding is uniform in space
    const sa::AirState held = m.at(h, 0.0, 0.0, t2 + 2 * 86400.0);
    EXPECT_EQ(held.dp_dt, 0.0);
    EXPECT_EQ(held.dwind_e_dt, 0.0);
  }
}
