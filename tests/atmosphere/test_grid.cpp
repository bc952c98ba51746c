// Gridded atmosphere (grid.hpp): values against ecCodes' own grib_get,
// exact interpolation of linear fields, the antimeridian and the poles, time
// interpolation between derived valid times, GRIB1 members, a flight through
// a uniform grid against the same flight through the equivalent sounding,
// and every bad input's error. Derived files are made with ecCodes' tools
// (grib_copy, grib_set) and netcdf-bin's ncgen from CDL text, in a
// temporary directory.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "sabat/atmosphere/blend.hpp"
#include "sabat/atmosphere/geopotential.hpp"
#include "sabat/atmosphere/grid.hpp"
#include "sabat/atmosphere/profile.hpp"
#include "sabat/atmosphere/readers.hpp"
#include "sabat/atmosphere/us76.hpp"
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
const std::string kEra5 = std::string(SABAT_SOURCE_DIR) + "/weather/era5/era5-levels-members.grib";

const fs::path& tmp() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / fmt::format("sabat-grid-test-{}", ::getpid());
    fs::create_directories(p);
    return p;
  }();
  return d;
}

std::string run(const std::string& cmd) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return "popen failed";
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int rc = pclose(p);
  EXPECT_EQ(rc, 0) << cmd << "\n" << out;
  return out;
}

//! The value grib_get reports at the grid point (lat, lon) for the message selection.
double grib_get(const std::string& file, const std::string& where, double lat, double lon) {
  const std::string out =
      run(fmt::format("grib_get -F %.10g -l {},{},1 -w {} {}", lat, lon, where, file));
  return std::stod(out);
}

//! A file derived once per test run by a shell command writing `name` in tmp().
std::string derived(const std::string& name, const std::string& cmd) {
  const fs::path f = tmp() / name;
  if (!fs::exists(f)) run(fmt::format("cd {} && {}", tmp().string(), cmd));
  return f.string();
}

//! Two GFS files a day apart, derived with ecCodes' tools: A is the shipped
//! file's isobaric levels, B the same one day later (the run of 2011-01-11,
//! +120 h) with t raised by 6 K.
std::pair<std::string, std::string> two_valid_times() {
  std::string a = derived("iso.grib2",
                          fmt::format("grib_copy -w typeOfLevel=isobaricInhPa {} iso.grib2", kGfs));
  std::string b =
      derived("iso-next.grib2",
              "grib_set -s dataDate=20110111 iso.grib2 b0.grib2 && grib_set -w shortName=t -s "
              "offsetValuesBy=6 b0.grib2 iso-next.grib2");
  return {std::move(a), std::move(b)};
}

std::shared_ptr<const sa::GridDataset> load(std::vector<std::string> files,
                                            std::vector<int> members = {}) {
  sa::GridOptions o;
  for (auto& f : files) o.files.emplace_back(f);
  o.members = std::move(members);
  return sa::GridDataset::load(o);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const sabat::InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

//! A NetCDF file in the CDS ERA5 layout from CDL text written here (ncgen).
//! lats/lons in file order; f(var, level, lat, lon) gives the values.
std::string make_netcdf(const std::string& name, const std::vector<double>& lats,
                        const std::vector<double>& lons, const std::vector<double>& levels_hPa,
                        const std::function<double(char, double, double, double)>& f,
                        double t_unix = unix_time(2011, 1, 15, 12), const std::string& extra = "",
                        const std::string& kind = "nc4", const std::string& level_units = "hPa") {
  std::ostringstream c;
  c << "netcdf x {\ndimensions:\n  valid_time = 1 ;\n  pressure_level = " << levels_hPa.size()
    << " ;\n  latitude = " << lats.size() << " ;\n  longitude = " << lons.size()
    << " ;\nvariables:\n  int64 valid_time(valid_time) ;\n"
    << "    valid_time:units = \"seconds since 1970-01-01\" ;\n"
    << "  double pressure_level(pressure_level) ;\n    pressure_level:units = \"" << level_units
    << "\" ;\n"
    << "  double latitude(latitude) ;\n  double longitude(longitude) ;\n";
  for (char v : {'z', 't', 'u', 'v'})
    c << "  double " << v << "(valid_time, pressure_level, latitude, longitude) ;\n";
  c << extra;
  c << "data:\n  valid_time = " << static_cast<long long>(t_unix) << " ;\n";
  auto list = [&](const char* n, const std::vector<double>& x) {
    c << "  " << n << " = ";
    for (std::size_t i = 0; i < x.size(); ++i) c << (i ? ", " : "") << fmt::format("{:.10g}", x[i]);
    c << " ;\n";
  };
  list("pressure_level", levels_hPa);
  list("latitude", lats);
  list("longitude", lons);
  for (char v : {'z', 't', 'u', 'v'}) {
    c << "  " << v << " = ";
    bool first = true;
    for (double p : levels_hPa)
      for (double la : lats)
        for (double lo : lons) {
          c << (first ? "" : ", ") << fmt::format("{:.17g}", f(v, p, la, lo));
          first = false;
        }
    c << " ;\n";
  }
  c << "}\n";
  const fs::path cdl = tmp() / (name + ".cdl");
  std::ofstream(cdl) << c.str();
  const fs::path nc = tmp() / name;
  run(fmt::format("ncgen -k {} -o {} {}", kind, nc.string(), cdl.string()));
  return nc.string();
}

//! A NetCDF file of surface geopotential only (as CDS delivers single-level
//! fields apart): z(valid_time, latitude, longitude) = g0 orog(lat, lon).
std::string make_orog_netcdf(const std::string& name, const std::vector<double>& lats,
                             const std::vector<double>& lons, double orog_m, double t_unix) {
  std::ostringstream c;
  c << "netcdf s {\ndimensions:\n  valid_time = 1 ;\n  latitude = " << lats.size()
    << " ;\n  longitude = " << lons.size() << " ;\nvariables:\n"
    << "  int64 valid_time(valid_time) ;\n    valid_time:units = \"hours since 1970-01-01 "
       "00:00:00\" ;\n"
    << "  double latitude(latitude) ;\n  double longitude(longitude) ;\n"
    << "  double z(valid_time, latitude, longitude) ;\ndata:\n  valid_time = "
    << static_cast<long long>(t_unix / 3600.0) << " ;\n  latitude = ";
  for (std::size_t i = 0; i < lats.size(); ++i) c << (i ? ", " : "") << lats[i];
  c << " ;\n  longitude = ";
  for (std::size_t i = 0; i < lons.size(); ++i) c << (i ? ", " : "") << lons[i];
  c << " ;\n  z = ";
  for (std::size_t i = 0; i < lats.size() * lons.size(); ++i)
    c << (i ? ", " : "") << fmt::format("{:.17g}", orog_m * 9.80665);
  c << " ;\n}\n";
  const fs::path cdl = tmp() / (name + ".cdl");
  std::ofstream(cdl) << c.str();
  const fs::path nc = tmp() / name;
  run(fmt::format("ncgen -k nc4 -o {} {}", nc.string(), cdl.string()));
  return nc.string();
}

//! US76-like levels for uniform grids: geometric heights independent of latitude.
double uniform_value(char v, double p_hPa, double lat_deg) {
  double lo = -1000.0, hi = 50000.0;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (sa::us76(sa::geometric_from_geopotential(mid)).p > p_hPa * 100.0 ? lo : hi) = mid;
  }
  const double H = 0.5 * (lo + hi);
  if (v == 'z') {
    const double h = sa::geometric_from_geopotential(H), phi = lat_deg * kD2R;
    const double g = sa::sea_level_gravity(phi), R = sa::effective_earth_radius(phi);
    return g * R * h / (R + h);
  }
  if (v == 't') return sa::us76_temperature_geopotential(H);
  return v == 'u' ? 5.0 : 2.0;
}

}  // namespace

// g at the equator and the pole against GRS80 normal gravity, 9.7803267715
// and 9.8321863685 m/s^2 (Moritz 1980). List's formula rests on the 1930
// International gravity formula, which differs from GRS80 by up to 1.1e-4
// m/s^2 (1.1e-5 relative: 0.3 m of height at 30 km): tolerance 1.5e-4.
TEST(Geopotential, NormalGravityAtEquatorAndPole) {
  EXPECT_NEAR(sa::sea_level_gravity(0.0), 9.7803267715, 1.5e-4);
  EXPECT_NEAR(sa::sea_level_gravity(90.0 * kD2R), 9.8321863685, 1.5e-4);
  // Where g(phi) = g0 (45.54 deg) the conversion is the USSA-1976 one with its
  // r0 = 6 356 766 m: the effective radius there is r0 within 0.01 % (600 m
  // of radius shifts h(30 km) by 0.1 m), so h agrees within 0.5 m at 30 km.
  double lo = 40.0, hi = 50.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (sa::sea_level_gravity(mid * kD2R) < sabat::constants::kG0 ? lo : hi) = mid;
  }
  EXPECT_NEAR(sa::geometric_height(30000.0, lo * kD2R), sa::geometric_from_geopotential(30000.0),
              0.5);
}

// A value at a grid point equals what grib_get reports there: the air at
// the geometric height of a level's gh is that level's t, u, v, and p the
// level's pressure. Tolerances: the fields are stored in float (1e-7
// relative: 3e-5 K, 1e-5 m/s) and grib_get prints 10 digits.
TEST(GridGrib, GfsGridPointsEqualGribGet) {
  const auto ds = load({kGfs});
  EXPECT_EQ(ds->geometry().nlat, 73);
  EXPECT_EQ(ds->geometry().nlon, 144);
  EXPECT_EQ(ds->pressures_Pa().size(), 26u);
  EXPECT_TRUE(ds->has_surface());
  const sa::GridAtmosphere atm(ds, 0, 78.925, 11.922, unix_time(2011, 1, 15, 12), 3600.0);
  struct P {
    double lat, lon;
    int level;
  };
  for (const P& q : {P{80.0, 12.5, 500}, P{-30.0, 150.0, 850}, P{87.5, 2.5, 10}}) {
    const std::string w = fmt::format("typeOfLevel=isobaricInhPa,level={}", q.level);
    const double gh = grib_get(kGfs, "shortName=gh," + w, q.lat, q.lon);
    const double t = grib_get(kGfs, "shortName=t," + w, q.lat, q.lon);
    const double u = grib_get(kGfs, "shortName=u," + w, q.lat, q.lon);
    const double v = grib_get(kGfs, "shortName=v," + w, q.lat, q.lon);
    const double h = sa::geometric_height(gh, q.lat * kD2R);
    const sa::AirState a = atm.at(h, q.lat * kD2R, q.lon * kD2R, unix_time(2011, 1, 15, 12));
    SCOPED_TRACE(fmt::format("{} hPa at ({}, {})", q.level, q.lat, q.lon));
    EXPECT_NEAR(a.T, t, 1e-3);
    EXPECT_NEAR(a.wind_e, u, 1e-3);
    EXPECT_NEAR(a.wind_n, v, 1e-3);
    EXPECT_NEAR(a.p, q.level * 100.0, 1e-4 * q.level * 100.0);
    EXPECT_NEAR(a.rho, a.p / (sabat::constants::kRAir * a.T), 1e-12);
  }
  // The terrain under a grid point is orog there.
  const double orog = grib_get(kGfs, "shortName=orog", 77.5, 15.0);
  EXPECT_NEAR(atm.surface_at(77.5 * kD2R, 15.0 * kD2R, 0.0).ground_m, orog, 1e-3);
  const double olr = grib_get(kGfs, "shortName=ulwrf,typeOfLevel=nominalTop", 77.5, 15.0);
  EXPECT_NEAR(atm.surface_at(77.5 * kD2R, 15.0 * kD2R, 0.0).olr, olr, 1e-3);
}

