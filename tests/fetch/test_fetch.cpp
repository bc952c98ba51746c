// The pieces of `sabat fetch` that need no server: index parsing and
// selection, byte ranges, option parsing, SHA-256, the cache's eviction.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/fetch/cache.hpp"
#include "sabat/fetch/fetch.hpp"
#include "sabat/fetch/index.hpp"

using namespace sabat;
using namespace sabat::fetch;
namespace fs = std::filesystem;

namespace {

const char* kIdx =
    "1:0:d=2011011012:HGT:10 mb:120 hour fcst:\n"
    "2:100:d=2011011012:TMP:10 mb:120 hour fcst:\n"
    "3:250:d=2011011012:RH:10 mb:120 hour fcst:\n"
    "4.1:300:d=2011011012:UGRD:10 mb:120 hour fcst:\n"
    "4.2:300:d=2011011012:VGRD:10 mb:120 hour fcst:\n"
    "5:420:d=2011011012:HGT:0.4 mb:120 hour fcst:\n"
    "6:500:d=2011011012:DSWRF:surface:114-120 hour ave fcst:\n"
    "7:560:d=2011011012:DSWRF:surface:120 hour fcst:\n"
    "8:640:d=2011011012:HGT:surface:120 hour fcst:\n";

}  // namespace

TEST(FetchIndex, NoaaLengthsFromTheNextMessage) {
  const auto e = parse_noaa_idx(kIdx, "u.idx");
  ASSERT_EQ(e.size(), 9u);
  EXPECT_EQ(e[0].length, 100u);
  EXPECT_EQ(e[1].length, 150u);
  // the two fields of message 4 share its extent, up to message 5
  EXPECT_EQ(e[3].offset, 300u);
  EXPECT_EQ(e[3].length, 120u);
  EXPECT_EQ(e[4].length, 120u);
  EXPECT_EQ(e[3].record, "4.1");
  // the last message runs to the end of the file
  EXPECT_EQ(e[8].length, 0u);
  EXPECT_EQ(e[5].level, "0.4 mb");
}

TEST(FetchIndex, NoaaSelectionAndRanges) {
  const auto sel = select_noaa(parse_noaa_idx(kIdx, "u.idx"), "u.idx");
  // HGT, TMP, the u/v message once, HGT 0.4 mb, the first DSWRF only, orography
  ASSERT_EQ(sel.size(), 6u);
  EXPECT_EQ(sel[2].short_name, "u");
  EXPECT_EQ(sel[3].level_type, "isobaricInPa");
  EXPECT_EQ(sel[3].level, 40);
  EXPECT_EQ(sel[4].offset, 500u);  // the average, listed first
  EXPECT_EQ(sel[5].short_name, "orog");
  const auto r = merge_ranges(sel);
  // [0, 249] (HGT + TMP), [300, 559] (u/v, HGT 0.4, DSWRF), [640, end]
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].range.first, 0u);
  EXPECT_EQ(r[0].range.last, 249u);
  EXPECT_EQ(r[1].range.first, 300u);
  EXPECT_EQ(r[1].range.last, 559u);
  EXPECT_EQ(r[2].range.first, 640u);
  EXPECT_EQ(r[2].range.last, kOpenEnd);
  // with gaps of up to 50 bytes fetched and dropped: RH (250-299) joins
  const auto g = merge_ranges(sel, 50);
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g[0].range.last, 559u);
  EXPECT_EQ(g[0].fields.size(), 5u);
  EXPECT_EQ(merge_ranges(sel, 80).size(), 1u);
}

TEST(FetchIndex, NoaaErrorsNameTheLine) {
  try {
    parse_noaa_idx("1:0:d=2011011012:HGT:10 mb:anl:\n2:x:d=1:TMP:10 mb:anl:\n", "U");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("U line 2: offset 'x'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_noaa_idx("1:50:d=1:HGT:10 mb:anl:\n2:10:d=1:TMP:10 mb:anl:\n", "U"),
               InputError);
  EXPECT_THROW(parse_noaa_idx("garbage\n", "U"), InputError);
  // no wind on pressure levels: what sabat needs is named
  try {
    select_noaa(parse_noaa_idx("1:0:d=1:HGT:10 mb:a:\n2:9:d=1:TMP:10 mb:a:\n", "U"), "U");
    FAIL();
  } catch (const RunError& e) {
    EXPECT_NE(std::string(e.what()).find("no UGRD on pressure levels"), std::string::npos);
  }
}

TEST(FetchIndex, EcmwfMembersAndErrors) {
  const std::string idx =
      R"({"param": "gh", "levtype": "pl", "levelist": "500", "number": "1", "_offset": 0, "_length": 10})"
      "\n"
      R"({"param": "t", "levtype": "pl", "levelist": "500", "number": "1", "_offset": 10, "_length": 10})"
      "\n"
      R"({"param": "u", "levtype": "pl", "levelist": "500", "number": "1", "_offset": 20, "_length": 10})"
      "\n"
      R"({"param": "v", "levtype": "pl", "levelist": "500", "number": "1", "_offset": 30, "_length": 10})"
      "\n"
      R"({"param": "gh", "levtype": "pl", "levelist": "500", "number": "2", "_offset": 40, "_length": 10})"
      "\n"
      R"({"param": "tp", "levtype": "sfc", "number": "1", "_offset": 50, "_length": 10})"
      "\n";
  const auto e = parse_ecmwf_index(idx, "I");
  ASSERT_EQ(e.size(), 6u);
  EXPECT_EQ(e[4].number, 2);
  const auto sel = select_ecmwf(e, {1}, "I");
  ASSERT_EQ(sel.size(), 4u);  // not member 2, not tp
  const auto r = merge_ranges(sel);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].range.last, 39u);
  EXPECT_THROW(select_ecmwf(e, {7}, "I"), InputError);
  EXPECT_THROW(parse_ecmwf_index(R"({"param": "t", "levtype": "pl", "_offset": 0})", "I"),
               InputError);
  EXPECT_THROW(parse_ecmwf_index("{not json\n", "I"), InputError);
}

