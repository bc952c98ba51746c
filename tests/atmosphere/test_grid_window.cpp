// The sliding window over valid times (GridOptions::max_bytes, window_slabs;
// docs/gridded-weather.md, "Memory"): a windowed dataset gives bitwise the
// values of the same dataset held whole, at any point and time, from any
// number of threads in any order, and through a whole flight; its resident
// slabs stay within window_slabs (counted, not timed); bad window keys are
// clear errors. The data: the shipped GFS file and three later valid times
// derived from it with ecCodes' grib_set (6 h apart, temperature and wind
// offsets so that each time differs), the later ones without surface fields
// (their orography is the first time's: the whole dataset's rule).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "sabat/atmosphere/grid.hpp"
#include "sabat/core/constants.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/flight/config_toml.hpp"
#include "sabat/flight/flight.hpp"

namespace sa = sabat::atmosphere;
namespace fs = std::filesystem;
using sabat::unix_time;

namespace {

constexpr double kD2R = sabat::constants::kDegToRad;
const std::string kGfs =
    std::string(SABAT_SOURCE_DIR) + "/weather/gfs/gfs.t12z.pgrbf120.2p5deg.grib2";

const fs::path& tmp() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / fmt::format("sabat-grid-window-test-{}", ::getpid());
    fs::create_directories(p);
    return p;
  }();
  return d;
}

void sh(const std::string& cmd) {
  const std::string full = fmt::format("cd '{}' && {} 2>&1", tmp().string(), cmd);
  std::string out;
  FILE* p = popen(full.c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  ASSERT_EQ(pclose(p), 0) << cmd << "\n" << out;
}

//! Four valid times 6 h apart (2011-01-15 12, 18 UTC, 16 00, 06 UTC): the GFS
//! file itself, then its isobaric levels with dataTime / dataDate moved and
//! t, u offset per time; and all four in one file.
struct Files {
  std::vector<std::string> separate;
  std::string one;
};
const Files& four_times() {
  static const Files f = [] {
    Files r;
    sh(
        fmt::format("cp {} t0.grib2 && grib_copy -w typeOfLevel=isobaricInhPa {} iso.grib2 && "
                    "grib_set -s dataTime=1800 iso.grib2 a1.grib2 && "
                    "grib_set -w shortName=t -s offsetValuesBy=3 a1.grib2 t1.grib2 && "
                    "grib_set -s dataDate=20110111,dataTime=0000 iso.grib2 a2.grib2 && "
                    "grib_set -w shortName=u -s offsetValuesBy=5 a2.grib2 b2.grib2 && "
                    "grib_set -w shortName=t -s offsetValuesBy=-2 b2.grib2 t2.grib2 && "
                    "grib_set -s dataDate=20110111,dataTime=0600 iso.grib2 a3.grib2 && "
                    "grib_set -w shortName=v -s offsetValuesBy=-4 a3.grib2 t3.grib2 && "
                    "cat t2.grib2 t0.grib2 t3.grib2 t1.grib2 > all.grib2",
                    kGfs, kGfs));
    for (int k = 0; k < 4; ++k)
      r.separate.push_back((tmp() / fmt::format("t{}.grib2", k)).string());
    r.one = (tmp() / "all.grib2").string();
    return r;
  }();
  return f;
}

std::shared_ptr<const sa::GridDataset> load(const std::vector<std::string>& files,
                                            double max_bytes = 4000e6, int slabs = 8) {
  sa::GridOptions o;
  for (const auto& f : files) o.files.emplace_back(f);
  o.max_bytes = max_bytes;
  o.window_slabs = slabs;
  return sa::GridDataset::load(o);
}

std::uint64_t bits(double x) {
  std::uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

//! Every field of the two states, bit for bit (NaN included).
::testing::AssertionResult same(const sa::AirState& a, const sa::AirState& b) {
  const double x[] = {a.T,
                      a.p,
                      a.rho,
                      a.g,
                      a.wind_e,
                      a.wind_n,
                      a.dwind_e_dt,
                      a.dwind_n_dt,
                      a.dwind_e_dlat,
                      a.dwind_n_dlat,
                      a.dwind_e_dlon,
                      a.dwind_n_dlon,
                      a.dp_dt,
                      a.dp_dlat,
                      a.dp_dlon};
  const double y[] = {b.T,
                      b.p,
                      b.rho,
                      b.g,
                      b.wind_e,
                      b.wind_n,
                      b.dwind_e_dt,
                      b.dwind_n_dt,
                      b.dwind_e_dlat,
                      b.dwind_n_dlat,
                      b.dwind_e_dlon,
                      b.dwind_n_dlon,
                      b.dp_dt,
                      b.dp_dlat,
                      b.dp_dlon};
  for (std::size_t i = 0; i < std::size(x); ++i)
    if (bits(x[i]) != bits(y[i]))
      return ::testing::AssertionFailure() << "field " << i << ": " << x[i] << " vs " << y[i];
  if (a.extrapolated != b.extrapolated || a.outside_grid != b.outside_grid)
    return ::testing::AssertionFailure() << "flags differ";
  return ::testing::AssertionSuccess();
}
::testing::AssertionResult same(const sa::SurfaceState& a, const sa::SurfaceState& b) {
  if (bits(a.ground_m) != bits(b.ground_m) || bits(a.T_ground) != bits(b.T_ground) ||
      bits(a.olr) != bits(b.olr) || bits(a.albedo) != bits(b.albedo))
    return ::testing::AssertionFailure()
           << a.ground_m << " " << a.T_ground << " vs " << b.ground_m << " " << b.T_ground;
  return ::testing::AssertionSuccess();
}

struct Probe {
  double h, lat, lon, t;
};
const double kT0 = unix_time(2011, 1, 15, 12);

//! Points over the globe (poles included), from the ground to above the data
//! top, at times from before the first to after the last valid time, in time
//! order when `sorted` (a flight's order) and at random otherwise.
std::vector<Probe> probes(unsigned seed, std::size_t n, bool sorted) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> h(0.0, 40000.0), lat(-90.0, 90.0), lon(-180.0, 360.0),
      t(kT0 - 3600.0, kT0 + 18 * 3600.0 + 3600.0);
  std::vector<Probe> p(n);
  for (auto& x : p) x = {h(rng), lat(rng) * kD2R, lon(rng) * kD2R, t(rng)};
  // Exactly on the valid times too (one time only in the stencil).
  for (std::size_t k = 0; k < 4 && k < n; ++k) p[k].t = kT0 + 6 * 3600.0 * static_cast<double>(k);
  if (sorted)
    std::sort(p.begin(), p.end(), [](const Probe& a, const Probe& b) { return a.t < b.t; });
  return p;
}

}  // namespace