// above_top = "none" on a grid, as on a sounding (docs/physics.md §7): at a
// grid point the top slot is the 10 hPa level at the height grib_get gives;
// above it there is no air (rho = 0, T and p held at the top's values, which
// are grib_get's to the tolerance of the test above), 50 m below it the
// density is half the extended one (smoothstep at s = 1/2), and more than
// 100 m below it the air is bitwise that of the default extension.
TEST(Grid, AboveTopNoneHasNoAirAboveTheTopSlot) {
  const auto ds = load({kGfs});
  const double t0 = unix_time(2011, 1, 15, 12);
  const sa::GridAtmosphere ext(ds, 0, 78.925, 11.922, t0, 3600.0);
  const sa::GridAtmosphere none(ds, 0, 78.925, 11.922, t0, 3600.0, sa::AboveTop::None);
  const double lat = 80.0, lon = 12.5;
  const std::string w = "typeOfLevel=isobaricInhPa,level=10";
  const double h_top =
      sa::geometric_height(grib_get(kGfs, "shortName=gh," + w, lat, lon), lat * kD2R);
  const double t_top = grib_get(kGfs, "shortName=t," + w, lat, lon);
  const double la = lat * kD2R, lo = lon * kD2R;
  for (const double dh : {1.0, 500.0, 5000.0}) {
    const sa::AirState a = none.at(h_top + dh, la, lo, t0);
    SCOPED_TRACE(dh);
    EXPECT_EQ(a.rho, 0.0);
    EXPECT_TRUE(a.extrapolated);
    EXPECT_NEAR(a.p, 1000.0, 0.1);
    EXPECT_NEAR(a.T, t_top, 1e-3);
    EXPECT_GT(ext.at(h_top + dh, la, lo, t0).rho, 0.0);  // the default still has air there
  }
  // The grid stores heights as float (0.002 m apart at 30 km), so s is 1/2
  // to ~4e-5 and the smoothstep's slope of 1.5 makes that ~1e-4 in rho.
  const sa::AirState half = none.at(h_top - 50.0, la, lo, t0);
  const double half_ext = 0.5 * ext.at(h_top - 50.0, la, lo, t0).rho;
  EXPECT_NEAR(half.rho, half_ext, 2e-4 * half_ext);
  const sa::AirState below = none.at(h_top - 150.0, la, lo, t0);
  const sa::AirState below_ext = ext.at(h_top - 150.0, la, lo, t0);
  EXPECT_EQ(below.rho, below_ext.rho);
  EXPECT_EQ(below.p, below_ext.p);
  EXPECT_FALSE(below.extrapolated);
}

// Seamless across 0 deg and the antimeridian of a 0..357.5 grid: the
// midpoint between the last and the first column is the mean of the two
// columns (bilinear weights 1/2), the same point written as -1.25 or
// 358.75 deg gives the same air, and -180 is 180.
TEST(GridGrib, LongitudeWrapAndPoles) {
  const auto ds = load({kGfs});
  const double t0 = unix_time(2011, 1, 15, 12);
  const sa::GridAtmosphere atm(ds, 0, 78.925, 11.922, t0, 3600.0);
  const double h = 9000.0, lat = 80.0 * kD2R;
  const sa::AirState a = atm.at(h, lat, 357.5 * kD2R, t0);
  const sa::AirState b = atm.at(h, lat, 0.0, t0);
  const sa::AirState m = atm.at(h, lat, 358.75 * kD2R, t0);
  const sa::AirState m2 = atm.at(h, lat, -1.25 * kD2R, t0);
  EXPECT_NEAR(m.T, 0.5 * (a.T + b.T), 1e-9);
  EXPECT_NEAR(m.wind_e, 0.5 * (a.wind_e + b.wind_e), 1e-9);
  EXPECT_NEAR(std::log(m.p), 0.5 * (std::log(a.p) + std::log(b.p)), 1e-12);
  EXPECT_NEAR(m2.T, m.T, 1e-9);
  EXPECT_NEAR(atm.at(h, lat, 180.0 * kD2R, t0).T, atm.at(h, lat, -180.0 * kD2R, t0).T, 1e-9);
  EXPECT_FALSE(m.extrapolated);
  // At the North Pole GFS's row holds one value for t: every longitude gives
  // the same air (to the float storage), and nothing is NaN just below it.
  const double tp = grib_get(kGfs, "shortName=t,typeOfLevel=isobaricInhPa,level=300", 90.0, 0.0);
  const double ghp = grib_get(kGfs, "shortName=gh,typeOfLevel=isobaricInhPa,level=300", 90.0, 0.0);
  const double hp = sa::geometric_height(ghp, 90.0 * kD2R);
  for (double lon : {0.0, 77.0, 180.0, -93.0}) {
    const sa::AirState p = atm.at(hp, 90.0 * kD2R, lon * kD2R, t0);
    EXPECT_NEAR(p.T, tp, 1e-3) << lon;
    EXPECT_FALSE(p.extrapolated);
    const sa::AirState q = atm.at(hp, 89.99 * kD2R, lon * kD2R, t0);
    EXPECT_TRUE(std::isfinite(q.T) && std::isfinite(q.wind_e) && std::isfinite(q.p)) << lon;
  }
  // The South Pole row too.
  const double ts = grib_get(kGfs, "shortName=t,typeOfLevel=isobaricInhPa,level=500", -90.0, 0.0);
  const double ghs = grib_get(kGfs, "shortName=gh,typeOfLevel=isobaricInhPa,level=500", -90.0, 0.0);
  EXPECT_NEAR(atm.at(sa::geometric_height(ghs, -90.0 * kD2R), -90.0 * kD2R, 1.0, t0).T, ts, 1e-3);
}

// A field linear in latitude and longitude (and constant in the vertical)
// is interpolated exactly anywhere inside the cells, on a regional subset
// that crosses the antimeridian of a -180..175 NetCDF grid. Tolerance 1e-3:
// float storage of values near 300.
TEST(GridNetcdf, LinearFieldExactAcrossTheAntimeridian) {
  std::vector<double> lats = {80, 70, 60, 50, 40}, lons;
  for (int i = 0; i < 72; ++i) lons.push_back(-180.0 + 5.0 * i);
  auto lonc = [](double lo) { return lo < 0 ? lo + 360.0 : lo; };  // continuous over the box
  auto T = [&](double la, double lo) { return 200.0 + 0.5 * la + 0.1 * (lonc(lo) - 170.0); };
  auto U = [&](double la, double lo) { return 5.0 + 0.25 * la - 0.3 * (lonc(lo) - 170.0); };
  auto V = [&](double la, double lo) { return -2.0 + 0.125 * la + 0.2 * (lonc(lo) - 170.0); };
  const std::string nc = make_netcdf(
      "linear.nc", lats, lons, {850, 500, 200}, [&](char v, double p, double la, double lo) {
        if (v == 'z') return 9.80665 * (p == 850 ? 1500.0 : p == 500 ? 5500.0 : 11800.0);
        if (v == 't') return T(la, lo);
        if (v == 'u') return U(la, lo);
        return V(la, lo);
      });
  sa::GridOptions o;
  o.files = {nc};
  o.lat_min = 45.0;
  o.lat_max = 75.0;
  o.lon_min = 170.0;
  o.lon_max = -170.0;
  const auto ds = sa::GridDataset::load(o);
  EXPECT_FALSE(ds->geometry().periodic);
  EXPECT_LE(ds->geometry().nlon, 6);
  const double t0 = unix_time(2011, 1, 15, 12);
  const sa::GridAtmosphere atm(ds, 0, 60.0, 180.0, t0, 0.0);
  for (double la : {46.0, 61.3, 72.5})
    for (double lo : {171.0, 179.9, -179.9, -175.0, 187.5 - 360.0, 189.0}) {
      const sa::AirState a = atm.at(4000.0, la * kD2R, lo * kD2R, t0);
      SCOPED_TRACE(fmt::format("({}, {})", la, lo));
      EXPECT_NEAR(a.T, T(la, lo), 1e-3);
      EXPECT_NEAR(a.wind_e, U(la, lo), 1e-3);
      EXPECT_NEAR(a.wind_n, V(la, lo), 1e-3);
      EXPECT_FALSE(a.extrapolated);
    }
  // Outside the subset (north of its last row): the last row's values, flagged.
  const sa::GridGeometry& g = ds->geometry();
  const double north = g.lat0 + (g.nlat - 1) * g.dlat;
  EXPECT_EQ(north, 80.0);  // the row at or beyond the box's 75 N
  const sa::AirState n = atm.at(4000.0, 85.0 * kD2R, 175.0 * kD2R, t0);
  EXPECT_TRUE(n.extrapolated);
  EXPECT_NEAR(n.T, T(north, 175.0), 1e-3);
}

// The same region of the same data read from GRIB with south-to-north rows
// and -180..180 longitudes (a CDS-style NetCDF) gives the same values.
TEST(GridNetcdf, ConventionsGiveTheSameAir) {
  std::vector<double> lats = {40, 50, 60, 70, 80}, lons;  // south to north
  for (int i = 0; i < 72; ++i) lons.push_back(-180.0 + 5.0 * i);
  auto f = [](char v, double p, double la, double lo) {
    const double x = std::sin(la * kD2R * 3.0) * std::cos(lo * kD2R * 2.0);
    if (v == 'z') return 9.80665 * ((p == 850 ? 1500.0 : p == 500 ? 5500.0 : 11800.0) + 30.0 * x);
    if (v == 't') return 250.0 + 10.0 * x - (p == 200 ? 30.0 : 0.0);
    if (v == 'u') return 10.0 * x;
    return 5.0 - 4.0 * x;
  };
  const std::string a = make_netcdf("sn.nc", lats, lons, {850, 500, 200}, f);
  std::vector<double> lats2 = {80, 70, 60, 50, 40}, lons2;  // north to south, 0..355
  for (int i = 0; i < 72; ++i) lons2.push_back(5.0 * i);
  const std::string b = make_netcdf("ns.nc", lats2, lons2, {850, 500, 200}, f);
  const double t0 = unix_time(2011, 1, 15, 12);
  const sa::GridAtmosphere A(load({a}), 0, 60, 0, t0, 0.0), B(load({b}), 0, 60, 0, t0, 0.0);
  for (double lo : {-177.0, -2.5, 0.0, 3.3, 179.0})
    for (double h : {1000.0, 6000.0, 11000.0, 20000.0}) {
      const sa::AirState x = A.at(h, 55.5 * kD2R, lo * kD2R, t0),
                         y = B.at(h, 55.5 * kD2R, lo * kD2R, t0);
      EXPECT_NEAR(x.T, y.T, 1e-9) << lo << " " << h;
      EXPECT_NEAR(x.p, y.p, 1e-9 * x.p) << lo << " " << h;
      EXPECT_NEAR(x.wind_e, y.wind_e, 1e-9) << lo << " " << h;
    }
}

// Linear in time between two valid times derived with grib_set: file B is
// file A one day later (the run of 2011-01-11, +120 h) with t raised by 6 K.
// Between them the air is (1 - w) A + w B with w the fraction of the day,
// against each file read alone (1e-9 K: the same arithmetic); B - A is 6 K
// within GRIB's re-packing precision (0.1 K).
TEST(GridGrib, LinearInTimeBetweenDerivedValidTimes) {
  const auto [a, b] = two_valid_times();
  const auto ds = load({b, a});  // any order
  ASSERT_EQ(ds->times_unix().size(), 2u);
  const double t0 = unix_time(2011, 1, 15, 12), t1 = unix_time(2011, 1, 16, 12);
  EXPECT_EQ(ds->times_unix()[0], t0);
  EXPECT_EQ(ds->times_unix()[1], t1);
  const sa::GridAtmosphere atm(ds, 0, 78.9, 11.9, t0, 0.0);
  const sa::GridAtmosphere A(load({a}), 0, 78.9, 11.9, t0, 0.0);
  const sa::GridAtmosphere B(load({b}), 0, 78.9, 11.9, t1, 0.0);
  const double lat = 78.0 * kD2R, lon = 20.0 * kD2R;
  for (double h : {3000.0, 15000.0, 25000.0}) {
    const sa::AirState xa = A.at(h, lat, lon, t0), xb = B.at(h, lat, lon, t1);
    EXPECT_NEAR(xb.T - xa.T, 6.0, 0.1) << h;
    for (double w : {0.0, 0.25, 0.5, 1.0}) {
      const sa::AirState x = atm.at(h, lat, lon, t0 + w * 86400.0);
      EXPECT_NEAR(x.T, (1 - w) * xa.T + w * xb.T, 1e-9) << h << " " << w;
      EXPECT_NEAR(x.wind_e, (1 - w) * xa.wind_e + w * xb.wind_e, 1e-9) << h << " " << w;
      EXPECT_NEAR(std::log(x.p), (1 - w) * std::log(xa.p) + w * std::log(xb.p), 1e-12);
    }
  }
  // Before the first and after the last valid time the fields are held.
  EXPECT_NEAR(atm.at(9000.0, lat, lon, t0 - 3600.0).T, A.at(9000.0, lat, lon, t0).T, 1e-12);
  EXPECT_NEAR(atm.at(9000.0, lat, lon, t1 + 3600.0).T, B.at(9000.0, lat, lon, t1).T, 1e-12);
}