TEST(FetchIndex, VerifyRejectsBytesThatAreNoMessage) {
  RangeRequest req;
  req.range = {0, 15};
  ExpectedField f;
  f.label = "HGT:500 mb";
  f.offset = 0;
  f.length = 16;
  req.fields = {f};
  try {
    verify_messages("<html>oops</html", req, "U");
    FAIL();
  } catch (const RunError& e) {
    EXPECT_NE(std::string(e.what()).find("does not start with 'GRIB'; the index says HGT:500 mb"),
              std::string::npos)
        << e.what();
  }
}

TEST(FetchOptions, StepsMembersCycleRegion) {
  EXPECT_EQ(parse_steps("0-12/6"), (std::vector<int>{0, 6, 12}));
  EXPECT_EQ(parse_steps("24,0,6-9/3"), (std::vector<int>{0, 6, 9, 24}));
  EXPECT_EQ(parse_steps("0-120/3").size(), 41u);
  EXPECT_THROW(parse_steps("12-6"), InputError);
  EXPECT_THROW(parse_steps("0-12/0"), InputError);
  EXPECT_THROW(parse_steps("a"), InputError);
  EXPECT_THROW(parse_steps(""), InputError);
  EXPECT_EQ(parse_members("", 30).size(), 31u);
  EXPECT_EQ(parse_members("0,5-6", 30), (std::vector<int>{0, 5, 6}));
  EXPECT_THROW(parse_members("31", 30), InputError);
  EXPECT_FALSE(parse_cycle("latest"));
  EXPECT_EQ(*parse_cycle("2011-01-10T12Z"), unix_time(2011, 1, 10, 12));
  EXPECT_EQ(cycle_name(unix_time(2011, 1, 10, 18)), "2011-01-10T18Z");
  EXPECT_THROW(parse_cycle("2011-01-10T13Z"), InputError);
  EXPECT_THROW(parse_cycle("2011-02-30T12Z"), InputError);
  const Region r = parse_region("85,0,70,40");
  EXPECT_EQ(r.north, 85.0);
  EXPECT_EQ(r.east, 40.0);
  EXPECT_THROW(parse_region("70,0,85,40"), InputError);  // S >= N
  EXPECT_THROW(parse_region("85,0,70"), InputError);
}

TEST(FetchCache, Sha256KnownVector) {
  // FIPS 180-2, appendix B.1
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(FetchCache, FindStoreAndEvictLeastRecentlyUsed) {
  const fs::path dir =
      fs::temp_directory_path() / ("sabat-cache-test-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    Cache c(dir, 250);
    CacheRecord a;
    a.source = "gfs";
    a.url = "http://x/a";
    a.cycle = "2011-01-10T12Z";
    a.name = "a.grib2";
    CacheRecord b = a;
    b.url = "http://x/b";
    b.name = "b.grib2";
    CacheRecord cc = a;
    cc.url = "http://x/c";
    cc.name = "c.grib2";
    c.store(a, std::string(100, 'a'));
    EXPECT_FALSE(c.find(b));
    std::this_thread::sleep_for(std::chrono::milliseconds(1100));
    c.store(b, std::string(100, 'b'));
    std::this_thread::sleep_for(std::chrono::milliseconds(1100));
    ASSERT_TRUE(c.find(a));              // a used now: b is the least recently used
    c.store(cc, std::string(100, 'c'));  // 300 > 250: evicts b
    EXPECT_TRUE(c.find(a));
    EXPECT_FALSE(c.find(b));
    EXPECT_TRUE(c.find(cc));
    EXPECT_EQ(c.records().size(), 2u);
    // another description (fields) is another request
    CacheRecord a2 = a;
    a2.fields = "other";
    EXPECT_FALSE(c.find(a2));
    // a damaged file is dropped, not served
    const auto p = *c.find(a);
    {
      std::ofstream out(p, std::ios::binary | std::ios::in);
      out.seekp(3);
      out.put('X');
    }
    EXPECT_FALSE(c.find(a));
    EXPECT_EQ(c.records().size(), 1u);
  }
  fs::remove_all(dir);
}
