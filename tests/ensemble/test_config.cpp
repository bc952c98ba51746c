// Ensemble-file reading: the shipped studies parse, every kind of bad input
// is an InputError naming file, key and value, raised before any flight.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "../key_tables.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/ensemble/catalog.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/keys.hpp"
#include "sabat/ensemble/runner.hpp"
#include "test_util.hpp"

using namespace sabat;
using namespace sabat::ensemble;
namespace fs = std::filesystem;

TEST(EnsembleConfig, ShippedDecemberStudyParses) {
  const EnsembleConfig c =
      load_ensemble_file(fs::path(SABAT_SOURCE_DIR) / "ensembles/ny-alesund-december.toml");
  EXPECT_EQ(c.members, 1000);
  EXPECT_EQ(c.duration_s, 36000.0);
  EXPECT_EQ(c.flight.balloon.volume_m3, 340000.0);
  EXPECT_EQ(c.flight.termination.max_flight_time_s, 36000.0);
  ASSERT_GE(c.uncertain.size(), 3u);
  EXPECT_EQ(c.uncertain[0].name, "drag.K_CD");
  EXPECT_EQ(c.uncertain[0].distribution.sigma, 1.2);
  EXPECT_EQ(c.discard_before_s(), 36000.0);
  // Without the key nothing is discarded (it used to default to duration_s,
  // which silently emptied every run with a cut-down).
  const EnsembleConfig cut =
      load_ensemble_file(fs::path(SABAT_SOURCE_DIR) / "ensembles/ny-alesund-december-cutdown.toml");
  EXPECT_EQ(cut.discard_before_s(), 0.0);
  EXPECT_EQ(cut.statistics.gshhg, "auto");
  std::vector<std::string> warnings;
  const auto dates = resolve_soundings(c.soundings, c.source.string(), warnings);
  EXPECT_EQ(dates.size(), 14u);  // December 2019 days 1-15 without the 5th
  for (const auto& d : dates) {
    const CivilTime t = civil_time(d.time_unix);
    EXPECT_EQ(t.month, 12);
    EXPECT_EQ(t.hour, 12);
  }
}

TEST(EnsembleConfig, ShippedDec15StudyParses) {
  const EnsembleConfig c =
      load_ensemble_file(fs::path(SABAT_SOURCE_DIR) / "ensembles/ny-alesund-dec15-2003-2016.toml");
  EXPECT_EQ(c.soundings.kind, SoundingSourceKind::File);
  EXPECT_EQ(c.soundings.years.size(), 14u);
  EXPECT_EQ(c.soundings.years.front(), 2003);
  EXPECT_EQ(c.soundings.years.back(), 2016);
  EXPECT_TRUE(selected(c.soundings, unix_time(2009, 12, 15, 12)));
  EXPECT_FALSE(selected(c.soundings, unix_time(2009, 12, 15, 0)));
  EXPECT_FALSE(selected(c.soundings, unix_time(2009, 12, 16, 12)));
  EXPECT_FALSE(selected(c.soundings, unix_time(2017, 12, 15, 12)));
}

// The date selection of the 2003-2016 study applied to an IGRA2 station file we ship.
TEST(EnsembleConfig, DateSelectionOnIgra2File) {
  SoundingSelection s;
  s.kind = SoundingSourceKind::File;
  s.path = fs::path(SABAT_SOURCE_DIR) / "soundings/igra2/USM00070026-data.txt";
  s.path_text = s.path.string();
  std::vector<std::string> w;
  const auto all = resolve_soundings(s, "test", w);
  ASSERT_FALSE(all.empty());
  // Select the day and hour of the first sounding, in its year only.
  const CivilTime first = civil_time(all.front().time_unix);
  s.years = {first.year};
  s.months = {first.month};
  s.days = {first.day};
  s.hours = {first.hour};
  const auto sel = resolve_soundings(s, "test", w);
  ASSERT_GE(sel.size(), 1u);
  for (const auto& d : sel) EXPECT_TRUE(selected(s, d.time_unix));
  // The 15 December 12 UT 2003-2016 selection on a file that lacks them is an error naming the key.
  s.years.clear();
  for (int y = 2003; y <= 2016; ++y) s.years.push_back(y);
  s.months = {12};
  s.days = {15};
  s.hours = {12};
  bool none = true;
  for (const auto& d : all) none = none && !selected(s, d.time_unix);
  if (none) {
    try {
      resolve_soundings(s, "test.toml", w);
      FAIL() << "expected InputError";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("soundings.file"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("matches none"), std::string::npos) << e.what();
    }
  }
}