// The windowed dataset (max_bytes = 0: always; two slabs) against the whole
// one: the same description of the data, and at() / surface_at() / lookup()
// bitwise the same at 1 500 points, for the four files and for one file of
// all four times.
TEST(GridWindow, WindowedEqualsWholeBitwise) {
  const Files& f = four_times();
  for (const auto& files : {f.separate, std::vector<std::string>{f.one}}) {
    const auto whole = load(files);
    const auto win = load(files, 0.0, 2);
    ASSERT_FALSE(whole->windowed());
    ASSERT_TRUE(win->windowed());
    EXPECT_EQ(whole->times_unix(), win->times_unix());
    ASSERT_EQ(win->times_unix().size(), 4u);
    EXPECT_EQ(whole->pressures_Pa(), win->pressures_Pa());
    EXPECT_EQ(whole->members(), win->members());
    EXPECT_EQ(whole->slots(), win->slots());
    EXPECT_EQ(whole->has_surface(), win->has_surface());
    EXPECT_TRUE(win->has_terrain());
    EXPECT_EQ(whole->has_terrain(), win->has_terrain());
    EXPECT_EQ(whole->has_radiation(), win->has_radiation());
    EXPECT_EQ(whole->bytes(), win->bytes());
    EXPECT_NE(win->describe().find("sliding window of 2 slabs"), std::string::npos)
        << win->describe();
    const sa::GridAtmosphere A(whole, 0, 78.925, 11.922, kT0, 0.0);
    const sa::GridAtmosphere B(win, 0, 78.925, 11.922, kT0, 0.0);
    EXPECT_EQ(bits(A.surface_temperature()), bits(B.surface_temperature()));
    EXPECT_EQ(bits(A.top_m()), bits(B.top_m()));
    sa::LookupHint ha, hb;
    for (const Probe& p : probes(7, 1500, true)) {
      // lookup() first: the hint moves on to this time's slabs, which at()
      // and surface_at() then share (else they would need a third).
      sa::SurfaceState sa_, sb_;
      ASSERT_TRUE(same(A.lookup(p.h, p.lat, p.lon, p.t, ha, &sa_),
                       B.lookup(p.h, p.lat, p.lon, p.t, hb, &sb_)));
      ASSERT_TRUE(same(sa_, sb_));
      ASSERT_TRUE(same(A.at(p.h, p.lat, p.lon, p.t), B.at(p.h, p.lat, p.lon, p.t)));
      ASSERT_TRUE(same(A.surface_at(p.lat, p.lon, p.t), B.surface_at(p.lat, p.lon, p.t)));
    }
    // The later times have no orography of their own: the first time's.
    EXPECT_NEAR(B.surface_at(-80.0 * kD2R, 160.0 * kD2R, kT0 + 18 * 3600.0).ground_m,
                A.surface_at(-80.0 * kD2R, 160.0 * kD2R, kT0).ground_m, 0.0);
    EXPECT_LE(win->window_stats().peak_resident, 2u);
  }
}

