// libFuzzer entry point of one target: SABAT_FUZZ_TARGET names it (set per
// executable in tests/fuzz/CMakeLists.txt).
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "harness.hpp"

// A C library asked for an absurd amount of memory (netcdf-c allocates
// what a corrupt header declares, e.g. 34 GB): without the sanitizers
// calloc returns NULL and the reader an error (an InputError); the
// sanitizer's allocator is made to do the same. C++ allocations (new)
// that fail are still reported.
extern "C" const char* __asan_default_options() {
  return "allocator_may_return_null=1";
}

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
