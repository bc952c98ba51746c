// GeoJSON areas (holes, antimeridian, poles, bad files) and GSHHG land/sea.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "sabat/core/error.hpp"
#include "sabat/geo/gshhg.hpp"
#include "sabat/geo/polygon.hpp"

namespace geo = sabat::geo;

namespace {
std::string message_of(const std::string& text, const std::string& source = "zone.geojson") {
  try {
    geo::parse_geojson(text, source);
  } catch (const sabat::InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

// A NUL (\u0000) in a zone's name would cut it short in the outputs: refused, naming it.
TEST(Polygon, NulInTheNameIsRefused) {
  const std::string e =
      message_of(R"({"type": "Feature", "properties": {"name": "Sval\u0000bard"}, "geometry": )"
                 R"({"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 0]]]}})");
  EXPECT_NE(e.find("zone.geojson: properties.name = "), std::string::npos) << e;
  EXPECT_NE(e.find("a NUL character (\\u0000) in the name"), std::string::npos) << e;
}

TEST(Polygon, WithHole) {
  const geo::Area a = geo::parse_geojson(R"({"type": "Polygon", "coordinates": [
      [[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]],
      [[4, 4], [4, 6], [6, 6], [6, 4], [4, 4]]]})",
                                         "hole.geojson");
  ASSERT_EQ(a.polygons.size(), 1u);
  EXPECT_EQ(a.polygons[0].holes.size(), 1u);
  EXPECT_TRUE(a.contains(2.0, 2.0));  // lat, lon
  EXPECT_TRUE(a.contains(9.9, 0.1));
  EXPECT_FALSE(a.contains(5.0, 5.0));   // in the hole
  EXPECT_TRUE(a.contains(5.0, 3.9));    // just outside the hole
  EXPECT_FALSE(a.contains(5.0, 10.1));  // outside
  EXPECT_FALSE(a.contains(-0.1, 5.0));
  // The same at lon + 360 (any longitude convention).
  EXPECT_TRUE(a.contains(2.0, 362.0));
  EXPECT_FALSE(a.contains(5.0, 365.0));
}

TEST(Polygon, MultiPolygonIslandInLake) {
  // A ring with a hole, and an island inside the hole: the union.
  const geo::Area a = geo::parse_geojson(R"({"type": "Feature", "properties": {"name": "lake"},
      "geometry": {"type": "MultiPolygon", "coordinates": [
        [[[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]], [[2, 2], [8, 2], [8, 8], [2, 8], [2, 2]]],
        [[[4, 4], [6, 4], [6, 6], [4, 6], [4, 4]]]]}})",
                                         "lake.geojson");
  EXPECT_EQ(a.name, "lake");
  EXPECT_TRUE(a.contains(1, 1));
  EXPECT_FALSE(a.contains(3, 3));
  EXPECT_TRUE(a.contains(5, 5));
}

TEST(Polygon, AcrossTheAntimeridian) {
  // Written three ways: jumping from 170 to -170, with longitudes beyond 180,
  // and as RFC 7946 wants it (cut into two polygons at 180).
  const char* forms[] = {
      R"({"type": "Polygon", "coordinates": [[[170, -10], [-170, -10], [-170, 10], [170, 10], [170, -10]]]})",
      R"({"type": "Polygon", "coordinates": [[[170, -10], [190, -10], [190, 10], [170, 10], [170, -10]]]})",
      R"({"type": "MultiPolygon", "coordinates": [
          [[[170, -10], [180, -10], [180, 10], [170, 10], [170, -10]]],
          [[[-180, -10], [-170, -10], [-170, 10], [-180, 10], [-180, -10]]]]})"};
  for (const char* text : forms) {
    const geo::Area a = geo::parse_geojson(text, "dateline.geojson");
    EXPECT_TRUE(a.contains(0.0, 180.0)) << text;
    EXPECT_TRUE(a.contains(0.0, -180.0)) << text;
    EXPECT_TRUE(a.contains(5.0, 175.0)) << text;
    EXPECT_TRUE(a.contains(-5.0, -175.0)) << text;
    EXPECT_TRUE(a.contains(-5.0, 185.0)) << text;
    EXPECT_FALSE(a.contains(0.0, 0.0)) << text;
    EXPECT_FALSE(a.contains(0.0, 165.0)) << text;
    EXPECT_FALSE(a.contains(0.0, -165.0)) << text;
    EXPECT_FALSE(a.contains(11.0, 180.0)) << text;
  }
  // A hole that straddles the antimeridian.
  const geo::Area h = geo::parse_geojson(R"({"type": "Polygon", "coordinates": [
      [[160, -20], [-160, -20], [-160, 20], [160, 20], [160, -20]],
      [[178, -1], [-178, -1], [-178, 1], [178, 1], [178, -1]]]})",
                                         "dateline-hole.geojson");
  EXPECT_FALSE(h.contains(0.0, 180.0));
  EXPECT_FALSE(h.contains(0.0, -179.0));
  EXPECT_TRUE(h.contains(5.0, 180.0));
  EXPECT_TRUE(h.contains(0.0, 170.0));
}