// Eviction bounds the resident slabs: with two slabs, one flight walking
// forward through the four valid times loads each once (4 loads) and never
// holds more than 2; walking back reloads, still never more than 2; no holder
// left, at most 2 stay. With window_slabs = 3 the same walk keeps 3.
TEST(GridWindow, EvictionBoundsResidentSlabs) {
  const Files& f = four_times();
  const auto win = load(f.separate, 0.0, 2);
  {
    const sa::GridAtmosphere B(win, 0, 78.925, 11.922, kT0, 0.0);
    EXPECT_EQ(win->window_stats().loads, 1u);  // the launch time alone
    EXPECT_GT(win->window_stats().slab_bytes, 0u);
    EXPECT_EQ(win->window_stats().limit, 2);
    sa::LookupHint hint;
    for (double t = kT0; t <= kT0 + 18 * 3600.0; t += 600.0) {
      B.lookup(20000.0, 78.0 * kD2R, 15.0 * kD2R, t, hint);
      EXPECT_LE(win->window_stats().resident, 2u) << t;
    }
    EXPECT_EQ(win->window_stats().loads, 4u);
    EXPECT_EQ(win->window_stats().peak_resident, 2u);
    for (double t = kT0 + 18 * 3600.0; t >= kT0; t -= 600.0)
      B.lookup(20000.0, 78.0 * kD2R, 15.0 * kD2R, t, hint);
    EXPECT_EQ(win->window_stats().loads, 6u);  // slabs 1 and 0 again
    EXPECT_EQ(win->window_stats().peak_resident, 2u);
  }
  EXPECT_LE(win->window_stats().resident, 2u);
  const auto win3 = load(f.separate, 0.0, 3);
  const sa::GridAtmosphere C(win3, 0, 78.925, 11.922, kT0, 0.0);
  sa::LookupHint hint;
  for (double t = kT0; t <= kT0 + 18 * 3600.0; t += 600.0)
    C.lookup(20000.0, 78.0 * kD2R, 15.0 * kD2R, t, hint);
  EXPECT_EQ(win3->window_stats().loads, 4u);
  EXPECT_EQ(win3->window_stats().peak_resident, 3u);
  EXPECT_EQ(win3->window_stats().resident, 3u);
}