// The gradients of the interpolation (AirState dwind_*_d*, dp_d*: the
// derivatives of its own weights, docs/physics.md §2) equal central
// differences of at() inside one cell and one pair of valid times, where the
// interpolation is linear in each of latitude, longitude and time: u, v and
// ln p exactly (to rounding; 1e-7 relative), p to the second order of the
// step (1e-6 relative). Outside the grid's latitudes nothing varies there.
TEST(GridGrib, GradientsAreTheInterpolationsDerivatives) {
  const auto [a, b] = two_valid_times();
  const auto ds = load({a, b});
  const double t0 = unix_time(2011, 1, 15, 12);
  const sa::GridAtmosphere atm(ds, 0, 78.9, 11.9, t0, 0.0);
  const double dl = 1e-3 * kD2R, dt = 60.0;
  for (const double h : {9000.0, 20000.0, 28000.0}) {
    const double lat = 76.3 * kD2R, lon = 21.1 * kD2R, t = t0 + 30000.0;
    const sa::AirState x = atm.at(h, lat, lon, t);
    const sa::AirState n = atm.at(h, lat + dl, lon, t), s = atm.at(h, lat - dl, lon, t);
    const sa::AirState e = atm.at(h, lat, lon + dl, t), w = atm.at(h, lat, lon - dl, t);
    const sa::AirState l = atm.at(h, lat, lon, t + dt), r = atm.at(h, lat, lon, t - dt);
    auto near = [&](double got, double want, double rel) {
      EXPECT_NEAR(got, want, rel * std::max(std::fabs(want), 1e-6)) << h;
    };
    near(x.dwind_e_dlat, (n.wind_e - s.wind_e) / (2 * dl), 1e-6);
    near(x.dwind_n_dlat, (n.wind_n - s.wind_n) / (2 * dl), 1e-6);
    near(x.dwind_e_dlon, (e.wind_e - w.wind_e) / (2 * dl), 1e-6);
    near(x.dwind_n_dlon, (e.wind_n - w.wind_n) / (2 * dl), 1e-6);
    near(x.dwind_e_dt, (l.wind_e - r.wind_e) / (2 * dt), 1e-6);
    near(x.dwind_n_dt, (l.wind_n - r.wind_n) / (2 * dt), 1e-6);
    near(x.dp_dlat, (n.p - s.p) / (2 * dl), 1e-5);
    near(x.dp_dlon, (e.p - w.p) / (2 * dl), 1e-5);
    near(x.dp_dt, (l.p - r.p) / (2 * dt), 1e-5);
    EXPECT_NE(x.dwind_e_dlat, 0.0);  // real gradients, not an empty test
    EXPECT_NE(x.dp_dt, 0.0);
  }
  // The grid ends at 60 N (region): south of it the edge row is held.
  sa::GridOptions o60;
  o60.files.emplace_back(kGfs);
  o60.lat_min = 60.0;
  o60.lat_max = 90.0;
  const sa::GridAtmosphere reg(sa::GridDataset::load(o60), 0, 78.9, 11.9, t0, 3600.0);
  const sa::AirState o = reg.at(9000.0, 55.0 * kD2R, 10.0 * kD2R, t0);
  EXPECT_TRUE(o.outside_grid);
  EXPECT_EQ(o.dwind_e_dlat, 0.0);
  EXPECT_EQ(o.dp_dlon, 0.0);
}

// GRIB1 ERA5 with 10 members and 4 times: with u and v derived from its t
// (paramId 131/132), every member and time is read, and a grid-point value
// of member 3 at 2017-01-01 12 UTC equals grib_get's.
TEST(GridGrib, Grib1MembersAndTimes) {
  const std::string et =
      derived("era5-t.grib", fmt::format("grib_copy -w shortName=t {} era5-t.grib", kEra5));
  // Winds made from the temperatures, shifted into the physical range
  // (T - 230 K: -20 .. 70 m/s; the grid readers refuse |u| > 250 m/s).
  const std::string eu = derived("era5-u.grib",
                                 "grib_set -s paramId=131 era5-t.grib era5-u0.grib && grib_set -s "
                                 "offsetValuesBy=-230 era5-u0.grib era5-u.grib");
  const std::string ev = derived("era5-v.grib",
                                 "grib_set -s paramId=132 era5-t.grib era5-v0.grib && grib_set -s "
                                 "offsetValuesBy=-230 era5-v0.grib era5-v.grib");
  const auto ds = load({kEra5, eu, ev});
  EXPECT_EQ(ds->members().size(), 10u);
  EXPECT_EQ(ds->times_unix().size(), 4u);
  EXPECT_EQ(ds->pressures_Pa().size(), 2u);
  EXPECT_EQ(ds->geometry().nlon, 120);
  const double t = unix_time(2017, 1, 1, 12);
  const sa::GridAtmosphere atm(ds, 3, 78.9, 11.9, t, 0.0);
  const std::string w = "number=3,dataTime=1200,dataDate=20170101,level=500";
  const double z = grib_get(kEra5, "shortName=z," + w, 60.0, 12.0);
  const double T = grib_get(kEra5, "shortName=t," + w, 60.0, 12.0);
  const double h = sa::geometric_height(z / sabat::constants::kG0, 60.0 * kD2R);
  EXPECT_NEAR(atm.at(h, 60.0 * kD2R, 12.0 * kD2R, t).T, T, 1e-3);
  EXPECT_NEAR(atm.at(h, 60.0 * kD2R, 12.0 * kD2R, t).p, 50000.0, 5.0);
  // Another member differs there.
  const sa::GridAtmosphere atm0(ds, 0, 78.9, 11.9, t, 0.0);
  const double T0 =
      grib_get(kEra5, "shortName=t,number=0,dataTime=1200,dataDate=20170101,level=500", 60.0, 12.0);
  EXPECT_NEAR(atm0.at(h, 60.0 * kD2R, 12.0 * kD2R, t).T, T0, 0.05);  // h differs by a few m
  EXPECT_NE(T0, T);
  // A member subset loads only those members.
  EXPECT_EQ(load({kEra5, eu, ev}, {2, 5})->members(), (std::vector<int>{2, 5}));
}

namespace {

std::uint64_t bits(double x) {
  std::uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

//! What a random walk visited (each must be > 0: the walk covers it).
struct WalkCover {
  int above_top = 0, below_bottom = 0, antimeridian = 0, near_pole = 0, level_changes = 0,
      cell_changes = 0, hint_scrambles = 0;
};

//! A random walk of n lookups through atm with one LookupHint (small steps
//! up and down, jumps anywhere, the hint sometimes overwritten with junk):
//! every lookup() equals at() and surface_at() of the same point bit for bit.
//! lat_min..90 deg, all longitudes; times t0 .. t0 + t_span.
void hinted_walk(const sa::Atmosphere& atm, double lat_min, double t0, double t_span,
                 double cell_deg, std::uint64_t seed, int n, WalkCover& c) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  sa::LookupHint hint;
  double h = 12000.0, lat = 0.5 * (lat_min + 90.0), lon = 170.0, t = t0;
  // A grid has no one bottom (its columns start at the terrain): below sea level is below it.
  const double top = atm.top_m(), bottom = std::isfinite(atm.bottom_m()) ? atm.bottom_m() : 0.0;
  for (int k = 0; k < n; ++k) {
    const double r = U(rng);
    const double h0 = h, lat0 = lat, lon0 = lon;
    if (r < 0.04) {
      h = -800.0 + 48000.0 * U(rng);  // anywhere: below the ground to above the top
    } else if (r < 0.07) {
      lat = lat_min + (90.0 - lat_min) * U(rng);
      lon = -180.0 + 360.0 * U(rng);
    } else if (r < 0.09) {
      for (int& x : hint.slot) x = static_cast<int>(U(rng) * 80.0) - 20;  // junk, some in range
      ++c.hint_scrambles;
    } else {
      // A step: metres to a kilometre, across cells now and then; the
      // balloon's own moves are far smaller.
      h += (U(rng) < 0.8 ? 60.0 : 1500.0) * (2.0 * U(rng) - 1.0);
      lat = std::min(90.0, lat + 0.4 * cell_deg * (2.0 * U(rng) - 1.0));
      if (lat < lat_min) lat = lat_min;
      if (U(rng) < 0.01) lat = 90.0;  // at the pole itself
      lon += 0.6 * cell_deg * (2.0 * U(rng) - 1.0);
      if (lon > 180.0) lon -= 360.0;
      if (lon <= -180.0) lon += 360.0;
    }
    t = t0 + t_span * U(rng);
    if (std::fabs(lon - lon0) > 180.0) ++c.antimeridian;
    if (lat > 89.0) ++c.near_pole;
    if (h > top) ++c.above_top;
    if (h < bottom) ++c.below_bottom;
    if (std::floor(lat / cell_deg) != std::floor(lat0 / cell_deg) ||
        std::floor(lon / cell_deg) != std::floor(lon0 / cell_deg))
      ++c.cell_changes;
    if (std::floor(h / 1000.0) != std::floor(h0 / 1000.0)) ++c.level_changes;
    const double la = lat * kD2R, lo = lon * kD2R;
    sa::SurfaceState sh;
    const sa::AirState a = atm.lookup(h, la, lo, t, hint, &sh);
    const sa::AirState b = atm.at(h, la, lo, t);
    const sa::SurfaceState sb = atm.surface_at(la, lo, t);
    SCOPED_TRACE(fmt::format("step {}: h {} m, ({}, {}), t {}", k, h, lat, lon, t));
    ASSERT_EQ(bits(a.T), bits(b.T));
    ASSERT_EQ(bits(a.p), bits(b.p));
    ASSERT_EQ(bits(a.rho), bits(b.rho));
    ASSERT_EQ(bits(a.g), bits(b.g));
    ASSERT_EQ(bits(a.wind_e), bits(b.wind_e));
    ASSERT_EQ(bits(a.wind_n), bits(b.wind_n));
    ASSERT_EQ(a.extrapolated, b.extrapolated);
    ASSERT_EQ(bits(sh.ground_m), bits(sb.ground_m));
    ASSERT_EQ(bits(sh.T_ground), bits(sb.T_ground));
    ASSERT_EQ(bits(sh.olr), bits(sb.olr));
    ASSERT_EQ(bits(sh.albedo), bits(sb.albedo));
    // The isothermal gas model's +-1 m lookups share the hint.
    const sa::AirState up = atm.lookup(h + 1.0, la, lo, t, hint);
    ASSERT_EQ(bits(up.T), bits(atm.at(h + 1.0, la, lo, t).T));
  }
}

//! hinted_walk, then: the walk went where it was meant to.
void walk_and_check(const sa::Atmosphere& atm, double lat_min, double t0, double t_span,
                    std::uint64_t seed, int n, bool horizontal) {
  WalkCover c;
  hinted_walk(atm, lat_min, t0, t_span, 2.5, seed, n, c);
  EXPECT_GT(c.above_top, 0);
  EXPECT_GT(c.below_bottom, 0);
  EXPECT_GT(c.level_changes, 100);
  EXPECT_GT(c.hint_scrambles, 0);
  if (horizontal) {
    EXPECT_GT(c.antimeridian, 0);
    EXPECT_GT(c.near_pole, 0);
    EXPECT_GT(c.cell_changes, 100);
  }
}

}  // namespace

