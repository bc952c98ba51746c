// The ensemble file's dataset tables (ensemble/schema.hpp, kSeriesColumns in
// runner.hpp): the docs tables are the generated ones, the series table is
// the members' record layout (every series read back where it was written,
// in memory and through the scratch file), and the time-grid statistics the
// table names are the values of GridStats.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>
#include <string>

#include "../key_tables.hpp"
#include "sabat/ensemble/schema.hpp"

using namespace sabat::ensemble;
namespace fs = std::filesystem;

// docs/output-ensemble.md carries the members, timeseries, distributions,
// landing and tracks tables generated from schema.hpp; SABAT_UPDATE_DOCS=1 rewrites them.
TEST(EnsembleDatasets, DocsTablesAreTheGeneratedOnes) {
  sabat::test::expect_generated_tables(
      fs::path(SABAT_SOURCE_DIR) / "docs/output-ensemble.md", "datasets",
      {"members", "timeseries", "distributions", "landing", "tracks"},
      [](std::string_view t) { return datasets_markdown(t); }, "EnsembleDatasets.DocsTables");
}

// docs/output-window.md carries the window file's /timeseries table, from
// the same tables (the statistics marked for the window file).
TEST(EnsembleDatasets, WindowDocsTableIsTheGeneratedOne) {
  sabat::test::expect_generated_tables(
      fs::path(SABAT_SOURCE_DIR) / "docs/output-window.md", "datasets", {"window_timeseries"},
      [](std::string_view t) { return datasets_markdown(t); }, "EnsembleDatasets.WindowDocs");
}

// Every dataset name of a group occurs once.
TEST(EnsembleDatasets, NamesAreDistinct) {
  std::set<std::string> members{"member"};
  for (const MemberColumn& c : member_columns()) {
    EXPECT_TRUE(members.insert(c.name).second) << c.name;
    EXPECT_NE(c.integer == nullptr, c.text == nullptr) << c.name;
  }
  for (const MemberField& f : kMemberFields) EXPECT_TRUE(members.insert(f.name).second) << f.name;
  std::set<std::string> ts{"time", "percentile", "t_s", "percentiles"};
  std::size_t n = 0;
  for (const GridMembers& set : kGridMembers) {
    EXPECT_TRUE(ts.insert(set.count_name).second) << set.count_name;
    for (const GridSeries& gs : kGridSeries) {
      EXPECT_TRUE(series_column(gs.series).on_grid);
      for (const GridStatistic& x : kGridStatistics) {
        if (x.held_only && !set.held) continue;
        EXPECT_TRUE(ts.insert(grid_dataset_name(series_column(gs.series), set, x)).second);
        ++n;
      }
    }
  }
  // 2 series x (5 statistics aloft + 7 over all members).
  EXPECT_EQ(n, 24u);
  std::set<std::string> landing;
  for (const LandingDataset& d : landing_datasets()) {
    EXPECT_TRUE(landing.insert(d.name).second) << d.name;
    EXPECT_NE(d.scalar == nullptr, d.values == nullptr) << d.name;
    EXPECT_EQ(d.scalar != nullptr, std::string_view(d.dims).empty()) << d.name;
  }
  std::set<std::string> distribution{"percentile"};
  for (const DistributionDataset& d : distribution_datasets()) {
    EXPECT_TRUE(distribution.insert(d.name).second) << d.name;
    EXPECT_NE(d.scalar == nullptr, d.values == nullptr) << d.name;
  }
  EXPECT_THROW(datasets_markdown("nothing"), sabat::InputError);
}

// The record of a member is the series of kSeriesColumns one after the
// other: a record whose values are their own positions reads back, series
// by series, as the consecutive positions, in memory and in a scratch file.
TEST(EnsembleDatasets, SeriesTableIsTheRecordLayout) {
  for (const std::size_t spill : {std::size_t{1} << 30, std::size_t{0}}) {
    EnsembleRun r;
    const std::size_t n_grid = 7, n_track = 3, members = 2;
    allocate_series(r, members, n_grid, n_track, spill, fs::temp_directory_path());
    EXPECT_EQ(static_cast<bool>(r.scratch), spill == 0);
    ASSERT_EQ(r.record_floats(), 2 * n_grid + 3 * n_track);
    std::vector<float> rec(r.record_floats());
    for (std::size_t i = 0; i < rec.size(); ++i) rec[i] = static_cast<float>(1000 + i);
    write_member_series(r, 1, rec.data());
    std::size_t offset = 0;
    for (const SeriesColumn& c : kSeriesColumns) {
      const std::size_t len = c.on_grid ? n_grid : n_track;
      std::vector<float> got(len);
      read_series(r, 1, c.series, 0, len, got.data());
      for (std::size_t k = 0; k < len; ++k)
        EXPECT_EQ(got[k], static_cast<float>(1000 + offset + k)) << c.name << " " << k;
      if (!r.scratch) {  // in memory, slot 0 (never written) is NaN
        read_series(r, 0, c.series, 0, len, got.data());
        for (float v : got) EXPECT_TRUE(std::isnan(v)) << c.name;
      }
      const std::vector<double> all = series_doubles(r, c.series);
      ASSERT_EQ(all.size(), members * len);
      EXPECT_EQ(all[len], static_cast<double>(1000 + offset)) << c.name;
      offset += len;
    }
    EXPECT_EQ(offset, r.record_floats());
  }
}

// The statistics the table names are GridStats' values: the mean's error
// std / sqrt(n) (NaN below two members), percentiles [time][percentile].
TEST(EnsembleDatasets, GridValuesAreTheStatistics) {
  GridStats s;
  s.mean = {1.0, 2.0, 3.0};
  s.std = {0.5, 4.0, 9.0};
  s.min = {0.0, 1.0, 2.0};
  s.max = {2.0, 3.0, 4.0};
  s.n = {1, 4, 9};
  s.percentiles = {{10.0, 11.0, 12.0}, {20.0, 21.0, 22.0}};
  s.percentiles_mcse = {{0.1, 0.2, 0.3}};  // the second percentile's errors missing
  EXPECT_EQ(grid_values(s, GridStat::Mean, 2), s.mean);
  EXPECT_EQ(grid_values(s, GridStat::Max, 2), s.max);
  const std::vector<double> se = grid_values(s, GridStat::MeanMcse, 2);
  ASSERT_EQ(se.size(), 3u);
  EXPECT_TRUE(std::isnan(se[0]));
  EXPECT_DOUBLE_EQ(se[1], 2.0);
  EXPECT_DOUBLE_EQ(se[2], 3.0);
  EXPECT_EQ(grid_values(s, GridStat::Percentiles, 2),
            (std::vector<double>{10.0, 20.0, 11.0, 21.0, 12.0, 22.0}));
  const std::vector<double> pe = grid_values(s, GridStat::PercentilesMcse, 2);
  ASSERT_EQ(pe.size(), 6u);
  EXPECT_DOUBLE_EQ(pe[2], 0.2);
  EXPECT_TRUE(std::isnan(pe[3]));
  const GridStatistic& mean = kGridStatistics[0];
  EXPECT_EQ(grid_dataset_name(series_column(Series::VUp), kGridMembers[1], mean), "v_up_all_mean");
  EXPECT_EQ(grid_long_name(series_column(Series::Altitude), kGridMembers[0], mean),
            std::string("altitude: mean ") + kAloft);
}
