// The members' series in a scratch file (scratch.hpp): a spilled run holds
// the same series as one in memory, bit for bit, the statistics read in
// blocks of grid times equal those of the whole grid at once, packing and
// unpacking (MPI, checkpoints) go through either, and no scratch file is
// left behind, after success or failure.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "sabat/core/error.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/run_buffer.hpp"
#include "sabat/ensemble/runner.hpp"
#include "sabat/ensemble/scratch.hpp"
#include "test_util.hpp"

using namespace sabat;
using namespace sabat::ensemble;
namespace fs = std::filesystem;

namespace {

PreparedEnsemble prepare_tracked(int members) {
  std::string text = test_util::small_ensemble_text(members, 3600.0);
  text += "tracks = true\ntrack_step_s = 300.0\n";  // under [statistics]
  text +=
      "[[uncertain]]\nname = \"gas.free_lift\"\ndistribution = \"uniform\"\nmin = 0.12\n"
      "max = 0.2\n";
  return prepare_ensemble(parse_ensemble_toml(text, "test.toml", "."));
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

void expect_same_grid(const GridStats& a, const GridStats& b) {
  EXPECT_TRUE(same_bits(a.mean, b.mean));
  EXPECT_TRUE(same_bits(a.std, b.std));
  EXPECT_EQ(a.n, b.n);
  ASSERT_EQ(a.percentiles.size(), b.percentiles.size());
  for (std::size_t q = 0; q < a.percentiles.size(); ++q)
    EXPECT_TRUE(same_bits(a.percentiles[q], b.percentiles[q]));
}

// A fresh, empty folder for a test's scratch files.
fs::path empty_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("sabat-test-scratch-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::size_t entries(const fs::path& d) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(d)) ++n;
  return n;
}

constexpr Series kAll[] = {Series::Altitude, Series::VUp, Series::TrackLat, Series::TrackLon,
                           Series::TrackAlt};

}  // namespace

TEST(SeriesScratch, SpilledRunEqualsInMemoryRunBitwise) {
  const PreparedEnsemble p = prepare_tracked(10);
  const fs::path dir = empty_dir("equal");
  RunOptions mem, spill;
  mem.threads = 1;
  spill.threads = 2;
  spill.spill_above_bytes = 0;
  spill.scratch_dir = dir;
  const EnsembleRun a = run_ensemble(p, mem);
  const EnsembleRun b = run_ensemble(p, spill);
  ASSERT_FALSE(a.scratch);
  ASSERT_TRUE(b.scratch);
  EXPECT_TRUE(b.altitude_m.empty() && b.track_lat_deg.empty());
  ASSERT_GT(a.n_track, 0u);
  // Every series of every member, bit for bit (NaN included: memcmp).
  for (const Series q : kAll) EXPECT_TRUE(same_bits(series_doubles(a, q), series_doubles(b, q)));
  // The in-memory arrays are what series_doubles returns for them.
  EXPECT_EQ(series_doubles(a, Series::VUp),
            std::vector<double>(a.v_up_mps.begin(), a.v_up_mps.end()));
  // The members' images (what MPI ranks send and checkpoints hold) are identical.
  EXPECT_EQ(pack_members(a), pack_members(b));

  // Statistics: in one block, in blocks of one grid time and of 7 (not a
  // divisor of the 61 grid times), from memory and from the scratch, all
  // equal to grid_stats over a compact copy of the kept members' rows.
  std::vector<float> alt, vup;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < a.members.size(); ++i) {
    if (!a.members[i].kept) continue;
    ++kept;
    alt.insert(alt.end(), a.altitude_m.begin() + static_cast<std::ptrdiff_t>(i * a.n_grid),
               a.altitude_m.begin() + static_cast<std::ptrdiff_t>((i + 1) * a.n_grid));
    vup.insert(vup.end(), a.v_up_mps.begin() + static_cast<std::ptrdiff_t>(i * a.n_grid),
               a.v_up_mps.begin() + static_cast<std::ptrdiff_t>((i + 1) * a.n_grid));
  }
  ASSERT_GE(kept, 8u);
  const std::vector<double>& pct = p.config.statistics.percentiles;
  const GridStats ref_alt = grid_stats(alt, kept, a.n_grid, pct);
  const GridStats ref_vup = grid_stats(vup, kept, a.n_grid, pct);
  ASSERT_EQ(ref_alt.n[30], static_cast<std::int64_t>(kept));  // aloft at 30 min: a real test
  for (const EnsembleRun* r : {&a, &b})
    for (const std::size_t bytes : {kStatisticsBlockBytes, std::size_t{1}, 7 * 4 * kept}) {
      const EnsembleStatistics s = compute_statistics(p, *r, bytes);
      expect_same_grid(s.altitude, ref_alt);
      expect_same_grid(s.v_up, ref_vup);
    }

