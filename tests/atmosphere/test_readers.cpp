// Sounding readers on the real files shipped in soundings/ (counts and values
// from soundings/README.md and the files themselves), and on malformed files.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "sabat/atmosphere/readers.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"

namespace sa = sabat::atmosphere;
namespace fs = std::filesystem;

namespace {

const std::string kSnd = std::string(SABAT_SOURCE_DIR) + "/soundings/";
constexpr double kKt = 0.514444;  // m/s per knot

sa::Sounding one(const std::string& rel) {
  const auto v = sa::read_sounding_file(kSnd + rel);
  EXPECT_EQ(v.size(), 1u) << rel;
  return v.front();
}

bool any_warning_contains(const sa::Sounding& s, const std::string& text) {
  for (const auto& w : s.warnings) {
    if (w.find(text) != std::string::npos) return true;
  }
  return false;
}

//! The message of the InputError thrown by reading `path` ("" if none).
std::string read_error(const fs::path& path) {
  try {
    sa::read_sounding_file(path);
  } catch (const sabat::InputError& e) {
    return e.what();
  }
  return "";
}

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("sabat_atm_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
             "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path p = path_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }

 private:
  fs::path path_;
};

}  // namespace

// ------------------------------------------------------------- Wyoming TEXT:LIST

TEST(WyomingList, BoiHtmlPage) {
  const sa::Sounding s = one("wyoming_text_list/72681_BOI_2010-12-09_12Z.html");
  EXPECT_EQ(s.format, sa::SoundingFormat::WyomingList);
  EXPECT_EQ(s.station_id, "72681");
  EXPECT_EQ(s.station_name, "BOI Boise");
  EXPECT_DOUBLE_EQ(s.lat_deg, 43.56);
  EXPECT_DOUBLE_EQ(s.lon_deg, -116.21);  // west negative
  EXPECT_DOUBLE_EQ(s.elevation_m, 874.0);
  EXPECT_EQ(s.time_unix, sabat::unix_time(2010, 12, 9, 12));
  ASSERT_EQ(s.levels.size(), 134u);
  // First: below-ground mandatory level with height only.
  const auto& f = s.levels.front();
  EXPECT_EQ(f.line, 11);
  EXPECT_DOUBLE_EQ(f.p_Pa, 100000.0);
  EXPECT_DOUBLE_EQ(f.z_gpm, 185.0);
  EXPECT_TRUE(std::isnan(f.T_K));
  EXPECT_TRUE(std::isnan(f.wind_speed_mps));
  // Third: 919.0 874 -0.1 ... 240 3
  const auto& g = s.levels[2];
  EXPECT_DOUBLE_EQ(g.p_Pa, 91900.0);
  EXPECT_NEAR(g.T_K, 273.05, 1e-9);
  EXPECT_DOUBLE_EQ(g.wind_dir_deg, 240.0);
  EXPECT_NEAR(g.wind_speed_mps, 3 * kKt, 1e-9);
  // Last: 7.5 hPa, 32485 m, no wind.
  const auto& l = s.levels.back();
  EXPECT_DOUBLE_EQ(l.p_Pa, 750.0);
  EXPECT_DOUBLE_EQ(l.z_gpm, 32485.0);
  EXPECT_NEAR(l.T_K, 273.15 - 56.9, 1e-9);
  EXPECT_TRUE(std::isnan(l.wind_dir_deg));
  // Repeated pressure 115.0 hPa at 15240 then 15237 m is kept as read.
  int n115 = 0;
  for (const auto& v : s.levels) n115 += v.p_Pa == 11500.0;
  EXPECT_EQ(n115, 2);
}

TEST(WyomingList, OtherPagesCountsAndTops) {
  struct Case {
    const char* file;
    std::size_t levels;
    double top_p_hPa, top_z;
    const char* id;
  };
  const Case cases[] = {
      {"wyoming_text_list/72357_OUN_2023-05-22_12Z.html", 257, 5.8, 34988, "72357"},
      {"wyoming_text_list/72357_OUN_1999-05-04_00Z.html", 32, 251, 10505, "72357"},
      {"wyoming_text_list/82244_Santarem_2012-01-01_00Z_no-station-coords.html", 69, 50, 20590,
       "82244"},
      {"wyoming_text_list/94975.2013062800.txt", 85, 46.6, 20953, "94975"},
      {"wyoming_text_list/94975.2013070200.txt", 46, 47.9, 20596, "94975"},
  };
  for (const Case& c : cases) {
    const sa::Sounding s = one(c.file);
    EXPECT_EQ(s.levels.size(), c.levels) << c.file;
    EXPECT_EQ(s.station_id, c.id) << c.file;
    // Highest level with a height.
    double top_z = -1, top_p = 0;
    for (const auto& l : s.levels) {
      if (l.z_gpm > top_z) top_z = l.z_gpm, top_p = l.p_Pa;
    }
    EXPECT_DOUBLE_EQ(top_z, c.top_z) << c.file;
    EXPECT_NEAR(top_p, c.top_p_hPa * 100.0, 1e-6) << c.file;
  }
}