namespace {
void expect_error(const std::string& text, const std::vector<std::string>& fragments) {
  const fs::path dir = test_util::temp_dir("cfg");
  const fs::path f = dir / "bad.toml";
  std::ofstream(f) << text;
  try {
    EnsembleConfig c = load_ensemble_file(f);
    std::vector<std::string> w;
    resolve_soundings(c.soundings, c.source.string(), w);
    FAIL() << "expected InputError for:\n" << text;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.toml"), std::string::npos) << msg;
    for (const std::string& frag : fragments)
      EXPECT_NE(msg.find(frag), std::string::npos) << "missing '" << frag << "' in: " << msg;
  }
}
}  // namespace

TEST(EnsembleConfig, UnknownTopLevelKey) {
  expect_error(test_util::small_ensemble_text() + "membres = 3\n", {"membres"});
}

TEST(EnsembleConfig, UnknownKeyInUncertain) {
  expect_error(test_util::small_ensemble_text() +
                   "[[uncertain]]\nname = \"drag.K_CD\"\ndistribution = \"normal\"\nmean = 19.8\n"
                   "sigma = 1.2\nsigam = 3\n",
               {"sigam", "known keys"});
}

TEST(EnsembleConfig, NegativeSigma) {
  expect_error(test_util::small_ensemble_text() +
                   "[[uncertain]]\nname = \"drag.K_CD\"\ndistribution = \"normal\"\nmean = 19.8\n"
                   "sigma = -1.2\n",
               {"sigma", "-1.2", ">= 0"});
}

TEST(EnsembleConfig, UnknownParameterListsValidOnes) {
  expect_error(test_util::small_ensemble_text() +
                   "[[uncertain]]\nname = \"drag.KCD\"\ndistribution = \"fixed\"\nvalue = 1\n",
               {"drag.KCD", "valid names", "drag.K_CD", "ballast.mass_kg"});
}

TEST(EnsembleConfig, TableFormOfUncertain) {
  const fs::path dir = test_util::temp_dir("cfg");
  std::ofstream(dir / "ok.toml") << test_util::small_ensemble_text()
                                 << "[uncertain.\"drag.k1\"]\ndistribution = \"uniform\"\n"
                                    "min = 1e7\nmax = 2e7\n";
  const EnsembleConfig c = load_ensemble_file(dir / "ok.toml");
  ASSERT_EQ(c.uncertain.size(), 1u);
  EXPECT_EQ(c.uncertain[0].name, "drag.k1");
  EXPECT_EQ(c.uncertain[0].distribution.kind, DistributionKind::Uniform);
}

TEST(EnsembleConfig, ImpossibleDistributions) {
  expect_error(
      test_util::small_ensemble_text() +
          "[[uncertain]]\nname = \"drag.k1\"\ndistribution = \"uniform\"\nmin = 2\nmax = 1\n",
      {"min < max"});
  // A uniform over +-1e308: max - min is inf, every draw would be inf or NaN.
  expect_error(test_util::small_ensemble_text() +
                   "[[uncertain]]\nname = \"gas.free_lift\"\ndistribution = \"uniform\"\n"
                   "min = -1e308\nmax = 1e308\n",
               {"max - min overflows"});
  expect_error(test_util::small_ensemble_text() +
                   "[[uncertain]]\nname = \"drag.k1\"\ndistribution = \"gauss\"\n",
               {"distribution", "gauss", "truncated-normal"});
  expect_error(test_util::small_ensemble_text() +
                   "[[uncertain]]\nname = \"drag.k1\"\ndistribution = \"lognormal\"\nmedian = -1\n"
                   "sigma_ln = 0.1\n",
               {"median", "> 0"});
}