  // Unpacking into a spilled run (MPI's rank 0 with a large block of its own).
  EnsembleRun c;
  allocate_series(c, 0, a.n_grid, a.n_track, 0, dir);
  ASSERT_TRUE(c.scratch);
  append_packed_members(pack_members(a), c);
  ASSERT_EQ(c.members.size(), a.members.size());
  for (const Series q : kAll) EXPECT_TRUE(same_bits(series_doubles(a, q), series_doubles(c, q)));
  // A run restored from a spilled one (resume) flies nothing and equals it.
  RunOptions again = spill;
  again.done = &b;
  again.on_member = [](const EnsembleRun&) { FAIL() << "a restored member was flown"; };
  const EnsembleRun d = run_ensemble(p, again);
  EXPECT_EQ(pack_members(d), pack_members(a));
  fs::remove_all(dir);
}

TEST(SeriesScratch, NoFileIsLeftBehind) {
  const PreparedEnsemble p = prepare_tracked(6);
  const fs::path dir = empty_dir("leftover");
  RunOptions o;
  o.threads = 2;
  o.spill_above_bytes = 0;
  o.scratch_dir = dir;
  // While the run writes its scratch file, the file has no name in the folder.
  std::atomic<int> seen{0}, named{0};
  o.on_member = [&](const EnsembleRun&) {
    ++seen;
    if (entries(dir) != 0) ++named;
  };
  {
    const EnsembleRun r = run_ensemble(p, o);
    ASSERT_TRUE(r.scratch);
    EXPECT_EQ(seen.load(), 6);
    EXPECT_EQ(named.load(), 0);
    // Its data are there all the same.
    float x = 0.0f;
    read_series(r, 5, Series::Altitude, 10, 1, &x);
    EXPECT_GT(x, 100.0f);
  }
  EXPECT_EQ(entries(dir), 0u);
  // A run that fails (its on_member throws, as a full checkpoint disk does).
  o.on_member = [](const EnsembleRun& one) {
    if (one.members[0].id == 2) throw RunError("test: checkpoint disk full");
  };
  EXPECT_THROW(run_ensemble(p, o), RunError);
  EXPECT_EQ(entries(dir), 0u);
  fs::remove_all(dir);
  // A folder that cannot take the scratch file: an error naming it, before any flight.
  o.on_member = nullptr;
  o.scratch_dir = dir / "missing";
  try {
    run_ensemble(p, o);
    FAIL() << "expected RunError";
  } catch (const RunError& e) {
    EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos) << e.what();
  }
}

TEST(SeriesScratch, SmallRunsStayInMemory) {
  const PreparedEnsemble p = prepare_tracked(4);
  const EnsembleRun r = run_ensemble(p);  // 4 x (2 x 61 + 3 x 13) floats: far below 8 MB
  EXPECT_FALSE(r.scratch);
  EXPECT_EQ(r.altitude_m.size(), 4 * r.n_grid);
  // Out of range is an error, not a read past the end.
  float x = 0.0f;
  EXPECT_THROW(read_series(r, 4, Series::Altitude, 0, 1, &x), std::out_of_range);
  EXPECT_THROW(read_series(r, 0, Series::TrackLat, r.n_track, 1, &x), std::out_of_range);
}