TEST(Polygon, AroundThePole) {
  const geo::Area a = geo::parse_geojson(R"({"type": "Polygon", "coordinates": [
      [[0, 80], [90, 80], [180, 80], [-90, 80], [0, 80]]]})",
                                         "arctic.geojson");
  ASSERT_EQ(a.polygons[0].outer.pole, 1);
  EXPECT_TRUE(a.contains(85.0, 45.0));
  EXPECT_TRUE(a.contains(89.9, -120.0));
  EXPECT_TRUE(a.contains(90.0, 0.0));
  EXPECT_FALSE(a.contains(75.0, 0.0));
  EXPECT_FALSE(a.contains(-85.0, 45.0));
}

TEST(Polygon, BadFiles) {
  std::string m = message_of("{\"type\": \"Polygon\", \"coordinates\": [[[0, 0], [1, 0]");
  EXPECT_NE(m.find("zone.geojson"), std::string::npos) << m;
  EXPECT_NE(m.find("malformed JSON"), std::string::npos) << m;
  m = message_of(R"({"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 1]]]})");
  EXPECT_NE(m.find("coordinates[0]"), std::string::npos) << m;
  EXPECT_NE(m.find("does not close"), std::string::npos) << m;
  EXPECT_NE(m.find("[0, 1]"), std::string::npos) << m;
  m = message_of(R"({"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [0, 0]]]})");
  EXPECT_NE(m.find("at least 4 positions"), std::string::npos) << m;
  m = message_of(R"({"type": "Polygon", "coordinates": [[[0, 0], [1, 95], [1, 1], [0, 0]]]})");
  EXPECT_NE(m.find("outside [-90, 90]"), std::string::npos) << m;
  m = message_of(R"({"type": "Polygon", "coordinates": [[[0, 0], ["a", 1], [1, 1], [0, 0]]]})");
  EXPECT_NE(m.find("coordinates[0][1]"), std::string::npos) << m;
  m = message_of(R"({"type": "FeatureCollection", "features": [
      {"type": "Feature", "geometry": {"type": "Point", "coordinates": [0, 0]}}]})");
  EXPECT_NE(m.find("features[0].geometry.type"), std::string::npos) << m;
  m = message_of(R"({"type": "FeatureCollection", "features": []})");
  EXPECT_NE(m.find("holds no Polygon"), std::string::npos) << m;
  EXPECT_THROW(geo::read_geojson_file("/nonexistent/zone.geojson"), sabat::InputError);
  // Found by fuzzing: a number that overflows a double made the JSON layer
  // throw out_of_range past the reader (tests/fuzz/regressions/geojson/).
  m = message_of(R"({"type": "Polygon", "coordinates": [[[0, 0], [1, 6E666], [1, 1], [0, 0]]]})");
  EXPECT_NE(m.find("zone.geojson"), std::string::npos) << m;
  EXPECT_NE(m.find("unreadable JSON"), std::string::npos) << m;
}

namespace {
const std::filesystem::path kIntermediate = geo::kDefaultGshhgFile;
}

TEST(Gshhg, KnownPoints) {
  for (const char* res : {"l", "i"}) {
    const std::filesystem::path f =
        kIntermediate.parent_path() / (std::string("binned_GSHHS_") + res + ".nc");
    if (!std::filesystem::exists(f)) GTEST_SKIP() << f << " missing (scripts/setup.sh installs it)";
    const geo::Shoreline s(f);
    EXPECT_EQ(s.resolution(), res);
    EXPECT_NE(s.description().find("2.3"), std::string::npos) << s.description();
    struct P {
      const char* name;
      double lat, lon;
      int level;
    };
    const P points[] = {
        {"Ny-Alesund", 78.925, 11.922, 1},
        {"Longyearbyen", 78.22, 15.65, 1},
        {"Fram Strait", 79.0, 0.0, 0},
        {"mid-Atlantic", 45.0, -30.0, 0},
        {"central Greenland (Summit)", 72.58, -38.46, 1},
        {"equatorial Pacific", 0.0, -140.0, 0},
        {"Paris", 48.85, 2.35, 1},
        {"Great Plains", 40.0, -100.0, 1},
        {"Lake Geneva", 46.45, 6.55, 2},
        {"Nordaustlandet", 79.9, 23.0, 1},
        {"Barents Sea", 75.0, 35.0, 0},
        {"Tasman Sea, east of 180 written as -170", -40.0, -170.0, 0},
        {"Fiji (Viti Levu), 178 E", -17.8, 178.0, 1},
    };
    for (const P& p : points) EXPECT_EQ(s.level(p.lat, p.lon), p.level) << res << " " << p.name;
    EXPECT_TRUE(s.is_land(78.925, 11.922 + 360.0));
    EXPECT_TRUE(s.is_ocean(79.0, -360.0));
  }
}

TEST(Gshhg, BadFile) {
  EXPECT_THROW(geo::Shoreline("/nonexistent/binned_GSHHS_i.nc"), sabat::InputError);
  const std::filesystem::path tmp = std::filesystem::temp_directory_path() / "not-gshhg.nc";
  {
    std::FILE* f = std::fopen(tmp.c_str(), "w");
    std::fputs("hello", f);
    std::fclose(f);
  }
  try {
    geo::Shoreline s(tmp);
    FAIL() << "no error";
  } catch (const sabat::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(tmp.string()), std::string::npos) << e.what();
  }
  std::filesystem::remove(tmp);
}
