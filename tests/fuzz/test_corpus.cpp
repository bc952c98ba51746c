// Replays every seed input (tests/fuzz/corpus/<target>/) and every input that
// once made a reader fail (tests/fuzz/regressions/<target>/) through its
// harness: none may crash, abort or throw anything but the InputError the
// harness expects. Runs in every build, under the sanitizers in the ASan build.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <cstring>
#include <string>

#include "harness.hpp"
#include "sabat/core/error.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/flight/config_toml.hpp"
#include "sabat/window/config.hpp"

namespace fs = std::filesystem;

namespace {
std::size_t replay(const std::string& kind) {
  std::size_t n = 0;
  const fs::path root = fs::path(SABAT_SOURCE_DIR) / "tests/fuzz" / kind;
  for (const sabat::fuzz::Target& t : sabat::fuzz::targets()) {
    const fs::path dir = root / t.name;
    if (!fs::is_directory(dir)) continue;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (!e.is_regular_file()) continue;
      std::ifstream f(e.path(), std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(f)),
                              std::istreambuf_iterator<char>());
      SCOPED_TRACE(e.path().string());
      EXPECT_NO_THROW(t.run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
      ++n;
    }
  }
  return n;
}
}  // namespace

TEST(FuzzCorpus, EveryTargetHasASeedCorpus) {
  for (const sabat::fuzz::Target& t : sabat::fuzz::targets()) {
    const fs::path dir = fs::path(SABAT_SOURCE_DIR) / "tests/fuzz/corpus" / t.name;
    EXPECT_TRUE(fs::is_directory(dir) && !fs::is_empty(dir)) << dir;
  }
}

TEST(FuzzCorpus, SeedInputsReplayCleanly) {
  EXPECT_GT(replay("corpus"), 20u);
}

TEST(FuzzCorpus, CrashRegressionsReplayCleanly) {
  replay("regressions");
}

// libFuzzer runs the empty input first: the TOML targets of every file kind
// must refuse it as an input error naming what is missing (an empty file is
// the most common broken input), not crash or abort.
TEST(FuzzRegressions, EmptyFilesAreInputErrorsNamingWhatIsMissing) {
  auto message = [](auto parse) {
    try {
      parse();
    } catch (const sabat::InputError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  for (const char* text : {"", "\n", "# only a comment\n"}) {
    SCOPED_TRACE(text);
    EXPECT_NE(message([&] {
                return sabat::ensemble::parse_ensemble_toml(text, "e.toml", "/nonexistent");
              }).find("e.toml:1: flight: is required"),
              std::string::npos);
    EXPECT_NE(message([&] {
                return sabat::window::parse_window_toml(text, "w.toml", "/nonexistent");
              }).find("w.toml:1: candidates: is required"),
              std::string::npos);
    EXPECT_NE(message([&] {
                return sabat::flight::parse_flight_toml(text, "f.toml", "/nonexistent");
              }).find("f.toml: launch.time is missing"),
              std::string::npos);
    for (const char* target : {"toml_flight", "toml_ensemble", "toml_window"}) {
      const sabat::fuzz::Harness h = sabat::fuzz::find(target);
      ASSERT_NE(h, nullptr) << target;
      EXPECT_NO_THROW(h(reinterpret_cast<const std::uint8_t*>(text), std::strlen(text)))
          << target;
    }
  }
}