// The flight's LookupHint changes where the searches start, never what they
// find: over random walks (steps up and down across levels, across cells,
// the antimeridian and the pole, jumps anywhere, a scrambled hint) every
// hinted lookup equals the unhinted at() and surface_at() bit for bit, for
// the GFS grid (one valid time; with above_top "none"; two valid times),
// a sounding and soundings blended in time.
TEST(LookupHint, HintedEqualsUnhintedBitwise) {
  const auto ds = load({kGfs});
  const double t0 = unix_time(2011, 1, 15, 12);
  const sa::GridAtmosphere gfs(ds, 0, 78.925, 11.922, t0, 3600.0);
  walk_and_check(gfs, 55.0, t0, 0.0, 1, 6000, true);
  walk_and_check(gfs, -90.0, t0, 0.0, 2, 3000, true);
  const sa::GridAtmosphere none(ds, 0, 78.925, 11.922, t0, 3600.0, sa::AboveTop::None);
  walk_and_check(none, 55.0, t0, 0.0, 3, 3000, true);
  // Two valid times a day apart (the derived files of LinearInTimeBetweenDerivedValidTimes).
  const auto [a, b] = two_valid_times();
  const sa::GridAtmosphere two(load({a, b}), 0, 78.9, 11.9, t0, 0.0);
  walk_and_check(two, 55.0, t0 - 3600.0, 86400.0 + 7200.0, 4, 3000, true);
  // A sounding (T/p and wind layers) and three soundings blended in time.
  const std::string ny = std::string(SABAT_SOURCE_DIR) + "/soundings/ny-alesund/";
  auto prof = [&](const std::string& f) {
    return std::make_shared<const sa::SoundingProfile>(sa::read_sounding_file(ny + f).front());
  };
  const auto p15 = prof("ID_01004_201912151200.txt");
  walk_and_check(*p15, 60.0, 0.0, 0.0, 5, 6000, false);
  const sa::BlendedAtmosphere blend(
      {prof("ID_01004_201912021200.txt"), prof("ID_01004_201912031200.txt"),
       prof("ID_01004_201912041200.txt")},
      unix_time(2019, 12, 2, 12));
  walk_and_check(blend, 60.0, unix_time(2019, 12, 2, 6), 3 * 86400.0, 6, 6000, false);
}