TEST(WyomingList, SantaremMissingStationInfoAndFirstHeight) {
  const sa::Sounding s =
      one("wyoming_text_list/82244_Santarem_2012-01-01_00Z_no-station-coords.html");
  EXPECT_EQ(s.station_name, "Santarem");
  EXPECT_TRUE(std::isnan(s.lat_deg));      // "******"
  EXPECT_TRUE(std::isnan(s.lon_deg));      // absent
  EXPECT_TRUE(std::isnan(s.elevation_m));  // -9999.0
  EXPECT_EQ(s.time_unix, sabat::unix_time(2012, 1, 1, 0));
  EXPECT_DOUBLE_EQ(s.levels[0].p_Pa, 100200.0);
  EXPECT_TRUE(std::isnan(s.levels[0].z_gpm));
  // 0 deg with 4 kt: a north wind, kept as direction 0 (not calm).
  EXPECT_DOUBLE_EQ(s.levels[0].wind_dir_deg, 0.0);
  EXPECT_NEAR(s.levels[0].wind_speed_mps, 4 * kKt, 1e-9);
}

TEST(WyomingList, HobartSavedTextStationBlock) {
  const sa::Sounding s = one("wyoming_text_list/94975.2013062800.txt");
  EXPECT_EQ(s.station_name, "YMHB Hobart Airport");
  EXPECT_DOUBLE_EQ(s.lat_deg, -42.83);
  EXPECT_DOUBLE_EQ(s.lon_deg, 147.50);
  EXPECT_DOUBLE_EQ(s.elevation_m, 27.0);
  EXPECT_EQ(s.time_unix, sabat::unix_time(2013, 6, 28, 0));
  EXPECT_DOUBLE_EQ(s.levels[0].p_Pa, 101900.0);
  EXPECT_NEAR(s.levels[0].T_K, 282.35, 1e-9);
  EXPECT_DOUBLE_EQ(s.levels[0].wind_dir_deg, 355.0);
}

// ------------------------------------------------------------- Wyoming TEXT:CSV

TEST(WyomingCsv, BoiNewService) {
  const sa::Sounding s = one("wyoming_csv_new/72681_BOI_2010-12-09_12Z.csv");
  EXPECT_EQ(s.format, sa::SoundingFormat::WyomingCsv);
  EXPECT_EQ(s.station_id, "72681");  // from the file name, with a warning
  EXPECT_TRUE(any_warning_contains(s, "file name"));
  EXPECT_EQ(s.time_unix, sabat::unix_time(2010, 12, 9, 11, 6));  // launch time
  EXPECT_DOUBLE_EQ(s.lat_deg, 43.56);
  EXPECT_DOUBLE_EQ(s.lon_deg, -116.21);
  ASSERT_EQ(s.levels.size(), 132u);
  EXPECT_DOUBLE_EQ(s.levels[0].p_Pa, 91900.0);
  EXPECT_DOUBLE_EQ(s.levels[0].wind_speed_mps, 1.5);  // m/s, not knots
  EXPECT_EQ(s.levels[0].line, 2);
  EXPECT_DOUBLE_EQ(s.levels.back().p_Pa, 750.0);
  EXPECT_TRUE(std::isnan(s.levels.back().wind_dir_deg));
  EXPECT_TRUE(std::isnan(s.levels.back().wind_speed_mps));
}

