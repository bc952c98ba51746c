#pragma once
// Fuzz harnesses: one per reader. Each takes arbitrary bytes, feeds them to
// the reader and uses what it returns. A reader may refuse its input with an
// InputError (the harness swallows it); anything else is a defect the
// fuzzer reports: a crash, a sanitizer report, another exception, or a
// property check below that fails (std::abort with a message).
//
// The same functions serve the libFuzzer targets (tests/fuzz/fuzz_*.cpp,
// -DSABAT_FUZZ=ON, docs/fuzzing.md) and the CTest replay of the seed corpus
// and of every input that once crashed (tests/fuzz/test_corpus.cpp).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace sabat::fuzz {

//! A harness: bytes in, returns normally or aborts.
using Harness = void (*)(const std::uint8_t* data, std::size_t size);

struct Target {
  const char* name;  //!< also the folder of its corpus: tests/fuzz/corpus/<name>/
  Harness run;
};

//! Every target, in a fixed order.
const std::vector<Target>& targets();

//! The harness of a target by name (nullptr when unknown).
Harness find(const std::string& name);

}  // namespace sabat::fuzz