// A flight through a spatially uniform, time-constant grid equals the same
// flight through the equivalent sounding (same levels, same geometric
// heights): the vertical scheme and the extensions are the same, the grid
// stores float. Tolerance: 1 m in altitude, 1e-5 deg in position (the float
// storage moves T by 1e-5 K).
TEST(GridFlight, UniformGridEqualsSounding) {
  const std::vector<double> levels = {1013.25, 1000, 925, 850, 700, 500, 400, 300, 250,
                                      200,     150,  100, 70,  50,  30,  20,  10};
  const double lat0 = 78.925;
  auto H_of = [](double p_hPa) {  // US76 geopotential altitude of pressure p
    double lo = -1000.0, hi = 50000.0;
    for (int i = 0; i < 100; ++i) {
      const double mid = 0.5 * (lo + hi);
      (sa::us76(sa::geometric_from_geopotential(mid)).p > p_hPa * 100.0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  auto wind = [](double p) { return std::make_pair(8.0 + 0.02 * (1000.0 - p), -3.0 + 0.005 * p); };
  std::vector<double> lats = {90, 80, 70}, lons;
  for (int i = 0; i < 72; ++i) lons.push_back(5.0 * i);
  const std::string nc = make_netcdf(
      "uniform.nc", lats, lons, levels,
      [&](char v, double p, double la, double) {
        const double H = H_of(p);
        if (v == 'z') {
          // The geopotential whose geometric height at this latitude is the
          // same everywhere: Z = h g R / (g0 (R + h)) (geopotential.hpp inverted).
          const double h = sa::geometric_from_geopotential(H), phi = la * kD2R;
          const double g = sa::sea_level_gravity(phi), R = sa::effective_earth_radius(phi);
          return g * R * h / (R + h);
        }
        if (v == 't')
          return static_cast<double>(static_cast<float>(sa::us76_temperature_geopotential(H)));
        return v == 'u' ? wind(p).first : wind(p).second;
      },
      unix_time(2019, 12, 15, 12));
  const auto ds = load({nc});
  const double t0 = unix_time(2019, 12, 15, 12);
  const sa::GridAtmosphere grid(ds, 0, lat0, 11.922, t0, 24 * 3600.0);
  // The equivalent sounding: the grid's stored geometric heights (float) as
  // USSA-1976 geopotential, the same T (float) and wind.
  sa::Sounding s;
  s.source = "equivalent";
  s.time_unix = t0;
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const float* slot = ds->column(0, 0, 1, 0) + 4 * (k + 1);
    sa::SoundingLevel l;
    l.p_Pa = levels[k] * 100.0;
    l.z_gpm = sa::geopotential_from_geometric(static_cast<double>(slot[0]));
    l.T_K = slot[1];
    const double u = slot[2], v = slot[3];
    l.wind_speed_mps = std::hypot(u, v);
    l.wind_dir_deg = std::fmod(std::atan2(-u, -v) / kD2R + 360.0, 360.0);
    l.line = static_cast<int>(k + 1);
    s.levels.push_back(l);
  }
  const sa::SoundingProfile snd(s);
  // The two atmospheres agree at every height (the same nodes; roundoff only).
  for (double h = -200.0; h < 40000.0; h += 97.0) {
    const sa::AirState x = grid.at(h, lat0 * kD2R, 11.922 * kD2R, t0);
    const sa::AirState y = snd.at(h, 0.0, 0.0, t0);
    // Float storage of the heights (2 mm at 30 km) may round two rows apart.
    ASSERT_NEAR(x.T, y.T, 1e-4) << h;
    ASSERT_NEAR(x.p, y.p, 1e-7 * y.p) << h;
    ASSERT_NEAR(x.wind_e, y.wind_e, 1e-4) << h;
    ASSERT_NEAR(x.wind_n, y.wind_n, 1e-4) << h;
    ASSERT_EQ(x.extrapolated, y.extrapolated) << h;
  }
  sabat::flight::FlightConfig cfg = sabat::flight::load_flight_file(std::string(SABAT_SOURCE_DIR) +
                                                                    "/ensembles/isa-per-axis.toml");
  cfg.launch.time_unix = t0;
  cfg.gas.free_lift = 0.22;
  cfg.termination.max_flight_time_s = 4 * 3600.0;
  // A tight tolerance, so that the comparison is of the atmospheres and not
  // of two step sequences that round differently (at the default rtol 1e-4
  // the float oscillation alone differs by ~2 m between two such runs).
  cfg.integrator.rtol = 1e-8;
  const auto a = sabat::flight::simulate_flight(cfg, grid);
  const auto b = sabat::flight::simulate_flight(cfg, snd);
  EXPECT_NEAR(a.summary.float_altitude_m, b.summary.float_altitude_m, 1.0);
  EXPECT_NEAR(a.summary.final_altitude_m, b.summary.final_altitude_m, 1.0);
  EXPECT_NEAR(a.summary.final_lat_deg, b.summary.final_lat_deg, 1e-5);
  EXPECT_NEAR(a.summary.final_lon_deg, b.summary.final_lon_deg, 1e-5);
  EXPECT_GT(a.summary.max_above_data_top_m, 500.0);  // the float is above 10 hPa: extension used
  EXPECT_NEAR(a.summary.max_above_data_top_m, b.summary.max_above_data_top_m, 1.0);
}

// Every bad input gets its error, naming the file and what is wrong.
TEST(GridErrors, EveryBadInputNamesItsCause) {
  const double t0 = unix_time(2011, 1, 15, 12);
  // No wind (the ERA5 sample has z and t only).
  EXPECT_NE(error_of([&] { load({kEra5}); }).find("no u/v wind in " + kEra5), std::string::npos);
  // Mixed grids: GFS 2.5 deg with ERA5 3 deg.
  const std::string mixed = error_of([&] { load({kGfs, kEra5}); });
  EXPECT_NE(mixed.find("mixed grids"), std::string::npos) << mixed;
  EXPECT_NE(mixed.find(kEra5 + " message 1"), std::string::npos) << mixed;
  // A non-regular (reduced Gaussian) grid.
  const std::string rgg =
      derived("rgg.grib2",
              "grib_set -s shortName=t,typeOfLevel=isobaricInhPa,level=500 "
              "/usr/share/eccodes/samples/reduced_gg_pl_32_grib2.tmpl rgg.grib2");
  const std::string e_rgg = error_of([&] { load({rgg}); });
  EXPECT_NE(e_rgg.find("message 1"), std::string::npos) << e_rgg;
  EXPECT_NE(
      e_rgg.find(rgg + ": GRIB message 1 (starting at byte 0) is not supported: at byte 66: "
                       "grid definition template 3.40 (expected 3.0, a regular latitude/longitude "
                       "grid)"),
      std::string::npos)
      << e_rgg;
  // A level type that is not isobaric.
  const std::string hyb = derived(
      "hybrid.grib2",
      fmt::format("grib_copy -w shortName=t,level=500,typeOfLevel=isobaricInhPa {} t500.grib2 && "
                  "grib_set -s typeOfLevel=hybrid,level=10 t500.grib2 hybrid.grib2",
                  kGfs));
  const std::string e_hyb = error_of([&] { load({hyb}); });
  EXPECT_NE(e_hyb.find("level type 'hybrid'"), std::string::npos) << e_hyb;
  EXPECT_NE(e_hyb.find("only isobaric levels"), std::string::npos) << e_hyb;
  // The same field twice.
  const std::string twice = error_of([&] { load({kGfs, kGfs}); });
  EXPECT_NE(twice.find("is given twice"), std::string::npos) << twice;
  // A time outside the data.
  const auto ds = load({kGfs});
  const std::string late = error_of(
      [&] { sa::GridAtmosphere(ds, 0, 78.9, 11.9, unix_time(2011, 1, 16, 12), 6 * 3600.0); });
  EXPECT_NE(late.find("launch time 2011-01-16T12:00:00Z is outside the data"), std::string::npos)
      << late;
  EXPECT_NE(late.find("2011-01-15T12:00:00Z"), std::string::npos) << late;
  // A member that is not in the data.
  const std::string mem = error_of([&] { sa::GridAtmosphere(ds, 12, 78.9, 11.9, t0, 0.0); });
  EXPECT_NE(mem.find("member 12 is not in the data (members: 0)"), std::string::npos) << mem;
  // Not a GRIB or NetCDF file.
  const fs::path junk = tmp() / "junk.grib";
  std::ofstream(junk) << "not a weather file\n";
  const std::string e_junk = error_of([&] { load({junk.string()}); });
  EXPECT_NE(e_junk.find(junk.string()), std::string::npos) << e_junk;
  // A missing file.
  EXPECT_NE(error_of([&] { load({"/nonexistent/gfs.grib2"}); }).find("cannot open"),
            std::string::npos);
  // A launch site outside a regional subset.
  sa::GridOptions o;
  o.files = {kGfs};
  o.lat_min = 60;
  o.lat_max = 70;
  o.lon_min = 0;
  o.lon_max = 30;
  const std::string out =
      error_of([&] { sa::GridAtmosphere(sa::GridDataset::load(o), 0, 78.9, 11.9, t0, 0.0); });
  EXPECT_NE(out.find("outside the grid"), std::string::npos) << out;
}

// The OLR under the balloon replaces ThermalParams::olr in the Earth IR
// from below (thermal.hpp: q_up = OLR + (eps_g sigma T_g^4 - OLR) min(p/p0, 1)):
// the parameter's own value gives the same flux, a lower OLR less, at the top
// of the atmosphere the flux is the OLR and at the ground the ground's
// emission whatever the OLR. An albedo input replaces ThermalParams::albedo
// (q_albedo is proportional to it). Tolerance 1e-9 relative: the same arithmetic.
TEST(GridRadiation, OlrAndAlbedoInTheThermalModel) {
  namespace sp = sabat::physics;
  sp::ThermalParams prm;
  sp::ThermalInputs in{};
  in.T_film = 220;
  in.T_gas = 220;
  in.T_air = 220;
  in.p_air = 1000;
  in.rho_air = 0.016;
  in.mu_air = 1.4e-5;
  in.k_air = 0.02;
  in.g = 9.7;
  in.u_rel = 1;
  in.h = 31000;
  in.sin_el = 0.3;
  in.distance_factor = 1;
  in.A_top = 5000;
  in.S = 20000;
  in.d = 80;
  in.T_ground = 250;
  const sp::ThermalFluxes base = sp::thermal_fluxes(prm, in);
  sp::ThermalInputs o = in;
  o.olr = prm.olr;
  EXPECT_NEAR(sp::thermal_fluxes(prm, o).q_ir_earth, base.q_ir_earth, 1e-9 * base.q_ir_earth);
  o.olr = 150.0;  // a cold cloud top
  EXPECT_LT(sp::thermal_fluxes(prm, o).q_ir_earth, base.q_ir_earth);
  const double Eg = prm.eps_ground * sabat::constants::kStefanBoltzmann * std::pow(250.0, 4);
  for (double pr : {1e-9, 1.0}) {
    sp::ThermalInputs x = o, y = in;
    x.p_air = y.p_air = pr * sabat::constants::kP0;
    const double q_base = sp::thermal_fluxes(prm, y).q_ir_earth;
    const double up_base = sp::earth_ir_up(prm, pr, 250.0);
    const double expect = pr < 0.5 ? 150.0 : Eg;  // the OLR on top, the ground's emission below
    EXPECT_NEAR(sp::thermal_fluxes(prm, x).q_ir_earth, q_base / up_base * expect, 1e-6 * q_base)
        << pr;
  }
  sp::ThermalInputs a = in;
  a.albedo = 2.0 * sp::albedo_from(prm, in.T_ground);
  EXPECT_NEAR(sp::thermal_fluxes(prm, a).q_albedo, 2.0 * base.q_albedo, 1e-9 * base.q_albedo);
}

// Landing uses the terrain under the balloon: the same cut-down flight over a
// grid whose terrain is 1000 m lands at 1000 m (1 m: event location), and
// at the configured 0 m ground without the terrain file.
TEST(GridFlight, LandsOnTheTerrain) {
  std::vector<double> lats = {90, 80, 70}, lons;
  for (int i = 0; i < 72; ++i) lons.push_back(5.0 * i);
  const std::vector<double> levels = {1000, 850, 700, 500, 300, 200, 100, 50, 30, 20, 10};
  const double t0 = unix_time(2019, 12, 15, 12);
  const std::string air = make_netcdf(
      "terrain-air.nc", lats, lons, levels,
      [](char v, double p, double la, double) { return uniform_value(v, p, la); }, t0);
  const std::string orog = make_orog_netcdf("terrain-orog.nc", lats, lons, 1000.0, t0);
  sabat::flight::FlightConfig cfg = sabat::flight::load_flight_file(std::string(SABAT_SOURCE_DIR) +
                                                                    "/ensembles/isa-per-axis.toml");
  cfg.launch.time_unix = t0;
  cfg.launch.elevation_m = 1200.0;
  cfg.launch.ground_elevation_m = 0.0;
  cfg.gas.free_lift = 0.22;
  cfg.termination.cutdown_time_s = 1800.0;
  cfg.termination.max_flight_time_s = 4 * 3600.0;
  const auto with = load({air, orog});
  EXPECT_TRUE(with->has_terrain());
  const sa::GridAtmosphere a(with, 0, 78.925, 11.922, t0, 0.0);
  EXPECT_NEAR(a.surface_at(79 * kD2R, 12 * kD2R, t0).ground_m, 1000.0, 1e-3);
  const auto r = sabat::flight::simulate_flight(cfg, a);
  EXPECT_EQ(r.summary.status, sabat::flight::FlightStatus::CutDown) << r.summary.message;
  EXPECT_NEAR(r.summary.final_altitude_m, 1000.0, 1.0);
  const sa::GridAtmosphere b(load({air}), 0, 78.925, 11.922, t0, 0.0);
  EXPECT_FALSE(b.has_surface_fields());
  const auto r0 = sabat::flight::simulate_flight(cfg, b);
  EXPECT_EQ(r0.summary.status, sabat::flight::FlightStatus::CutDown) << r0.summary.message;
  EXPECT_NEAR(r0.summary.final_altitude_m, 0.0, 1.0);
}

// A GRIB2 message whose time unit is outside code table 4.4 (here 71, from
// the grib fuzz target) made ecCodes 2.28 loop for ever computing its
// validity time (grib_get -p validityTime hangs on it too): refused at once,
// naming the message and the code.
TEST(GridGrib, TimeUnitOutsideCodeTable44IsRefusedNotAHang) {
  {
    const std::string f = std::string(SABAT_SOURCE_DIR) +
                          "/tests/fuzz/regressions/grib/eccodes-hang-validity-time-unit-255.grib2";
    const std::string e = error_of([&] { load({f}); });
    EXPECT_NE(e.find(f + ": corrupt GRIB message 1 (starting at byte 0): at byte 126: time unit "
                         "255 (indicatorOfUnitOfTimeRange"),
              std::string::npos)
        << e;
  }
  const std::string f = std::string(SABAT_SOURCE_DIR) +
                        "/tests/fuzz/regressions/grib/eccodes-hang-validity-time-unit-71.grib2";
  const std::string e = error_of([&] { load({f}); });
  EXPECT_NE(e.find(f + ": corrupt GRIB message 1 (starting at byte 0): at byte 126: time unit 71 "
                       "(indicatorOfUnitOfTimeRange; expected code table 4.4: 0-7 or 10-13)"),
            std::string::npos)
      << e;
}

// The launch against the model terrain (docs/gridded-weather.md, "The
// ground"). Far below it (a wrong file or site: here 3800 m, beyond
// atmosphere.max_below_terrain_m = 2000) the flight is refused naming the
// key and the depth; before, it started underground and a cut-down never
// landed (status time_limit deep under the ground).
TEST(GridFlight, LaunchFarBelowTheModelTerrainIsRefused) {
  std::vector<double> lats = {90, 80, 70}, lons;
  for (int i = 0; i < 72; ++i) lons.push_back(5.0 * i);
  const std::vector<double> levels = {1000, 850, 700, 500, 300, 200, 100, 50, 30, 20, 10};
  const double t0 = unix_time(2019, 12, 15, 12);
  const std::string air = make_netcdf(
      "terrain-far-air.nc", lats, lons, levels,
      [](char v, double p, double la, double) { return uniform_value(v, p, la); }, t0);
  const std::string orog = make_orog_netcdf("terrain-orog-5km.nc", lats, lons, 5000.0, t0);
  sabat::flight::FlightConfig cfg = sabat::flight::load_flight_file(std::string(SABAT_SOURCE_DIR) +
                                                                    "/ensembles/isa-per-axis.toml");
  cfg.launch.time_unix = t0;
  cfg.launch.elevation_m = 1200.0;
  cfg.launch.ground_elevation_m = 0.0;
  cfg.gas.free_lift = 0.22;
  cfg.termination.cutdown_time_s = 1800.0;
  cfg.termination.max_flight_time_s = 4 * 3600.0;
  const sa::GridAtmosphere a(load({air, orog}), 0, 78.925, 11.922, t0, 0.0);
  const std::string e = error_of([&] { sabat::flight::simulate_flight(cfg, a); });
  EXPECT_NE(e.find("launch.elevation_m = 1200 is 3800 m below the weather model's terrain at "
                   "the launch site (5000 m"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("beyond atmosphere.max_below_terrain_m = 2000"), std::string::npos) << e;
  // The key moves the limit: at 4000 m the same launch flies and lands on
  // the model terrain after the cut-down (1 m: event location).
  cfg.atmosphere.max_below_terrain_m = 4000.0;
  const auto r = sabat::flight::simulate_flight(cfg, a);
  EXPECT_EQ(r.summary.status, sabat::flight::FlightStatus::CutDown) << r.summary.message;
  EXPECT_NEAR(r.summary.final_altitude_m, 5000.0, 1.0);
  EXPECT_NEAR(r.summary.launch_below_terrain_m, 3800.0, 1e-3);
}

// A launch site a few hundred metres under the model's smoothed terrain
// starts where the balloon is (launch.elevation_m, the air there from the
// extension below the data) and lands on the model terrain once it has been
// above it; a cut-down before it rose above the model terrain lands on the
// configured ground instead (it never was over the model's surface). Both
// are landings (status cut_down), never a flight that sinks through the
// ground until the time limit.
TEST(GridFlight, LaunchALittleBelowTheModelTerrainLandsOnIt) {
  std::vector<double> lats = {90, 80, 70}, lons;
  for (int i = 0; i < 72; ++i) lons.push_back(5.0 * i);
  const std::vector<double> levels = {1000, 850, 700, 500, 300, 200, 100, 50, 30, 20, 10};
  const double t0 = unix_time(2019, 12, 15, 12);
  const std::string air = make_netcdf(
      "terrain-near-air.nc", lats, lons, levels,
      [](char v, double p, double la, double) { return uniform_value(v, p, la); }, t0);
  const std::string orog = make_orog_netcdf("terrain-orog-1500.nc", lats, lons, 1500.0, t0);
  sabat::flight::FlightConfig cfg = sabat::flight::load_flight_file(std::string(SABAT_SOURCE_DIR) +
                                                                    "/ensembles/isa-per-axis.toml");
  cfg.launch.time_unix = t0;
  cfg.launch.elevation_m = 1200.0;
  cfg.launch.ground_elevation_m = 0.0;
  cfg.gas.free_lift = 0.22;
  cfg.termination.cutdown_time_s = 1800.0;
  cfg.termination.max_flight_time_s = 4 * 3600.0;
  const sa::GridAtmosphere a(load({air, orog}), 0, 78.925, 11.922, t0, 0.0);
  const auto r = sabat::flight::simulate_flight(cfg, a);
  EXPECT_EQ(r.summary.status, sabat::flight::FlightStatus::CutDown) << r.summary.message;
  EXPECT_NEAR(r.summary.launch_below_terrain_m, 300.0, 1e-3);
  EXPECT_NEAR(r.summary.final_altitude_m, 1500.0, 1.0);
  EXPECT_GT(r.summary.ceiling_m, 5000.0);  // well above the model terrain before the cut-down
  // Cut down 20 s after launch (some 100 m up, still under the model terrain).
  cfg.termination.cutdown_time_s = 20.0;
  const auto early = sabat::flight::simulate_flight(cfg, a);
  EXPECT_EQ(early.summary.status, sabat::flight::FlightStatus::CutDown) << early.summary.message;
  EXPECT_LT(early.summary.ceiling_m, 1500.0);
  EXPECT_NEAR(early.summary.final_altitude_m, 0.0, 1.0);
  // On the terrain exactly: nothing below it.
  cfg.termination.cutdown_time_s = 1800.0;
  cfg.launch.elevation_m = 1500.0;
  EXPECT_EQ(sabat::flight::simulate_flight(cfg, a).summary.launch_below_terrain_m, 0.0);
}

// A flight that leaves a regional grid holds the edge's values: its summary
// says when it left and how long it was outside. Region 0..15 E (non-periodic)
// with a uniform 30 m/s east wind: from 11.922 E at 78.925 N the edge is
// 3.078 deg of longitude = 65.4 km away, reached after about 2180 s (the
// balloon starts with the wind's speed). Tolerances: left_grid_s is the end
// of the first step outside (steps of a few tens of seconds here: 120 s),
// and every later step counts. The same flight over the global grid never
// leaves it.
TEST(GridFlight, LeavingTheGridIsReported) {
  std::vector<double> lats = {90, 80, 70}, lons, lons_all;
  for (int i = 0; i <= 3; ++i) lons.push_back(5.0 * i);
  for (int i = 0; i < 72; ++i) lons_all.push_back(5.0 * i);
  const std::vector<double> levels = {1000, 850, 700, 500, 300, 200, 100, 50, 30, 20, 10};
  const double t0 = unix_time(2019, 12, 15, 12);
  auto f = [](char v, double p, double la, double) {
    return v == 'u' ? 30.0 : v == 'v' ? 0.0 : uniform_value(v, p, la);
  };
  const std::string regional = make_netcdf("edge-regional.nc", lats, lons, levels, f, t0);
  const std::string global = make_netcdf("edge-global.nc", lats, lons_all, levels, f, t0);
  sabat::flight::FlightConfig cfg = sabat::flight::load_flight_file(std::string(SABAT_SOURCE_DIR) +
                                                                    "/ensembles/isa-per-axis.toml");
  cfg.launch.time_unix = t0;
  cfg.gas.free_lift = 0.22;
  cfg.termination.max_flight_time_s = 2 * 3600.0;
  const sa::GridAtmosphere a(load({regional}), 0, 78.925, 11.922, t0, 0.0);
  const auto r = sabat::flight::simulate_flight(cfg, a);
  const double phi = 78.925 * kD2R;
  const double edge_km = 3.078 * kD2R * 6378.137 * std::cos(phi) /
                         std::sqrt(1.0 - 0.00669438 * std::sin(phi) * std::sin(phi));
  const double t_edge = edge_km * 1000.0 / 30.0;
  ASSERT_TRUE(std::isfinite(r.summary.left_grid_s)) << r.summary.message;
  EXPECT_GE(r.summary.left_grid_s, t_edge - 20.0);
  EXPECT_LE(r.summary.left_grid_s, t_edge + 120.0);
  EXPECT_GE(r.summary.outside_grid_s, r.summary.flight_time_s - r.summary.left_grid_s);
  EXPECT_LE(r.summary.outside_grid_s, r.summary.flight_time_s - r.summary.left_grid_s + 120.0);
  // The edge's values held: the drift goes on with the edge wind.
  EXPECT_GT(r.summary.final_lon_deg, 15.0);
  const sa::GridAtmosphere b(load({global}), 0, 78.925, 11.922, t0, 0.0);
  const auto rg = sabat::flight::simulate_flight(cfg, b);
  EXPECT_EQ(rg.summary.outside_grid_s, 0.0);
  EXPECT_TRUE(std::isnan(rg.summary.left_grid_s));
  EXPECT_NEAR(rg.summary.final_lon_deg, r.summary.final_lon_deg, 1e-6);
}

// ---------------------------------------------------------------------------
// Gridded data checked like soundings (docs/gridded-weather.md, "Checks").

namespace {

constexpr double kNaNd = std::numeric_limits<double>::quiet_NaN();
const std::vector<double> kChkLats = {90, 80, 70};
const std::vector<double> kChkLevels = {1000, 850, 700, 500, 300, 200, 100, 50, 30, 20, 10};
std::vector<double> chk_lons() {
  std::vector<double> l;
  for (int i = 0; i < 72; ++i) l.push_back(5.0 * i);
  return l;
}
double chk_value(char v, double p, double la, double) {
  return uniform_value(v, p, la);
}

}  // namespace

// Every field is held to a physical range (the sounding readers' bounds for
// T, heights and winds); the message names the field, level, value, point
// and, where it can tell, the likely cause.
TEST(GridChecks, FieldsOutsideTheirPhysicalRangeAreRefused) {
  const auto lons = chk_lons();
  auto with = [&](const std::string& name, const std::function<double(char, double, double)>& f,
                  const std::string& extra = "", const std::string& lu = "hPa") {
    const std::string nc = make_netcdf(
        name, kChkLats, lons, kChkLevels,
        [&](char v, double p, double la, double) { return f(v, p, la); },
        unix_time(2011, 1, 15, 12), extra, "nc4", lu);
    return error_of([&] { load({nc}); });
  };
  // T in degrees Celsius without units: T < 100 K.
  const std::string celsius = with("chk-celsius.nc", [](char v, double p, double la) {
    return uniform_value(v, p, la) - (v == 't' ? 273.15 : 0.0);
  });
  EXPECT_NE(celsius.find("t at 1000 hPa is"), std::string::npos) << celsius;
  EXPECT_NE(celsius.find("outside the physical range 100 .. 400 K: in degrees Celsius"),
            std::string::npos)
      << celsius;
  // A wind of 3e5 m/s.
  const std::string wind = with("chk-wind.nc", [](char v, double p, double la) {
    return v == 'u' && p == 300 ? 3e5 : uniform_value(v, p, la);
  });
  EXPECT_NE(wind.find("u at 300 hPa is 300000 m/s"), std::string::npos) << wind;
  // Geopotential height stored as z (geopotential): recognised by value.
  const std::string gh_as_z = with("chk-gh-as-z.nc", [](char v, double p, double la) {
    return uniform_value(v, p, la) / (v == 'z' ? sabat::constants::kG0 : 1.0);
  });
  EXPECT_NE(gh_as_z.find("geopotential height (gpm) labelled as geopotential"), std::string::npos)
      << gh_as_z;
  // Geopotential declared as geopotential height by its units.
  const std::string z_as_gh = with(
      "chk-z-as-gh.nc", [](char v, double p, double la) { return uniform_value(v, p, la); },
      "  z:units = \"gpm\" ;\n");
  EXPECT_NE(z_as_gh.find("geopotential (m^2/s^2) labelled as geopotential height"),
            std::string::npos)
      << z_as_gh;
  // Levels in hPa labelled Pa: the heights do not fit the levels.
  const std::string pa = with(
      "chk-levels-pa.nc", [](char v, double p, double la) { return uniform_value(v, p, la); }, "",
      "Pa");
  EXPECT_NE(pa.find("are the levels in the unit they say"), std::string::npos) << pa;
  // Units sabat does not know are refused, naming them.
  const std::string furlong = with(
      "chk-furlong.nc", [](char v, double p, double la) { return uniform_value(v, p, la); },
      "  u:units = \"furlongs per fortnight\" ;\n");
  EXPECT_NE(furlong.find("variable u: units 'furlongs per fortnight' are not supported"),
            std::string::npos)
      << furlong;
  // A text scale_factor is an error, not ignored.
  const std::string text_sf = with(
      "chk-text-sf.nc", [](char v, double p, double la) { return uniform_value(v, p, la); },
      "  t:scale_factor = \"2\" ;\n");
  EXPECT_NE(text_sf.find("variable t: attribute scale_factor is text ('2'), expected one number"),
            std::string::npos)
      << text_sf;
}

// Units are read and converted: T in degC (an NC_STRING attribute, as
// xarray's h5netcdf engine writes it), sp-free; the air equals the kelvin
// file's to float rounding (values are stored as float: 1e-4 K).
TEST(GridChecks, UnitsAreConvertedNcStringIncluded) {
  const auto lons = chk_lons();
  const double t0 = unix_time(2011, 1, 15, 12);
  const std::string k = make_netcdf("chk-kelvin.nc", kChkLats, lons, kChkLevels, chk_value, t0);
  const std::string c = make_netcdf(
      "chk-degc.nc", kChkLats, lons, kChkLevels,
      [](char v, double p, double la, double) {
        return uniform_value(v, p, la) - (v == 't' ? 273.15 : 0.0);
      },
      t0, "  string t:units = \"degC\" ;\n  string u:units = \"m s**-1\" ;\n");
  const sa::GridAtmosphere a(load({k}), 0, 78.9, 11.9, t0, 0.0);
  const sa::GridAtmosphere b(load({c}), 0, 78.9, 11.9, t0, 0.0);
  for (double h : {500.0, 5000.0, 20000.0}) {
    const auto x = a.at(h, 78.9 * kD2R, 11.9 * kD2R, t0), y = b.at(h, 78.9 * kD2R, 11.9 * kD2R, t0);
    EXPECT_NEAR(x.T, y.T, 1e-4) << h;
    EXPECT_NEAR(x.p, y.p, 1e-6 * x.p) << h;
  }
}

// The level set is checked for every variable at every member and time: a
// level missing for one variable at the first member and time is an error
// naming variable, level, time and member (it used to remove that level for
// all); a field at another valid time is reported as what it is.
TEST(GridChecks, ALevelMissingAnywhereIsAnError) {
  const auto [a, b] = two_valid_times();
  (void)b;
  const std::string gap =
      derived("gap-u500.grib2",
              "printf 'if (!(shortName is \"u\" && level == 500)) { write; }\\n' > "
              "gap.filter && grib_filter -o gap-u500.grib2 gap.filter iso.grib2");
  const std::string e = error_of([&] { load({gap}); });
  EXPECT_NE(e.find("u at 500 hPa is missing for 2011-01-15T12:00:00Z member 0"), std::string::npos)
      << e;
  // t of the next day alone: at the first time t is absent at every level.
  const std::string t_next =
      derived("t-next.grib2",
              "grib_copy -w shortName=t iso-next.grib2 t-next.grib2 && printf 'if "
              "(!(shortName is \"t\")) { write; }\\n' > not-t.filter && grib_filter -o "
              "no-t.grib2 not-t.filter iso.grib2");
  const std::string no_t = (tmp() / "no-t.grib2").string();
  const std::string e2 = error_of([&] { load({no_t, t_next}); });
  EXPECT_NE(e2.find("at 2011-01-15T12:00:00Z member 0 only gh, u, v are given, t at no level"),
            std::string::npos)
      << e2;
  EXPECT_NE(e2.find("another valid time"), std::string::npos) << e2;
}

// A global grid stored 0 .. 360 with the 0-degree column repeated at 360:
// periodic with 72 columns, whatever the region, and the same air as the
// grid without the repeated column (1e-9 K: the same values).
TEST(GridChecks, DuplicatedLongitudeColumnIsPeriodic) {
  std::vector<double> lons_dup = chk_lons(), lons = chk_lons();
  lons_dup.push_back(360.0);
  const double t0 = unix_time(2011, 1, 15, 12);
  auto field = [](char v, double p, double la, double lo) {
    return uniform_value(v, p, la) + (v == 't' ? 5.0 * std::cos(lo * kD2R) : 0.0);
  };
  const std::string dup = make_netcdf("chk-dup360.nc", kChkLats, lons_dup, kChkLevels, field, t0);
  const std::string one = make_netcdf("chk-nodup.nc", kChkLats, lons, kChkLevels, field, t0);
  for (const auto& [w, e] :
       {std::pair{-180.0, 180.0}, std::pair{-30.0, 30.0}, std::pair{kNaNd, kNaNd}}) {
    sa::GridOptions o;
    o.files = {dup};
    o.lat_min = 70;
    o.lat_max = 90;
    o.lon_min = w;
    o.lon_max = e;
    if (std::isnan(w)) o.lat_min = o.lat_max = NAN;
    const auto ds = sa::GridDataset::load(o);
    if (w == -180.0 || std::isnan(w)) {
      EXPECT_EQ(ds->geometry().nlon, 72) << w;
      EXPECT_TRUE(ds->geometry().periodic) << w;
    }
    const sa::GridAtmosphere a(ds, 0, 78.9, 11.9, t0, 0.0);
    const sa::GridAtmosphere b(load({one}), 0, 78.9, 11.9, t0, 0.0);
    for (double lon : {-170.0, -20.0, -2.5, 0.0, 11.9, 25.0, 175.0}) {
      if (!std::isnan(w) && (lon < w || lon > e)) continue;
      EXPECT_NEAR(a.at(5000, 79 * kD2R, lon * kD2R, t0).T, b.at(5000, 79 * kD2R, lon * kD2R, t0).T,
                  1e-9)
          << w << " " << lon;
    }
  }
}

// A classic NetCDF cut short is refused (netcdf-c would read zeros for
// the missing tail); the whole file loads.
TEST(GridChecks, TruncatedClassicNetcdfIsRefused) {
  const auto lons = chk_lons();
  const std::string nc = make_netcdf("chk-classic.nc", kChkLats, lons, kChkLevels, chk_value,
                                     unix_time(2011, 1, 15, 12), "", "classic");
  EXPECT_NO_THROW(load({nc}));
  const fs::path cut = tmp() / "chk-classic-cut.nc";
  fs::copy_file(nc, cut, fs::copy_options::overwrite_existing);
  fs::resize_file(cut, fs::file_size(cut) - 1000);
  const std::string e = error_of([&] { load({cut.string()}); });
  EXPECT_NE(e.find(cut.string() + ": the file is truncated"), std::string::npos) << e;
}

// A classic header is walked before netcdf-c reads it (NetCDF classic format
// specification): every count must fit in the bytes left and every name in
// NC_MAX_NAME, else an input error naming the byte offset. The three
// classic variants load; corruptions of a real header, and the input that
// once made netcdf-c 4.9.0 copy a name past its buffer, are refused.
TEST(GridChecks, CorruptClassicHeaderIsRefusedBeforeNetcdfReadsIt) {
  const auto lons = chk_lons();
  for (const char* kind : {"classic", "64-bit-offset", "cdf5"}) {
    const std::string nc =
        make_netcdf(fmt::format("chk-hdr-{}.nc", kind[0] == '6' ? "64" : kind), kChkLats, lons,
                    kChkLevels, chk_value, unix_time(2011, 1, 15, 12), "", kind);
    EXPECT_NO_THROW(load({nc})) << kind;
  }
  const std::string nc = make_netcdf("chk-hdr.nc", kChkLats, lons, kChkLevels, chk_value,
                                     unix_time(2011, 1, 15, 12), "", "classic");
  std::ifstream in(nc, std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), {});
  // CDF1: magic (4), numrecs (4), NC_DIMENSION tag (4) at byte 8, the
  // number of dimensions at 12, the first name's length at 16.
  ASSERT_EQ(good.substr(0, 4), std::string("CDF\x01", 4));
  ASSERT_EQ(good[11], '\x0a');
  auto corrupt = [&](const char* name, std::size_t at, std::uint32_t value) {
    std::string b = good;
    for (int k = 0; k < 4; ++k)
      b[at + static_cast<std::size_t>(k)] = static_cast<char>(value >> (24 - 8 * k));
    const fs::path f = tmp() / name;
    std::ofstream(f, std::ios::binary) << b;
    return error_of([&] { load({f.string()}); });
  };
  const std::string dims = corrupt("chk-hdr-dims.nc", 12, 0x40000000u);
  EXPECT_NE(dims.find(": corrupt NetCDF header at byte 16: 1073741824 dimension list"),
            std::string::npos)
      << dims;
  const std::string name = corrupt("chk-hdr-name.nc", 16, 1000u);
  EXPECT_NE(name.find(": corrupt NetCDF header at byte 20: a dimension name of 1000 characters "
                      "(expected 1 to 256)"),
            std::string::npos)
      << name;
  const std::string tag = corrupt("chk-hdr-tag.nc", 8, 11u);
  EXPECT_NE(tag.find("tag 11 where the dimension list (tag 10) begins"), std::string::npos) << tag;
  const std::string finding = std::string(SABAT_SOURCE_DIR) +
                              "/tests/fuzz/regressions/netcdf/netcdf-c-inq-dim-strncpy-overflow.nc";
  const std::string e = error_of([&] { load({finding}); });
  EXPECT_NE(e.find("corrupt NetCDF header at byte"), std::string::npos) << e;
}

// Structural errors in a NetCDF file, and files that are no weather files
// at all, are input errors naming the cause (and a FIFO or /dev/zero does
// not hang the reader).
TEST(GridChecks, MalformedNetcdfAndSpecialFilesAreClearErrors) {
  const std::string cdl = tmp() / "chk-number.cdl";
  std::ofstream(cdl) << "netcdf n {\ndimensions:\n  valid_time = 1 ;\n  number = 2 ;\n"
                        "  pressure_level = 2 ;\n  latitude = 2 ;\n  longitude = 2 ;\nvariables:\n"
                        "  int64 valid_time(valid_time) ;\n"
                        "    valid_time:units = \"seconds since 1970-01-01\" ;\n"
                        "  double pressure_level(pressure_level) ;\n  double latitude(latitude) ;\n"
                        "  double longitude(longitude) ;\n"
                        "  double t(valid_time, number, pressure_level, latitude, longitude) ;\n"
                        "data:\n  valid_time = 0 ;\n  pressure_level = 500, 300 ;\n"
                        "  latitude = 0, 1 ;\n  longitude = 0, 1 ;\n"
                        "  t = 250, 250, 250, 250, 250, 250, 250, 250, 250, 250, 250, 250, 250, "
                        "250, 250, 250 ;\n}\n";
  const std::string number = (tmp() / "chk-number.nc").string();
  run(fmt::format("ncgen -k nc4 -o {} {}", number, cdl));
  const std::string e = error_of([&] { load({number}); });
  EXPECT_NE(e.find("its dimension 'number' has 2 members but the coordinate variable 'number' is "
                   "missing"),
            std::string::npos)
      << e;
  // NaN latitudes.
  const std::string nan_lat =
      make_netcdf("chk-nanlat.nc", {90, NAN, 70}, chk_lons(), kChkLevels, chk_value);
  const std::string e_nan = error_of([&] { load({nan_lat}); });
  EXPECT_NE(e_nan.find("variable latitude holds nan"), std::string::npos) << e_nan;
  // A folder, /dev/zero, a FIFO.
  EXPECT_NE(error_of([&] { load({tmp().string()}); }).find("is a folder"), std::string::npos);
  EXPECT_NE(error_of([&] { load({"/dev/zero"}); }).find("/dev/zero: is a device, a FIFO"),
            std::string::npos);
  const fs::path fifo = tmp() / "chk.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(error_of([&] { load({fifo.string()}); }).find("is a device, a FIFO"),
            std::string::npos);
}

// The two GFS messages with a corrupt complex-packing section on which
// ecCodes asserted (found by byte mutation; the same bytes abort
// grib_get_data with "ecCodes assertion failed"), first made input errors by
// the assertion handler, are now refused by the structural walk before
// ecCodes reads them: their group lengths do not add up to the values of
// section 5. (The handler stays installed for what the walk does not see.)
TEST(GridChecks, CorruptGribMessageIsAnInputError) {
  const std::string dir = std::string(SABAT_SOURCE_DIR) + "/tests/fuzz/regressions/grib/";
  for (const char* name :
       {"eccodes-assertion-g22order-packing.grib2", "eccodes-assertion-leak.grib2"}) {
    const std::string f = dir + name;
    const std::string e = error_of([&] { load({f}); });
    EXPECT_NE(e.find(f + ": corrupt GRIB message 1 (starting at byte 0): at byte "),
              std::string::npos)
        << e;
    EXPECT_NE(e.find("group"), std::string::npos) << e;
  }
  EXPECT_EQ(load({kGfs})->pressures_Pa().size(), 26u);
}

namespace {
//! The grid, with the latitude NaN after t_nan (a NaN state reaching it).
class NanAfter : public sabat::atmosphere::Atmosphere {
 public:
  NanAfter(const sa::GridAtmosphere& g, double t_nan) : g_(g), t_nan_(t_nan) {}
  sa::AirState at(double h, double lat, double lon, double t) const override {
    return g_.at(h, t > t_nan_ ? NAN : lat, lon, t);
  }
  double surface_temperature() const override { return g_.surface_temperature(); }
  double top_m() const override { return g_.top_m(); }
  std::string describe() const override { return "nan"; }

 private:
  const sa::GridAtmosphere& g_;
  double t_nan_;
};
}  // namespace

// A NaN in a grid flight's state is the flight's numerical_failure with its
// reason, never an index cast of NaN (which crashed the process).
TEST(GridChecks, NanStateIsANumericalFailure) {
  const double t0 = unix_time(2019, 12, 15, 12);
  const std::string air =
      make_netcdf("chk-nan-air.nc", kChkLats, chk_lons(), kChkLevels, chk_value, t0);
  const sa::GridAtmosphere g(load({air}), 0, 78.925, 11.922, t0, 0.0);
  EXPECT_THROW((void)g.at(1000.0, NAN, 0.2, t0), sabat::NumericalError);
  EXPECT_THROW((void)g.at(1000.0, 1.3, 0.2, NAN), sabat::NumericalError);
  sabat::flight::FlightConfig cfg = sabat::flight::load_flight_file(std::string(SABAT_SOURCE_DIR) +
                                                                    "/ensembles/isa-per-axis.toml");
  cfg.launch.time_unix = t0;
  cfg.termination.max_flight_time_s = 3600.0;
  const NanAfter nan(g, t0 + 600.0);
  const auto r = sabat::flight::simulate_flight(cfg, nan);
  EXPECT_EQ(r.summary.status, sabat::flight::FlightStatus::NumericalFailure);
  EXPECT_NE(r.summary.message.find("non-finite state handed to the gridded atmosphere"),
            std::string::npos)
      << r.summary.message;
}

// ---------------------------------------------------------------------------
// The GRIB structural walk (docs/gridded-weather.md, "Corrupt GRIB files"):
// every message is checked by the WMO Manual on Codes (FM 92 GRIB editions 1
// and 2) before ecCodes reads a byte of it, and ecCodes runs in a child
// process, so that what the walk misses cannot end sabat.

namespace {
const std::string kSeedGrib2 =
    std::string(SABAT_SOURCE_DIR) + "/tests/fuzz/corpus/grib/gfs-4x3-2levels.grib2";
const std::string kSeedGrib1 =
    std::string(SABAT_SOURCE_DIR) + "/tests/fuzz/corpus/grib/gfs-4x3-2levels.grib1";
const std::string kSeedComplex =
    std::string(SABAT_SOURCE_DIR) + "/tests/fuzz/corpus/grib/gfs-t500.grib2";

std::string bytes_of(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

std::uint64_t be(const std::string& b, std::size_t at, int n) {
  std::uint64_t v = 0;
  for (int k = 0; k < n; ++k)
    v = (v << 8) | static_cast<unsigned char>(b[at + static_cast<std::size_t>(k)]);
  return v;
}

void put_be(std::string& b, std::size_t at, int n, std::uint64_t v) {
  for (int k = 0; k < n; ++k)
    b[at + static_cast<std::size_t>(k)] = static_cast<char>(v >> (8 * (n - 1 - k)));
}

std::string write_tmp(const std::string& name, const std::string& bytes) {
  const fs::path f = tmp() / name;
  std::ofstream(f, std::ios::binary) << bytes;
  return f.string();
}

//! The error of loading `bytes` with `n` bytes at `at` set to `v`.
std::string corrupt_error(const std::string& good, const std::string& name, std::size_t at, int n,
                          std::uint64_t v) {
  std::string b = good;
  put_be(b, at, n, v);
  const std::string f = write_tmp(name, b);
  return error_of([&] { load({f}); });
}

std::shared_ptr<const sa::GridDataset> load_mode(const std::string& file, bool child) {
  sa::GridOptions o;
  o.files = {file};
  o.grib_decoder_process = child;
  return sa::GridDataset::load(o);
}

//! Every column slot and surface record of a and b bitwise equal.
void expect_same_fields(const sa::GridDataset& a, const sa::GridDataset& b) {
  ASSERT_EQ(a.slots(), b.slots());
  ASSERT_EQ(a.members(), b.members());
  ASSERT_EQ(a.times_unix(), b.times_unix());
  ASSERT_EQ(a.pressures_Pa(), b.pressures_Pa());
  const sa::GridGeometry& g = a.geometry();
  ASSERT_EQ(g.nlat, b.geometry().nlat);
  ASSERT_EQ(g.nlon, b.geometry().nlon);
  std::size_t differ = 0;
  for (int m = 0; m < static_cast<int>(a.members().size()); ++m)
    for (int k = 0; k < static_cast<int>(a.times_unix().size()); ++k)
      for (int j = 0; j < g.nlat; ++j)
        for (int i = 0; i < g.nlon; ++i) {
          if (std::memcmp(a.column(m, k, j, i), b.column(m, k, j, i),
                          4 * sizeof(float) * static_cast<std::size_t>(a.slots())) != 0)
            ++differ;
          if (std::memcmp(&a.surface(m, k, j, i), &b.surface(m, k, j, i),
                          sizeof(sa::GridSurface)) != 0)
            ++differ;
        }
  EXPECT_EQ(differ, 0u);
}
}  // namespace

// The seeds load; corruptions of a real GRIB2 message (the 4 x 3 seed:
// section 3 at byte 37, 4 at 109, 5 at 143, 6 at 164, 7 at 170; message 2
// at byte 215) are refused naming the byte and what was expected.
TEST(GribWalk, CorruptGrib2StructureIsRefusedBeforeEccodesReadsIt) {
  const std::string good = bytes_of(kSeedGrib2);
  ASSERT_EQ(good.substr(0, 4), "GRIB");
  ASSERT_EQ(be(good, 8, 8), 215u);
  ASSERT_EQ(be(good, 37, 4), 72u);
  ASSERT_EQ(good[41], 3);
  ASSERT_EQ(good[147], 5);
  ASSERT_EQ(good[168], 6);
  EXPECT_EQ(load({kSeedGrib2})->pressures_Pa().size(), 2u);
  const std::string head = ": corrupt GRIB message 1 (starting at byte 0): at byte ";
  const std::string other = ": GRIB message 1 (starting at byte 0) is not supported: at byte ";
  struct Case {
    const char* name;
    std::size_t at;
    int n;
    std::uint64_t v;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"edition", 7, 1, 3, head + "7: GRIB edition 3 (expected 1 or 2)"},
      {"length", 8, 8, 100000,
       head + "0: the message declares 100000 bytes, 1720 are left in the file"},
      {"ni", 67, 4, 5,
       head + "67: a grid of Ni x Nj = 5 x 3 points for 12 data points (expected Ni Nj = the "
              "number of data points)"},
      {"grid-template", 49, 2, 1,
       other +
           "49: grid definition template 3.1 (expected 3.0, a regular latitude/longitude grid)"},
      {"basic-angle", 75, 4, 1,
       head + "79: basic angle 1 with 4294967295 subdivisions (expected subdivisions when a basic "
              "angle "
              "is given)"},
      {"bits", 162, 1, 40, head + "162: 40 bits per value (expected 0 to 32)"},
      {"packed-size", 162, 1, 32,
       head + "170: section 7 holds 288 bits of data, the packed values need 384 (12 values)"},
      {"values", 148, 4, 13,
       head + "148: 13 values for 12 data points (expected at most the points)"},
      {"order", 168, 1, 4, head + "168: section 4 after section 5 (expected 6)"},
      {"section-length", 164, 4, 100,
       head + "164: section 6 declares 100 bytes (expected 5 to the 47 left before '7777')"},
      {"bitmap", 169, 1, 7,
       other + "169: bit map indicator 7 (a predefined bit map; expected 0, 254 or 255)"},
      {"bitmap-previous", 169, 1, 254,
       head + "169: bit map indicator 254 (the previous bit map) with no bit map before it on "
              "this grid"},
      {"time-unit", 126, 1, 71,
       head + "126: time unit 71 (indicatorOfUnitOfTimeRange; expected code table 4.4: 0-7 or "
              "10-13)"},
      // 255 (missing): ecCodes 2.28 never returns from validityDate (the
      // grib fuzz target, regressions/grib/eccodes-hang-validity-time-unit-255.grib2).
      {"time-unit-missing", 126, 1, 255,
       head + "126: time unit 255 (indicatorOfUnitOfTimeRange; expected code table 4.4: 0-7 or "
              "10-13)"},
      {"end", 211, 4, 0x37373736,
       head + "211: no end section '7777' at the declared length of 215 bytes"},
      {"product-template", 324 + 7, 2, 30,
       ": GRIB message 2 (starting at byte 215) is not supported: at byte 331: product definition "
       "template 4.30 (expected 4.0, 4.1, 4.2, 4.8, 4.11, 4.12 or 4.15)"},
      {"repr-template", 143 + 9, 2, 50,
       other + "152: data representation template 5.50 (expected 5.0, 5.2, 5.3, 5.4, 5.40, 5.41 "
               "or 5.42)"},
  };
  for (const Case& c : cases) {
    const std::string e =
        corrupt_error(good, fmt::format("walk2-{}.grib2", c.name), c.at, c.n, c.v);
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.name << ": " << e;
    EXPECT_NE(e.find(fmt::format("walk2-{}.grib2", c.name)), std::string::npos) << e;
  }
}

// Complex packing with spatial differencing (template 5.3, the GFS file):
// the group widths and lengths in section 7 are walked, their lengths must
// add up to the values of section 5 and their values fit the section.
TEST(GribWalk, ComplexPackingGroupsAreWalked) {
  const std::string good = bytes_of(kSeedComplex);
  ASSERT_EQ(be(good, 143 + 9, 2), 3u);  // section 5 at 143, template 5.3
  // Walked and decoded: the message is t alone, no u/v (an error after the decode).
  EXPECT_NE(error_of([&] { load({kSeedComplex}); }).find("no u/v wind in "), std::string::npos);
  const std::uint64_t ng = be(good, 143 + 31, 4);
  const std::string head = ": corrupt GRIB message 1 (starting at byte 0): at byte ";
  const std::string groups = corrupt_error(good, "walk-ng.grib2", 143 + 31, 4, ng - 1);
  EXPECT_NE(groups.find(head + "198: the group lengths add up to "), std::string::npos) << groups;
  const std::string order = corrupt_error(good, "walk-order.grib2", 143 + 47, 1, 3);
  EXPECT_NE(order.find(head + "190: order of spatial differencing 3 (expected 1 or 2, or 0)"),
            std::string::npos)
      << order;
  // Every group 20 bits wider: the values no longer fit section 7.
  const std::string width =
      corrupt_error(good, "walk-width.grib2", 143 + 35, 1, be(good, 143 + 35, 1) + 20);
  EXPECT_NE(width.find(head + "198: "), std::string::npos) << width;
  // Every message of the shipped GFS file (complex packing, bit maps,
  // multi-field u/v messages) passes the walk.
  EXPECT_EQ(load({kGfs})->pressures_Pa().size(), 26u);
}

// GRIB1 (the 4 x 3 seed: PDS at 8, GDS at 60, BDS at 92).
TEST(GribWalk, CorruptGrib1StructureIsRefused) {
  const std::string good = bytes_of(kSeedGrib1);
  ASSERT_EQ(good[7], 1);
  ASSERT_EQ(be(good, 4, 3), 144u);
  EXPECT_EQ(load({kSeedGrib1})->pressures_Pa().size(), 2u);
  // Every message of the shipped ERA5 file passes the walk and is decoded
  // (it has no u/v: the error after the decode).
  EXPECT_NE(error_of([&] { load({kEra5}); }).find("no u/v wind in "), std::string::npos);
  const std::string head = ": corrupt GRIB message 1 (starting at byte 0): at byte ";
  const std::string other = ": GRIB message 1 (starting at byte 0) is not supported: at byte ";
  EXPECT_NE(corrupt_error(good, "walk1-gds.grib1", 15, 1, 0)
                .find(other + "15: no grid description section (a catalogued grid"),
            std::string::npos);
  EXPECT_NE(corrupt_error(good, "walk1-type.grib1", 65, 1, 4)
                .find(other + "65: data representation type 4 (expected 0, a regular "
                              "latitude/longitude grid)"),
            std::string::npos);
  EXPECT_NE(corrupt_error(good, "walk1-bits.grib1", 102, 1, 40)
                .find(head + "102: 40 bits per value (expected 0 to 32)"),
            std::string::npos);
  EXPECT_NE(corrupt_error(good, "walk1-bits16.grib1", 102, 1, 16)
                .find(head + "92: 288 bits of packed data for 12 values of 16 bits"),
            std::string::npos);
  EXPECT_NE(
      corrupt_error(good, "walk1-ni.grib1", 66, 2, 0).find(head + "66: a grid of 0 x 3 points"),
      std::string::npos);
  EXPECT_NE(corrupt_error(good, "walk1-large.grib1", 4, 3, 0x800090)
                .find(other + "4: a GRIB1 message over 8 MB"),
            std::string::npos);
}

// Multi-field messages: the eight fields of the 4 x 3 seed packed into one
// GRIB2 message (sections 4 to 7 repeated, as GFS packs u and v) load to
// bitwise the same grid as the eight messages; a repeated field that is
// corrupt is refused naming its byte.
TEST(GribWalk, MultiFieldMessageIsWalkedFieldByField) {
  const std::string good = bytes_of(kSeedGrib2);
  ASSERT_EQ(good.size(), 8u * 215u);
  std::string multi = good.substr(0, 109);  // sections 0, 1, 3 of message 1
  for (std::size_t m = 0; m < 8; ++m) multi += good.substr(215 * m + 109, 211 - 109);
  multi += "7777";
  put_be(multi, 8, 8, multi.size());
  const std::string f = write_tmp("walk-multi.grib2", multi);
  expect_same_fields(*load({kSeedGrib2}), *load({f}));
  // Field 5's bit map indicator (section 6 at 109 + 4 * 102 + 55) as 254:
  // no bit map was given before it.
  const std::size_t s6 = 109 + 4 * 102 + 55;
  ASSERT_EQ(multi[s6 + 4], 6);
  const std::string e = corrupt_error(multi, "walk-multi-254.grib2", s6 + 5, 1, 254);
  EXPECT_NE(e.find(fmt::format("at byte {}: bit map indicator 254 (the previous bit map) with no "
                               "bit map before it",
                               s6 + 5)),
            std::string::npos)
      << e;
  // Field 3's section 5 numbered 6: out of order.
  const std::size_t s5 = 109 + 2 * 102 + 34;
  ASSERT_EQ(multi[s5 + 4], 5);
  const std::string o = corrupt_error(multi, "walk-multi-order.grib2", s5 + 4, 1, 6);
  EXPECT_NE(o.find(fmt::format("at byte {}: section 6 after section 4 (expected 5)", s5 + 4)),
            std::string::npos)
      << o;
}

// The four inputs with which the grib fuzz target crashed inside ecCodes
// 2.28 (a double free with multi-field support, a heap overflow and an
// overlapping memcpy in codes_handle_new_from_file, a read far outside the
// message decoding the values) are refused by the walk before ecCodes
// reads them, each for what is corrupt in it.
TEST(GribWalk, EccodesCrashFindingsAreRefusedBeforeEccodesReadsThem) {
  const std::string dir = std::string(SABAT_SOURCE_DIR) + "/tests/fuzz/regressions/grib/";
  const std::vector<std::pair<std::string, std::string>> findings = {
      {"eccodes-double-free-multi-field.grib2",
       "corrupt GRIB message 7 (starting at byte 1290): at byte 1399: section 241 declares "
       "1536949168 bytes (expected 5 to the 102 left before '7777')"},
      {"eccodes-heap-overflow-new-from-file.grib2",
       "corrupt GRIB message 1 (starting at byte 0): at byte 143: section 5 (template 5.3) of "
       "48 bytes (expected at least 49)"},
      {"eccodes-memcpy-overlap-new-from-file.grib2",
       "corrupt GRIB message 4 (starting at byte 645): at byte 815: section 7 declares 1065 "
       "bytes (expected 5 to the 41 left before '7777')"},
      {"eccodes-segv-decode-unsigned-long.grib2",
       "corrupt GRIB message 1 (starting at byte 0): at byte 174: 2147484428 groups for 10512 "
       "values (expected 1 to the number of values)"},
  };
  for (const auto& finding : findings) {
    const std::string& name = finding.first;
    const std::string& expect = finding.second;
    for (const bool child : {false, true}) {
      const std::string file = dir + name;
      const std::string e = error_of([&] { load_mode(file, child); });
      EXPECT_NE(e.find(dir + name + ": corrupt GRIB message "), std::string::npos) << e;
      EXPECT_NE(e.find(expect), std::string::npos) << name << ": " << e;
    }
  }
}

// The decoder process: the same grid, bitwise, as decoding in this process
// (GFS: complex packing, bit maps, multi-field; the GRIB1 seed); an
// error inside it is the same InputError; a crash of it (a signal, as a
// memory error inside ecCodes would raise) is an InputError naming the
// file and the message, and the next file loads.
TEST(GribWalk, DecoderProcessGivesTheSameGridAndSurvivesACrash) {
  // The decoder process first: in-process decoding initialises ecCodes'
  // context in this process (docs/gridded-weather.md, "Threads").
  ::setenv("SABAT_TEST_GRIB_DECODER_CRASH_AT", "3", 1);
  const std::string crash = error_of([&] { load_mode(kSeedGrib2, true); });
  ::unsetenv("SABAT_TEST_GRIB_DECODER_CRASH_AT");
  EXPECT_NE(crash.find("the GRIB decoder crashed on " + kSeedGrib2 +
                       " (ecCodes, in its own process, ended with signal 11 (Segmentation "
                       "fault) while decoding message 3)"),
            std::string::npos)
      << crash;
  EXPECT_EQ(load_mode(kSeedGrib2, true)->pressures_Pa().size(), 2u);
  // An error found while decoding (after the walk): month 13 in section 1.
  std::string b = bytes_of(kSeedGrib2);
  b[16 + 14] = 13;  // octet 15 of section 1 (at byte 16)
  const std::string f = write_tmp("walk-month.grib2", b);
  const std::string child = error_of([&] { load_mode(f, true); });
  EXPECT_NE(child.find("impossible"), std::string::npos) << child;
  const auto gfs = load_mode(kGfs, true), grib1 = load_mode(kSeedGrib1, true);
  EXPECT_EQ(error_of([&] { load_mode(f, false); }), child);
  expect_same_fields(*load_mode(kGfs, false), *gfs);
  expect_same_fields(*load_mode(kSeedGrib1, false), *grib1);
}
