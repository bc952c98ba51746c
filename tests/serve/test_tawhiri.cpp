// The Tawhiri-compatible prediction (include/sabat/serve/tawhiri.hpp) and
// the ellipse scaling of the result views (results.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sabat/atmosphere/grid.hpp"
#include "sabat/core/time.hpp"
#include "sabat/outputs/results.hpp"
#include "sabat/serve/tawhiri.hpp"

namespace {

using namespace sabat;
using namespace sabat::serve;

std::shared_ptr<const atmosphere::GridDataset> gfs() {
  atmosphere::GridOptions o;
  o.files = {std::string(SABAT_SOURCE_DIR) + "/weather/gfs/gfs.t12z.pgrbf120.2p5deg.grib2"};
  return atmosphere::load_grid_cached(o);
}

std::map<std::string, std::string> standard() {
  return {{"launch_latitude", "78.925"},
          {"launch_longitude", "11.922"},
          {"launch_datetime", "2011-01-15T12:00:00Z"},
          {"launch_altitude", "15.5"},
          {"ascent_rate", "5"},
          {"burst_altitude", "30000"},
          {"descent_rate", "5"}};
}

TEST(TawhiriTime, Rfc3339AsTawhirisDocumentation) {
  // The documentation's request: 2014-08-20T00:00:00+01:00 is echoed as 2014-08-19T23:00:00Z.
  EXPECT_EQ(format_rfc3339(parse_rfc3339("2014-08-20T00:00:00+01:00")), "2014-08-19T23:00:00Z");
  EXPECT_EQ(format_rfc3339(parse_rfc3339("2014-08-20T00:39:59.53125Z")),
            "2014-08-20T00:39:59.53125Z");
  EXPECT_DOUBLE_EQ(parse_rfc3339("2011-01-15T12:00:00-02:30"), unix_time(2011, 1, 15, 14, 30));
  EXPECT_THROW(parse_rfc3339("2011-01-15"), std::invalid_argument);
  EXPECT_THROW(parse_rfc3339("yesterday"), std::invalid_argument);
}

TEST(TawhiriRequest, ErrorsAsTawhiri) {
  auto p = standard();
  p.erase("launch_datetime");
  try {
    parse_tawhiri_request(p);
    FAIL();
  } catch (const TawhiriError& e) {
    EXPECT_EQ(e.type(), "RequestException");
    EXPECT_EQ(e.http_status(), 400);
    EXPECT_STREQ(e.what(), "Parameter 'launch_datetime' not provided in request.");
  }
  for (const auto& [k, v] : std::map<std::string, std::string>{{"launch_latitude", "91"},
                                                               {"ascent_rate", "-1"},
                                                               {"burst_altitude", "10"},
                                                               {"descent_rate", "abc"},
                                                               {"profile", "rocket"},
                                                               {"launch_datetime", "noon"}}) {
    auto q = standard();
    q[k] = v;
    try {
      parse_tawhiri_request(q);
      ADD_FAILURE() << k;
    } catch (const TawhiriError& e) {
      EXPECT_EQ(e.http_status(), 400);
      const std::string what = e.what();
      EXPECT_NE(what.find(k == "profile" ? "rocket" : k), std::string::npos) << what;
    }
  }
  auto f = standard();
  f["profile"] = "float_profile";
  f["float_altitude"] = "25000";
  EXPECT_THROW(parse_tawhiri_request(f), TawhiriError);  // no stop_datetime
  f["stop_datetime"] = "2011-01-15T11:00:00Z";
  EXPECT_THROW(parse_tawhiri_request(f), TawhiriError);  // before the launch
  // Negative longitudes are taken as -180..0 and given back in 0..360 as Tawhiri's.
  auto w = standard();
  w["launch_longitude"] = "-10";
  EXPECT_DOUBLE_EQ(parse_tawhiri_request(w).launch_longitude, 350.0);
}

// The stages end where the profile says: the ascent at the burst altitude
// after exactly (burst - launch) / rate, the descent on the grid's ground;
// the drift of every step is the wind sampled independently along the
// returned trajectory (trapezoid rule; RK4 with 60 s steps differs from it
// by the wind's curvature over a step, well under 2 % of the drift).
TEST(TawhiriPredict, StandardProfileThroughGfs) {
  const TawhiriRequest r = parse_tawhiri_request(standard());
  const auto g = gfs();
  const auto stages = predict_kinematic(r, g, 6 * 3600.0);
  ASSERT_EQ(stages.size(), 2u);
  EXPECT_EQ(stages[0].stage, "ascent");
  EXPECT_EQ(stages[1].stage, "descent");
  const auto& up = stages[0].trajectory;
  EXPECT_NEAR(up.back().altitude, 30000.0, 1e-6);
  EXPECT_NEAR(up.back().t_unix - r.launch_time_unix, (30000.0 - 15.5) / 5.0, 1e-2);
  EXPECT_DOUBLE_EQ(stages[1].trajectory.front().t_unix, up.back().t_unix);

  const atmosphere::GridAtmosphere atm(g, 0, r.launch_latitude, r.launch_longitude,
                                       r.launch_time_unix, 6 * 3600.0);
  constexpr double d = std::numbers::pi / 180.0;
  const auto& down = stages[1].trajectory;
  const double ground =
      atm.surface_at(down.back().latitude * d, down.back().longitude * d, down.back().t_unix)
          .ground_m;
  EXPECT_NEAR(down.back().altitude, std::isfinite(ground) ? ground : 0.0, 0.5);
  // The descent law dh/dt = -5 sqrt(1.225 / rho(h)): the first step's
  // duration is the integral of dh / |dh/dt| over the height it fell
  // (trapezoid rule on 400 intervals, air at the step's start; RK4 agrees
  // to well under 1 %).
  {
    const TawhiriPoint& a = down[0];
    const TawhiriPoint& b = down[1];
    double t = 0.0;
    const int n = 400;
    auto inv = [&](double h) {
      const double rho = atm.at(h, a.latitude * d, a.longitude * d, a.t_unix).rho;
      return 1.0 / (5.0 * std::sqrt(1.225 / rho));
    };
    for (int k = 0; k < n; ++k) {
      const double h0 = b.altitude + (a.altitude - b.altitude) * k / n;
      const double h1 = b.altitude + (a.altitude - b.altitude) * (k + 1) / n;
      t += 0.5 * (inv(h0) + inv(h1)) * (h1 - h0);
    }
    EXPECT_NEAR(t, b.t_unix - a.t_unix, 0.01 * (b.t_unix - a.t_unix));
  }

  for (const auto& st : stages) {
    double north = 0.0, east = 0.0, north_ref = 0.0, east_ref = 0.0;
    for (std::size_t k = 1; k < st.trajectory.size(); ++k) {
      const TawhiriPoint& a = st.trajectory[k - 1];
      const TawhiriPoint& b = st.trajectory[k];
      const auto wa = atm.at(a.altitude, a.latitude * d, a.longitude * d, a.t_unix);
      const auto wb = atm.at(b.altitude, b.latitude * d, b.longitude * d, b.t_unix);
      const double dt = b.t_unix - a.t_unix;
      north_ref += 0.5 * (wa.wind_n + wb.wind_n) * dt;
      east_ref += 0.5 * (wa.wind_e + wb.wind_e) * dt;
      const double rr = 6371009.0 + 0.5 * (a.altitude + b.altitude);
      north += (b.latitude - a.latitude) * d * rr;
      east += std::remainder(b.longitude - a.longitude, 360.0) * d * rr *
              std::cos(0.5 * (a.latitude + b.latitude) * d);
    }
    const double drift = std::hypot(north_ref, east_ref);
    EXPECT_GT(drift, 10e3) << st.stage;  // a real drift, not a calm
    EXPECT_NEAR(north, north_ref, 0.02 * drift) << st.stage;
    EXPECT_NEAR(east, east_ref, 0.02 * drift) << st.stage;
  }
}

TEST(TawhiriPredict, FloatProfileEndsAtStopTime) {
  auto p = standard();
  p["profile"] = "float_profile";
  p["float_altitude"] = "25000";
  p["stop_datetime"] = "2011-01-15T16:30:00Z";
  p.erase("burst_altitude");
  p.erase("descent_rate");
  const TawhiriRequest r = parse_tawhiri_request(p);
  const auto stages = predict_kinematic(r, gfs(), 6 * 3600.0);
  ASSERT_EQ(stages.size(), 2u);
  EXPECT_EQ(stages[1].stage, "float");
  EXPECT_NEAR(stages[0].trajectory.back().altitude, 25000.0, 1e-6);
  EXPECT_NEAR(stages[1].trajectory.back().t_unix, unix_time(2011, 1, 15, 16, 30), 1e-6);
  for (const TawhiriPoint& q : stages[1].trajectory) EXPECT_NEAR(q.altitude, 25000.0, 1e-6);
}

TEST(TawhiriPredict, LaunchOutsideTheDataIsARequestError) {
  auto p = standard();
  p["launch_datetime"] = "2011-02-15T12:00:00Z";  // a month after the only valid time
  try {
    predict_kinematic(parse_tawhiri_request(p), gfs(), 6 * 3600.0);
    FAIL();
  } catch (const TawhiriError& e) {
    EXPECT_EQ(e.type(), "RequestException");
    EXPECT_EQ(e.http_status(), 400);
  }
}

TEST(ResultViews, EllipseScaleOfTheChiSquareLaw) {
  // chi-square with 2 degrees of freedom: P(r^2 <= k^2) = 1 - exp(-k^2 / 2);
  // quantiles 1.386294 (50 %) and 4.605170 (90 %) (e.g. Abramowitz & Stegun table 26.8).
  EXPECT_NEAR(ellipse_sigma_for(0.5) * ellipse_sigma_for(0.5), 1.386294, 1e-6);
  EXPECT_NEAR(ellipse_sigma_for(0.9) * ellipse_sigma_for(0.9), 4.605170, 1e-6);
}

TEST(ResultViews, PathInside) {
  const std::filesystem::path root = SABAT_SOURCE_DIR;
  EXPECT_TRUE(path_inside(root / "ensembles" / "x.toml", root));
  EXPECT_FALSE(path_inside(root / ".." / "x", root));
  EXPECT_FALSE(path_inside(root / "ensembles" / ".." / ".." / "etc", root));
  EXPECT_FALSE(path_inside("/etc/passwd", root));
}

}  // namespace