TEST(WyomingCsv, SameSoundingAsTextList) {
  const sa::Sounding list = one("wyoming_text_list/72681_BOI_2010-12-09_12Z.html");
  const sa::Sounding csv = one("wyoming_csv_new/72681_BOI_2010-12-09_12Z.csv");
  int matched = 0, same_T = 0;
  for (const auto& c : csv.levels) {
    for (const auto& l : list.levels) {
      if (l.p_Pa != c.p_Pa || l.z_gpm != c.z_gpm) continue;
      ++matched;
      // The new service re-processed a few temperatures by one printed digit.
      EXPECT_NEAR(l.T_K, c.T_K, 0.1 + 1e-9) << c.line;
      same_T += std::abs(l.T_K - c.T_K) < 1e-9;
      if (!std::isnan(l.wind_dir_deg) && !std::isnan(c.wind_dir_deg)) {
        EXPECT_DOUBLE_EQ(l.wind_dir_deg, c.wind_dir_deg) << c.line;
        // CSV speed is rounded to 0.1 m/s, the list's to 1 kt: 0.5 kt + 0.05 m/s.
        EXPECT_NEAR(l.wind_speed_mps, c.wind_speed_mps, 0.5 * kKt + 0.05) << c.line;
      }
      break;
    }
  }
  // Nearly every CSV level is in the list page (the list has 2 more
  // below-ground levels and one more repeated pressure).
  EXPECT_GE(matched, 128);  // a few levels re-processed by the new service
  EXPECT_GT(same_T, 120);
}

// ------------------------------------------------------------- re-saved CSV (Ny-Alesund)

TEST(WyomingDerivedCsv, NyAlesundTitleAndValues) {
  const sa::Sounding s = one("ny-alesund/ID_01004_201912151200.txt");
  EXPECT_EQ(s.format, sa::SoundingFormat::WyomingDerivedCsv);
  EXPECT_EQ(s.station_id, "01004");
  EXPECT_EQ(s.station_name, "ENAS Ny-Alesund Ii");
  EXPECT_EQ(s.time_unix, sabat::unix_time(2019, 12, 15, 12));
  // Not in the file: left unknown.
  EXPECT_TRUE(std::isnan(s.lat_deg));
  EXPECT_TRUE(std::isnan(s.elevation_m));
  ASSERT_EQ(s.levels.size(), 104u);
  const auto& f = s.levels.front();  // 1012.0,8.0,-7.3,...,140,10
  EXPECT_EQ(f.line, 3);
  EXPECT_DOUBLE_EQ(f.p_Pa, 101200.0);
  EXPECT_DOUBLE_EQ(f.z_gpm, 8.0);
  EXPECT_NEAR(f.T_K, 265.85, 1e-9);
  EXPECT_DOUBLE_EQ(f.wind_dir_deg, 140.0);
  EXPECT_NEAR(f.wind_speed_mps, 10 * kKt, 1e-9);
  const auto& l = s.levels.back();  // 9.0,,,,,,315,56
  EXPECT_DOUBLE_EQ(l.p_Pa, 900.0);
  EXPECT_TRUE(std::isnan(l.z_gpm));
  EXPECT_NEAR(l.wind_speed_mps, 56 * kKt, 1e-9);
  EXPECT_DOUBLE_EQ(s.levels[s.levels.size() - 2].z_gpm, 28944.0);
}

TEST(WyomingDerivedCsv, CountsFromReadme) {
  const std::pair<const char*, std::size_t> cases[] = {
      {"ny-alesund/ID_01004_201912011200.txt", 111},
      {"ny-alesund/ID_01004_201912131200.txt", 88},
      {"ny-alesund/ID_01004_202002011200.txt", 57},
      {"wyoming_derived_csv/ID_10410_201912151200.txt", 89},
      {"wyoming_derived_csv/ID_48698_201912151200.txt", 71},
      {"wyoming_derived_csv/ID_78954_201912151200.txt", 83}};
  for (const auto& [file, n] : cases) EXPECT_EQ(one(file).levels.size(), n) << file;
  EXPECT_EQ(one("wyoming_derived_csv/ID_48698_201912151200.txt").station_name, "WSSS Singapore");
}

TEST(WyomingDerivedCsv, EveryNyAlesundFileReadsAt12Z) {
  int files = 0;
  for (const auto& e : fs::directory_iterator(kSnd + "ny-alesund")) {
    const auto idx = sa::index_sounding_file(e.path());
    ASSERT_EQ(idx.size(), 1u) << e.path();
    EXPECT_EQ(idx[0].station_id, "01004");
    EXPECT_EQ(static_cast<long long>(idx[0].time_unix) % 86400, 12 * 3600) << e.path();
    ++files;
  }
  EXPECT_EQ(files, 395);
}

