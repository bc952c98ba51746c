// Soundings that used to be read silently wrong: truncated or corrupt gzip,
// a UTF-8 byte order mark, binary bytes quoted in messages, Wyoming rows
// with a missing field, hydrostatically inconsistent levels, soundings
// without wind. References: the shipped real soundings themselves (a damaged
// copy must be refused or must read as the intact file minus the damaged
// rows), the hypsometric equation, RFC 1952 (gzip trailer).

#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "sabat/atmosphere/profile.hpp"
#include "sabat/atmosphere/readers.hpp"
#include "sabat/atmosphere/us76.hpp"
#include "sabat/core/error.hpp"

namespace sa = sabat::atmosphere;
namespace fs = std::filesystem;

namespace {

const std::string kSnd = std::string(SABAT_SOURCE_DIR) + "/soundings/";

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream os;
  os << f.rdbuf();
  return os.str();
}

//! gzip (RFC 1952) of `text`, by zlib's deflate with the gzip wrapper.
std::string gzip(const std::string& text) {
  z_stream zs{};
  EXPECT_EQ(deflateInit2(&zs, 9, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&zs, static_cast<uLong>(text.size())) + 64, '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));
  zs.avail_in = static_cast<uInt>(text.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

std::string error_of_bytes(const std::string& bytes, const std::string& name) {
  try {
    sa::parse_sounding_bytes(bytes, name);
  } catch (const sabat::InputError& e) {
    return e.what();
  }
  return "";
}

std::string profile_error(const sa::Sounding& s) {
  try {
    sa::SoundingProfile p(s);
  } catch (const sabat::InputError& e) {
    return e.what();
  }
  return "";
}

bool has_warning(const std::vector<std::string>& w, const std::string& a,
                 const std::string& b = "") {
  for (const auto& s : w)
    if (s.find(a) != std::string::npos && s.find(b) != std::string::npos) return true;
  return false;
}

const std::string kNy1201 = kSnd + "ny-alesund/ID_01004_201912011200.txt";  // 111 levels, 31.5 km
const std::string kBoi = kSnd + "wyoming_text_list/72681_BOI_2010-12-09_12Z.html";

}  // namespace

// ------------------------------------------------------------------ gzip

TEST(Gzip, IntactStreamReadsAsThePlainFile) {
  const std::string plain = slurp(kNy1201);
  const auto a = sa::parse_sounding_bytes(plain, "plain.txt");
  const auto b = sa::parse_sounding_bytes(gzip(plain), "plain.txt.gz");
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  ASSERT_EQ(a[0].levels.size(), 111u);  // soundings/README.md
  ASSERT_EQ(b[0].levels.size(), a[0].levels.size());
  for (std::size_t k = 0; k < a[0].levels.size(); ++k)
    EXPECT_EQ(b[0].levels[k].z_gpm, a[0].levels[k].z_gpm);
  // Two members (RFC 1952 §2.2: a gzip file is a series of members) read as
  // their concatenation.
  EXPECT_EQ(sa::gunzip(gzip("abc") + gzip("def"), "two.gz"), "abcdef");
}

// A NUL byte in a sounding (UTF-16 text, a binary file) is refused with
// its line and column, plain or gzipped, never read as a station name or
// a field cut short.
TEST(Gzip, NulByteInASoundingIsRefusedWithItsLine) {
  std::string plain = slurp(kNy1201);
  const std::size_t line3 = plain.find('\n', plain.find('\n') + 1) + 1;
  plain.insert(line3 + 4, 1, '\0');
  for (const auto& [bytes, name] : {std::pair{plain, std::string("nul.txt")},
                                    std::pair{gzip(plain), std::string("nul.txt.gz")}}) {
    const std::string e = error_of_bytes(bytes, name);
    EXPECT_NE(e.find(name + ":3: a NUL byte at column 5"), std::string::npos) << e;
  }
}

TEST(Gzip, TruncatedStreamIsAnErrorNotAShorterSounding) {
  // The case: the first 1 800 bytes of the gzip of a 111-level
  // sounding used to read as 75 levels to 18 km.
  const std::string gz = gzip(slurp(kNy1201));
  ASSERT_GT(gz.size(), 1800u);
  for (std::size_t keep : {std::size_t{1800}, gz.size() / 2, gz.size() - 8, gz.size() - 1}) {
    const std::string msg = error_of_bytes(gz.substr(0, keep), "cut.txt.gz");
    EXPECT_NE(msg.find("cut.txt.gz"), std::string::npos) << keep << ": " << msg;
    EXPECT_NE(msg.find("truncated"), std::string::npos) << keep << ": " << msg;
  }
  // The shipped IGRA2 gzip cut at 1 800 bytes.
  const std::string vienna = slurp(kSnd + "igra2/AUM00011035-data.txt.gz");
  EXPECT_NE(error_of_bytes(vienna.substr(0, 1800), "v.gz").find("truncated"), std::string::npos);
}

TEST(Gzip, CrcAndLengthOfTheTrailerAreChecked) {
  const std::string gz = gzip(slurp(kNy1201));
  // Trailer: CRC32 (4 bytes, little-endian), then ISIZE (4 bytes).
  std::string bad_crc = gz;
  bad_crc[gz.size() - 8] = static_cast<char>(bad_crc[gz.size() - 8] ^ 0x01);
  EXPECT_NE(error_of_bytes(bad_crc, "crc.gz").find("CRC32"), std::string::npos);
  std::string bad_len = gz;
  bad_len[gz.size() - 4] = static_cast<char>(bad_len[gz.size() - 4] ^ 0x01);
  EXPECT_NE(error_of_bytes(bad_len, "len.gz").find("length"), std::string::npos);
  // A flipped bit in the compressed data: a deflate error or a CRC mismatch.
  std::string bad_data = gz;
  bad_data[gz.size() / 2] = static_cast<char>(bad_data[gz.size() / 2] ^ 0x10);
  EXPECT_NE(error_of_bytes(bad_data, "data.gz").find("data.gz"), std::string::npos);
  EXPECT_NE(error_of_bytes(bad_data, "data.gz"), "");
  // Garbage after the last member.
  const std::string msg = error_of_bytes(gz + "junk", "tail.gz");
  EXPECT_NE(msg.find("after the end of the gzip stream"), std::string::npos) << msg;
}

TEST(Gzip, ReadFromDiskNamesTheFile) {
  const fs::path p = fs::temp_directory_path() / "sabat_hostile_cut.txt.gz";
  const std::string gz = gzip(slurp(kNy1201));
  std::ofstream(p, std::ios::binary) << gz.substr(0, gz.size() - 8);
  try {
    sa::read_sounding_file(p);
    ADD_FAILURE() << "a gzip without its trailer was accepted";
  } catch (const sabat::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(sa::index_sounding_file(p), sabat::InputError);
  fs::remove(p);
}

// ------------------------------------------------------------------ BOM, binary

TEST(Encoding, Utf8ByteOrderMarkIsAccepted) {
  for (const std::string& f : {kNy1201, kBoi, kSnd + "igra2/USM00070026-data.txt",
                               kSnd + "wyoming_csv_new/72681_BOI_2010-12-09_12Z.csv"}) {
    const std::string plain = slurp(f);
    const auto a = sa::parse_sounding_bytes(plain, f);
    const auto b = sa::parse_sounding_bytes("\xEF\xBB\xBF" + plain, f);
    ASSERT_EQ(a.size(), b.size()) << f;
    EXPECT_EQ(a.front().levels.size(), b.front().levels.size()) << f;
    EXPECT_EQ(a.front().time_unix, b.front().time_unix) << f;
  }
}

TEST(Encoding, PrintableEscapesControlAndInvalidBytes) {
  EXPECT_EQ(sabat::printable("abc"), "abc");
  EXPECT_EQ(sabat::printable("Ny-\xC3\x85lesund 5\xC2\xB0"),
            "Ny-\xC3\x85lesund 5\xC2\xB0");  // kept
  EXPECT_EQ(sabat::printable(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(sabat::printable("\x1b[2J"), "\\x1b[2J");  // terminal escape sequence
  EXPECT_EQ(sabat::printable("\xff\xfe"), "\\xff\\xfe");
  EXPECT_EQ(sabat::printable("\xC2\x9B"), "\\xc2\\x9b");           // C1 control (CSI)
  EXPECT_EQ(sabat::printable("\xC3"), "\\xc3");                    // truncated sequence
  EXPECT_EQ(sabat::printable("\xE0\x80\x80"), "\\xe0\\x80\\x80");  // overlong
  EXPECT_EQ(sabat::printable("t\tn\nr\r"), "t\\tn\\nr\\r");
  const std::string cut = sabat::quote_input(std::string(1000, 'x'));
  EXPECT_LT(cut.size(), 110u);
  EXPECT_NE(cut.find("(1000 bytes)"), std::string::npos);
}

TEST(Encoding, BinaryInputIsNotEchoedRaw) {
  // Random-looking binary with terminal escapes: the message quotes at most
  // 80 bytes, escaped.
  std::string bin;
  for (int i = 0; i < 3000; ++i) bin.push_back(static_cast<char>((i * 37 + 11) % 256));
  bin[0] = 'x';  // not gzip, not zip
  const std::string msg = error_of_bytes(bin, "binary.dat");
  ASSERT_NE(msg, "");
  EXPECT_NE(msg.find("binary.dat"), std::string::npos);
  EXPECT_LT(msg.size(), 400u) << msg;
  EXPECT_EQ(sabat::printable(msg), msg) << "message holds unescaped bytes";
}

// ------------------------------------------------------------------ Wyoming rows

namespace {
//! BOI with the 7-character field `k` removed from the 850 hPa line (1509 m).
std::string boi_without_field(std::size_t k, int* line_out = nullptr) {
  std::string text = slurp(kBoi);
  const std::string row =
      "  850.0   1509    3.8    1.2     83   4.93    250      2  290.1  304.5  291.0";
  const std::size_t pos = text.find(row);
  EXPECT_NE(pos, std::string::npos);
  if (line_out)
    *line_out = 1 + static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n'));
  text.erase(pos + 7 * k, 7);
  return text;
}
}  // namespace

TEST(WyomingRows, MissingFieldShiftsAreDroppedAndCounted) {
  const sa::Sounding intact = sa::read_sounding_file(kBoi).front();
  // Each of the first nine fields removed in turn: the row is dropped.
  // (Removing THTE moves only THTV, which sabat does not use, into THTE's
  // column: the row's p, z, T and wind stay right and it is kept. Removing
  // THTV, the last, only shortens the line, which is allowed.)
  for (std::size_t k = 0; k < 9; ++k) {
    int line = 0;
    const auto v = sa::parse_sounding_bytes(boi_without_field(k, &line), "boi.html");
    ASSERT_EQ(v.size(), 1u);
    const sa::Sounding& s = v.front();
    EXPECT_EQ(s.levels.size(), intact.levels.size() - 1) << "field " << k;
    for (const auto& l : s.levels) EXPECT_NE(l.line, line) << "field " << k;
    EXPECT_TRUE(
        has_warning(s.warnings, "boi.html: dropped 1 malformed data line(s)", std::to_string(line)))
        << "field " << k;
  }
  for (std::size_t k : {9, 10}) {
    const sa::Sounding s = sa::parse_sounding_bytes(boi_without_field(k), "boi.html").front();
    ASSERT_EQ(s.levels.size(), intact.levels.size());
    for (std::size_t i = 0; i < s.levels.size(); ++i) {
      // Same values, NaN (missing) included.
      EXPECT_EQ(std::isnan(s.levels[i].T_K) ? -1.0 : s.levels[i].T_K,
                std::isnan(intact.levels[i].T_K) ? -1.0 : intact.levels[i].T_K);
      EXPECT_EQ(
          std::isnan(s.levels[i].wind_speed_mps) ? -1.0 : s.levels[i].wind_speed_mps,
          std::isnan(intact.levels[i].wind_speed_mps) ? -1.0 : intact.levels[i].wind_speed_mps);
    }
  }
  // The symptom: no 100 m/s wind and no dew point taken for the
  // temperature at 1.5 km. With the row dropped the profile interpolates
  // between 862 and 839 hPa: T within 1 K of the row's 3.8 degC (the two
  // neighbours are 4.8 and 3.0 degC) and wind below 5 kt.
  const sa::SoundingProfile p(sa::parse_sounding_bytes(boi_without_field(2), "boi.html").front());
  const auto a = p.at(sa::geometric_from_geopotential(1509.0), 0, 0, 0);
  EXPECT_NEAR(a.T, 273.15 + 3.8, 1.0);
  EXPECT_LT(std::hypot(a.wind_e, a.wind_n), 5 * 0.514444);
}

TEST(WyomingRows, DecimalsAndJustificationAreCheckedPerColumn) {
  std::string text = slurp(kBoi);
  const std::string row =
      "  850.0   1509    3.8    1.2     83   4.93    250      2  290.1  304.5  291.0";
  // Wind speed with a decimal point (a THTA value in the SKNT column).
  std::string t1 = text;
  t1.replace(t1.find(row), row.size(),
             "  850.0   1509    3.8    1.2     83   4.93    250  290.1  304.5  291.0       ");
  auto s = sa::parse_sounding_bytes(t1, "b.html").front();
  EXPECT_TRUE(has_warning(s.warnings, "SKNT (columns 50-56)", "decimal"));
  // A value straddling two columns (one character missing).
  std::string t2 = text;
  t2.replace(t2.find(row), row.size(),
             "  850.0  1509    3.8    1.2     83   4.93    250      2  290.1  304.5  291.0");
  s = sa::parse_sounding_bytes(t2, "b.html").front();
  EXPECT_TRUE(has_warning(s.warnings, "dropped 1 malformed", "right-justified"));
  // Potential temperature that contradicts p and T (T replaced by the dew point).
  std::string t3 = text;
  t3.replace(t3.find(row), row.size(),
             "  850.0   1509    1.2    1.2     83   4.93    250      2  290.1  304.5  291.0");
  s = sa::parse_sounding_bytes(t3, "b.html").front();
  EXPECT_TRUE(has_warning(s.warnings, "dropped 1 malformed", "potential temperature 290.1 K"));
  // Dew point above the temperature.
  std::string t4 = text;
  t4.replace(t4.find(row), row.size(),
             "  850.0   1509    3.8    9.2     83   4.93    250      2  290.1  304.5  291.0");
  s = sa::parse_sounding_bytes(t4, "b.html").front();
  EXPECT_TRUE(has_warning(s.warnings, "dropped 1 malformed", "dew point"));
}

TEST(WyomingRows, ManyMalformedRowsRejectTheFile) {
  std::string text = slurp(kBoi);
  // Remove the TEMP field of 20 rows (of 134): more than 10 %.
  std::size_t pos = text.find("  919.0    874");
  for (int i = 0; i < 20; ++i) {
    text.erase(pos + 14, 7);
    pos = text.find('\n', pos) + 1;
  }
  const std::string msg = error_of_bytes(text, "many.html");
  EXPECT_NE(msg.find("many.html:13"), std::string::npos) << msg;
  EXPECT_NE(msg.find("20 of 134 data lines are malformed"), std::string::npos) << msg;
}

TEST(WyomingRows, EveryShippedPageHasNoMalformedRow) {
  // The checks must not fire on real pages (all 492 data lines are well formed).
  for (const auto& e : fs::directory_iterator(kSnd + "wyoming_text_list")) {
    for (const auto& s : sa::read_sounding_file(e.path()))
      EXPECT_FALSE(has_warning(s.warnings, "malformed")) << e.path();
  }
}

// ------------------------------------------------------------------ profile consistency

namespace {
sa::Sounding us76_sounding() {
  sa::Sounding s;
  s.source = "synthetic.txt";
  s.time_unix = 0.0;
  int line = 1;
  for (double H = 0.0; H <= 30000.0; H += 1000.0) {
    const sa::Us76Point a = sa::us76(sa::geometric_from_geopotential(H));
    sa::SoundingLevel l;
    l.p_Pa = a.p;
    l.z_gpm = H;
    l.T_K = a.T;
    l.wind_dir_deg = 270.0;
    l.wind_speed_mps = 10.0;
    l.line = ++line;
    s.levels.push_back(l);
  }
  return s;
}
}  // namespace

TEST(ProfileConsistency, HydrostaticOutlierIsDroppedWithAWarning) {
  // US76 levels agree with the hypsometric equation to well under the 20 m +
  // 3 % tolerance (same model); nothing is dropped.
  const sa::SoundingProfile ok(us76_sounding());
  EXPECT_EQ(ok.thermo_levels(), 31u);
  EXPECT_FALSE(has_warning(ok.warnings(), "hydrostatic"));
  // One height mistyped by 400 m at 12 km (line 14): dropped and counted;
  // the profile then interpolates US76 at 12 km from 11 and 13 km.
  for (double dz : {+400.0, -400.0}) {
    sa::Sounding s = us76_sounding();
    s.levels[12].z_gpm += dz;
    const sa::SoundingProfile p(s);
    EXPECT_EQ(p.thermo_levels(), 30u);
    EXPECT_TRUE(
        has_warning(p.warnings(), "dropped 1 level(s) whose height contradicts", "lines 14"));
    const double h = sa::geometric_from_geopotential(12000.0);
    EXPECT_NEAR(p.at(h, 0, 0, 0).p, sa::us76(h).p, 0.002 * sa::us76(h).p);
  }
  // A pressure typo (500 hPa written 400 hPa near 5.5 km): dropped too.
  sa::Sounding s = us76_sounding();
  s.levels[5].p_Pa *= 0.8;
  const sa::SoundingProfile p(s);
  EXPECT_TRUE(has_warning(p.warnings(), "hydrostatic", "lines 7"));
  // The top level mistyped: checked against its neighbour.
  s = us76_sounding();
  s.levels.back().z_gpm += 1500.0;
  EXPECT_TRUE(has_warning(sa::SoundingProfile(s).warnings(), "hydrostatic", "lines 32"));
  // Many: an error.
  s = us76_sounding();
  for (std::size_t k = 2; k < 30; k += 2) s.levels[k].z_gpm += 600.0;
  EXPECT_NE(profile_error(s).find("contradict the hydrostatic equation"), std::string::npos)
      << profile_error(s);
}

TEST(ProfileConsistency, ShippedSoundingsLoseNoLevelToTheCheck) {
  // Real data must pass: every shipped Ny-Alesund, Wyoming and IGRA2 sounding.
  std::size_t n = 0;
  for (const char* dir :
       {"ny-alesund", "wyoming_text_list", "wyoming_csv_new", "wyoming_derived_csv"}) {
    for (const auto& e : fs::directory_iterator(kSnd + dir)) {
      if (e.path().extension() == ".md") continue;
      for (const auto& s : sa::read_sounding_file(e.path())) {
        const sa::SoundingProfile p(s);
        EXPECT_FALSE(has_warning(p.warnings(), "hydrostatic")) << e.path();
        ++n;
      }
    }
  }
  for (const auto& s : sa::read_sounding_file(kSnd + "igra2/AUM00011035-data.txt.gz")) {
    const sa::SoundingProfile p(s);
    EXPECT_FALSE(has_warning(p.warnings(), "hydrostatic")) << s.first_line;
    ++n;
  }
  EXPECT_GT(n, 700u);
}

TEST(ProfileConsistency, SoundingWithoutWindIsRefused) {
  sa::Sounding s = us76_sounding();
  for (auto& l : s.levels) l.wind_speed_mps = NAN;
  const std::string msg = profile_error(s);
  EXPECT_NE(msg.find("synthetic.txt:2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("has no wind"), std::string::npos) << msg;
  // Wind direction only is no wind either.
  s = us76_sounding();
  for (auto& l : s.levels) l.wind_dir_deg = NAN;
  EXPECT_NE(profile_error(s).find("has no wind"), std::string::npos);
}

// Found by fuzzing (tests/fuzz/regressions/wyoming_derived_csv/, sounding_any/):
// a title and column line without data rows was returned as a sounding with
// no level. In every layout such a block is skipped with a warning, and a
// file of nothing else is an input error naming it.
TEST(FuzzFindings, TitleWithoutDataRowsIsNoSounding) {
  const std::string ny = slurp(kSnd + "ny-alesund/ID_01004_201912151200.txt");
  const std::string title_and_columns = ny.substr(0, ny.find('\n', ny.find('\n') + 1) + 1);
  try {
    (void)sa::parse_sounding_bytes(title_and_columns, "cut.txt");
    ADD_FAILURE() << "a file of a title and a column line was accepted";
  } catch (const sabat::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cut.txt:1"), std::string::npos) << msg;
    EXPECT_NE(msg.find("no sounding with data levels"), std::string::npos) << msg;
  }
  // The empty block before a complete sounding: the sounding is read as the
  // intact file (same levels), with a warning naming the empty block's line.
  const std::vector<sa::Sounding> intact = sa::parse_sounding_bytes(ny, "ny.txt");
  const std::vector<sa::Sounding> both =
      sa::parse_sounding_bytes(title_and_columns + ny, "two.txt");
  ASSERT_EQ(intact.size(), 1u);
  ASSERT_EQ(both.size(), 1u);
  EXPECT_EQ(both[0].levels.size(), intact[0].levels.size());
  EXPECT_EQ(both[0].levels.back().p_Pa, intact[0].levels.back().p_Pa);
  EXPECT_EQ(both[0].levels.back().line, intact[0].levels.back().line + 2);  // 2 lines later
  bool warned = false;
  for (const std::string& w : both[0].warnings)
    warned = warned || (w.find("two.txt:1") != std::string::npos &&
                        w.find("no data levels; skipped") != std::string::npos);
  EXPECT_TRUE(warned);
  // The same through the other layouts' readers: an IGRA2 header without its
  // data lines (numlev 0) and a Wyoming CSV header line alone.
  for (const char* layout :
       {"igra2/soundingData_2023013012-OUN.txt", "wyoming_csv_new/72681_BOI_2010-12-09_12Z.csv"}) {
    const std::string text = slurp(kSnd + layout);
    const std::string head = text.substr(0, text.find('\n') + 1);
    EXPECT_THROW((void)sa::parse_sounding_bytes(head, layout), sabat::InputError) << layout;
  }
}

// Found by fuzzing (tests/fuzz/regressions/wyoming_derived_csv/title-hour-negative.txt,
// sounding_any/title-year-huge.txt): a Wyoming title time with a negative
// hour threw std::invalid_argument out of the reader, a year of 30 digits was
// converted to int (undefined behaviour). Both, and a fractional day, are
// input errors naming the line and the time.
// Found by fuzzing (UBSan): "1E48" in the 4-character year field of an
// IGRA2 header parsed as a number and overflowed the int conversion. An
// integer field of N characters holds fewer than 10^N: anything else is an
// input error naming the field (tests/fuzz/regressions/igra2/year-1e48).
TEST(FuzzFindings, IgraIntegerFieldBeyondItsWidthIsAnInputError) {
  const std::string good =
      "#AUM00011035 2015 01 23 12 1134    2 ncdc-gts           482333   163500\n"
      "21 -9999  99200B-9999    38B-9999    22   300    50 \n"
      "20 -9999  97700 -9999 -9999 -9999 -9999   300   110 \n";
  EXPECT_NO_THROW(sa::parse_sounding_bytes(good, "good.txt"));
  std::string bad = good;
  bad.replace(13, 4, "1E48");
  try {
    (void)sa::parse_sounding_bytes(bad, "bad.txt");
    ADD_FAILURE() << "a year of 1E48 was accepted";
  } catch (const sabat::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.txt:1"), std::string::npos) << msg;
    EXPECT_NE(msg.find("year"), std::string::npos) << msg;
    EXPECT_NE(msg.find("1E48"), std::string::npos) << msg;
  }
}

TEST(FuzzFindings, TitleTimeOutOfRangeIsAnInputError) {
  const std::string ny = slurp(kSnd + "ny-alesund/ID_01004_201912151200.txt");
  const std::string body = ny.substr(ny.find('\n'));
  for (const char* when : {"-2Z 15 Dec 2019", "12Z 15 Dec 266666666666666666666666666666666",
                           "12Z 1.5 Dec 2019", "12Z 15 Dec -2019", "12Z 32 Dec 2019"}) {
    const std::string text =
        std::string("# 01004 ENAS Ny-Alesund Ii Observations at ") + when + body;
    try {
      (void)sa::parse_sounding_bytes(text, "t.txt");
      ADD_FAILURE() << when << " was accepted";
    } catch (const sabat::InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("t.txt:1"), std::string::npos) << msg;
      EXPECT_NE(msg.find("is not 'HHZ DD Mon YYYY'"), std::string::npos) << msg;
    }
  }
}