TEST(EnsembleConfig, EmptyDateSelection) {
  std::string t = test_util::small_ensemble_text();
  t.replace(t.find("days = [1, 2]"), 13, "days = [31]");
  expect_error(t, {"soundings.folder", "matches none", "2019-"});
  std::string t2 = test_util::small_ensemble_text();
  t2.replace(t2.find("days = [1, 2]"), 13, "days = []");
  expect_error(t2, {"soundings.days", "must not be empty"});
  std::string t3 = test_util::small_ensemble_text();
  t3.replace(t3.find("months = [12]"), 13, "months = [13]");
  expect_error(t3, {"soundings.months", "13"});
}

TEST(EnsembleConfig, FolderWithoutSoundings) {
  const fs::path empty = test_util::temp_dir("nosoundings");
  std::ofstream(empty / "notes.txt") << "not a sounding\n";
  std::string t = test_util::small_ensemble_text();
  const std::string key = "folder = \"";
  const auto a = t.find(key) + key.size();
  t.replace(a, t.find('"', a) - a, empty.string());
  expect_error(t, {"soundings.folder", "no usable sounding"});
  std::string t2 = test_util::small_ensemble_text();
  const auto b = t2.find(key) + key.size();
  t2.replace(b, t2.find('"', b) - b, "/does/not/exist");
  expect_error(t2, {"soundings.folder", "/does/not/exist", "no such folder"});
}

TEST(EnsembleConfig, MissingAndConflictingSections) {
  expect_error("members = 3\n", {"flight"});
  std::string t = test_util::small_ensemble_text();
  t.replace(t.find("[soundings]"), 11, "[soundings]\nfile = \"x.txt\"");
  expect_error(t, {"exactly one of folder, glob, file"});
  std::string t2 = test_util::small_ensemble_text();
  t2.replace(t2.find("members = "), 10, "members = -");
  expect_error(t2, {"members", ">= 1"});
}

TEST(EnsembleConfig, GlobSource) {
  std::string t = test_util::small_ensemble_text();
  const std::string key = "folder = \"";
  const auto a = t.find(key);
  const auto e = t.find('"', a + key.size());
  t.replace(
      a, e + 1 - a,
      "glob = \"" + std::string(SABAT_SOURCE_DIR) + "/soundings/ny-alesund/ID_01004_201912*\"");
  const fs::path dir = test_util::temp_dir("cfg");
  std::ofstream(dir / "glob.toml") << t;
  const EnsembleConfig c = load_ensemble_file(dir / "glob.toml");
  std::vector<std::string> w;
  EXPECT_EQ(resolve_soundings(c.soundings, "glob.toml", w).size(), 2u);  // days 1 and 2
}