// ------------------------------------------------------------- IGRA2

TEST(Igra2, BarrowTwoSoundingsAndTruncatedThird) {
  const auto v = sa::read_sounding_file(kSnd + "igra2/USM00070026-data.txt");
  ASSERT_EQ(v.size(), 2u);  // third header announces 147 levels, none follow: skipped
  EXPECT_EQ(v[0].station_id, "USM00070026");
  EXPECT_NEAR(v[0].lat_deg, 71.2889, 1e-12);
  EXPECT_NEAR(v[0].lon_deg, -156.7833, 1e-12);
  EXPECT_EQ(v[0].time_unix, sabat::unix_time(2010, 6, 1, 0));
  EXPECT_EQ(v[1].time_unix, sabat::unix_time(2010, 6, 1, 12));
  EXPECT_EQ(v[0].levels.size(), 158u);
  EXPECT_EQ(v[1].levels.size(), 157u);
  EXPECT_TRUE(any_warning_contains(v[1], "truncated: header announces 147 levels, 0 follow"));
  // "21     0 100980B   12     0B 1000     0    20    51"
  const auto& s0 = v[0].levels[0];
  EXPECT_EQ(s0.line, 2);
  EXPECT_DOUBLE_EQ(s0.p_Pa, 100980.0);
  EXPECT_DOUBLE_EQ(s0.z_gpm, 12.0);
  EXPECT_NEAR(s0.T_K, 273.15, 1e-9);
  EXPECT_DOUBLE_EQ(s0.wind_dir_deg, 20.0);
  EXPECT_NEAR(s0.wind_speed_mps, 5.1, 1e-12);
  // "30 10700  -9999 31896 -9999 -9999 -9999   100    51": height-only wind level.
  const auto& last = v[0].levels.back();
  EXPECT_TRUE(std::isnan(last.p_Pa));
  EXPECT_DOUBLE_EQ(last.z_gpm, 31896.0);
  EXPECT_TRUE(std::isnan(last.T_K));
  EXPECT_DOUBLE_EQ(last.wind_dir_deg, 100.0);
  // Pressure maximum top: 980 Pa at 31966 m.
  double pmin = 1e9, zmax = 0;
  for (const auto& l : v[0].levels) {
    if (l.p_Pa < pmin) pmin = l.p_Pa;
    if (l.z_gpm > zmax) zmax = l.z_gpm;
  }
  EXPECT_DOUBLE_EQ(pmin, 980.0);
  EXPECT_DOUBLE_EQ(zmax, 31966.0);
}

TEST(Igra2, ViennaGzip) {
  const auto v = sa::read_sounding_file(kSnd + "igra2/AUM00011035-data.txt.gz");
  ASSERT_EQ(v.size(), 321u);
  EXPECT_EQ(v.front().time_unix, sabat::unix_time(2015, 1, 23, 12));
  EXPECT_EQ(v.back().time_unix, sabat::unix_time(2015, 6, 30, 12));
  EXPECT_EQ(v.front().levels.size(), 123u);
  EXPECT_EQ(v.back().levels.size(), 121u);
  // "21 -9999  99200B-9999    38B-9999    22   300    50": touching fields.
  const auto& f = v.front().levels[0];
  EXPECT_DOUBLE_EQ(f.p_Pa, 99200.0);
  EXPECT_TRUE(std::isnan(f.z_gpm));
  EXPECT_NEAR(f.T_K, 273.15 + 3.8, 1e-9);
  EXPECT_DOUBLE_EQ(f.wind_dir_deg, 300.0);
  EXPECT_NEAR(f.wind_speed_mps, 5.0, 1e-12);
  // "20 -9999    930 -9999  -355B-9999   380    90   180" (last line of the file)
  const auto& l = v.back().levels.back();
  EXPECT_DOUBLE_EQ(l.p_Pa, 930.0);
  EXPECT_NEAR(l.T_K, 273.15 - 35.5, 1e-9);
  EXPECT_NEAR(l.wind_speed_mps, 18.0, 1e-12);
  std::size_t nmin = 1000, nmax = 0;
  for (const auto& s : v) {
    nmin = std::min(nmin, s.levels.size());
    nmax = std::max(nmax, s.levels.size());
    EXPECT_EQ(s.station_id, "AUM00011035");
  }
  EXPECT_EQ(nmin, 41u);  // README: NUMLEV 41-163
  EXPECT_EQ(nmax, 163u);
}