// Threads share one window (two slabs, so that they evict each other's and
// wait for each other's loads): each of 1, 2 and 4 threads walks its own
// points in time order with its own hint (lookup) and without (at), and
// every value is bitwise the whole dataset's. While more slabs are held than the
// window keeps, more are resident: at most two per thread plus one per
// unhinted call in progress.
TEST(GridWindow, ThreadsGetTheWholeDatasetsValues) {
  const Files& f = four_times();
  const auto whole = load(f.separate);
  const sa::GridAtmosphere A(whole, 0, 78.925, 11.922, kT0, 0.0);
  for (int threads : {1, 2, 4}) {
    const auto win = load(f.separate, 0.0, 2);
    const sa::GridAtmosphere B(win, 0, 78.925, 11.922, kT0, 0.0);
    std::vector<int> bad(static_cast<std::size_t>(threads), 0);
    std::vector<std::thread> pool;
    for (int i = 0; i < threads; ++i)
      pool.emplace_back([&, i] {
        sa::LookupHint hint;
        // In time order, as flights go (random order would reload a slab
        // almost every call: correct, but slow).
        const auto pts = probes(100u + static_cast<unsigned>(i), 400, true);
        for (const Probe& p : pts) {
          sa::LookupHint ha;
          if (!same(A.lookup(p.h, p.lat, p.lon, p.t, ha), B.lookup(p.h, p.lat, p.lon, p.t, hint)))
            ++bad[static_cast<std::size_t>(i)];
          if (!same(A.at(p.h, p.lat, p.lon, p.t), B.at(p.h, p.lat, p.lon, p.t)))
            ++bad[static_cast<std::size_t>(i)];
        }
      });
    for (auto& t : pool) t.join();
    for (int i = 0; i < threads; ++i) EXPECT_EQ(bad[static_cast<std::size_t>(i)], 0) << threads;
    EXPECT_LE(win->window_stats().peak_resident,
              static_cast<std::size_t>(std::max(2, 3 * threads)));
    EXPECT_GE(win->window_stats().loads, 4u);
  }
}

// A whole flight through the four valid times (launch 2011-01-15 12 UTC from
// Ny-Alesund, 18 h; the balloon of ensembles/isa-per-axis.toml): the summary
// and the trajectory are bitwise the same from the window of two slabs as
// from the whole dataset.
TEST(GridWindow, FlightThroughTheWindowIsTheWholeDatasetsFlight) {
  const Files& f = four_times();
  sabat::flight::FlightConfig cfg = sabat::flight::load_flight_file(std::string(SABAT_SOURCE_DIR) +
                                                                    "/ensembles/isa-per-axis.toml");
  cfg.launch.latitude_deg = 78.925;
  cfg.launch.longitude_deg = 11.922;
  cfg.launch.time_unix = kT0;
  cfg.termination.max_flight_time_s = 18 * 3600.0;
  const auto whole = load(f.separate);
  const auto win = load(f.separate, 0.0, 2);
  const sa::GridAtmosphere A(whole, 0, 78.925, 11.922, kT0, 0.0);
  const sa::GridAtmosphere B(win, 0, 78.925, 11.922, kT0, 0.0);
  const auto ra = sabat::flight::simulate_flight(cfg, A);
  const auto rb = sabat::flight::simulate_flight(cfg, B);
  EXPECT_EQ(ra.summary.status, rb.summary.status);
  EXPECT_GT(ra.summary.flight_time_s, 6 * 3600.0) << ra.summary.message;  // crosses valid times
  for (auto m :
       {&sabat::flight::FlightSummary::flight_time_s,
        &sabat::flight::FlightSummary::final_altitude_m,
        &sabat::flight::FlightSummary::final_lat_deg, &sabat::flight::FlightSummary::final_lon_deg,
        &sabat::flight::FlightSummary::ceiling_m, &sabat::flight::FlightSummary::float_altitude_m,
        &sabat::flight::FlightSummary::ballast_dropped_kg})
    EXPECT_EQ(bits(ra.summary.*m), bits(rb.summary.*m));
  ASSERT_EQ(ra.trajectory.t_s.size(), rb.trajectory.t_s.size());
  for (std::size_t i = 0; i < ra.trajectory.t_s.size(); ++i) {
    ASSERT_EQ(bits(ra.trajectory.lat_deg[i]), bits(rb.trajectory.lat_deg[i])) << i;
    ASSERT_EQ(bits(ra.trajectory.lon_deg[i]), bits(rb.trajectory.lon_deg[i])) << i;
    ASSERT_EQ(bits(ra.trajectory.altitude_m[i]), bits(rb.trajectory.altitude_m[i])) << i;
  }
  // Every time was loaded; with two slabs, the integrator's trial stages on
  // either side of a valid time reload some (values unchanged).
  EXPECT_GE(win->window_stats().loads, 4u);
}

