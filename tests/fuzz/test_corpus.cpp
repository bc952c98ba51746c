// Replays every seed input (tests/fuzz/corpus/<target>/) and every input that
// once made a reader fail (tests/fuzz/regressions/<target>/) through its
// harness: none may crash, abort or throw anything but the InputError the
// harness expects. Runs in every build, under the sanitizers in the ASan build.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "harness.hpp"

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