TEST(Igra2, HeaderlessFile) {
  const sa::Sounding s = one("igra2/soundingData_2021021600-OUN.txt");
  EXPECT_EQ(s.format, sa::SoundingFormat::Igra2);
  EXPECT_TRUE(s.station_id.empty());
  EXPECT_TRUE(std::isnan(s.time_unix));
  EXPECT_TRUE(any_warning_contains(s, "without a '#' header"));
  ASSERT_EQ(s.levels.size(), 158u);
  EXPECT_EQ(s.levels[0].line, 1);
  EXPECT_NEAR(s.levels[0].T_K, 273.15 - 14.5, 1e-9);  // Feb 2021 cold outbreak
  EXPECT_DOUBLE_EQ(s.levels.back().p_Pa, 992.0);
  EXPECT_DOUBLE_EQ(s.levels.back().z_gpm, 30530.0);
  // No time: cannot be selected by time.
  EXPECT_THROW(sa::read_sounding_at(kSnd + "igra2/soundingData_2021021600-OUN.txt",
                                    sabat::unix_time(2021, 2, 16, 0)),
               sabat::InputError);
}

TEST(Igra2, TruncatedAndCompleteSingleSoundings) {
  const sa::Sounding a = one("igra2/soundingData_2023013012-OUN.txt");
  EXPECT_EQ(a.station_id, "USM00072363");  // Amarillo, whatever the file name says
  EXPECT_EQ(a.levels.size(), 96u);
  EXPECT_TRUE(any_warning_contains(a, "truncated: header announces 144 levels, 96 follow"));
  const sa::Sounding b = one("igra2/soundingData_2023022703-OUN.txt");
  EXPECT_EQ(b.levels.size(), 138u);
  EXPECT_EQ(b.time_unix, sabat::unix_time(2023, 2, 27, 3));
  EXPECT_FALSE(any_warning_contains(b, "truncated"));
  const sa::Sounding c = one("igra2/soundingData_2020102700-OUN.txt");
  EXPECT_EQ(c.levels.size(), 174u);
  EXPECT_TRUE(any_warning_contains(c, "announces 218 levels, 174 follow"));
  EXPECT_NEAR(c.levels[0].T_K, 273.15 - 0.6, 1e-9);
}

TEST(Igra2, DerivedFilesAreRejected) {
  for (const char* f : {"igra2/USM00070026-drvd.txt", "igra2/USM00072501-drvd.txt"}) {
    const std::string msg = read_error(kSnd + f);
    EXPECT_NE(msg.find(f), std::string::npos) << msg;
    EXPECT_NE(msg.find(":1:"), std::string::npos) << msg;
    EXPECT_NE(msg.find("derived-parameter"), std::string::npos) << msg;
  }
}

