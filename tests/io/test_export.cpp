// Unit tests of the export geometry and text helpers (sabat/outputs/export.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "sabat/outputs/export.hpp"

namespace {

using sabat::io::GeoLine;

TEST(Export, WrapLongitude) {
  EXPECT_DOUBLE_EQ(sabat::io::wrap_longitude(180.0), 180.0);
  EXPECT_DOUBLE_EQ(sabat::io::wrap_longitude(-180.0), 180.0);
  EXPECT_DOUBLE_EQ(sabat::io::wrap_longitude(190.0), -170.0);
  EXPECT_DOUBLE_EQ(sabat::io::wrap_longitude(-190.0), 170.0);
  EXPECT_DOUBLE_EQ(sabat::io::wrap_longitude(540.0), 180.0);
  EXPECT_DOUBLE_EQ(sabat::io::wrap_longitude(11.5), 11.5);
  EXPECT_TRUE(std::isnan(sabat::io::wrap_longitude(std::nan(""))));
}

TEST(Export, SplitAtAntimeridianEastward) {
  const GeoLine track = {{179.0, 10.0, 100.0}, {-179.0, 12.0, 300.0}, {-178.0, 13.0, 400.0}};
  const auto pieces = sabat::io::split_antimeridian(track);
  ASSERT_EQ(pieces.size(), 2u);
  ASSERT_EQ(pieces[0].size(), 2u);
  EXPECT_DOUBLE_EQ(pieces[0][1].lon_deg, 180.0);
  EXPECT_NEAR(pieces[0][1].lat_deg, 11.0, 1e-12);  // halfway in longitude
  EXPECT_NEAR(pieces[0][1].alt_m, 200.0, 1e-9);
  EXPECT_DOUBLE_EQ(pieces[1][0].lon_deg, -180.0);
  EXPECT_DOUBLE_EQ(pieces[1][0].lat_deg, pieces[0][1].lat_deg);
  EXPECT_EQ(pieces[1].size(), 3u);
}

TEST(Export, SplitAtAntimeridianWestwardAndNaN) {
  const GeoLine track = {{-170.0, 0.0, 0.0},
                         {170.0, 2.0, 0.0},
                         {std::nan(""), 0.0, 0.0},
                         {10.0, 0.0, 0.0},
                         {20.0, 0.0, 0.0}};
  const auto pieces = sabat::io::split_antimeridian(track);
  ASSERT_EQ(pieces.size(), 3u);
  EXPECT_DOUBLE_EQ(pieces[0].back().lon_deg, -180.0);
  EXPECT_NEAR(pieces[0].back().lat_deg, 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(pieces[1].front().lon_deg, 180.0);
  EXPECT_EQ(pieces[2].size(), 2u);  // after the NaN gap
}

TEST(Export, ShortestWayDecidesTheCrossing) {
  // 11 -> 190 (= -170 after wrapping) is 179 deg east: over the antimeridian.
  const GeoLine track = {{10.0, 0.0, 0.0}, {11.0, 1.0, 0.0}, {190.0, 1.0, 0.0}};
  const auto pieces = sabat::io::split_antimeridian(track);
  ASSERT_EQ(pieces.size(), 2u);
  EXPECT_DOUBLE_EQ(pieces[0].back().lon_deg, 180.0);
  EXPECT_DOUBLE_EQ(pieces[1].back().lon_deg, -170.0);
  // 10 -> 100 -> -60 (160 deg west on the second step) never crosses.
  const GeoLine west = {{10.0, 0.0, 0.0}, {100.0, 0.0, 0.0}, {-60.0, 0.0, 0.0}};
  EXPECT_EQ(sabat::io::split_antimeridian(west).size(), 1u);
}

TEST(Export, EllipseRingClosedCounterClockwiseAndSized) {
  const GeoLine ring = sabat::io::ellipse_ring(60.0, 10.0, 50.0, 20.0, 30.0, 72);
  ASSERT_EQ(ring.size(), 73u);
  EXPECT_DOUBLE_EQ(ring.front().lon_deg, ring.back().lon_deg);
  EXPECT_DOUBLE_EQ(ring.front().lat_deg, ring.back().lat_deg);
  double area = 0.0;
  for (std::size_t i = 0; i + 1 < ring.size(); ++i)
    area += ring[i].lon_deg * ring[i + 1].lat_deg - ring[i + 1].lon_deg * ring[i].lat_deg;
  EXPECT_GT(area, 0.0);
  // The farthest vertex lies 50 km from the centre (1 deg of latitude ~ 111.4 km at 60 N).
  double dmax = 0.0;
  for (const auto& v : ring) {
    const double dn = (v.lat_deg - 60.0) * 111.4;
    const double de = (v.lon_deg - 10.0) * 111.4 * std::cos(60.0 * std::numbers::pi / 180.0);
    dmax = std::max(dmax, std::hypot(de, dn));
  }
  EXPECT_NEAR(dmax, 50.0, 0.5);
}

TEST(Export, RingCutAtAntimeridian) {
  const GeoLine ring = sabat::io::ellipse_ring(0.0, 179.9, 100.0, 50.0, 90.0, 72);
  const auto parts = sabat::io::split_ring_antimeridian(ring);
  ASSERT_EQ(parts.size(), 2u);
  for (const auto& p : parts) {
    EXPECT_DOUBLE_EQ(p.front().lon_deg, p.back().lon_deg);
    EXPECT_DOUBLE_EQ(p.front().lat_deg, p.back().lat_deg);
    for (const auto& v : p) {
      EXPECT_LE(v.lon_deg, 180.0);
      EXPECT_GE(v.lon_deg, -180.0);
    }
  }
  const auto whole =
      sabat::io::split_ring_antimeridian(sabat::io::ellipse_ring(0.0, 10.0, 100.0, 50.0, 0.0));
  EXPECT_EQ(whole.size(), 1u);
}

TEST(Export, XmlAndCsvEscaping) {
  EXPECT_EQ(sabat::io::xml_escape("a<b & \"c\" 'd'>"),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt;");
  EXPECT_EQ(sabat::io::xml_escape(std::string("x\x01y")), "xy");
  EXPECT_EQ(sabat::io::csv_field("plain"), "plain");
  EXPECT_EQ(sabat::io::csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(sabat::io::csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
}

}  // namespace
