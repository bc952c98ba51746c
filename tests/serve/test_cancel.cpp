// Cancelling a run (ensemble::RunOptions::cancel, RunSettings::cancel): what
// `sabat serve` uses to stop a job.
#include <gtest/gtest.h>

#include <atomic>

#include "sabat/core/error.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/runner.hpp"
#include "sabat/sabat.hpp"

namespace {

using namespace sabat;

const std::string kGfs = std::string(SABAT_SOURCE_DIR) + "/ensembles/gfs-2011-01-15-ensemble.toml";

// One thread: the member that sets the flag is the last one flown.
TEST(RunCancel, StopsAfterTheMembersInFlight) {
  ensemble::EnsembleConfig cfg = ensemble::load_ensemble_file(kGfs);
  cfg.members = 12;
  const ensemble::PreparedEnsemble p = ensemble::prepare_ensemble(cfg);
  std::atomic<bool> cancel{false};
  std::atomic<int> flown{0};
  ensemble::RunOptions o;
  o.threads = 1;
  o.cancel = &cancel;
  o.on_member = [&](const ensemble::EnsembleRun&) {
    if (++flown == 3) cancel = true;
  };
  EXPECT_THROW(ensemble::run_ensemble(p, o), Cancelled);
  EXPECT_EQ(flown.load(), 3);
  // Not set: the same run completes.
  cancel = false;
  flown = 0;
  o.on_member = [&](const ensemble::EnsembleRun&) { ++flown; };
  EXPECT_EQ(ensemble::run_ensemble(p, o).members.size(), 12u);
  EXPECT_EQ(flown.load(), 12);
}

TEST(RunCancel, ThroughTheApiForEnsemblesAndWindows) {
  std::atomic<bool> cancel{true};
  RunSettings s;
  s.members = 4;
  s.threads = 2;
  s.cancel = &cancel;
  EXPECT_THROW(run_ensemble(std::filesystem::path(kGfs), s), Cancelled);
  window::WindowConfig w = window::load_window_file(std::string(SABAT_SOURCE_DIR) +
                                                    "/ensembles/ny-alesund-2019-window.toml");
  w.ensemble.members = 2;
  EXPECT_THROW(run_window(std::move(w), s), Cancelled);
}

}  // namespace