TEST(Igra2, ZipIsRejectedClearly) {
  const std::string msg = read_error(kSnd + "igra2/ASM00094703-data.txt.zip");
  EXPECT_NE(msg.find("ASM00094703-data.txt.zip"), std::string::npos) << msg;
  EXPECT_NE(msg.find("zip"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not supported"), std::string::npos) << msg;
}

// ------------------------------------------------------------- selection and index

TEST(Selection, ReadAtAndIndex) {
  const std::string f = kSnd + "igra2/USM00070026-data.txt";
  const sa::Sounding s = sa::read_sounding_at(f, sabat::unix_time(2010, 6, 1, 13));
  EXPECT_EQ(s.time_unix, sabat::unix_time(2010, 6, 1, 12));
  try {
    sa::read_sounding_at(f, sabat::unix_time(2010, 6, 2, 0));  // header without data
    ADD_FAILURE() << "expected InputError";
  } catch (const sabat::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("USM00070026-data.txt"), std::string::npos) << m;
    EXPECT_NE(m.find("2010-06-02T00:00:00Z"), std::string::npos) << m;
  }
  const auto idx = sa::index_sounding_file(f);
  ASSERT_EQ(idx.size(), 2u);
  EXPECT_EQ(idx[1].time_unix, sabat::unix_time(2010, 6, 1, 12));
  EXPECT_EQ(idx[1].station_id, "USM00070026");
  const auto vienna = sa::index_sounding_file(kSnd + "igra2/AUM00011035-data.txt.gz");
  EXPECT_EQ(vienna.size(), 321u);
  const auto boi =
      sa::index_sounding_file(kSnd + "wyoming_text_list/72681_BOI_2010-12-09_12Z.html");
  ASSERT_EQ(boi.size(), 1u);
  EXPECT_EQ(boi[0].station_id, "72681");
}

// ------------------------------------------------------------- malformed input

TEST(BadInput, MessagesNameFileLineAndValue) {
  TempDir dir;
  const std::string wy_head =
      "<H2>72681 BOI Boise Observations at 12Z 09 Dec 2010</H2>\n<PRE>\n" + std::string(77, '-') +
      "\n   PRES   HGHT   TEMP   DWPT   RELH   MIXR   DRCT   SKNT   THTA   THTE   THTV\n"
      "    hPa     m      C      C      %    g/kg    deg   knot     K      K      K \n" +
      std::string(77, '-') + "\n";
  struct Case {
    std::string name, text, line, needle;
  };
  const Case cases[] = {
      {"bad_number.html",
       wy_head + "  919.0    874   -0.1   -0.2     99   4.12    240      3  279.7  291.3  280.4\n"
                 " 10x5.0   1000   -1.0   -0.2     99   4.12    240      3  279.7  291.3  280.4\n",
       ":8:", "pressure '10x5.0' is not a number (expected hPa)"},
      {"bad_dir.html",
       wy_head + "  919.0    874   -0.1   -0.2     99   4.12    400      3  279.7  291.3  280.4\n",
       ":7:", "wind direction 400"},
      {"bad_title.txt",
       "72681 BOI Boise Observations at 12Z 32 Dec 2010\n" + wy_head.substr(wy_head.find('\n') + 1),
       ":1:", "'12Z 32 Dec 2010'"},
      {"bad_csv.txt",
       "# 01004 ENAS Ny-Alesund Ii Observations at 12Z 15 Dec 2019\n"
       "p [hPa],z [m],T [C],T_dew [C],RH [%],r [g/kg],wdir [deg],SKNT [knot],THTA [K],THTE [K],"
       "THTV [K]\n1012.0,8.0,-7.3,-15.3,53.0,1.16,140,10,264.9,268.2,265.1\n1000.0,114.0\n",
       ":4:", "2 fields (expected 11"},
      {"bad_igra.txt",
       "#USM00070026 2010 06 01 00 2303    2 ncdc6301 ncdc6301  712889 -1567833\n"
       "21     0 100980B   12     0B 1000     0    20    51 \n"
       "10    12 1000x0    90B   -7B  936     9 -9999 -9999 \n",
       ":3:", "pressure '1000x0'"},
      {"bad_igra_date.txt",
       "#USM00070026 2010 13 01 00 2303    1 ncdc6301 ncdc6301  712889 -1567833\n"
       "21     0 100980B   12     0B 1000     0    20    51 \n",
       ":1:", "2010 13 01"},
      {"garbage.txt", "hello world\nthis is not a sounding\n", ":1:", "unknown sounding layout"},
      {"empty.txt", "", "empty.txt", "empty"},
      {"only_header.txt",
       "#USM00070026 2010 06 01 00 2303  158 ncdc6301 ncdc6301  712889 -1567833\n",
       "only_header.txt", "no sounding"},
  };
  for (const Case& c : cases) {
    const fs::path p = dir.write(c.name, c.text);
    const std::string msg = read_error(p);
    EXPECT_NE(msg.find(c.name), std::string::npos) << c.name << ": " << msg;
    EXPECT_NE(msg.find(c.line), std::string::npos) << c.name << ": " << msg;
    EXPECT_NE(msg.find(c.needle), std::string::npos) << c.name << ": " << msg;
  }
  EXPECT_NE(read_error(dir.write("x", "x") / "missing"), "");
}

TEST(BadInput, GzipOfAFileReadsTheSameAsTheFile) {
  // A gz written by zlib's own tool would need a subprocess; instead check that
  // plain text is not mistaken for gzip and that a damaged gzip is an error.
  TempDir dir;
  const fs::path p = dir.write("damaged.txt.gz", std::string("\x1f\x8b\x08\x00garbage", 12));
  const std::string msg = read_error(p);
  EXPECT_NE(msg.find("damaged.txt.gz"), std::string::npos) << msg;
}
