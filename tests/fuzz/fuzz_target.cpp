// libFuzzer entry point of one target: SABAT_FUZZ_TARGET names it (set per
// executable in tests/fuzz/CMakeLists.txt).
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "harness.hpp"

namespace {
const sabat::fuzz::Harness kRun = sabat::fuzz::find(SABAT_FUZZ_TARGET);
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (kRun == nullptr) {
    std::fprintf(stderr, "unknown fuzz target %s\n", SABAT_FUZZ_TARGET);
    std::abort();
  }
  kRun(data, size);
  return 0;
}