// Small data keeps the whole-dataset path (max_bytes above the fields'
// size, or files under kWindowScanFileBytes); bad window values are errors
// naming the key, the value and what is expected, in the library and in a
// flight file.
TEST(GridWindow, SmallDataIsWholeAndBadKeysAreClearErrors) {
  const Files& f = four_times();
  EXPECT_FALSE(load(f.separate)->windowed());
  EXPECT_FALSE(load(f.separate, 1.0, 2)->windowed());  // under 64 MB of files: no index pass
  auto error_of = [&](double mb, int k) {
    try {
      load(f.separate, mb, k);
    } catch (const sabat::InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no InputError)");
  };
  EXPECT_NE(error_of(0.0, 1).find("atmosphere.window_slabs = 1: expected 2 .. 100000"),
            std::string::npos)
      << error_of(0.0, 1);
  EXPECT_NE(error_of(-1e6, 8).find("atmosphere.max_grid_mb = -1: expected a memory budget >= 0"),
            std::string::npos)
      << error_of(-1e6, 8);
  EXPECT_NE(error_of(std::nan(""), 8).find("atmosphere.max_grid_mb = nan"), std::string::npos);
  const std::string base = std::string(SABAT_SOURCE_DIR) + "/ensembles/gfs-2011-01-15.toml";
  std::ifstream in(base);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_NE(text.find("[atmosphere]"), std::string::npos);
  auto file_error = [&](const std::string& line) {
    std::string t = text;
    t.replace(t.find("[atmosphere]"), 12, "[atmosphere]\n" + line);
    t.replace(t.find("\"../weather/"), 12, "\"" + std::string(SABAT_SOURCE_DIR) + "/weather/");
    const fs::path p = tmp() / "window-keys.toml";
    std::ofstream(p) << t;
    std::string what = "(no InputError)";
    try {
      sabat::flight::load_flight_file(p.string());
    } catch (const sabat::InputError& e) {
      what = e.what();
    }
    fs::remove(p);
    return what;
  };
  const std::string e1 = file_error("window_slabs = 1");
  EXPECT_NE(e1.find("atmosphere.window_slabs = 1: expected 2 .. 100000 slabs"), std::string::npos)
      << e1;
  const std::string e2 = file_error("max_grid_mb = -5.0");  // rendered -5
  EXPECT_NE(e2.find("atmosphere.max_grid_mb = -5: expected a memory budget >= 0 MB"),
            std::string::npos)
      << e2;
  EXPECT_EQ(file_error("max_grid_mb = 0.0\nwindow_slabs = 2"), "(no InputError)");
}

// A bad value in a later valid time: the index pass decodes no values, so
// the windowed dataset opens, and the slab holding it is refused when a
// flight reaches it, with the whole dataset's error (the same checks, the
// file named); the whole dataset refuses it at load. The slab is not kept:
// the next call meets the same error.
TEST(GridWindow, BadValueInALaterSlabIsTheSameInputErrorWhenReached) {
  const Files& f = four_times();
  sh("grib_set -w shortName=t,level=500 -s offsetValuesBy=300 t2.grib2 t2bad.grib2");
  const std::vector<std::string> files = {f.separate[0], f.separate[1],
                                          (tmp() / "t2bad.grib2").string(), f.separate[3]};
  auto error_of = [](const std::function<void()>& fn) {
    try {
      fn();
    } catch (const sabat::InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no InputError)");
  };
  const std::string whole = error_of([&] { load(files); });
  EXPECT_NE(whole.find("t2bad.grib2 message"), std::string::npos) << whole;
  EXPECT_NE(whole.find("t at 500 hPa is"), std::string::npos) << whole;
  EXPECT_NE(whole.find("outside the physical range 100 .. 400 K"), std::string::npos) << whole;
  const auto win = load(files, 0.0, 2);
  const sa::GridAtmosphere B(win, 0, 78.925, 11.922, kT0, 0.0);
  EXPECT_TRUE(std::isfinite(B.at(5000.0, 78.0 * kD2R, 15.0 * kD2R, kT0 + 3 * 3600.0).T));
  const double t2 = kT0 + 12 * 3600.0;
  for (int k = 0; k < 2; ++k)
    EXPECT_EQ(error_of([&] { B.at(5000.0, 78.0 * kD2R, 15.0 * kD2R, t2); }), whole);
  // Of the two good slabs one was dropped to make room; the bad one is not kept.
  EXPECT_EQ(win->window_stats().resident, 1u);
}