// [soundings] above_top and min_top_m: bad values name the key, the value
// and what is allowed; a threshold above every top is an error naming the key.
TEST(EnsembleConfig, AboveTopAndMinTopErrors) {
  auto error_of = [](const std::string& extra_soundings) {
    std::string text = test_util::small_ensemble_text(2, 600.0);
    const std::string key = "hours = [12]\n";
    text.replace(text.find(key), key.size(), key + extra_soundings);
    try {
      prepare_ensemble(parse_ensemble_toml(text, "t.toml", "."));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string bad = error_of("above_top = \"clamp\"\n");
  EXPECT_NE(bad.find("above_top"), std::string::npos) << bad;
  EXPECT_NE(bad.find("clamp"), std::string::npos) << bad;
  EXPECT_NE(bad.find("\"extend\""), std::string::npos) << bad;
  EXPECT_NE(bad.find("\"none\""), std::string::npos) << bad;
  EXPECT_EQ(error_of("above_top = \"none\"\n"), "");
  const std::string all = error_of("min_top_m = 60000.0\n");
  EXPECT_NE(all.find("min_top_m"), std::string::npos) << all;
  EXPECT_NE(all.find("excludes every"), std::string::npos) << all;
  EXPECT_NE(error_of("min_top_m = -5.0\n").find("min_top_m"), std::string::npos);
}

// min_top_m excludes the soundings whose data end lower, with a warning
// naming each; the others fly. December 2019 days 1-15: the three tops below
// 29.5 km (25 951, 27 582 and 29 006 m geometric, 13-15 December) go, eleven
// stay (the next lowest top, 12 December, is 30.45 km).
TEST(EnsembleConfig, MinTopExcludesLowSoundingsWithAWarning) {
  std::string text = test_util::small_ensemble_text(2, 600.0);
  text.replace(text.find("days = [1, 2]\n"), 14,
               "days = [1, 2, 3, 4, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]\nmin_top_m = 29500.0\n");
  const PreparedEnsemble p = prepare_ensemble(parse_ensemble_toml(text, "t.toml", "."));
  EXPECT_EQ(p.dates.size() + p.excluded.size(), 14u);
  EXPECT_EQ(p.excluded.size(), 3u);
  std::size_t named = 0;
  for (const ExcludedSounding& e : p.excluded) {
    EXPECT_NE(e.reason.find("min_top_m"), std::string::npos) << e.reason;
    for (const std::string& w : p.warnings)
      if (w.find(e.date.file.string()) != std::string::npos &&
          w.find("min_top_m") != std::string::npos)
        ++named;
  }
  EXPECT_EQ(named, 3u);
  for (const auto& a : p.atmospheres) EXPECT_GE(a->top_m(), 29500.0);
}

// The key table of ensemble files (ensemble/keys.hpp): the docs carry the
// tables it generates; SABAT_UPDATE_DOCS=1 rewrites them.
TEST(EnsembleKeys, DocsTablesAreTheGeneratedOnes) {
  sabat::test::expect_generated_tables(fs::path(SABAT_SOURCE_DIR) / "docs/ensemble-file.md", "keys",
                                       ensemble_key_tables(), ensemble_keys_markdown,
                                       "EnsembleKeys.DocsTables");
}

// Every row names a distinct key with a description; every default a number
// holds lies within its bounds (or is unset).
TEST(EnsembleKeys, EveryKeyOnceWithItsDefaultInBounds) {
  std::set<std::string> names;
  EnsembleConfig d;
  for (const EnsembleKey& k : ensemble_keys()) {
    EXPECT_TRUE(names.insert(k.name()).second) << k.name() << " twice";
    EXPECT_FALSE(k.description.empty()) << k.name();
    if (const auto* ref = std::get_if<double& (*)(EnsembleConfig&)>(&k.slot)) {
      const double v = (*ref)(d) / k.scale;
      EXPECT_TRUE(std::isnan(v) || k.bounds.contains(v)) << k.name() << " default " << v;
    }
  }
  // The keys that are the flight's take the flight key's bounds (written once).
  EXPECT_EQ(ensemble_key("soundings", "blend_max_gap_h").bounds.text(), "in [1, 240]");
  EXPECT_EQ(ensemble_key("run", "max_memory_gb").bounds.text(), "in (0, 100000]");
}

// Every bounded number of an ensemble file is refused just outside its
// bounds, naming file, line, key, value and the bound.
TEST(EnsembleKeys, ReaderRefusesNumbersOutsideTheirBounds) {
  const std::string src = SABAT_SOURCE_DIR;
  const auto parse = [&](const EnsembleKey& k, const std::string& v) {
    const std::string line = fmt::format("{} = {}\n", k.key, v);
    std::string text = k.table.empty() ? line : "";
    text +=
        "[flight.launch]\ntime = \"2019-12-15T12:00:00Z\"\n[flight.gas]\nfree_lift = 0.1\n"
        "[soundings]\nfolder = \"" +
        src + "/soundings/ny-alesund\"\n";
    if (k.table == "soundings") text += line;
    if (!k.table.empty() && k.table != "soundings") text += fmt::format("[{}]\n{}", k.table, line);
    (void)parse_ensemble_toml(text, "keys.toml", ".");
  };
  const int checked =
      sabat::test::expect_bounds_refused<EnsembleConfig>(ensemble_keys(), parse, "keys.toml");
  EXPECT_GE(checked, 12);
}
