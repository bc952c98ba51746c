#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds with warnings as
# errors (in ./build-ci), runs every test (C++ and Python) with CTest.
#   bash scripts/test.sh
# Optional parts (the time each takes is printed at its end):
#   SABAT_TEST_MPI=0       builds no sabat-mpi and so skips its tests (ctest -L
#                          mpi, docs/mpi.md): about 30 s on 2 idle cores
#   SABAT_TEST_FUZZ=0      skips the short fuzz runs: each libFuzzer target for
#                          SABAT_FUZZ_RUNS (50 000) executions from seed
#                          SABAT_FUZZ_SEED (1), repeatable (./build-fuzz,
#                          clang; docs/fuzzing.md), 5-15 s each; a crash or a
#                          broken property fails
#   SABAT_TEST_SANITIZE=0  skips the whole suite once more under
#                          AddressSanitizer + UndefinedBehaviorSanitizer
#                          (./build-asan, docs/fuzzing.md; any report
#                          fails): about 12 minutes of build and 1 minute of
#                          tests on 2 cores
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --werror

# The stages' builds through ccache when it is there (scripts/setup.sh
# installs it), with paths relative to the checkout.
LAUNCHER=()
if command -v ccache > /dev/null 2>&1; then
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}"
  LAUNCHER=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi

stage_start=0
stage() { stage_start=$(date +%s); echo "sabat test: $1"; }
stage_done() { echo "sabat test: $1 took $(( $(date +%s) - stage_start )) s"; }

# The whole suite under ASan + UBSan. ecCodes' own allocations, which it
# leaves behind when a corrupt message ends in its assertion handler, are
# suppressed as leaks on purpose (src/atmosphere/grid_grib.cpp); LeakSanitizer
# would still write the count of what it suppressed into the report folder,
# which is no report: print_suppressions=0. Every sanitizer report, of a test or of
# a sabat process a test starts, is written to build-asan/sanitizer-reports/
# and fails the stage, whatever the exit code the test expected; a report
# also ends its process (-fno-sanitize-recover=all, halt_on_error) with
# exit code 86, which no test expects.
if [ "${SABAT_TEST_SANITIZE:-1}" != 0 ]; then
  stage "sanitizers (build-asan: ASan + UBSan, whole suite)"
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSABAT_SANITIZE=ON "${LAUNCHER[@]}" \
    -DSABAT_BUILD_BENCHMARKS=OFF > build-asan.log 2>&1 || { tail -40 build-asan.log; exit 1; }
  cmake --build build-asan -j"$(nproc)" >> build-asan.log 2>&1 ||
    { tail -60 build-asan.log; echo "sabat test: sanitizer build failed (full log: build-asan.log)"; exit 1; }
  reports="$PWD/build-asan/sanitizer-reports"
  rm -rf "$reports" && mkdir -p "$reports"
  status=0
  (cd build-asan &&
    ASAN_OPTIONS="halt_on_error=1:exitcode=86:detect_leaks=1:log_path=$reports/asan" \
    UBSAN_OPTIONS="halt_on_error=1:exitcode=86:print_stacktrace=1:log_path=$reports/ubsan" \
    LSAN_OPTIONS="print_suppressions=0" \
    ctest --output-on-failure -j"$(nproc)" --timeout 1800) || status=$?
  if [ -n "$(ls -A "$reports")" ]; then
    for f in "$reports"/*; do echo "== $f"; head -40 "$f"; done
    echo "sabat test: sanitizer reports in $reports"
    status=1
  fi
  stage_done "sanitizer stage"
  [ $status = 0 ] || exit 1
fi

# Short fuzz runs: every target from its seed corpus (tests/fuzz/corpus).
if [ "${SABAT_TEST_FUZZ:-1}" != 0 ]; then
  stage "fuzzing (build-fuzz: every target ${SABAT_FUZZ_RUNS:-50000} runs, seed ${SABAT_FUZZ_SEED:-1})"
  CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSABAT_FUZZ=ON -DSABAT_BUILD_TESTS=OFF -DSABAT_BUILD_BENCHMARKS=OFF "${LAUNCHER[@]}" \
    > build-fuzz.log 2>&1 || { tail -40 build-fuzz.log; exit 1; }
  cmake --build build-fuzz -j"$(nproc)" --target fuzz_all >> build-fuzz.log 2>&1 ||
    { tail -60 build-fuzz.log; echo "sabat test: fuzz build failed (full log: build-fuzz.log)"; exit 1; }
  # A fresh corpus each time: with the same seed, the same inputs.
  rm -rf build-fuzz/fuzz-work
  bash scripts/fuzz.sh build-fuzz --runs "${SABAT_FUZZ_RUNS:-50000}" --seed "${SABAT_FUZZ_SEED:-1}"
  stage_done "fuzz stage"
fi

cd build-ci
ctest --output-on-failure -j"$(nproc)" --timeout 900
